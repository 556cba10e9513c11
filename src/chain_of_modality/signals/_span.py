"""Force events, the one type of a period of applied force (detectors, force stage, analysis text); runs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chain_of_modality.tiers import Tier, tier_of

_PEAK_DECIMALS = 2


@dataclass(frozen=True)
class ForceEvent:
    """One period of applied force.

    Attributes:
        start: onset time [s] on the video clock.
        end: offset time [s], >= start.
        peak: peak force in [0, 1].
        tier: force tier of the held force (light < 0.34 <= medium < 0.67 <= firm).
        held: the force held in [0, 1], which the tier is judged by: below the peak where a
            contraction's onset burst overshoots what the muscle then holds; the peak for a hit;
            None: the peak.
    """

    start: float
    end: float
    peak: float
    tier: Tier
    held: float | None = None

    @classmethod
    def detected(cls, start: float, end: float, peak: float, held: float | None = None) -> ForceEvent:
        """A detector's event, its tier judged by ``held`` (None: a hit, whose force held is its peak)."""
        level = peak if held is None else held
        return cls(start, end, peak, tier_of(level), level)

    @property
    def level(self) -> float:
        """The force that sets the tier: the level held, or the peak."""
        return self.peak if self.held is None else self.held

    @property
    def strength(self) -> str:
        """``medium (held 0.52, peak 0.81)``: the tier and the values it comes from."""
        peak = f"peak {self.peak:.{_PEAK_DECIMALS}f}"
        if self.held is None or round(self.held, _PEAK_DECIMALS) == round(self.peak, _PEAK_DECIMALS):
            return f"{self.tier} ({peak})"
        return f"{self.tier} (held {self.held:.{_PEAK_DECIMALS}f}, {peak})"


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index runs where the 1-D boolean ``mask`` is True, in order."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]
