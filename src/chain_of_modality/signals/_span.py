"""Detected periods of force before they get their tiers (what detectors hand to ``events``); mask runs."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Span(NamedTuple):
    """One period of applied force.

    Attributes:
        start: onset [s] on the video clock.
        end: offset [s], >= start.
        peak: peak force in [0, 1].
        level: the force held during the period, which its tier is judged by (a contraction's
            onset burst overshoots what the muscle then holds); None: the peak.
    """

    start: float
    end: float
    peak: float
    level: float | None = None


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index runs where the 1-D boolean ``mask`` is True, in order."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]
