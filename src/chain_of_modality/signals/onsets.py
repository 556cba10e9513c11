"""Hits in a sound force signal: onsets as peaks of spectral flux, each with its own peak loudness."""

from __future__ import annotations

import numpy as np

from chain_of_modality.signals._span import ForceEvent
from chain_of_modality.signals.force import OnsetEnvelope

# Two hits closer than this [s] are one (a fast roll is ~15 strokes a second; a flam's grace note is
# not a separate hit).
MIN_INTERVAL_S = 0.05
# A hit raises the sound, averaged over the frequency bands, by at least _MIN_FLUX_DB over half an
# analysis window. It counts if that rise is also _MIN_FLUX_OVER_BACKGROUND times the flux of the
# clip's stationary background (its median: ~0.5 dB for any noise, since each band is measured
# against its own floor), or if the overall loudness jumps by _MIN_LEVEL_RISE_DB across the onset
# (a hit confined to a few bands, such as a kick drum, dilutes the average rise but not the level:
# 9 dB for the kick of tests/data/drums). Room rumble and a decaying ring flutter by up to 7 dB:
# on 20 synthetic drum demos 4 of 4 false hits rose 6.2-7.0 dB with a weak flux (under 0.9 of
# the threshold, every true hit over 1.49), and quiet tracks had such zero-loudness hits too.
_MIN_FLUX_DB = 1.5
_MIN_FLUX_OVER_BACKGROUND = 4.0
_MIN_LEVEL_RISE_DB = 8.0
# A hit's loudness is the peak within this long after its onset [s], less the sound already there
# just before the onset (the ring of earlier hits, hum, noise), power from power.
_PEAK_SEARCH_S = 0.05
# When the sound before the onset is nearly as loud as the peak (a hit under the ring of a louder
# one), the hit is taken as at least this far under the peak [dB] instead of vanishing.
_MAX_MASKING_DB = 10.0


def detect_hits(onsets: OnsetEnvelope, *, min_interval_s: float = MIN_INTERVAL_S) -> list[ForceEvent]:
    """Hits (drum strokes, taps, knocks) in a sound's onset envelope.

    A hit is a peak of the spectral flux, the largest within ``min_interval_s``, that passes the
    flux thresholds above. Its span runs from the onset to the moment of its loudest sound. Its
    peak is the loudness the hit itself added (see ``_PEAK_SEARCH_S``) relative to the loudest hit's,
    mapped to force like the frame values: hits are told apart by how hard they were, not by how much
    ring of earlier hits they landed on.

    Args:
        onsets: fine-hop onset strength and loudness of the sound.
        min_interval_s: shortest time between two hits [s].

    Returns:
        Hits in time order.
    """
    strength = onsets.strength
    strong = max(_MIN_FLUX_DB, _MIN_FLUX_OVER_BACKGROUND * float(np.median(strength)))
    half = max(1, int(round(min_interval_s * onsets.rate / 2)))
    search = max(1, int(round(_PEAK_SEARCH_S * onsets.rate)))
    hits = []
    for hop in _local_maxima(strength, half, _MIN_FLUX_DB):
        peak_hop, before_db, added_db = _hit_level(onsets.level_db, hop, search)
        if strength[hop] >= strong or onsets.level_db[peak_hop] - before_db >= _MIN_LEVEL_RISE_DB:
            hits.append((hop, peak_hop, added_db))
    if not hits:
        return []
    loudest = max(added_db for _, _, added_db in hits)
    return [
        ForceEvent.detected(
            hop / onsets.rate, peak_hop / onsets.rate, float(onsets.force_of(added_db - loudest))
        )
        for hop, peak_hop, added_db in hits
    ]


def _local_maxima(strength: np.ndarray, half: int, threshold: float) -> list[int]:
    """Hops where ``strength`` >= ``threshold`` and is the first maximum within +-``half`` hops."""
    from scipy.ndimage import maximum_filter1d

    is_max = (strength >= threshold) & (strength == maximum_filter1d(strength, 2 * half + 1, mode="nearest"))
    picked: list[int] = []
    for hop in np.flatnonzero(is_max):
        if not picked or hop - picked[-1] > half:
            picked.append(int(hop))
    return picked


def _hit_level(level_db: np.ndarray, hop: int, search: int) -> tuple[int, float, float]:
    """(hop of the loudest moment after ``hop``, level just before [dB], loudness the hit added [dB])."""
    after = level_db[hop : hop + search + 1]
    peak_hop = hop + int(np.argmax(after))
    before_db = float(level_db[max(0, hop - search) : hop + 1].min())
    peak_power = 10.0 ** (float(after.max()) / 10.0)
    added = max(peak_power - 10.0 ** (before_db / 10.0), peak_power * 10.0 ** (-_MAX_MASKING_DB / 10.0))
    return peak_hop, before_db, 10.0 * float(np.log10(added))
