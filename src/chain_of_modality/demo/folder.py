"""A demo folder as one object on the video's frame clock: loading with validation, checking, saving.

Loading validates in the order that fails cheapest: the manifest first (before any video is
decoded), then the video (packets indexed, header checked, first frame decoded), then every
other file against the video: rates, frame counts, sizes and durations. ``load_demo`` raises
the first problem as a one-line :class:`DemoFormatError`; ``validate_demo`` collects them all.

A folder without ``demo.json`` still loads: the manifest is inferred from the files present
(``video.mp4``, optional ``emg.csv``, ``audio.wav`` or the video's own sound, ``hands.json``),
with a warning. ``plan.json`` and ``synth.json`` are never read here: they hold the answer,
and no reasoning stage may see them.

Saving is atomic: every file is written into a hidden sibling folder, which is then loaded
back as a check and renamed into place; an existing demo is replaced only once the new one is
complete, so a crash leaves either the old demo or the new one, never a half-written folder.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import uuid
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from chain_of_modality.demo.emg import EmgRecording, read_emg_csv, write_emg_csv
from chain_of_modality.demo.manifest import (
    AUDIO_FILE,
    EMG_FILE,
    HANDS_FILE,
    MANIFEST_FILE,
    MASKS_DIR,
    PLAN_FILE,
    SYNTH_FILE,
    VIDEO_FILE,
    Arm,
    AudioInfo,
    CameraIntrinsics,
    DemoManifest,
    EmgInfo,
    ForceSource,
    Modality,
    load_manifest,
)
from chain_of_modality.demo.masks import ObjectMasks, write_masks
from chain_of_modality.errors import ChainOfModalityError, DemoFormatError
from chain_of_modality.hands.tracks import HandTracks, load_hands_json, save_hands_json
from chain_of_modality.media.audio import AudioRecording, read_audio, write_wav
from chain_of_modality.media.files import file_label
from chain_of_modality.media.video import VideoReader, write_video

if TYPE_CHECKING:
    from chain_of_modality.plan.schema import TaskPlan
    from chain_of_modality.signals.force import ForceSignal

_T = TypeVar("_T")

_DURATION_TOLERANCE_S = 0.5  # a recording may be this much [s] longer or shorter than the video,
_DURATION_TOLERANCE_FRACTION = 0.05  # or this fraction of the video, whichever is more
_FPS_TOLERANCE = 1e-3  # relative: 29.97 and 30000/1001 agree, 25 and 30 do not
_RATE_TOLERANCE = 0.05  # relative: emg.rate against the rate of the file's time column
_MANIFEST_FIX = "fix demo.json (or delete it to infer one from the files)"
_STAGING_PREFIX = ".saving-"
_RETIRED_PREFIX = ".replaced-"


@dataclass(frozen=True)
class MultimodalDemo:
    """One multimodal human demonstration, every modality on the video's frame clock.

    Frame ``k`` is at ``k / fps`` seconds; EMG sample ``i`` at ``i / emg.rate`` and audio
    sample ``i`` at ``i / audio.rate`` seconds on the same clock. Build with
    :func:`load_demo`; use as a context manager (or call :meth:`close`) to release the video.

    Attributes:
        path: the demo folder.
        manifest: the validated (or inferred) ``demo.json``.
        video: the RGB frames.
        emg: raw muscle activity, if recorded.
        audio: sound (``audio.wav`` or the video's own track), if recorded.
        hands: fingertip tracks from ``hands.json``, if computed.
        masks: per-frame object masks, if the demo has them (synthetic demos do).
    """

    path: Path
    manifest: DemoManifest
    video: VideoReader
    emg: EmgRecording | None = None
    audio: AudioRecording | None = None
    hands: HandTracks | None = None
    masks: ObjectMasks | None = None

    def __enter__(self) -> MultimodalDemo:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        """Release the video decoder and the mask archive."""
        self.video.close()
        if self.masks is not None:
            self.masks.close()

    @property
    def fps(self) -> float:
        """Video frame rate [Hz]."""
        return self.manifest.fps

    @property
    def n_frames(self) -> int:
        """Number of video frames."""
        return self.manifest.n_frames

    @property
    def times(self) -> np.ndarray:
        """(n_frames,) frame times [s]: ``k / fps``."""
        return np.arange(self.n_frames) / self.fps

    @property
    def duration(self) -> float:
        """Video length [s]: ``n_frames / fps``."""
        return self.n_frames / self.fps

    @property
    def modalities(self) -> tuple[Modality, ...]:
        """What this demo offers reasoning: ``image``, ``force`` with a force source, ``hand`` with tracks.

        ``hand`` appears once ``hands.json`` exists (``com hands`` computes it from the video).
        """
        return _modalities(self.manifest.force_source, has_hands=self.hands is not None)

    @property
    def masks_dir(self) -> Path | None:
        """The ``masks/`` folder, None when the demo has no masks."""
        return None if self.masks is None else self.masks.path

    def force(self) -> ForceSignal | None:
        """Force on the frame clock from the manifest's force source (EMG or audio), one value a frame.

        Returns:
            The signal, ``n_frames`` long; None when the demo records no force.

        Raises:
            SignalError: the recording cannot be turned into force (flat, too short, ...).
        """
        from chain_of_modality.signals.force import audio_force, emg_force

        source = self.manifest.force_source
        if source == "emg" and self.emg is not None:
            scale = self.manifest.emg.scale if self.manifest.emg is not None else None
            return emg_force(self.emg.samples, self.emg.rate, self.fps, n_frames=self.n_frames, scale=scale)
        if source == "audio" and self.audio is not None:
            return audio_force(self.audio.samples, self.audio.rate, self.fps, n_frames=self.n_frames)
        return None


@dataclass(frozen=True)
class DemoParts:
    """The content of a new demo, for :func:`save_demo` (the synthetic generator builds these).

    Attributes:
        frames: (height, width, 3) uint8 RGB frames, even width and height; any iterable,
            consumed once while encoding.
        fps: frame rate [Hz].
        emg: raw EMG, sample 0 at frame 0.
        emg_lines: the EMG file as recorded, one line a sample of ``emg`` (e.g. the Myo-style
            lines of a synthetic armband, with their malformed lines); written as they are
            instead of rewriting ``emg``, whose rate and channels the manifest records.
        emg_scale: calibration for the force (``emg.scale`` of the manifest).
        audio: sound, sample 0 at frame 0.
        audio_in_video: mux the sound into ``video.mp4`` (AAC) instead of ``audio.wav``.
        force_source: which recording gives the force; None: EMG if given, else audio.
        hands: fingertip tracks, one row per frame.
        mask_labels: (height, width) uint8 label images, one per frame (see
            :mod:`chain_of_modality.demo.masks`); needs ``mask_ids``.
        mask_ids: object name -> label id.
        camera: pinhole intrinsics [px].
        armband: the arm wearing the EMG armband.
        mirrored: whether the image is mirrored.
        notes: free text (never the task name).
        plan: ground-truth plan, written to ``plan.json`` for evaluation only.
        synth: provenance of a synthetic demo (task, seed, variation), written to ``synth.json``.
    """

    frames: Iterable[np.ndarray]
    fps: float
    emg: EmgRecording | None = None
    emg_lines: Sequence[str] | None = None
    emg_scale: float | None = None
    audio: AudioRecording | None = None
    audio_in_video: bool = False
    force_source: ForceSource | None = None
    hands: HandTracks | None = None
    mask_labels: Iterable[np.ndarray] | None = None
    mask_ids: Mapping[str, int] | None = None
    camera: CameraIntrinsics | None = None
    armband: Arm | None = None
    mirrored: bool = False
    notes: str = ""
    plan: TaskPlan | None = None
    synth: Mapping[str, Any] | None = None


def load_demo(path: str | Path, *, check_duration: bool = True) -> MultimodalDemo:
    """Load and validate a demo folder.

    Args:
        path: the demo folder.
        check_duration: refuse EMG or audio much shorter or longer than the video (more
            than 0.5 s or 5 %, whichever is more).

    Returns:
        The demo; close it (or use ``with``) when done.

    Raises:
        DemoFormatError: the first problem found, as one line naming the file and the fix.
    """
    demo = _load(Path(path), _Problems(collect=False), check_duration=check_duration)
    assert demo is not None  # a problem would have raised
    return demo


def validate_demo(path: str | Path) -> list[str]:
    """Every problem of a demo folder, for ``com inspect``; raises nothing.

    Returns:
        One line per problem, in the order :func:`load_demo` meets them (it would raise the
        first); empty for a usable demo. Files that depend on a broken one (everything
        depends on the manifest and the video) are not checked further.
    """
    demo, problems = inspect_demo(path)
    if demo is not None:
        demo.close()
    return problems


def inspect_demo(path: str | Path) -> tuple[MultimodalDemo | None, list[str]]:
    """Load what can be loaded of a demo folder, and list every problem; raises nothing.

    Returns:
        The demo with None for each recording that failed (None altogether when the
        manifest or the video is unusable; close it when not None), and the problems as in
        :func:`validate_demo`.
    """
    problems = _Problems(collect=True)
    demo = _load(Path(path), problems, check_duration=True)
    return demo, problems.items


def infer_manifest(path: str | Path) -> DemoManifest:
    """A manifest for a folder without ``demo.json``, from the files present.

    ``video.mp4`` gives fps, frame count and size; ``emg.csv`` (rate and channels from
    the file) is the force source if present, else ``audio.wav``, else the video's own
    sound track; ``hands.json`` adds the hand modality.

    Raises:
        DemoFormatError: the folder has no ``video.mp4``, or it is unusable.
    """
    path = Path(path)
    if not (path / VIDEO_FILE).exists():
        raise DemoFormatError(f"{path}: not a demo folder (neither {MANIFEST_FILE} nor {VIDEO_FILE})")
    with VideoReader(path / VIDEO_FILE) as video:
        video.verify()
        emg = EmgInfo() if (path / EMG_FILE).is_file() else None
        audio = None
        if (path / AUDIO_FILE).is_file():
            audio = AudioInfo()
        elif video.has_audio:
            audio = AudioInfo(file=None)
        force_source: ForceSource | None = "emg" if emg else "audio" if audio else None
        return DemoManifest(
            fps=video.fps,
            n_frames=video.n_frames,
            width=video.width,
            height=video.height,
            modalities=_modalities(force_source, has_hands=(path / HANDS_FILE).is_file()),
            force_source=force_source,
            emg=emg,
            audio=audio,
        )


def save_demo(demo_or_parts: MultimodalDemo | DemoParts, path: str | Path) -> Path:
    """Write a demo folder atomically.

    Every file goes into a hidden sibling folder (``.saving-<name>-...``), which is loaded
    back as a check and then renamed to ``path``. An existing demo at ``path`` is moved
    aside only after that and deleted last; if anything fails, the old demo stays as it was
    and the staging folder is removed. Saving a loaded demo copies its video as is (no
    re-encoding) and rewrites the other recordings in the standard form (EMG with a time
    column, 16-bit wav); its ``plan.json``, ``synth.json`` and masks are copied.

    Args:
        demo_or_parts: a loaded demo (to copy or rewrite it) or new content.
        path: the demo folder to create or replace; its parent is created if missing.

    Returns:
        ``path``.

    Raises:
        DemoFormatError: ``path`` is a file or a non-empty folder that is not a demo (it is
            never replaced), or the written demo does not load back.
        ValueError: inconsistent parts (e.g. frames of different sizes).
    """
    path = Path(path)
    _check_replaceable(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    staging = _sibling(path, _STAGING_PREFIX)
    staging.mkdir()  # not mkdtemp: its 0700 mode would end up on the saved demo
    try:
        if isinstance(demo_or_parts, MultimodalDemo):
            manifest = _write_from_demo(demo_or_parts, staging)
        else:
            manifest = _write_from_parts(demo_or_parts, staging)
        (staging / MANIFEST_FILE).write_text(
            json.dumps(manifest.to_json(), indent=2) + "\n", encoding="utf-8"
        )
        _check_saved(staging, path)
        _fsync_tree(staging)
        _replace_folder(staging, path)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return path


def _modalities(force_source: ForceSource | None, *, has_hands: bool) -> tuple[Modality, ...]:
    """The modalities a demo offers, in the canonical order."""
    present: list[Modality] = ["image"]
    if force_source is not None:
        present.append("force")
    if has_hands:
        present.append("hand")
    return tuple(present)


# --- loading --------------------------------------------------------------------------------


class _Problems:
    """Raises the first problem (``load_demo``) or collects them all (``validate_demo``)."""

    def __init__(self, collect: bool) -> None:
        self.collect = collect
        self.items: list[str] = []

    def add(self, message: str) -> None:
        if not self.collect:
            raise DemoFormatError(message)
        self.items.append(message)

    def attempt(self, load: Callable[[], _T]) -> _T | None:
        """``load()``, or None after recording its error when collecting."""
        if not self.collect:
            return load()
        try:
            return load()
        except ChainOfModalityError as error:  # e.g. SignalError from a track that breaks its invariants
            self.items.append(str(error))
            return None


def _load(path: Path, problems: _Problems, *, check_duration: bool) -> MultimodalDemo | None:
    """Load a demo, reporting problems; None when collecting and the manifest or video is unusable."""
    if not path.is_dir():
        problems.add(f"{path}: {'is not a folder' if path.exists() else 'no such demo folder'}")
        return None
    manifest = problems.attempt(lambda: _manifest_of(path))
    if manifest is None:
        return None
    video = VideoReader(path / VIDEO_FILE)
    if problems.attempt(lambda: _verified(video)) is None:
        return None
    try:
        _compare_with_video(manifest, video, file_label(path / MANIFEST_FILE), problems)
        # The video is the reference from here on: a wrong manifest must not hide other problems.
        tolerance = _duration_tolerance(video.duration) if check_duration else None
        emg = audio = hands = masks = None
        if manifest.emg is not None:
            emg = problems.attempt(lambda: _load_emg(path, manifest, video, tolerance))
        if manifest.audio is not None:
            audio = problems.attempt(lambda: _load_audio(path, manifest, video, tolerance))
        if (path / HANDS_FILE).exists():
            hands = problems.attempt(lambda: _load_hands(path, video))
        if (path / MASKS_DIR).exists():
            masks = problems.attempt(lambda: _load_masks(path, video))
    except BaseException:
        video.close()
        raise
    for name, entry, key in ((EMG_FILE, manifest.emg, "emg"), (AUDIO_FILE, manifest.audio, "audio")):
        if entry is None and (path / name).exists():
            warnings.warn(f"{file_label(path / name)}: ignored, demo.json has no {key} entry", stacklevel=3)
    if not (path / HANDS_FILE).exists():  # never tracked behind the user's back: it takes a while
        warnings.warn(
            f"{file_label(path / HANDS_FILE)}: missing, so no hand modality; "
            f"`com hands {path}` tracks the fingertips",
            stacklevel=3,
        )
    return MultimodalDemo(
        path=path, manifest=manifest, video=video, emg=emg, audio=audio, hands=hands, masks=masks
    )


def _manifest_of(path: Path) -> DemoManifest:
    if (path / MANIFEST_FILE).exists():
        return load_manifest(path / MANIFEST_FILE)
    manifest = infer_manifest(path)
    warnings.warn(
        f"{file_label(path / MANIFEST_FILE)}: missing; inferred from the files: {manifest.fps:g} fps, "
        f"{manifest.n_frames} frames, modalities {', '.join(manifest.modalities)}",
        stacklevel=4,
    )
    return manifest


def _verified(video: VideoReader) -> VideoReader:
    try:
        video.verify()
    except BaseException:
        video.close()
        raise
    return video


def _compare_with_video(manifest: DemoManifest, video: VideoReader, label: str, problems: _Problems) -> None:
    """The manifest's fps, frame count and size must describe the video."""
    if not math.isclose(manifest.fps, video.fps, rel_tol=_FPS_TOLERANCE):
        problems.add(
            f"{label}: fps is {manifest.fps:g} but {VIDEO_FILE} runs at {video.fps:.6g} fps; {_MANIFEST_FIX}"
        )
    if manifest.n_frames != video.n_frames:
        problems.add(
            f"{label}: n_frames is {manifest.n_frames} but {VIDEO_FILE} has {video.n_frames} frames; "
            + _MANIFEST_FIX
        )
    if (manifest.width, manifest.height) != (video.width, video.height):
        problems.add(
            f"{label}: size is {manifest.width}x{manifest.height} but {VIDEO_FILE} is "
            f"{video.width}x{video.height}; {_MANIFEST_FIX}"
        )


def _duration_tolerance(video_duration: float) -> float:
    """How much [s] a recording's length may differ from the video's."""
    return max(_DURATION_TOLERANCE_S, _DURATION_TOLERANCE_FRACTION * video_duration)


def _check_duration(label: str, duration: float, video_duration: float, tolerance: float, fix: str) -> None:
    """Refuse a recording whose length differs from the video's by more than ``tolerance`` [s]."""
    difference = duration - video_duration
    if abs(difference) > tolerance:
        relation = "shorter" if difference < 0 else "longer"
        raise DemoFormatError(
            f"{label}: {duration:.1f} s long but {VIDEO_FILE} is {video_duration:.1f} s "
            f"({abs(difference):.1f} s {relation}); {fix}"
        )


def _load_emg(
    path: Path, manifest: DemoManifest, video: VideoReader, tolerance: float | None
) -> EmgRecording:
    info = manifest.emg
    assert info is not None
    file = path / info.file
    recording = read_emg_csv(file, channels=info.channels, rate=info.rate)
    rate_off = info.rate is not None and not math.isclose(recording.rate, info.rate, rel_tol=_RATE_TOLERANCE)
    if rate_off and recording.rate_origin == "time-column":
        raise DemoFormatError(
            f"{file_label(path / MANIFEST_FILE)}: emg.rate is {info.rate:g} Hz but the time column of "
            f"{info.file} gives {recording.rate:.1f} Hz; {_MANIFEST_FIX}"
        )
    if tolerance is not None:
        fix = "check emg.rate in demo.json, trim the recording or re-record"
        _check_duration(file_label(file), recording.duration, video.duration, tolerance, fix)
    return recording


def _load_audio(
    path: Path, manifest: DemoManifest, video: VideoReader, tolerance: float | None
) -> AudioRecording:
    info = manifest.audio
    assert info is not None
    if info.file is None and not video.has_audio:
        raise DemoFormatError(
            f"{file_label(video.path)}: has no audio track, but demo.json says the sound is in it "
            f"(audio.file is null); add {AUDIO_FILE} or set audio to null"
        )
    file = video.path if info.file is None else path / info.file
    recording = read_audio(file)
    if tolerance is not None:
        _check_duration(
            file_label(file), recording.duration, video.duration, tolerance, "trim it or re-record"
        )
    return recording


def _load_hands(path: Path, video: VideoReader) -> HandTracks:
    file = path / HANDS_FILE
    tracks = load_hands_json(file)
    _check_clock(file_label(file), tracks.fps, tracks.n_frames, tracks.width, tracks.height, video)
    return tracks


def _load_masks(path: Path, video: VideoReader) -> ObjectMasks:
    masks = ObjectMasks.open(path / MASKS_DIR)
    _check_clock(file_label(path / MASKS_DIR), masks.fps, masks.n_frames, masks.width, masks.height, video)
    return masks


def _check_clock(label: str, fps: float, n_frames: int, width: int, height: int, video: VideoReader) -> None:
    """Per-frame data (hands, masks) must have the video's frame rate, count and size."""
    fix = "recompute it for this video (`com hands` for hands.json)"
    if not math.isclose(fps, video.fps, rel_tol=_FPS_TOLERANCE):
        raise DemoFormatError(f"{label}: {fps:g} fps but {VIDEO_FILE} runs at {video.fps:.6g} fps; {fix}")
    if n_frames != video.n_frames:
        raise DemoFormatError(f"{label}: {n_frames} frames but {VIDEO_FILE} has {video.n_frames}; {fix}")
    if (width, height) != (video.width, video.height):
        raise DemoFormatError(
            f"{label}: made for {width}x{height} images but {VIDEO_FILE} is "
            f"{video.width}x{video.height}; {fix}"
        )


# --- saving ---------------------------------------------------------------------------------


def _check_replaceable(path: Path) -> None:
    """Only an empty folder or a demo folder may be replaced: never a user's other files."""
    if not path.exists():
        return
    if not path.is_dir():
        raise DemoFormatError(f"{path}: exists and is a file; save the demo elsewhere")
    is_demo = (path / MANIFEST_FILE).exists() or (path / VIDEO_FILE).exists()
    if not is_demo and any(path.iterdir()):
        raise DemoFormatError(
            f"{path}: exists and is not a demo folder (no {MANIFEST_FILE} or {VIDEO_FILE}); "
            "save elsewhere or empty it"
        )


def _write_from_demo(demo: MultimodalDemo, folder: Path) -> DemoManifest:
    """Copy or rewrite a loaded demo's files into ``folder``; returns its manifest."""
    shutil.copyfile(demo.video.path, folder / VIDEO_FILE)
    updates: dict[str, Any] = {}
    if demo.emg is not None:
        write_emg_csv(demo.emg, folder / EMG_FILE)
        scale = demo.manifest.emg.scale if demo.manifest.emg is not None else None
        updates["emg"] = EmgInfo(rate=demo.emg.rate, channels=demo.emg.n_channels, scale=scale)
    sound_in_video = demo.manifest.audio is not None and demo.manifest.audio.file is None
    if demo.audio is not None and not sound_in_video:
        write_wav(demo.audio, folder / AUDIO_FILE)
        updates["audio"] = AudioInfo()
    if demo.hands is not None:
        save_hands_json(demo.hands, folder / HANDS_FILE)
    if demo.masks is not None:
        shutil.copytree(demo.masks.path, folder / MASKS_DIR)
    for name in (PLAN_FILE, SYNTH_FILE):
        if (demo.path / name).is_file():
            shutil.copyfile(demo.path / name, folder / name)
    return demo.manifest.model_copy(update=updates)


def _write_from_parts(parts: DemoParts, folder: Path) -> DemoManifest:
    """Encode and write new content into ``folder``; returns its manifest."""
    muxed = parts.audio if parts.audio_in_video else None
    n_frames = write_video(folder / VIDEO_FILE, parts.frames, parts.fps, audio=muxed)
    with VideoReader(folder / VIDEO_FILE) as video:
        fps, width, height = video.fps, video.width, video.height
    emg = audio = None
    if parts.emg is not None:
        if parts.emg_lines is not None:
            (folder / EMG_FILE).write_text("".join(line + "\n" for line in parts.emg_lines), encoding="ascii")
        else:
            write_emg_csv(parts.emg, folder / EMG_FILE)
        emg = EmgInfo(rate=parts.emg.rate, channels=parts.emg.n_channels, scale=parts.emg_scale)
    if parts.audio is not None:
        if not parts.audio_in_video:
            write_wav(parts.audio, folder / AUDIO_FILE)
        audio = AudioInfo(file=None if parts.audio_in_video else AUDIO_FILE)
    if parts.hands is not None:
        save_hands_json(parts.hands, folder / HANDS_FILE)
    if parts.mask_labels is not None:
        if not parts.mask_ids:
            raise ValueError("save_demo: mask_labels need mask_ids (object name -> label id)")
        write_masks(folder / MASKS_DIR, parts.mask_labels, parts.mask_ids, fps)
    if parts.plan is not None:
        from chain_of_modality.plan.schema import save_plan

        save_plan(parts.plan, folder / PLAN_FILE)
    if parts.synth is not None:
        (folder / SYNTH_FILE).write_text(json.dumps(dict(parts.synth), indent=2) + "\n", encoding="utf-8")
    force_source = parts.force_source or ("emg" if emg else "audio" if audio else None)
    return DemoManifest(
        fps=fps,
        n_frames=n_frames,
        width=width,
        height=height,
        modalities=_modalities(force_source, has_hands=parts.hands is not None),
        force_source=force_source,
        emg=emg,
        audio=audio,
        camera=parts.camera,
        armband=parts.armband,
        mirrored=parts.mirrored,
        notes=parts.notes,
    )


def _sibling(path: Path, prefix: str) -> Path:
    """A new hidden name beside ``path``: on the same file system, so renames are atomic."""
    return path.parent / f"{prefix}{path.name}-{uuid.uuid4().hex[:8]}"


def _check_saved(staging: Path, path: Path) -> None:
    """Load the staged demo back; its problems are reported under the final folder name.

    Its warnings (skipped lines, ...) are not repeated here: loading the saved demo gives them.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _load(staging, _Problems(collect=False), check_duration=True).close()
    except DemoFormatError as error:
        raise DemoFormatError(str(error).replace(staging.name, path.name)) from None


def _replace_folder(staging: Path, path: Path) -> None:
    """Rename ``staging`` to ``path``; an existing ``path`` is moved aside first and deleted last."""
    if not path.exists():
        os.rename(staging, path)
    else:
        retired = _sibling(path, _RETIRED_PREFIX)
        os.rename(path, retired)
        try:
            os.rename(staging, path)
        except BaseException:
            os.rename(retired, path)
            raise
        shutil.rmtree(retired, ignore_errors=True)
    _fsync(path.parent)


def _fsync_tree(folder: Path) -> None:
    """Flush every file and folder under ``folder`` to disk, so a power cut cannot undo the save."""
    for root, _, files in os.walk(folder):
        for name in files:
            _fsync(Path(root) / name)
        _fsync(Path(root))


def _fsync(path: Path) -> None:
    try:
        descriptor = os.open(path, os.O_RDONLY)
    except OSError:  # folders cannot be opened on some systems; nothing to flush there
        return
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)
