"""Force tiers: the one table of light, medium and firm that signals, plans, prompts and metrics share.

A force is in [0, 1] on the signal side (EMG effort, sound loudness) and 0-100 in plans and skills;
the tier bounds are the same on both scales: light < 34 <= medium < 67 <= firm.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

Tier = Literal["light", "medium", "firm"]
TIERS: tuple[Tier, ...] = ("light", "medium", "firm")

LIGHT_BELOW = 0.34
"""A force in [0, 1] below this is light."""

FIRM_FROM = 0.67
"""A force in [0, 1] from this on is firm."""

TIER_FORCE: Mapping[Tier, float] = {"light": 20.0, "medium": 50.0, "firm": 85.0}
"""One 0-100 force well inside each tier: what a tier word in a plan means, and what a reading of a tier
writes into a plan."""


def tier_of(force: float) -> Tier:
    """Tier of a force in [0, 1]: light < ``LIGHT_BELOW`` <= medium < ``FIRM_FROM`` <= firm."""
    if force < LIGHT_BELOW:
        return "light"
    return "medium" if force < FIRM_FROM else "firm"


def force_tier(force: float) -> Tier:
    """Tier of a 0-100 force: ``light`` < 34 <= ``medium`` < 67 <= ``firm``."""
    return tier_of(force / 100.0)
