"""Synthetic demo folders: a task's performance rendered and sensed, written as a user's recording would be.

One seed fixes everything: the task variation, the person and camera, the performance, the sensor
noise. The demo folder has what a real recording has (video with its sound, EMG or audio, hand
tracks) plus what only a synthetic one can have: object masks, the ground-truth ``plan.json``, the
provenance ``synth.json`` and the renderer's true fingertips ``hands_true.json`` (none of them is
ever read by a reasoning stage).

``hands.json`` is what ``com hands`` writes for the demo's video: MediaPipe Hands runs on the
encoded video, as it would on a user's recording. ``tracks="simulated"`` swaps in the fast
tracker-like noise of :mod:`~chain_of_modality.synth.tracks` (its ``source`` says so), for tests
that are not about tracking.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel

from chain_of_modality.demo.emg import EmgRecording
from chain_of_modality.demo.folder import DemoParts, save_demo
from chain_of_modality.demo.manifest import CameraIntrinsics
from chain_of_modality.errors import ChainOfModalityError, DemoFormatError
from chain_of_modality.hands.mediapipe_tracker import track_path
from chain_of_modality.hands.tracks import HandTracks, save_hands_json
from chain_of_modality.jsonfile import STRICT, load_json
from chain_of_modality.media.audio import AudioRecording
from chain_of_modality.media.files import file_label
from chain_of_modality.media.video import write_video
from chain_of_modality.plan.skills import ARMS
from chain_of_modality.signals.force import emg_full_scale
from chain_of_modality.sim.performance import FORCE_RATE, REST_EFFORT, Performance, time_scaled
from chain_of_modality.synth import GENERATOR_VERSION
from chain_of_modality.synth.animate import hand_points
from chain_of_modality.synth.audio import AUDIO_RATE, synthesize_audio
from chain_of_modality.synth.camera import framed_camera
from chain_of_modality.synth.emg import MYO_RATE, emg_csv_lines, noise_scale, synthesize_emg
from chain_of_modality.synth.look import Look, sample_look
from chain_of_modality.synth.render import frame_times, render_performance
from chain_of_modality.tasks import get_task

NOISE_LEVELS = ("low", "medium", "high")
FPS_CHOICES = (30.0, 60.0)
_SIZE = (640, 480)
# The calibration squeeze after the demonstration [s], with rest before and after it.
_CALIBRATION_SQUEEZE_S = 3.0
_CALIBRATION_REST_S = 2.0
# Independent random streams per concern, so that e.g. a new sensor model does not change the scene.
_STREAMS = ("variation", "look", "performance", "tracker", "emg", "audio")
_SYNTH_FIX = "regenerate the demo with `com synth`"
TRACKERS = ("mediapipe", "simulated")
"""What makes a synthetic demo's ``hands.json``: MediaPipe on its video, or the simulated tracker."""
HANDS_TRUE_FILE = "hands_true.json"
"""The renderer's true fingertips in a synthetic demo (for measuring trackers; never read by reasoning)."""


@dataclass(frozen=True)
class SynthOptions:
    """How to generate demos of a task.

    Attributes:
        fps: video frame rate [Hz], 30 or 60.
        noise: sensor noise level, ``low``, ``medium`` (like real recordings) or ``high``.
        force_modality: the force sensor (``emg`` or ``audio``); None: the task's own (the paper's).
        duration_scale: slow the person down (> 1) or speed them up (< 1).
        size: (width, height) [px].
        overrides: task variation values to fix (``twists=3``, ``beat="LSSL"``, ...).
        tracks: ``mediapipe`` (``hands.json`` is MediaPipe's tracks of the video, as ``com hands``
            writes them) or ``simulated`` (the renderer's tips with tracker-like noise; fast).
    """

    fps: float = 30.0
    noise: str = "medium"
    force_modality: Literal["emg", "audio"] | None = None
    duration_scale: float = 1.0
    size: tuple[int, int] = _SIZE
    overrides: Mapping[str, Any] = field(default_factory=dict)
    tracks: Literal["mediapipe", "simulated"] = "mediapipe"

    def __post_init__(self) -> None:
        noise_scale(self.noise)  # raises for an unknown level, naming the valid ones
        if self.tracks not in TRACKERS:
            raise ChainOfModalityError(f"tracks must be 'mediapipe' or 'simulated', not {self.tracks!r}")
        if self.fps not in FPS_CHOICES:
            raise ChainOfModalityError(f"fps must be 30 or 60, not {self.fps:g}")
        if not 0.5 <= self.duration_scale <= 3.0:
            raise ChainOfModalityError(f"duration scale must be within 0.5-3, not {self.duration_scale:g}")
        if self.force_modality not in (None, "emg", "audio"):
            raise ChainOfModalityError(
                f"force modality must be 'emg' or 'audio', not {self.force_modality!r}"
            )


class SynthRecord(BaseModel):
    """The validated content of a synthetic demo's ``synth.json``: how :func:`generate_demo` made it.

    Attributes:
        task: the task's registry name.
        seed: the seed of every random choice.
        generator_version: ``GENERATOR_VERSION`` of the generator that wrote the demo.
        fps: video frame rate [Hz].
        noise: sensor noise level.
        force_modality: the force sensor the demo records.
        duration_scale: the person's tempo factor.
        overrides: the variation values the user fixed.
        variation: the task's variation (``Task.variation_from_json`` rebuilds it).
        look: the person and the camera.
        tracks: what made ``hands.json`` (demos from before the option were all simulated).
    """

    model_config = STRICT

    task: str
    seed: int
    generator_version: str
    fps: float
    noise: str
    force_modality: Literal["emg", "audio"]
    duration_scale: float
    overrides: dict[str, Any]
    variation: dict[str, Any]
    look: Look
    tracks: Literal["mediapipe", "simulated"] = "simulated"


def load_synth(path: str | Path) -> SynthRecord:
    """Read and validate a ``synth.json`` file.

    Raises:
        DemoFormatError: the file is missing, not JSON, or not a synth record; one line naming the
            file and the field.
    """
    path = Path(path)
    return load_json(path, SynthRecord, DemoFormatError, label=file_label(path), fix=_SYNTH_FIX)


def generate_demo(
    task_name: str,
    path: str | Path,
    *,
    seed: int,
    options: SynthOptions = SynthOptions(),
    progress: Callable[[int, int], None] | None = None,
    tracking_progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Generate one synthetic demo folder at ``path`` (replacing a previous one atomically).

    Args:
        task_name: a registered task.
        path: the demo folder to write.
        seed: fixes every random choice; equal seeds and options give equal demos.
        options: frame rate, noise, force sensor, tempo, variation overrides.
        progress: called as ``progress(frames_rendered, n_frames)``.
        tracking_progress: called as ``tracking_progress(frames_tracked, n_frames)`` while
            MediaPipe tracks the video.

    Returns:
        The demo folder.

    Raises:
        UnknownTaskError: no such task.
        VariationError: an override is unknown for the task or out of range.
    """
    task = get_task(task_name)
    streams = dict(zip(_STREAMS, np.random.default_rng(seed).spawn(len(_STREAMS)), strict=True))
    variation = task.variation(streams["variation"], **options.overrides)
    look = sample_look(streams["look"])
    performance = task.perform(variation, streams["performance"])
    if options.duration_scale != 1.0:
        performance = time_scaled(performance, options.duration_scale)
    force_modality = options.force_modality or task.force_modality
    width, height = options.size
    hands = hand_points(performance, look.person, frame_times(performance.duration, options.fps))
    look = dataclasses.replace(look, camera=framed_camera(look.camera, hands, width / height))

    sensors = sense(performance, streams["emg"], streams["audio"], options.noise)
    audio = AudioRecording(sensors.audio, float(AUDIO_RATE), "synthetic microphone")
    channels = tuple(f"ch{i + 1}" for i in range(sensors.emg.shape[1]))
    emg = EmgRecording(sensors.emg.astype(np.float64), MYO_RATE, channels, "synthetic armband")

    with (
        render_performance(task, variation, performance, options.fps, options.size, look=look) as rendering,
        tempfile.TemporaryDirectory(prefix="com-synth-") as spool,
    ):
        rgb = np.lib.format.open_memmap(
            Path(spool) / "rgb.npy", mode="w+", dtype=np.uint8, shape=(rendering.n_frames, height, width, 3)
        )
        labels = np.lib.format.open_memmap(
            Path(spool) / "labels.npy", mode="w+", dtype=np.uint8, shape=(rendering.n_frames, height, width)
        )
        for frame in rendering.frames():
            rgb[frame.index], labels[frame.index] = frame.rgb, frame.labels
            if progress is not None:
                progress(frame.index + 1, rendering.n_frames)
        if options.tracks == "simulated":
            hands = rendering.hand_tracks(options.noise, streams["tracker"])
        else:
            hands = _mediapipe_tracks(Path(spool) / "tracked.mp4", _rows(rgb), options.fps, tracking_progress)
        k = rendering.intrinsics
        parts = DemoParts(
            frames=_rows(rgb),
            fps=options.fps,
            emg=emg if force_modality == "emg" else None,
            emg_lines=sensors.emg_lines if force_modality == "emg" else None,
            emg_scale=sensors.emg_scale if force_modality == "emg" else None,
            audio=audio,
            audio_in_video=True,
            force_source=force_modality,
            hands=hands,
            mask_labels=_rows(labels),
            mask_ids={name: index for index, name in enumerate(rendering.names) if index > 0},
            camera=CameraIntrinsics(fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy),
            armband=performance.armband if force_modality == "emg" else None,
            plan=performance.plan,
            synth={
                "task": task.name,
                "seed": seed,
                "generator_version": GENERATOR_VERSION,
                "fps": options.fps,
                "noise": options.noise,
                "force_modality": force_modality,
                "duration_scale": options.duration_scale,
                "overrides": dict(options.overrides),
                "variation": variation.to_json(),
                "look": look.to_json(),
                "tracks": options.tracks,
            },
        )
        save_demo(parts, path)
        save_hands_json(rendering.true_tracks(), Path(path) / HANDS_TRUE_FILE)
        return Path(path)


def _mediapipe_tracks(
    video: Path, frames: Iterator[np.ndarray], fps: float, progress: Callable[[int, int], None] | None
) -> HandTracks:
    """MediaPipe's tracks of the frames as ``com hands`` gets them: from the encoded H.264 video.

    The frames are encoded as :func:`save_demo` encodes them (the encoder is deterministic, so the
    demo's ``video.mp4`` decodes to the same images) and tracked with default settings.
    """
    n_frames = write_video(video, frames, fps)
    report = None if progress is None else (lambda done: progress(done, n_frames))
    return track_path(video, progress=report)


@dataclass(frozen=True, eq=False)
class Sensors:
    """What the sensors record of a performance.

    Attributes:
        emg: (n, 8) int16 Myo-style EMG of the armband arm at ``MYO_RATE``.
        emg_lines: ``emg`` as the armband's CSV lines, a few of them malformed as in real files.
        emg_scale: the calibration squeeze's level (``emg.scale`` of the manifest).
        audio: (n,) float32 sound at ``AUDIO_RATE``.
    """

    emg: np.ndarray
    emg_lines: list[str]
    emg_scale: float
    audio: np.ndarray


def sense(
    performance: Performance, emg_rng: np.random.Generator, audio_rng: np.random.Generator, noise: str
) -> Sensors:
    """Record a performance with an armband on its acting arm and a microphone."""
    assert FORCE_RATE == MYO_RATE  # the effort profile is sampled at the armband's rate
    effort = performance.force[:, ARMS.index(performance.armband)]
    emg, scale = _armband(effort, emg_rng, noise)
    audio = synthesize_audio(performance.sounds, performance.duration, rng=audio_rng, noise=noise)
    return Sensors(emg, emg_csv_lines(emg, rng=emg_rng), scale, audio)


def _armband(effort: np.ndarray, rng: np.random.Generator, noise: str) -> tuple[np.ndarray, float]:
    """The armband's EMG of the demonstration, and its calibration.

    As in an EMG session, the person also squeezes as hard as they can for a few seconds (a maximum
    voluntary contraction) after the demonstration, with rest around it; the same wearer and
    electrodes give both. The demo keeps its own part; the squeeze gives ``emg.scale``, the level
    that means full force, so force tiers are absolute rather than relative to the demo's hardest
    moment.
    """
    rest = np.full(int(_CALIBRATION_REST_S * MYO_RATE), REST_EFFORT)
    squeeze = np.full(int(_CALIBRATION_SQUEEZE_S * MYO_RATE), 100.0)
    session = synthesize_emg(np.concatenate([effort, rest, squeeze, rest]), rng=rng, noise=noise)
    demo = session[: len(effort)]
    return demo, emg_full_scale(session[len(effort) :], MYO_RATE, reference=demo)


def _rows(array: np.ndarray) -> Iterator[np.ndarray]:
    """The frames of a (n, ...) array one at a time (a memory map is read as it goes)."""
    for row in array:
        yield np.asarray(row)


def demo_folder_name(task_name: str, index: int) -> str:
    """``TASK-0000``: the folder name of the ``index``-th demo of a task."""
    return f"{task_name}-{index:04d}"
