"""One hand's kinematics as the built-in reasoner reads them, and the grip spans every rule builds on.

A :class:`HandTrace` is a hand's fingertip tracks on the frame clock, a real tracker's single-frame
errors dropped (:func:`~chain_of_modality.hands.tracks.clean_tracks`), short dropouts filled and
jitter smoothed away; the helpers here (runs of a mask, usable apertures, the open hand's
span, grip spans) are shared by the grip, twist and stroke analyses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from chain_of_modality.hands.features import hand_motion, smooth
from chain_of_modality.hands.tracks import HANDS, HandTracks, clean_tracks, fill_gaps

_SMOOTHING_S = 0.1  # [s] fingertip smoothing: tracker jitter is faster than any hand action
MAX_GAP_S = 0.5  # [s] tracker dropouts shorter than this are interpolated over
_CLOSED_FRACTION = 0.5  # without force, a hand is closed below this share of its open aperture
_OPEN_PERCENTILE = 98.0  # the open hand's span: a high percentile of the aperture (a tracker glitch is rarer)
TRAVEL_FRACTION = 0.12  # a travel: the grip point moves this share of the image width or more
_FAST_ROTATION_DEG_S = 150.0  # aperture changes during turns this fast are foreshortening
MERGE_GAP_S = 0.15  # [s] rotation runs closer than this are one twist
MIN_HOLD_S = 0.4  # [s] a motion-only grasp holds at least this long


@dataclass(frozen=True)
class HandTrace:
    """One hand's kinematics on the frame clock, tracker gaps up to half a second filled.

    Attributes:
        side: ``left`` or ``right``.
        times: (n,) [s].
        aperture: (n,) thumb tip to middle fingertip distance [px], NaN unseen.
        angle: (n,) unwrapped angle of the thumb-to-middle vector [deg], counterclockwise on
            screen positive.
        centre: (n, 2) grip point, the midpoint of the two tips [px], NaN unseen.
        width: image width [px], the scale of every distance rule.
        tips: (n, 2, 2) smoothed thumb tip ([:, 0]) and middle fingertip ([:, 1]) [px], for
            reading turns through the camera (:mod:`~chain_of_modality.reasoning.twist_view`);
            None: not kept (turns are read on screen).
    """

    side: str
    times: np.ndarray
    aperture: np.ndarray
    angle: np.ndarray
    centre: np.ndarray
    width: int
    tips: np.ndarray | None = None

    def window(self, start: float, end: float) -> np.ndarray:
        """(n,) bool: frames within [start, end] [s]."""
        return (self.times >= start) & (self.times <= end)

    def extreme(self, values: np.ndarray, start: float, end: float, kind: str) -> float:
        """``max``/``min``/``median`` of ``values`` over the seen frames in [start, end]; NaN if none."""
        chosen = values[self.window(start, end)]
        chosen = chosen[np.isfinite(chosen)]
        if not len(chosen):
            return math.nan
        return float({"max": np.max, "min": np.min, "median": np.median}[kind](chosen))

    def point(self, time: float) -> np.ndarray:
        """(2,) grip point [px] at the seen frame nearest ``time``; NaN if the hand is never seen."""
        seen = np.flatnonzero(np.isfinite(self.centre[:, 0]))
        if not len(seen):
            return np.full(2, np.nan)
        return self.centre[seen[np.argmin(np.abs(self.times[seen] - time))]]

    def displacement(self, start: float, end: float) -> np.ndarray:
        """(2,) grip-point travel [px] from ``start`` to ``end`` (nearest seen frames)."""
        return self.point(end) - self.point(start)

    def rotation(self, start: float, end: float) -> float:
        """Net turn of the thumb-to-middle vector [deg] from the first to the last seen frame in the span."""
        frames = np.flatnonzero(self.window(start, end) & np.isfinite(self.angle))
        return math.nan if len(frames) < 2 else float(self.angle[frames[-1]] - self.angle[frames[0]])


def hand_traces(tracks: HandTracks) -> dict[str, HandTrace]:
    """The :class:`HandTrace` of each hand."""
    filled = fill_gaps(clean_tracks(tracks), MAX_GAP_S)
    traces = {}
    for h, side in enumerate(HANDS):
        motion = hand_motion(filled, side, smoothing_s=_SMOOTHING_S)
        sigma = _SMOOTHING_S * filled.fps
        centre = smooth(filled.points[:, h].mean(axis=1), sigma, degree=0)
        tips = smooth(filled.points[:, h].reshape(filled.n_frames, 4), sigma, degree=0).reshape(-1, 2, 2)
        traces[side] = HandTrace(
            side, filled.times, motion.aperture_px, motion.angle_deg, centre, tracks.width, tips
        )
    return traces


def grip_spans(trace: HandTrace, closed_fraction: float = _CLOSED_FRACTION) -> list[tuple[float, float]]:
    """(closed, reopened) times [s] of each grip: the aperture below the close share of the open hand's.

    The open hand's span is the aperture's :data:`_OPEN_PERCENTILE` th percentile (a hand that
    holds something for most of the demo is open only briefly, before and after); frames turning
    fast are skipped (a grip seen edge-on looks closed); a grip shorter than ``MIN_HOLD_S`` is a
    flicker of the tracker.
    """
    usable = usable_aperture(trace)
    if usable.sum() < 2:
        return []
    closed = usable & (trace.aperture < closed_fraction * open_span(trace))
    spans = []
    for first, last in mask_runs(closed, trace.times, MERGE_GAP_S * 2):
        if trace.times[last] - trace.times[first] >= MIN_HOLD_S:
            spans.append((float(trace.times[first]), float(trace.times[last])))
    return spans


def usable_aperture(trace: HandTrace) -> np.ndarray:
    """(n,) bool: frames whose aperture is seen and not foreshortened by a fast turn."""
    return np.isfinite(trace.aperture) & (
        np.abs(np.gradient(trace.angle, trace.times)) < _FAST_ROTATION_DEG_S
    )


def open_span(trace: HandTrace) -> float:
    """The open hand's aperture [px]: a high percentile of the usable apertures (NaN: none seen)."""
    usable = usable_aperture(trace)
    return float(np.percentile(trace.aperture[usable], _OPEN_PERCENTILE)) if usable.any() else math.nan


def final_run(seen: np.ndarray, state: np.ndarray) -> int | None:
    """The first of the ``seen`` frames from which ``state`` (n,) holds on every one to the last.

    None: no frame is seen, or ``state`` does not hold on the last one seen.
    """
    if not len(seen) or not state[seen[-1]]:
        return None
    broken = seen[~state[seen]]
    return int(seen[seen > broken[-1]][0]) if len(broken) else int(seen[0])


def side_of(travel: np.ndarray, mirrored: bool) -> str:
    """``right`` or ``left``: the sideways sense of a travel as the demonstrator sees it."""
    return "right" if (travel[0] > 0) != mirrored else "left"


def mask_runs(mask: np.ndarray, times: np.ndarray, max_gap_s: float) -> list[tuple[int, int]]:
    """(first, last) frame of each run of True, runs apart by at most ``max_gap_s`` joined."""
    frames = np.flatnonzero(mask)
    if not len(frames):
        return []
    runs = []
    first = previous = frames[0]
    for frame in frames[1:]:
        if times[frame] - times[previous] > max_gap_s:
            runs.append((int(first), int(previous)))
            first = frame
        previous = frame
    runs.append((int(first), int(previous)))
    return runs
