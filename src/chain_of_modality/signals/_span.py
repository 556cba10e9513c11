"""A detected period of force before it gets its tier: what the detectors hand to ``events``."""

from __future__ import annotations

from typing import NamedTuple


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
