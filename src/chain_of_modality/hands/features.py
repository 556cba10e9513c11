"""Hand-motion features for the reasoning stages: grip aperture, grip rotation, hand speed.

All features come from the two tracked fingertips of a hand after NaN-aware Gaussian
smoothing of their pixel positions; a frame where the hand is unseen stays NaN in every
feature (no feature invents data; gap filling is :func:`~chain_of_modality.hands.tracks.fill_gaps`'s job).

Angle convention: the grip angle is the direction of the vector from the thumb tip to the
middle fingertip, measured as seen on screen: 0 deg points right, 90 deg points up (towards
the top of the image, i.e. -y in pixel coordinates). Positive rotation is therefore
counterclockwise as the viewer sees the image; a clockwise twist on screen gives a negative
rotation. The angle is unwrapped, so a half turn reads as +-180 deg rather than jumping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from chain_of_modality.errors import SignalError
from chain_of_modality.hands.tracks import HANDS, HandTracks, hand_index

DEFAULT_SMOOTHING_S = 0.05
"""Standard deviation [s] of the Gaussian that smooths fingertip positions before differentiating."""

DEFAULT_MIN_APERTURE_CHANGE = 0.3
"""Smallest relative aperture change (of the larger aperture of the two ends) counted as a close or open."""

_KERNEL_HALF_WIDTH_SIGMAS = 3.0
_TRANSITION_EDGE = 0.1  # an aperture change starts and ends 10 % of its amplitude from the extremes


@dataclass(frozen=True)
class HandMotion:
    """Motion features of one hand, one value per frame, NaN where the hand is unseen.

    Attributes:
        side: ``"left"`` or ``"right"``.
        times: (n_frames,) frame times [s].
        aperture_px: (n_frames,) thumb tip to middle fingertip distance [px].
        aperture_ratio: (n_frames,) aperture divided by the hand size (wrist to middle
            knuckle), comparable across hand distances from the camera; NaN if no hand size.
        angle_deg: (n_frames,) unwrapped grip angle [deg] (see the module doc for the convention).
        rotation_rate_deg_s: (n_frames,) time derivative of ``angle_deg`` [deg/s];
            positive = counterclockwise on screen.
        speed_px_s: (n_frames,) speed of the grip centre (midpoint of the two tips) [px/s].
    """

    side: str
    times: np.ndarray
    aperture_px: np.ndarray
    aperture_ratio: np.ndarray
    angle_deg: np.ndarray
    rotation_rate_deg_s: np.ndarray
    speed_px_s: np.ndarray

    @property
    def seen(self) -> np.ndarray:
        """(n_frames,) bool: frames with features."""
        return np.isfinite(self.aperture_px)

    def rotation_between(self, start_s: float, end_s: float) -> float:
        """Net grip rotation [deg] from the first to the last frame seen in [start_s, end_s].

        Positive is counterclockwise on screen; NaN if fewer than two frames are seen.
        """
        frames = np.flatnonzero(self.seen & (self.times >= start_s) & (self.times <= end_s))
        if len(frames) < 2:
            return math.nan
        return float(self.angle_deg[frames[-1]] - self.angle_deg[frames[0]])


@dataclass(frozen=True)
class ApertureChange:
    """A closing (grasp-like) or opening (release-like) of the thumb-middle grip.

    Attributes:
        kind: ``"close"`` (aperture falls) or ``"open"`` (aperture rises).
        start: last time the aperture is within 10 % of the change from its starting extreme [s].
        end: first time it is within 10 % of the change from its final extreme [s].
        aperture_before_px: the starting extreme (local maximum for a close) [px].
        aperture_after_px: the final extreme [px].
    """

    kind: Literal["close", "open"]
    start: float
    end: float
    aperture_before_px: float
    aperture_after_px: float


def hand_motion(tracks: HandTracks, side: str, *, smoothing_s: float = DEFAULT_SMOOTHING_S) -> HandMotion:
    """Motion features of one hand.

    Args:
        tracks: fingertip tracks.
        side: ``"left"`` or ``"right"``.
        smoothing_s: Gaussian standard deviation for the positions [s]; 0 disables smoothing.

    Returns:
        The features, one value per frame of ``tracks``.

    Raises:
        SignalError: unknown side or negative smoothing.
    """
    if not (math.isfinite(smoothing_s) and smoothing_s >= 0):
        raise SignalError(
            f"hand_motion: smoothing_s must be a non-negative number of seconds, got {smoothing_s}"
        )
    h = hand_index(side)
    sigma_frames = smoothing_s * tracks.fps
    tips = smooth(tracks.points[:, h].reshape(tracks.n_frames, 4), sigma_frames).reshape(-1, 2, 2)
    thumb, middle = tips[:, 0], tips[:, 1]
    grip = middle - thumb
    aperture = np.hypot(grip[:, 0], grip[:, 1])
    if tracks.hand_size is None:
        ratio = np.full(tracks.n_frames, np.nan)
    else:
        ratio = aperture / smooth(tracks.hand_size[:, h, None], sigma_frames)[:, 0]
    angle = _unwrapped_degrees(np.arctan2(-grip[:, 1], grip[:, 0]))  # -y: up on screen is positive
    centre = (thumb + middle) / 2
    velocity = np.stack([_gradient(centre[:, axis], tracks.times) for axis in range(2)], axis=1)
    return HandMotion(
        side=side,
        times=tracks.times,
        aperture_px=aperture,
        aperture_ratio=ratio,
        angle_deg=angle,
        rotation_rate_deg_s=_gradient(angle, tracks.times),
        speed_px_s=np.hypot(velocity[:, 0], velocity[:, 1]),
    )


def both_hands_motion(
    tracks: HandTracks, *, smoothing_s: float = DEFAULT_SMOOTHING_S
) -> dict[str, HandMotion]:
    """:func:`hand_motion` of each hand, keyed ``"left"`` and ``"right"``."""
    return {side: hand_motion(tracks, side, smoothing_s=smoothing_s) for side in HANDS}


def aperture_changes(
    motion: HandMotion, *, min_relative_change: float = DEFAULT_MIN_APERTURE_CHANGE
) -> list[ApertureChange]:
    """Closings and openings of the grip, in time order.

    Zig-zag extrema: the aperture's running maximum (or minimum) becomes a turning point
    once the aperture has moved away from it by ``min_relative_change`` of the larger of the
    two values; consecutive turning points bound one change. Tracker jitter smaller than the
    threshold never makes a change, and a slow close counts as much as a fast one.

    Args:
        motion: features of one hand.
        min_relative_change: threshold in (0, 1).

    Returns:
        Alternating closes and opens; empty if the hand is seen in fewer than two frames.

    Raises:
        SignalError: threshold outside (0, 1).
    """
    if not 0 < min_relative_change < 1:
        raise SignalError(
            f"aperture_changes: min_relative_change must lie in (0, 1), got {min_relative_change}"
        )
    frames = np.flatnonzero(motion.seen)
    values = motion.aperture_px[frames]
    turning = _zigzag_turning_points(values, min_relative_change)
    changes = []
    for first, last in zip(turning, turning[1:], strict=False):
        before, after = float(values[first]), float(values[last])
        progress = (values[first : last + 1] - before) / (after - before)
        # The change spans the 10 %-90 % part of the transition, not the plateaus at its extremes.
        end = first + int(np.argmax(progress >= 1 - _TRANSITION_EDGE))
        start = first + int(np.flatnonzero(progress[: end - first + 1] <= _TRANSITION_EDGE)[-1])
        changes.append(
            ApertureChange(
                kind="close" if after < before else "open",
                start=float(motion.times[frames[start]]),
                end=float(motion.times[frames[end]]),
                aperture_before_px=before,
                aperture_after_px=after,
            )
        )
    return changes


def _zigzag_turning_points(values: np.ndarray, threshold: float) -> list[int]:
    """Indices of the confirmed extremes of ``values`` (first occurrence of each), in order."""
    if len(values) < 2:
        return []
    turning: list[int] = []
    highest = lowest = extreme = 0
    direction = 0  # -1 falling towards a minimum, +1 rising towards a maximum, 0 before the first move
    for i in range(1, len(values)):
        value = values[i]
        if direction == 0:
            highest = i if value > values[highest] else highest
            lowest = i if value < values[lowest] else lowest
            if values[highest] - value >= threshold * values[highest]:
                turning, direction, extreme = [highest], -1, i
            elif value - values[lowest] >= threshold * value:
                turning, direction, extreme = [lowest], 1, i
        elif direction < 0:
            if value < values[extreme]:
                extreme = i
            elif value - values[extreme] >= threshold * value:
                turning.append(extreme)
                direction, extreme = 1, i
        elif value > values[extreme]:
            extreme = i
        elif values[extreme] - value >= threshold * values[extreme]:
            turning.append(extreme)
            direction, extreme = -1, i
    if direction != 0:
        turning.append(extreme)
    return turning


def smooth(values: np.ndarray, sigma_frames: float, *, degree: int = 1) -> np.ndarray:
    """Gaussian-weighted local fit along axis 0 that skips NaN samples and keeps them NaN.

    The one smoother of fingertip tracks. A plain moving average (``degree`` 0, the Gaussian-weighted
    mean of the seen neighbours) pulls the ends of a track (and the frames beside a gap) towards
    their inner neighbours, which shortens measured rotations and speeds; a local linear fit
    (``degree`` 1) reproduces straight-line motion exactly up to the last frame. The built-in
    reasoner's grip points are the mean (its thresholds were tuned on them); motion features are
    the linear fit.

    Args:
        values: (n, k) samples.
        sigma_frames: standard deviation of the weights [frames]; below 0.5 returns a copy.
        degree: 0 (weighted mean) or 1 (local linear fit; where a frame has too few seen
            neighbours to fit a slope, the weighted mean).

    Returns:
        (n, k) smoothed samples.
    """
    values = np.asarray(values, dtype=np.float64)
    if sigma_frames < 0.5 or len(values) == 0:
        return values.copy()
    half = int(math.ceil(_KERNEL_HALF_WIDTH_SIGMAS * sigma_frames))
    offsets = np.arange(-half, half + 1, dtype=np.float64)
    kernel = np.exp(-0.5 * (offsets / sigma_frames) ** 2)
    known = np.isfinite(values)
    out = np.full_like(values, np.nan)

    def window_sum(samples: np.ndarray, power: int) -> np.ndarray:
        """Sum over each frame's window of kernel * offset**power * samples (offset = neighbour - frame)."""
        return np.correlate(np.pad(samples, half), kernel * offsets**power, mode="valid")

    for column in range(values.shape[1]):
        mask = known[:, column]
        weights = mask.astype(np.float64)
        samples = np.where(mask, values[:, column], 0.0)
        s0, s1, s2 = (window_sum(weights, power) for power in range(3))
        t0, t1 = window_sum(samples, 0), window_sum(samples, 1)
        determinant = s0 * s2 - s1**2
        # Where a frame has too few neighbours to fit a slope, fall back to the weighted mean.
        sloped = determinant > 1e-9 * np.maximum(s0 * s2, 1e-300)
        level = np.divide(t0, s0, out=np.zeros_like(t0), where=s0 > 0)
        if degree:
            np.divide(s2 * t0 - s1 * t1, determinant, out=level, where=sloped)
        out[mask, column] = level[mask]
    return out


def _unwrapped_degrees(radians: np.ndarray) -> np.ndarray:
    """Unwrap over the finite samples (assuming the shortest turn across gaps), in degrees."""
    out = np.full_like(radians, np.nan)
    known = np.isfinite(radians)
    out[known] = np.degrees(np.unwrap(radians[known]))
    return out


def _gradient(values: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Time derivative where the frame or its neighbours are known: central, else one-sided, else NaN."""
    out = np.full_like(values, np.nan)
    if len(values) < 2:
        return out
    known = np.isfinite(values)
    previous = np.concatenate([[False], known[:-1]])
    following = np.concatenate([known[1:], [False]])
    index = np.arange(len(values))
    low = np.where(previous, index - 1, index)
    high = np.where(following, index + 1, index)
    usable = known & (low != high)
    out[usable] = (values[high[usable]] - values[low[usable]]) / (times[high[usable]] - times[low[usable]])
    return out
