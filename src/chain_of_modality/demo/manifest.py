"""The ``demo.json`` manifest and the file names of a demo folder.

``demo.json`` (format ``chain-of-modality-demo``, version 1)::

    {
      "format": "chain-of-modality-demo", "version": 1,
      "fps": 30.0, "n_frames": 600, "width": 640, "height": 480,
      "modalities": ["image", "force", "hand"],
      "force_source": "emg",                     # "emg" | "audio" | null
      "emg": {"file": "emg.csv", "rate": 200.0, "channels": 8, "scale": null},   # or null
      "audio": {"file": "audio.wav"},            # file null: the video's own track; or null
      "camera": {"fx": 600.0, "fy": 600.0, "cx": 320.0, "cy": 240.0},            # or null
      "armband": "right",                        # arm wearing the EMG armband, or null
      "mirrored": false,                         # camera image mirrored (selfie view)?
      "notes": ""
    }

``fps``, ``n_frames``, ``width`` and ``height`` describe ``video.mp4`` and must agree with it;
``emg.rate`` and ``emg.channels`` are passed to the EMG reader (null: from the file, see
:mod:`chain_of_modality.demo.emg`); ``emg.scale`` is the muscle activation taken as full force,
in multiples of the demo's noise floor, from a calibration recording
(:func:`chain_of_modality.signals.force.emg_full_scale` with the demo's EMG as ``reference``;
null: the recording's own peak).
The manifest never names the task: a ``task`` key is refused, so that no reasoning stage
can read the answer off the input.
Unknown keys are refused too (a typo would otherwise be silently ignored).
"""

from __future__ import annotations

import difflib
from pathlib import Path, PurePosixPath
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, field_validator, model_validator

from chain_of_modality.errors import DemoFormatError
from chain_of_modality.jsonfile import STRICT, known_version, parse_json
from chain_of_modality.media.files import file_label, require_file
from chain_of_modality.plan.skills import Arm

FORMAT_NAME = "chain-of-modality-demo"
FORMAT_VERSION = 1

MANIFEST_FILE = "demo.json"
VIDEO_FILE = "video.mp4"
EMG_FILE = "emg.csv"
AUDIO_FILE = "audio.wav"
HANDS_FILE = "hands.json"
MASKS_DIR = "masks"
PLAN_FILE = "plan.json"
SYNTH_FILE = "synth.json"

Modality = Literal["image", "force", "hand"]
ForceSource = Literal["emg", "audio"]

MODALITIES: tuple[Modality, ...] = ("image", "force", "hand")

_FIX = "fix demo.json (or delete it to infer one from the files)"
_FORBIDDEN_KEYS = {
    "task": "the task name must not be in a demo (reasoning has to work it out from the recordings)",
}


class _Strict(BaseModel):
    """Frozen, no unknown keys, no silent type coercion ("30" is not a number)."""

    model_config = STRICT


class EmgInfo(_Strict):
    """Where the EMG is and how to read it.

    Attributes:
        file: file name inside the demo folder.
        rate: sample rate [Hz]; None: from the file's time column, else 200 Hz (Myo).
        channels: number of leading signal columns that are channels; None: all of them
            except trailing label-like columns.
        scale: activation counted as full force [multiples of the EMG noise floor], see
            :func:`chain_of_modality.signals.force.emg_full_scale`; None: the recording's own peak.
    """

    file: str = EMG_FILE
    rate: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    channels: int | None = Field(default=None, ge=1)
    scale: float | None = Field(default=None, gt=0, allow_inf_nan=False)

    @field_validator("file")
    @classmethod
    def _plain_name(cls, name: str) -> str:
        return _plain_file_name(name)


class AudioInfo(_Strict):
    """Where the sound is.

    Attributes:
        file: file name inside the demo folder; None: the audio track of ``video.mp4``.
    """

    file: str | None = AUDIO_FILE

    @field_validator("file")
    @classmethod
    def _plain_name(cls, name: str | None) -> str | None:
        return None if name is None else _plain_file_name(name)


class CameraIntrinsics(_Strict):
    """Pinhole camera intrinsics [px]: focal lengths and principal point."""

    fx: float = Field(gt=0, allow_inf_nan=False)
    fy: float = Field(gt=0, allow_inf_nan=False)
    cx: float = Field(allow_inf_nan=False)
    cy: float = Field(allow_inf_nan=False)


class DemoManifest(_Strict):
    """The validated content of ``demo.json`` (see the module docstring for the layout)."""

    format: Literal["chain-of-modality-demo"] = FORMAT_NAME
    version: Annotated[int, known_version(FORMAT_VERSION)] = FORMAT_VERSION
    fps: float = Field(gt=0, allow_inf_nan=False)
    n_frames: int = Field(ge=1)
    width: int = Field(ge=1)
    height: int = Field(ge=1)
    modalities: tuple[Modality, ...]
    force_source: ForceSource | None = None
    emg: EmgInfo | None = None
    audio: AudioInfo | None = None
    camera: CameraIntrinsics | None = None
    armband: Arm | None = None
    mirrored: bool = False
    notes: str = ""

    @field_validator("modalities")
    @classmethod
    def _unique_modalities(cls, modalities: tuple[Modality, ...]) -> tuple[Modality, ...]:
        if len(set(modalities)) != len(modalities):
            raise ValueError(f"modalities repeat a name: {list(modalities)}")
        return modalities

    @model_validator(mode="after")
    def _consistent(self) -> DemoManifest:
        if ("force" in self.modalities) != (self.force_source is not None):
            if self.force_source is None:
                raise ValueError(
                    "modalities has 'force' but force_source is null; set it to 'emg' or 'audio'"
                )
            raise ValueError(f"force_source is {self.force_source!r} but modalities lacks 'force'")
        if self.force_source is not None and getattr(self, self.force_source) is None:
            raise ValueError(f"force_source is {self.force_source!r} but {self.force_source} is null")
        if self.camera is not None and not (
            0 <= self.camera.cx <= self.width and 0 <= self.camera.cy <= self.height
        ):
            raise ValueError(
                f"camera principal point ({self.camera.cx:g}, {self.camera.cy:g}) lies outside the "
                f"{self.width}x{self.height} image"
            )
        return self

    @property
    def duration(self) -> float:
        """Video length [s]: ``n_frames / fps``."""
        return self.n_frames / self.fps

    def to_json(self) -> dict[str, Any]:
        """The ``demo.json`` document."""
        return self.model_dump(mode="json")


def parse_manifest(text: str, label: str = MANIFEST_FILE) -> DemoManifest:
    """Validate the text of a ``demo.json``.

    Args:
        text: the file's content.
        label: how messages name the file.

    Raises:
        DemoFormatError: not JSON, not an object, a ``task`` key, unknown keys, a missing
            or invalid field, or fields that contradict each other; one line naming them.
    """
    document = parse_json(text, Any, DemoFormatError, label=label, fix=_FIX)
    if not isinstance(document, dict):
        raise DemoFormatError(f"{label}: must hold a JSON object, got {type(document).__name__}; {_FIX}")
    for key, why in _FORBIDDEN_KEYS.items():
        if key in document:
            raise DemoFormatError(f"{label}: has a {key!r} key, but {why}; remove it")
    _check_keys(document, DemoManifest, label, where="")
    for section, model in (("emg", EmgInfo), ("audio", AudioInfo), ("camera", CameraIntrinsics)):
        if isinstance(document.get(section), dict):
            _check_keys(document[section], model, label, where=f"{section}.")
    missing = [key for key in ("format", "version") if key not in document]
    if missing:
        raise DemoFormatError(f"{label}: lacks {' and '.join(missing)}; a demo.json starts with {_header()}")
    return parse_json(text, DemoManifest, DemoFormatError, label=label, fix=_FIX)


def load_manifest(path: str | Path) -> DemoManifest:
    """Read and validate a ``demo.json`` file.

    Raises:
        DemoFormatError: the file is missing, empty, or invalid (see :func:`parse_manifest`).
    """
    path = Path(path)
    require_file(path, _FIX)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise DemoFormatError(f"{file_label(path)}: cannot be read ({error}); {_FIX}") from None
    return parse_manifest(text, file_label(path))


def _plain_file_name(name: str) -> str:
    """A file name inside the demo folder: no folders, no ``..``, nothing absolute."""
    pure = PurePosixPath(name)
    if not name or len(pure.parts) != 1 or name in (".", "..") or "\\" in name:
        raise ValueError(f"file must be a plain file name inside the demo folder, got {name!r}")
    return name


def _check_keys(document: dict[str, Any], model: type[BaseModel], label: str, where: str) -> None:
    """Refuse unknown keys, suggesting the closest known one."""
    allowed = list(model.model_fields)
    unknown = [key for key in document if key not in allowed]
    if not unknown:
        return
    hints = []
    for key in unknown:
        close = difflib.get_close_matches(str(key), allowed, n=1)
        hints.append(repr(f"{where}{key}") + (f" (did you mean {close[0]!r}?)" if close else ""))
    raise DemoFormatError(
        f"{label}: unknown key{'s' if len(unknown) > 1 else ''} {', '.join(hints)}; "
        f"allowed: {', '.join(allowed)}"
    )


def _header() -> str:
    return f'{{"format": "{FORMAT_NAME}", "version": {FORMAT_VERSION}, ...}}'
