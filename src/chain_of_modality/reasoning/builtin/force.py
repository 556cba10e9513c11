"""Force stage of the built-in reasoner: the demo's force events, from its EMG or its sound."""

from __future__ import annotations

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.reasoning.errors import MissingModalityError
from chain_of_modality.signals import ForceEvent, detect_force_events

_SOUND_MIN_INTERVAL_S = 0.25  # [s] one strike: raise, swing and rebound take at least this long


def force_stage(demo: MultimodalDemo) -> list[ForceEvent]:
    """The force events of the demo, each with its tier (by the force held).

    Sounds closer than :data:`_SOUND_MIN_INTERVAL_S` are one strike (its ring or rebound).

    Raises:
        MissingModalityError: the demo records no force.
    """
    signal = demo.force()
    if signal is None:
        raise MissingModalityError(f"{demo.path.name}: the demo has no EMG or sound: analyse without force")
    options = {"min_interval_s": _SOUND_MIN_INTERVAL_S} if signal.kind == "audio" else {}
    return detect_force_events(signal, **options)


def force_kind_of(demo: MultimodalDemo) -> str:
    """``audio`` when the demo's force comes from its sound, else ``emg`` (the armband)."""
    return "audio" if demo.manifest.force_source == "audio" else "emg"
