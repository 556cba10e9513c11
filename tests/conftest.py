"""Shared fixtures: a factory of demo folders on ``tmp_path`` and the paths of the bundled real data.

``make_demo(...)`` writes a complete demo folder file by file (the manifest as a plain JSON
dict, EMG as CSV text, video and sound through PyAV), independently of ``save_demo``, so tests
of the readers do not depend on the writer. Every frame carries its own index as a barcode
(see :func:`frame_number`), so a test can tell which frame a decoder returned.
"""

from __future__ import annotations

import os

# MuJoCo picks its OpenGL backend when first imported: headless EGL (Mesa) unless the user chose one.
os.environ.setdefault("MUJOCO_GL", "egl")

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from chain_of_modality.media.audio import AudioRecording, write_wav
from chain_of_modality.media.video import write_video

DATA = Path(__file__).parent / "data"
MYO_DIR = DATA / "myo-emg"

CODE_BITS = 8  # a frame's index modulo 256, as 8 black/white stripes across its top half

_MALFORMED_VARIANTS = ("wrong-count", "empty-field", "non-numeric")
CORRUPTIONS = (
    "truncated-video",  # video.mp4 cut to half its bytes
    "empty-video",  # video.mp4 of 0 bytes
    "garbage-video",  # video.mp4 of random bytes
    "no-video",  # video.mp4 deleted
    "empty-emg",  # emg.csv of 0 bytes
    "nan-emg",  # 40 % of the EMG values are "nan"
    "text-emg",  # every EMG field is a word
    "empty-manifest",  # demo.json of 0 bytes
    "bad-json-manifest",  # demo.json with a syntax error
)


def frame_image(k: int, width: int, height: int) -> np.ndarray:
    """Frame ``k``: its index modulo 256 as stripes on top, a gray level below, (height, width, 3) uint8."""
    image = np.empty((height, width, 3), dtype=np.uint8)
    stripe = width // CODE_BITS
    for bit in range(CODE_BITS):
        image[: height // 2, bit * stripe : (bit + 1) * stripe] = 255 if (k >> bit) & 1 else 0
    image[: height // 2, CODE_BITS * stripe :] = 128
    image[height // 2 :] = (37 * k) % 256
    return image


def frame_number(image: np.ndarray) -> int:
    """The index (modulo 256) a decoded :func:`frame_image` carries, read back from its stripes."""
    height, width = image.shape[:2]
    stripe = width // CODE_BITS
    top = image[: height // 2].mean(axis=(0, 2))
    return sum(1 << bit for bit in range(CODE_BITS) if top[bit * stripe : (bit + 1) * stripe].mean() > 128)


def myo_like_emg(n: int, channels: int, rng: np.random.Generator) -> np.ndarray:
    """(n, channels) signed-byte EMG: noise with two bursts of contraction, as a Myo records."""
    envelope = np.full(n, 3.0)
    envelope[n // 5 : 2 * n // 5] = 40.0
    envelope[3 * n // 5 : 4 * n // 5] = 70.0
    return np.clip(np.round(rng.standard_normal((n, channels)) * envelope[:, None]), -128, 127)


@dataclass(frozen=True)
class DemoSpec:
    """What :func:`make_demo` wrote, for the test to compare against.

    Attributes:
        path: the demo folder.
        fps: frame rate [Hz].
        n_frames: frame count.
        width: frame width [px].
        height: frame height [px].
        emg: (n, channels) EMG values written (NaN on lines made malformed), or None.
        emg_rate: EMG rate [Hz].
        malformed_lines: how many EMG lines were made malformed.
        audio: the sound written, or None.
    """

    path: Path
    fps: float
    n_frames: int
    width: int
    height: int
    emg: np.ndarray | None
    emg_rate: float
    malformed_lines: int
    audio: AudioRecording | None

    @property
    def duration(self) -> float:
        return self.n_frames / self.fps


def _emg_lines(
    values: np.ndarray, rate: float, style: str, label_column: bool, time_offset: float
) -> tuple[list[str], str | None]:
    """Text lines of an EMG file in one of the styles, and its header (None for Myo style)."""
    n, channels = values.shape
    labels = (np.arange(n) >= n // 2).astype(int) * 7
    names = [f"emg{c + 1}" for c in range(channels)] + (["label"] if label_column and style != "myo" else [])
    rows = []
    for i in range(n):
        fields = [f"{v:g}" for v in values[i]]
        if label_column:
            fields.append(str(labels[i]))
        if style == "time-s":
            fields.insert(0, f"{time_offset + i / rate:.6f}")
        elif style == "time-ms":
            fields.insert(0, f"{(time_offset + i / rate) * 1e3:.3f}")
        rows.append(",".join(fields))
    header = {"myo": None, "header": ",".join(names), "time-s": "t," + ",".join(names)}
    header["time-ms"] = "time," + ",".join(names)  # no unit in the name: the magnitude tells ms
    return rows, header[style]


def _malform(rows: list[str], fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Spoil ``fraction`` of the lines in place (three kinds in turn); returns their indices."""
    chosen = np.sort(rng.choice(len(rows), size=int(round(fraction * len(rows))), replace=False))
    for j, i in enumerate(chosen):
        fields = rows[i].split(",")
        kind = _MALFORMED_VARIANTS[j % len(_MALFORMED_VARIANTS)]
        if kind == "wrong-count":
            fields = fields[:3]
        elif kind == "empty-field":
            fields[len(fields) // 2] = ""
        else:
            fields[-2] = "n/a"
        rows[i] = ",".join(fields)
    return chosen


def _corrupt(path: Path, corruption: str, rng: np.random.Generator) -> None:
    if corruption not in CORRUPTIONS:
        raise ValueError(f"unknown corruption {corruption!r}; known: {CORRUPTIONS}")
    video, emg, manifest = path / "video.mp4", path / "emg.csv", path / "demo.json"
    if corruption == "truncated-video":
        data = video.read_bytes()
        video.write_bytes(data[: len(data) // 2])
    elif corruption == "empty-video":
        video.write_bytes(b"")
    elif corruption == "garbage-video":
        video.write_bytes(rng.integers(0, 256, 20_000, dtype=np.uint8).tobytes())
    elif corruption == "no-video":
        video.unlink()
    elif corruption == "empty-emg":
        emg.write_text("")
    elif corruption in ("nan-emg", "text-emg"):
        lines = emg.read_text().splitlines()
        out = []
        for line in lines:
            fields = line.split(",")
            if corruption == "text-emg":
                fields = ["muscle"] * len(fields)
            else:
                fields = ["nan" if rng.random() < 0.4 else f for f in fields]
            out.append(",".join(fields))
        emg.write_text("\n".join(out) + "\n")
    elif corruption == "empty-manifest":
        manifest.write_text("")
    else:
        manifest.write_text(manifest.read_text()[:-5])


@pytest.fixture
def make_demo(tmp_path):
    """Factory of demo folders under ``tmp_path``: ``make_demo(name="demo", **options) -> DemoSpec``.

    Options (defaults give a 2 s, 30 fps, 64x48 demo with Myo-style EMG and nothing else):
        fps, n_frames, size=(width, height): the video.
        emg (bool), emg_rate [Hz], emg_channels, emg_style ("myo": no header, channels then a
            label column; "header": names, no time; "time-s"/"time-ms": a time column first),
            emg_label_column (bool), emg_duration_factor (EMG length / video length),
            emg_malformed_fraction (share of lines spoilt), emg_time_offset [s] (first timestamp).
        audio (None, "wav" or "muxed"), audio_rate [Hz], audio_duration_factor.
        hands (bool): a hands.json with both hands moving; masks (bool): a masks/ folder.
        manifest (bool): write demo.json; manifest_overrides: keys to set in it.
        corrupt: one of ``CORRUPTIONS``, applied last.
        seed: for every random choice.
    """

    def factory(
        name: str = "demo",
        *,
        fps: float = 30.0,
        n_frames: int = 60,
        size: tuple[int, int] = (64, 48),
        emg: bool = True,
        emg_rate: float = 200.0,
        emg_channels: int = 8,
        emg_style: str = "myo",
        emg_label_column: bool = True,
        emg_duration_factor: float = 1.0,
        emg_malformed_fraction: float = 0.0,
        emg_time_offset: float = 0.0,
        audio: str | None = None,
        audio_rate: int = 16_000,
        audio_duration_factor: float = 1.0,
        hands: bool = False,
        masks: bool = False,
        manifest: bool = True,
        manifest_overrides: dict | None = None,
        corrupt: str | None = None,
        seed: int = 0,
    ) -> DemoSpec:
        rng = np.random.default_rng(seed)
        path = tmp_path / name
        path.mkdir()
        width, height = size
        duration = n_frames / fps

        sound = None
        if audio is not None:
            n_audio = int(round(duration * audio_duration_factor * audio_rate))
            t = np.arange(n_audio) / audio_rate
            loud = (np.sin(2 * np.pi * t / max(duration, 1e-9)) > 0.5).astype(np.float32)
            sound = AudioRecording((0.1 + 0.6 * loud) * np.sin(2 * np.pi * 440 * t), float(audio_rate))
            if audio == "wav":
                write_wav(sound, path / "audio.wav")
        frames = (frame_image(k, width, height) for k in range(n_frames))
        write_video(path / "video.mp4", frames, fps, audio=sound if audio == "muxed" else None)

        values = None
        malformed = 0
        if emg:
            n_emg = int(round(duration * emg_duration_factor * emg_rate))
            values = myo_like_emg(n_emg, emg_channels, rng)
            rows, header = _emg_lines(values, emg_rate, emg_style, emg_label_column, emg_time_offset)
            if emg_malformed_fraction:
                spoilt = _malform(rows, emg_malformed_fraction, rng)
                values[spoilt] = np.nan
                malformed = len(spoilt)
            lines = ([header] if header else []) + rows
            (path / "emg.csv").write_text("\n".join(lines) + "\n")

        if hands:
            _write_hands(path / "hands.json", n_frames, fps, width, height)
        if masks:
            _write_masks(path / "masks", n_frames, fps, width, height)

        if manifest:
            force_source = "emg" if emg else "audio" if audio else None
            document = {
                "format": "chain-of-modality-demo",
                "version": 1,
                "fps": fps,
                "n_frames": n_frames,
                "width": width,
                "height": height,
                "modalities": ["image"] + (["force"] if force_source else []) + (["hand"] if hands else []),
                "force_source": force_source,
                "emg": {"file": "emg.csv", "rate": emg_rate, "channels": emg_channels, "scale": None}
                if emg
                else None,
                "audio": {"file": "audio.wav" if audio == "wav" else None} if audio else None,
                "camera": None,
                "armband": "right",
                "mirrored": False,
                "notes": "",
            }
            document.update(manifest_overrides or {})
            (path / "demo.json").write_text(json.dumps(document, indent=2))
        if corrupt is not None:
            _corrupt(path, corrupt, rng)
        return DemoSpec(
            path=path,
            fps=fps,
            n_frames=n_frames,
            width=width,
            height=height,
            emg=values,
            emg_rate=emg_rate,
            malformed_lines=malformed,
            audio=sound,
        )

    return factory


def _write_hands(path: Path, n_frames: int, fps: float, width: int, height: int) -> None:
    """Both hands sweeping across the image, the left one unseen in the first frames."""
    from chain_of_modality.hands.tracks import HandTracks, save_hands_json

    k = np.arange(n_frames)
    points = np.empty((n_frames, 2, 2, 2))
    for h in range(2):
        centre_x = width * (0.25 + 0.5 * h) + 5 * np.sin(k / 5)
        for tip, dy in enumerate((-3.0, 3.0)):
            points[:, h, tip, 0] = centre_x
            points[:, h, tip, 1] = height / 2 + dy
    confidence = np.full((n_frames, 2), 0.9)
    points[:3, 0] = np.nan
    confidence[:3, 0] = np.nan
    tracks = HandTracks(
        fps=fps,
        width=width,
        height=height,
        source="test-fixture",
        times=k / fps,
        points=points,
        confidence=confidence,
        interpolated=np.zeros((n_frames, 2), dtype=bool),
    )
    save_hands_json(tracks, path)


def _write_masks(path: Path, n_frames: int, fps: float, width: int, height: int) -> None:
    """A 'cap' box moving right one pixel a frame over a still 'bottle' box."""
    from chain_of_modality.demo.masks import write_masks

    def labels(k: int) -> np.ndarray:
        image = np.zeros((height, width), dtype=np.uint8)
        image[height // 2 :, 10:20] = 2
        image[5:15, 2 + k % (width - 12) : 12 + k % (width - 12)] = 1
        return image

    write_masks(path, (labels(k) for k in range(n_frames)), {"cap": 1, "bottle": 2}, fps)


@pytest.fixture
def myo_dir() -> Path:
    """The bundled real Myo EMG recordings (see tests/data/myo-emg/README.md)."""
    return MYO_DIR
