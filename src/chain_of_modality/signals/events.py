"""Force events: the periods when force is applied, with peak and tier."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Tier = Literal["light", "medium", "firm"]


@dataclass(frozen=True)
class ForceEvent:
    """One period of applied force.

    Attributes:
        start: onset time [s] on the video clock.
        end: offset time [s].
        peak: peak force in [0, 1].
        tier: force tier of the peak (light < 0.34 <= medium < 0.67 <= firm).
    """

    start: float
    end: float
    peak: float
    tier: Tier
