"""A demonstration encoded for prompts: its force and fingertip series, K frames, and the tools' hints.

The demo to analyse and the bundled example go through the same :func:`build_material`, with the
same settings, so the example always shows the very format the demo is given in.
"""

from __future__ import annotations

from dataclasses import dataclass

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.hands.tracks import HandTracks
from chain_of_modality.reasoning.config import AnalysisConfig
from chain_of_modality.reasoning.encode import (
    ForceSeries,
    Frame,
    FrameSource,
    HandSeries,
    Hints,
    VideoFrames,
    force_series,
    frame_indices,
    hand_series,
    hints_text,
    select_frames,
)
from chain_of_modality.reasoning.errors import MissingModalityError
from chain_of_modality.signals.events import detect_force_events
from chain_of_modality.signals.force import ForceKind, ForceSignal

NO_HINTS = Hints(None, None)


@dataclass(frozen=True)
class Material:
    """One demonstration as prompts show it; a modality not analysed is None (or no frames).

    Attributes:
        duration: length [s].
        force_kind: ``emg`` or ``audio``; None without force.
        armband: the arm wearing the EMG armband, if known.
        force: the force series.
        hands: the fingertip series, in pixels of the frames.
        frames: the K frames, in time order (empty without images).
        stretch_starts: start times [s] of the stretches the interleaved (``merged``) form cuts
            the recording into: the frame times, and 0 if the first frame is later.
        frame_size: (width, height) [px] of the frames (also the pixels of ``hands``).
        hints: the signal tools' findings (both None without ``--hints``).
        mirrored: whether the video is mirrored.
        force_calibrated: EMG: whether force 1 is the person's maximal squeeze (a calibration
            recording) or, False, the armband's typical firm fist.
    """

    duration: float
    force_kind: ForceKind | None
    armband: str | None
    force: ForceSeries | None
    hands: HandSeries | None
    frames: tuple[Frame, ...]
    stretch_starts: tuple[float, ...]
    frame_size: tuple[int, int]
    hints: Hints
    mirrored: bool = False
    force_calibrated: bool = True


def build_material(
    config: AnalysisConfig,
    *,
    duration: float,
    force: ForceSignal | None,
    tracks: HandTracks | None,
    frames: FrameSource,
    armband: str | None = None,
    mirrored: bool = False,
) -> Material:
    """Encode a demonstration's modalities as ``config`` asks.

    Args:
        config: the analysis settings (modalities, rate, frames, hints).
        duration: the demonstration's length [s].
        force: its force signal (needed when force is analysed).
        tracks: its fingertip tracks (needed when hand is analysed).
        frames: its frames.
        armband: the arm wearing the EMG armband.
        mirrored: whether its video is mirrored.

    Returns:
        The material, holding only the modalities of ``config``.
    """
    use = set(config.modalities)
    force = force if "force" in use else None
    tracks = tracks if "hand" in use else None
    needs_events = force is not None and (config.hints or config.frame_selection == "events")
    events = detect_force_events(force) if needs_events else []
    indices = frame_indices(frames.n_frames, frames.fps, config.frames, config.frame_selection, events)
    starts = [index / frames.fps for index in indices]
    if starts[0] > 0:
        starts.insert(0, 0.0)
    hints = NO_HINTS
    if config.hints:
        hints = hints_text(events if force is not None else None, tracks, frames.size)
    return Material(
        duration=duration,
        force_kind=None if force is None else force.kind,
        armband=armband if force is not None else None,
        force=None if force is None else force_series(force, config.signal_rate_hz),
        hands=None if tracks is None else hand_series(tracks, config.signal_rate_hz, frames.size),
        frames=select_frames(frames, config.frames, config.frame_selection, events) if "image" in use else (),
        stretch_starts=tuple(starts),
        frame_size=frames.size,
        hints=hints,
        mirrored=mirrored,
        force_calibrated=force is None or force.calibrated,
    )


def demo_material(demo: MultimodalDemo, config: AnalysisConfig) -> Material:
    """Encode a loaded demo for prompts; reads only its recordings, never ``plan.json`` or ``synth.json``.

    Raises:
        MissingModalityError: ``config`` asks for force or hand and the demo lacks it.
        SignalError: the force recording cannot be turned into force.
        DemoFormatError: a frame cannot be decoded.
    """
    force = None
    if "force" in config.modalities:
        force = demo.force()
        if force is None:
            raise MissingModalityError(
                f"{demo.path}: no force recording (emg.csv, audio.wav or sound in video.mp4) for the "
                "'force' modality; leave force out of the modalities (e.g. --modalities no-force)"
            )
    if "hand" in config.modalities and demo.hands is None:
        raise MissingModalityError(
            f"{demo.path}: no hand tracks (hands.json) for the 'hand' modality; run `com hands {demo.path}` "
            "first, or leave hand out of the modalities (e.g. --modalities no-hand)"
        )
    return build_material(
        config,
        duration=demo.duration,
        force=force,
        tracks=demo.hands,
        frames=VideoFrames(demo.video, demo.fps),
        armband=demo.manifest.armband,
        mirrored=demo.manifest.mirrored,
    )
