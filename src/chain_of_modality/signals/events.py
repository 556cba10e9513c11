"""Force events: the periods when force is applied, with peak and tier."""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from chain_of_modality.errors import SignalError
from chain_of_modality.signals._span import ForceEvent
from chain_of_modality.signals.contractions import detect_contractions
from chain_of_modality.signals.force import DEFAULT_DB_RANGE, ForceSignal, OnsetEnvelope
from chain_of_modality.signals.onsets import detect_hits
from chain_of_modality.tiers import FIRM_FROM, LIGHT_BELOW, TIERS, Tier, tier_of

__all__ = ["FIRM_FROM", "LIGHT_BELOW", "TIERS", "ForceEvent", "Tier", "detect_force_events", "tier_of"]


def detect_force_events(force: ForceSignal, **options: Any) -> list[ForceEvent]:
    """The periods when force is applied, each with its peak and tier.

    EMG: muscle contractions (see :func:`chain_of_modality.signals.contractions.detect_contractions`;
    options ``min_duration_s``, ``max_dip_s``). Audio: one event per hit, from the onset to the hit's
    loudest moment, peak by the loudness the hit added (see
    :func:`chain_of_modality.signals.onsets.detect_hits`; option ``min_interval_s``). An audio signal
    without ``onsets`` (e.g. synthetic) is searched for hits on its frame values, to frame precision.

    Args:
        force: the force signal.
        **options: detector settings, named as above.

    Returns:
        Events in time order.

    Raises:
        SignalError: an option the detector for ``force.kind`` does not have, or a bad option value.
    """
    if force.kind == "emg":
        detector, source = detect_contractions, (force.values, force.fps, force.full_scale)
    else:
        detector, source = detect_hits, (force.onsets or _frame_onsets(force),)
    _check_options(detector, options)
    return detector(*source, **options)


def _frame_onsets(force: ForceSignal) -> OnsetEnvelope:
    """Onset envelope from frame loudness alone: the rise of the level from one frame to the next."""
    level_db = (force.values - 1.0) * DEFAULT_DB_RANGE
    rise = np.concatenate([[0.0], np.maximum(np.diff(level_db), 0.0)])
    return OnsetEnvelope(force.fps, rise, level_db, DEFAULT_DB_RANGE)


def _check_options(detector: Any, options: dict[str, Any]) -> None:
    """Raise unless every option is a keyword of ``detector`` with a positive finite value."""
    known = [name for name, p in inspect.signature(detector).parameters.items() if p.kind is p.KEYWORD_ONLY]
    for name, value in options.items():
        if name not in known:
            raise SignalError(f"unknown force-event option {name!r}; valid: {', '.join(known)}")
        is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not (is_number and np.isfinite(value) and value > 0):
            raise SignalError(f"force-event option {name} must be a positive number, got {value!r}")
