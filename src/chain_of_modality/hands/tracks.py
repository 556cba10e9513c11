"""Fingertip tracks (thumb tip, middle fingertip, per hand) on the video's frame clock."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HANDS = ("left", "right")
TIPS = ("thumb_tip", "middle_tip")


@dataclass(frozen=True)
class HandTracks:
    """Pixel tracks of two fingertips of each hand, one row per video frame.

    Attributes:
        fps: frame rate [Hz].
        width: image width [px].
        height: image height [px].
        source: what produced the tracks (e.g. ``mediapipe-hands-0.10.21``, ``synthetic``).
        times: (n_frames,) frame times [s].
        points: (n_frames, 2, 2, 2) float64 pixels, indexed [frame, hand (left, right),
            tip (thumb_tip, middle_tip), (x, y)]; NaN where the hand was not seen.
        confidence: (n_frames, 2) float64 in [0, 1]; NaN where the hand was not seen.
        interpolated: (n_frames, 2) bool, True where a short gap was filled.
    """

    fps: float
    width: int
    height: int
    source: str
    times: np.ndarray
    points: np.ndarray
    confidence: np.ndarray
    interpolated: np.ndarray
