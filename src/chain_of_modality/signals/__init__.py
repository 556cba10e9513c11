"""Force signal from EMG or sound on the video's frame clock, and force events (contractions, hits).

Functions take numpy arrays and rates, never files: loading is ``demo/``'s business. SciPy is
imported only inside the functions that filter.
"""

from chain_of_modality.signals.events import (
    FIRM_FROM,
    LIGHT_BELOW,
    TIERS,
    ForceEvent,
    Tier,
    detect_force_events,
    tier_of,
)
from chain_of_modality.signals.force import (
    DEFAULT_DB_RANGE,
    FORCE_KINDS,
    ForceKind,
    ForceSignal,
    OnsetEnvelope,
    audio_force,
    emg_force,
    emg_full_scale,
)

__all__ = [
    "DEFAULT_DB_RANGE",
    "FIRM_FROM",
    "FORCE_KINDS",
    "LIGHT_BELOW",
    "TIERS",
    "ForceEvent",
    "ForceKind",
    "ForceSignal",
    "OnsetEnvelope",
    "Tier",
    "audio_force",
    "detect_force_events",
    "emg_force",
    "emg_full_scale",
    "tier_of",
]
