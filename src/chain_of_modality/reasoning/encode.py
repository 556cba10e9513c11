"""Modalities as prompt material: compact time-stamped signal tables, JPEG frames, and signal-tool hints.

Force table (:func:`force_table`): the force is downsampled to ``rate_hz`` by taking the MAXIMUM of
each bin ``[t, t + 1/rate_hz)`` (so a hit shorter than a bin survives), rounded to 2 decimals, and
written one row a second: the row's start time, ``|``, then the values at ``t``, ``t + 1/rate_hz``,
... (``rate_hz`` values a row, fewer in the last row)::

    t_s | force at t + 0.0 0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 s
    0.0 | 0.02 0.02 0.03 0.02 0.31 0.62 0.70 0.71 0.69 0.40
    1.0 | 0.05 0.02 0.02 0.02 0.03 0.02 0.02 0.02 0.02 0.02

Fingertip table (:func:`hand_table`): one row a sample, the mean position over the bin of the
thumb tip and middle fingertip of the left and right hand, ``x,y`` in integer pixels of the image
the prompt's frames have (x to the right, y down, from the top-left corner), ``-`` for a hand
unseen during the whole bin; a row where no fingertip moved :data:`STILL_PX` since the row
before it is left out (the hands are still)::

    t_s L_thumb L_middle R_thumb R_middle
    0.0 - - 402,251 431,220
    0.1 118,240 131,205 401,252 429,221

Frames (:func:`select_frames`): K frames, shrunk to fit :data:`FRAME_MAX_SIZE` (never enlarged) and
JPEG-encoded. 512x384 is the largest 4:3 size that still costs a single tile on the OpenAI and
Gemini tokenizers (about 255 and 258 tokens a frame; Anthropic about 262): detail for free up to
there, and K frames cost K times that.

Hints (:func:`hints_text`, for ``--hints``): what the built-in signal tools find, as short lists
beside the series: the detected force events with tiers, the grip closings and openings of each
hand (with the turn while closed) and, when force events are known, each hand's path and turn
during each event.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from chain_of_modality.hands.features import ApertureChange, HandMotion, aperture_changes, hand_motion
from chain_of_modality.hands.tracks import HANDS, HandTracks, clean_tracks
from chain_of_modality.reasoning.config import FrameSelection
from chain_of_modality.signals.events import ForceEvent
from chain_of_modality.signals.force import ForceSignal

if TYPE_CHECKING:
    from chain_of_modality.media.video import VideoReader

FRAME_MAX_SIZE = (512, 384)
"""Largest (width, height) [px] of a prompt frame; see the module docstring for why."""

JPEG_QUALITY = 85
"""JPEG quality of prompt frames: no visible artefacts, 12-15 kB a 512x384 synthetic frame."""

FORCE_DECIMALS = 2
"""Decimals of force values (0.01 of full force: finer than the sensors' noise)."""

STILL_PX = 6.0
"""A fingertip table row is left out while no fingertip moved this far [px] since the last row written."""

TURN_MIN_DEG = 15.0
"""Smallest rotation [deg] the hints call a turn: below it, tracker jitter dominates."""

_UNSEEN = "-"
_HAND_COLUMNS = ("L_thumb", "L_middle", "R_thumb", "R_middle")
_HINT_TIME_DECIMALS = 2


@dataclass(frozen=True)
class ForceSeries:
    """A force signal at the prompt's rate.

    Attributes:
        rate_hz: samples a second [Hz].
        times: (n,) bin start times [s], ``k / rate_hz``.
        values: (n,) maximum force of each bin, in [0, 1].
    """

    rate_hz: float
    times: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class HandSeries:
    """Fingertip positions at the prompt's rate, in the pixels of the prompt's frames.

    Attributes:
        rate_hz: samples a second [Hz].
        times: (n,) bin start times [s].
        points: (n, 2 hands (left, right), 2 tips (thumb, middle), 2 (x, y)) mean position over
            the bin [px of an image of ``size``], NaN where the hand is unseen in the whole bin.
        size: (width, height) [px] of the image the positions refer to.
    """

    rate_hz: float
    times: np.ndarray
    points: np.ndarray
    size: tuple[int, int]


@dataclass(frozen=True)
class Frame:
    """One video frame for a prompt.

    Attributes:
        index: frame number in the video.
        time: ``index / fps`` [s].
        jpeg: the encoded image.
        width: [px].
        height: [px].
    """

    index: int
    time: float
    jpeg: bytes
    width: int
    height: int


@dataclass(frozen=True)
class Hints:
    """What the built-in signal tools detect, as text for the prompt (None: modality not used).

    Attributes:
        force: the detected force events with peaks and tiers.
        hand: grip closings and openings per hand (with the rotation while closed), and, when
            force events are known, each hand's motion during each event.
    """

    force: str | None
    hand: str | None


def force_series(signal: ForceSignal, rate_hz: float) -> ForceSeries:
    """Downsample a force signal to ``rate_hz`` by the maximum of each bin.

    A bin holding no frame (``rate_hz`` above the video's rate) takes the frame nearest its start.

    Returns:
        ``ceil(duration * rate_hz)`` samples, ``duration = n_frames / fps``.
    """
    bins, times = _bins(signal.times, len(signal.values) / signal.fps, rate_hz)
    values = np.full(len(times), -np.inf)
    np.maximum.at(values, bins, signal.values)
    empty = ~np.isfinite(values)
    values[empty] = signal.values[_nearest(signal.times, times[empty])]
    return ForceSeries(rate_hz, times, values)


def hand_series(tracks: HandTracks, rate_hz: float, size: tuple[int, int]) -> HandSeries:
    """Downsample fingertip tracks to ``rate_hz`` by the mean over each bin of the frames a hand is seen in.

    Args:
        tracks: the tracks, in video pixels.
        rate_hz: output rate [Hz].
        size: (width, height) [px] of the image the output positions refer to (the prompt's
            frames); positions are scaled from the video's size.

    Returns:
        The series; a hand unseen in every frame of a bin is NaN there.
    """
    bins, times = _bins(tracks.times, tracks.n_frames / tracks.fps, rate_hz)
    scale = np.array([size[0] / tracks.width, size[1] / tracks.height])
    seen = tracks.seen  # (n, 2)
    sums = np.zeros((len(times), 2, 2, 2))
    counts = np.zeros((len(times), 2))
    np.add.at(sums, bins, np.where(seen[:, :, None, None], tracks.points, 0.0) * scale)
    np.add.at(counts, bins, seen.astype(np.float64))
    with np.errstate(invalid="ignore", divide="ignore"):
        points = sums / counts[:, :, None, None]
    return HandSeries(rate_hz, times, points, size)


def force_table(series: ForceSeries, start: float = 0.0, end: float = math.inf) -> str:
    """The samples in ``[start, end)`` as the force table of the module docstring ('' if there is none)."""
    keep = np.flatnonzero((series.times >= start - 1e-9) & (series.times < end - 1e-9))
    if not len(keep):
        return ""
    per_row = max(1, round(series.rate_hz))
    decimals = time_decimals(series.rate_hz)
    offsets = " ".join(f"{i / series.rate_hz:.{decimals}f}" for i in range(per_row))
    lines = [f"t_s | force at t + {offsets} s"]
    for first in range(0, len(keep), per_row):
        row = keep[first : first + per_row]
        values = " ".join(f"{v:.{FORCE_DECIMALS}f}" for v in series.values[row])
        lines.append(f"{series.times[row[0]]:.{decimals}f} | {values}")
    return "\n".join(lines)


def hand_table(series: HandSeries, start: float = 0.0, end: float = math.inf) -> str:
    """The samples in ``[start, end)`` as the fingertip table of the module docstring ('' if none).

    A row where the hands are still is left out: one whose every fingertip is within
    :data:`STILL_PX` of where the last row written shows it, with the same hands seen (the first
    and last rows are always written). A held grip or a resting hand then costs one row, not one
    a sample, and each row written is a change of the hands.
    """
    keep = np.flatnonzero((series.times >= start - 1e-9) & (series.times < end - 1e-9))
    if not len(keep):
        return ""
    decimals = time_decimals(series.rate_hz)
    lines = ["t_s " + " ".join(_HAND_COLUMNS)]
    written: np.ndarray | None = None
    for k in keep:
        points = series.points[k]
        if written is not None and k != keep[-1] and _still(written, points):
            continue
        written = points
        cells = [f"{series.times[k]:.{decimals}f}"]
        for hand in range(2):
            for tip in range(2):
                x, y = points[hand, tip]
                cells.append(_UNSEEN if math.isnan(x) else f"{round(x)},{round(y)}")
        lines.append(" ".join(cells))
    return "\n".join(lines)


def _still(before: np.ndarray, now: np.ndarray) -> bool:
    """Whether the same hands are seen and no fingertip moved :data:`STILL_PX` or more [px]."""
    if not np.array_equal(np.isnan(before), np.isnan(now)):
        return False
    seen = ~np.isnan(now)
    return bool(np.all(np.abs(now[seen] - before[seen]) < STILL_PX))


def force_text(signal: ForceSignal, rate_hz: float) -> str:
    """The whole force signal as a force table at ``rate_hz``."""
    return force_table(force_series(signal, rate_hz))


def hand_text(tracks: HandTracks, rate_hz: float, size: tuple[int, int] | None = None) -> str:
    """The whole fingertip tracks as a fingertip table at ``rate_hz`` (in video pixels unless ``size``)."""
    return hand_table(hand_series(tracks, rate_hz, size or (tracks.width, tracks.height)))


def time_decimals(rate_hz: float) -> int:
    """Decimals that write every multiple of ``1 / rate_hz`` s exactly (1 or 2; 2 where none is exact)."""
    step = 1.0 / rate_hz
    for decimals in (1, 2):
        if abs(step * 10**decimals - round(step * 10**decimals)) < 1e-6:
            return decimals
    return 2


def frame_size(width: int, height: int) -> tuple[int, int]:
    """(width, height) [px] of a prompt frame of a ``width`` x ``height`` video: in :data:`FRAME_MAX_SIZE`."""
    scale = min(1.0, FRAME_MAX_SIZE[0] / width, FRAME_MAX_SIZE[1] / height)
    return max(1, round(width * scale)), max(1, round(height * scale))


def frame_indices(
    n_frames: int, fps: float, k: int, selection: FrameSelection, events: Sequence[ForceEvent] = ()
) -> list[int]:
    """Which frames a prompt shows, in time order.

    ``"even"``: ``k`` frames evenly spaced from the first to the last. ``"events"``: the frames at
    the start and end of every force event; if that makes more than ``k``, ``k`` of them evenly
    spread over the list; if fewer, the first frame, the last frame, then the middle of the
    largest gap between chosen frames, until there are ``k``. Never more frames than the video has.

    Args:
        n_frames: frames of the video.
        fps: its frame rate [Hz].
        k: frames wanted.
        selection: ``"even"`` or ``"events"``.
        events: the force events (``"events"`` only).

    Returns:
        Distinct frame indices, sorted.
    """
    k = min(k, n_frames)
    if selection == "even" or n_frames == 1:
        return sorted({round(i) for i in np.linspace(0, n_frames - 1, k)})
    last = n_frames - 1
    boundaries = sorted(
        {min(last, max(0, round(t * fps))) for event in events for t in (event.start, event.end)}
    )
    if len(boundaries) >= k:
        return [boundaries[round(i)] for i in np.linspace(0, len(boundaries) - 1, k)]
    chosen = set(boundaries)
    for end in (0, last):
        if len(chosen) < k:
            chosen.add(end)
    while len(chosen) < k:
        ordered = sorted(chosen)
        gaps = [(b - a, a, b) for a, b in zip(ordered, ordered[1:], strict=False) if b - a > 1]
        if not gaps:
            break
        _, a, b = max(gaps, key=lambda gap: (gap[0], -gap[1]))
        chosen.add((a + b) // 2)
    return sorted(chosen)


def encode_jpeg(rgb: np.ndarray, size: tuple[int, int], quality: int = JPEG_QUALITY) -> bytes:
    """A (height, width, 3) uint8 RGB image, resized to ``size`` (width, height) if needed, as JPEG bytes."""
    from PIL import Image

    image = Image.fromarray(np.ascontiguousarray(rgb), mode="RGB")
    if image.size != tuple(size):
        image = image.resize(size, Image.Resampling.LANCZOS)
    buffer = io.BytesIO()
    image.save(buffer, format="JPEG", quality=quality)
    return buffer.getvalue()


class FrameSource(Protocol):
    """Where prompt frames come from: a demo's video (:class:`VideoFrames`) or the example's bundled frames.

    Attributes:
        n_frames: frames available; frame k is at ``k / fps`` seconds.
        fps: their rate [Hz].
        size: (width, height) [px] of the frames as sent.
    """

    n_frames: int
    fps: float
    size: tuple[int, int]

    def jpegs(self, indices: Sequence[int]) -> list[bytes]:
        """The frames at ``indices`` as JPEG files of :attr:`size`."""
        ...


class VideoFrames:
    """A demo's video as a :class:`FrameSource`: frames decoded on demand, shrunk by :func:`frame_size`."""

    def __init__(self, video: VideoReader, fps: float) -> None:
        self._video = video
        self.n_frames = video.n_frames
        self.fps = fps
        self.size = frame_size(video.width, video.height)

    def jpegs(self, indices: Sequence[int]) -> list[bytes]:
        """Decode, shrink and encode the frames at ``indices``.

        Raises:
            DemoFormatError: a frame cannot be decoded.
        """
        return [encode_jpeg(image, self.size) for image in self._video.frames(list(indices))]


def select_frames(
    source: FrameSource, k: int, selection: FrameSelection, events: Sequence[ForceEvent] = ()
) -> tuple[Frame, ...]:
    """The K prompt frames (see :func:`frame_indices`), JPEG-encoded, in time order.

    Args:
        source: the video (or the example's frames).
        k: frames wanted.
        selection: ``"even"`` or ``"events"``.
        events: the demonstration's force events (``"events"`` only).

    Raises:
        DemoFormatError: a frame of a video cannot be decoded.
    """
    indices = frame_indices(source.n_frames, source.fps, k, selection, events)
    return tuple(
        Frame(index, index / source.fps, jpeg, *source.size)
        for index, jpeg in zip(indices, source.jpegs(indices), strict=True)
    )


def hints_text(
    events: Sequence[ForceEvent] | None, tracks: HandTracks | None, size: tuple[int, int] | None = None
) -> Hints:
    """The signal tools' findings as text, for ``--hints``.

    Args:
        events: the detected force events, or None when force is not a modality of the analysis.
        tracks: the fingertip tracks, or None when hand is not a modality of the analysis.
        size: (width, height) [px] of the prompt's frames, for distances in their pixels
            (default: the video's).

    Returns:
        Force hints (the events) and hand hints (grip changes; each hand's motion during each
        force event, only when ``events`` is given too).
    """
    force = None if events is None else _force_hints(events)
    hand = None
    if tracks is not None:
        scale = (size or (tracks.width, tracks.height))[0] / tracks.width
        readable = clean_tracks(tracks)  # a real tracker's duplicates and jumping tips are not motion
        motions = [hand_motion(readable, side) for side in HANDS]
        hand = _grip_hints(motions, scale)
        if events is not None:
            hand += "\n" + _event_motion_hints(motions, events, scale)
    return Hints(force, hand)


def _force_hints(events: Sequence[ForceEvent]) -> str:
    lines = ["Detected force events (signal tools; they can miss or merge events):"]
    lines += [f"{i}. {_span(event.start, event.end)}: {event.strength}" for i, event in enumerate(events, 1)]
    if not events:
        lines.append("none")
    return "\n".join(lines)


def _grip_hints(motions: Sequence[HandMotion], scale: float) -> str:
    """Grip closings and openings of both hands in time order, with the turn while closed."""
    entries: list[tuple[float, str]] = []
    for motion in motions:
        changes = aperture_changes(motion)
        for index, change in enumerate(changes):
            following = changes[index + 1] if index + 1 < len(changes) else None
            text = (
                f"{_time(change.start)} s: {motion.side} grip {change.kind}s "
                f"({change.aperture_before_px * scale:.0f} -> {change.aperture_after_px * scale:.0f} px)"
            )
            if change.kind == "close" and following is not None:
                text += _turn_while_closed(motion, change, following)
            entries.append((change.start, text))
    lines = ["Detected grip changes (thumb-middle distance; signal tools, can be wrong):"]
    lines += [f"- {text}" for _, text in sorted(entries)] or ["none"]
    return "\n".join(lines)


def _turn_while_closed(motion: HandMotion, close: ApertureChange, opening: ApertureChange) -> str:
    """The grip's turn while fully closed, with its span: a turn during the closing is not in it.

    The span is given because the per-event hints measure over the force event, which may start
    while the grip is still closing: two turns of one hand over different spans, not a contradiction.
    """
    turn = motion.rotation_between(close.end, opening.start)
    span = _span(close.end, opening.start)
    if math.isnan(turn) or abs(turn) < TURN_MIN_DEG:
        return f", no turn while fully closed ({span})"
    return f", turns {_turn(turn)} while fully closed ({span})"


def _event_motion_hints(motions: Sequence[HandMotion], events: Sequence[ForceEvent], scale: float) -> str:
    """Per force event: each hand's path and turn, the hand that moves most first."""
    lines = ["Hand motion during each force event (signal tools):"]
    for i, event in enumerate(events, 1):
        parts = []
        for path, motion in sorted(
            ((_path_px(motion, event) * scale, motion) for motion in motions),
            key=lambda item: -np.nan_to_num(item[0], nan=-1.0),
        ):
            if math.isnan(path):
                parts.append(f"{motion.side} hand not seen")
                continue
            turn = motion.rotation_between(event.start, event.end)
            turned = "no turn" if math.isnan(turn) or abs(turn) < TURN_MIN_DEG else f"turns {_turn(turn)}"
            parts.append(f"{motion.side} hand path {path:.0f} px, {turned}")
        lines.append(f"{i}. {_span(event.start, event.end)}: " + "; ".join(parts))
    if not events:
        lines.append("no force event")
    return "\n".join(lines)


def _path_px(motion: HandMotion, event: ForceEvent) -> float:
    """Distance [video px] the grip centre travels during the event; NaN if the hand is unseen throughout."""
    inside = (motion.times >= event.start) & (motion.times <= event.end) & motion.seen
    if not inside.any():
        return math.nan
    dt = np.gradient(motion.times) if len(motion.times) > 1 else np.zeros(1)
    return float(np.nansum(motion.speed_px_s[inside] * dt[inside]))


def _turn(degrees: float) -> str:
    direction = "counterclockwise" if degrees > 0 else "clockwise"
    return f"{abs(degrees):.0f} degrees {direction} on screen"


def _span(start: float, end: float) -> str:
    return f"{_time(start)}-{_time(end)} s"


def _time(seconds: float) -> str:
    return f"{seconds:.{_HINT_TIME_DECIMALS}f}"


def _bins(times: np.ndarray, duration: float, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin of each sample time and the bin start times; bins ``[k, k + 1) / rate_hz`` cover ``duration``."""
    n_bins = max(1, math.ceil(duration * rate_hz - 1e-9))
    bins = np.clip(np.floor(times * rate_hz + 1e-9).astype(np.int64), 0, n_bins - 1)
    return bins, np.arange(n_bins) / rate_hz


def _nearest(times: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Index of the sample in sorted ``times`` nearest each of ``wanted``."""
    upper = np.clip(np.searchsorted(times, wanted), 1, max(1, len(times) - 1))
    lower = upper - 1
    closer_upper = np.abs(times[np.minimum(upper, len(times) - 1)] - wanted) < np.abs(times[lower] - wanted)
    return np.where(closer_upper, np.minimum(upper, len(times) - 1), lower)
