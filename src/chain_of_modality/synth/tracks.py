"""Fingertip tracks as a hand tracker would report them: noisy, with dropouts and identity swaps.

The true fingertips come from the renderer (sites projected through the camera, with the tips
hidden behind another object flagged). A tracker such as MediaPipe Hands or HaMeR errs in
recognisable ways, which this module reproduces, all scaled by the noise level:

- jitter: white noise of about a pixel per frame, plus a slow drift of the whole hand (about
  0.25 s correlation) and of each tip;
- occlusion: a tip hidden behind an object is guessed, with several pixels of extra error; a hand
  with both tips hidden, or outside the image, is lost;
- dropouts: now and then the tracker loses a visible hand for a few frames;
- swaps: now and then it labels the left hand right and the right hand left, for a few frames.
"""

from __future__ import annotations

import numpy as np

from chain_of_modality.hands.tracks import HandTracks
from chain_of_modality.synth.emg import noise_scale

TRACKER_SOURCE = "synthetic-tracker"
"""``source`` of simulated tracks in ``hands.json``."""

TRUTH_SOURCE = "renderer-truth"
"""``source`` of the renderer's true fingertips (a synthetic demo's ``hands_true.json``)."""

_REFERENCE_WIDTH = 640  # [px] pixel noise figures are for this width and scale with the image
_WHITE_PX = 1.0  # per-frame jitter of each coordinate [px]
_HAND_DRIFT_PX = 1.5  # slow error shared by a hand's tips [px]
_TIP_DRIFT_PX = 1.0  # slow error of each tip [px]
_DRIFT_TIME_S = 0.25  # correlation time of the drifts [s]
_OCCLUDED_PX = 4.0  # extra error of a tip guessed behind an object [px]
_OCCLUDED_DROP = 0.12  # chance per frame that a hand with one hidden tip is lost
_DROPOUTS_PER_S = 0.12  # rate of spontaneous losses of a visible hand [1/s]
_DROPOUT_S = (0.07, 0.25)  # their duration range [s]
_SWAPS_PER_S = 0.03  # rate of left/right swaps [1/s]
_SWAP_S = (0.07, 0.3)  # their duration range [s]
_SIZE_NOISE = 0.03  # relative error of the hand size


def simulate_tracker(
    pixels: np.ndarray,
    occluded: np.ndarray,
    hand_size: np.ndarray,
    fps: float,
    size: tuple[int, int],
    noise: str,
    rng: np.random.Generator,
) -> HandTracks:
    """Tracker-like fingertip tracks from the true fingertips.

    Args:
        pixels: (n, 2 hands, 2 tips, 2) true tip pixels [px], hands (left, right), tips
            (thumb, middle); NaN where a tip is behind the camera.
        occluded: (n, 2, 2) bool, a tip hidden behind another object.
        hand_size: (n, 2) true wrist to middle-knuckle distance [px].
        fps: frame rate [Hz].
        size: (width, height) [px].
        noise: ``"low"``, ``"medium"`` or ``"high"`` (the sensors' shared scale, ``synth.emg.NOISE_SCALES``).
        rng: random source.

    Returns:
        Tracks with ``source`` ``TRACKER_SOURCE``.

    Raises:
        SignalError: unknown noise level.
    """
    level = noise_scale(noise)
    px = level * size[0] / _REFERENCE_WIDTH
    n = len(pixels)
    points = np.array(pixels, dtype=float)
    points += rng.normal(0, _WHITE_PX * px, points.shape)
    points += _drift(rng, (n, 2, 1, 2), fps, _HAND_DRIFT_PX * px)
    points += _drift(rng, (n, 2, 2, 2), fps, _TIP_DRIFT_PX * px)
    points += occluded[..., None] * rng.normal(0, _OCCLUDED_PX * px, points.shape)

    inside = _inside(points, size)
    hidden = occluded.sum(axis=-1)
    seen = inside.all(axis=-1) & (hidden < 2)
    seen &= ~((hidden == 1) & (rng.random((n, 2)) < _OCCLUDED_DROP * level))
    for h in range(2):
        seen[:, h] &= ~_random_runs(rng, n, fps, _DROPOUTS_PER_S * level, _DROPOUT_S)
    confidence = np.clip(rng.uniform(0.88, 0.98, (n, 2)) - 0.2 * hidden, 0.3, 1.0)
    sizes = np.asarray(hand_size, dtype=float) * (1 + rng.normal(0, _SIZE_NOISE * level, (n, 2)))

    swapped = _random_runs(rng, n, fps, _SWAPS_PER_S * level, _SWAP_S) & seen.all(axis=1)
    for values in (points, confidence, sizes):
        values[swapped] = values[swapped][:, ::-1]
    confidence[swapped] *= 0.8
    return _frame_tracks(points, confidence, sizes, seen, fps, size, TRACKER_SOURCE)


def true_tracks(
    pixels: np.ndarray, occluded: np.ndarray, hand_size: np.ndarray, fps: float, size: tuple[int, int]
) -> HandTracks:
    """The true fingertips as tracks, the reference a real tracker is measured against.

    Args:
        pixels: (n, 2 hands, 2 tips, 2) true tip pixels [px], as for :func:`simulate_tracker`.
        occluded: (n, 2, 2) bool, a tip hidden behind another object.
        hand_size: (n, 2) true wrist to middle-knuckle distance [px].
        fps: frame rate [Hz].
        size: (width, height) [px].

    Returns:
        Tracks with ``source`` ``TRUTH_SOURCE``: a hand is there where both its tips are inside
        the image; its ``confidence`` is the share of its tips not hidden behind an object
        (1, 0.5 or 0), so a hand hidden whole is still told apart from one out of the image.
    """
    points = np.array(pixels, dtype=float)
    confidence = 1.0 - np.asarray(occluded, dtype=float).mean(axis=-1)
    sizes = np.asarray(hand_size, dtype=float).copy()
    return _frame_tracks(
        points, confidence, sizes, _inside(points, size).all(axis=-1), fps, size, TRUTH_SOURCE
    )


def _inside(points: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(..., 2 tips) bool: each (x, y) point is finite and within the ``size`` (width, height) image."""
    width, height = size
    x, y = points[..., 0], points[..., 1]
    return np.isfinite(points).all(axis=-1) & (x >= 0) & (x < width) & (y >= 0) & (y < height)


def _frame_tracks(
    points: np.ndarray,
    confidence: np.ndarray,
    sizes: np.ndarray,
    seen: np.ndarray,
    fps: float,
    size: tuple[int, int],
    source: str,
) -> HandTracks:
    """Tracks on the video's frame clock; each (frame, hand) not ``seen`` is blanked to NaN in place."""
    points[~seen] = np.nan
    confidence[~seen] = np.nan
    sizes[~seen] = np.nan
    n = len(points)
    return HandTracks(
        fps=fps,
        width=size[0],
        height=size[1],
        source=source,
        times=np.arange(n) / fps,
        points=points,
        confidence=confidence,
        interpolated=np.zeros((n, 2), dtype=bool),
        hand_size=sizes,
    )


def _drift(rng: np.random.Generator, shape: tuple[int, ...], fps: float, sigma: float) -> np.ndarray:
    """Slow AR(1) noise along axis 0 with stationary deviation ``sigma``, correlation _DRIFT_TIME_S."""
    a = float(np.exp(-1.0 / (_DRIFT_TIME_S * fps)))
    kicks = rng.normal(0, sigma * np.sqrt(1 - a * a), shape)
    out = np.empty(shape)
    out[0] = rng.normal(0, sigma, shape[1:])
    for k in range(1, shape[0]):
        out[k] = a * out[k - 1] + kicks[k]
    return out


def _random_runs(
    rng: np.random.Generator, n: int, fps: float, rate: float, length_s: tuple[float, float]
) -> np.ndarray:
    """(n,) bool: runs starting as a Poisson process of ``rate`` [1/s], each ``length_s`` long."""
    mask = np.zeros(n, dtype=bool)
    starts = np.flatnonzero(rng.random(n) < rate / fps)
    for start in starts:
        mask[start : start + max(1, int(round(rng.uniform(*length_s) * fps)))] = True
    return mask
