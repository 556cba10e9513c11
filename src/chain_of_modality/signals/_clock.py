"""Checks of raw sensor arrays and the video frame clock, shared by the EMG and audio paths."""

from __future__ import annotations

import math

import numpy as np

from chain_of_modality.errors import SignalError

# How far past the last sensor sample the frame clock may reach [s]: a video that runs a little
# longer than its recording is common (the sensor stops a moment earlier); more than this is a
# misalignment that the demo loader must resolve, not something to extrapolate silently.
_MAX_EXTRAPOLATION_S = 0.5


def require_positive(value: float, name: str, unit: str) -> float:
    """Return ``value`` as a float, or raise if it is not a finite positive number.

    Raises:
        SignalError: ``value`` is NaN, infinite, zero or negative.
    """
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise SignalError(f"{name} must be a positive number of {unit}, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise SignalError(f"{name} must be a positive number of {unit}, got {value!r}")
    return number


def require_finite(samples: np.ndarray, what: str) -> None:
    """Raise if any sample is NaN or infinite, naming how many and where the first one is.

    Raises:
        SignalError: the array holds NaN or infinite values.
    """
    bad = ~np.isfinite(samples)
    if bad.any():
        first = int(np.flatnonzero(bad.any(axis=tuple(range(1, samples.ndim))))[0])
        raise SignalError(
            f"{what} holds {int(bad.sum())} NaN/infinite values (first at sample {first}): "
            "drop or interpolate them before computing the force"
        )


def frame_count(duration_s: float, fps: float, n_frames: int | None) -> int:
    """Number of video frames (frame k at ``k / fps`` s) that a recording of ``duration_s`` covers.

    Args:
        duration_s: time of the recording's last sample [s] (its first is at 0 s).
        fps: frame rate [Hz].
        n_frames: the video's frame count, or None for as many frames as the recording covers.

    Raises:
        SignalError: ``n_frames`` is not a positive integer, or its last frame lies more than
            ``_MAX_EXTRAPOLATION_S`` after the recording ends.
    """
    if n_frames is None:
        return int(math.floor(duration_s * fps + 1e-9)) + 1
    if isinstance(n_frames, bool) or not isinstance(n_frames, (int, np.integer)) or n_frames < 1:
        raise SignalError(f"n_frames must be a positive integer, got {n_frames!r}")
    last_frame_s = (int(n_frames) - 1) / fps
    if last_frame_s > duration_s + _MAX_EXTRAPOLATION_S:
        raise SignalError(
            f"{n_frames} frames at {fps:g} fps reach {last_frame_s:.2f} s but the recording ends at "
            f"{duration_s:.2f} s: trim the video or pad the recording when aligning them"
        )
    return int(n_frames)
