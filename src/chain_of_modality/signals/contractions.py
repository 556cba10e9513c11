"""Muscle contractions in an EMG force signal: noise floor, hysteresis, dip merging, minimum durations."""

from __future__ import annotations

import numpy as np

from chain_of_modality.signals._span import ForceEvent, true_runs
from chain_of_modality.signals.emg import held_level, plateau_level

# The rest level is this low percentile of the force: it needs only a tenth of the recording at rest.
_FLOOR_PERCENTILE = 10.0
# The noise spread (MAD) is measured on the quietest 30 % of frames, which are rest in any demo.
_QUIET_PERCENTILE = 30.0
# Hysteresis: a contraction starts when the force rises this far over the floor and ends when it
# falls back under the lower level, so noise around one threshold cannot chatter. Each level is a
# number of noise spreads, but at least a fixed share of full force (10 % of full force is a light
# but deliberate grip; 5 % is back at rest).
_ON_SIGMAS = 4.0
_OFF_SIGMAS = 2.0
_ON_MIN_RISE = 0.10
_OFF_MIN_RISE = 0.05
# A dip shorter than this [s] inside a contraction (a regrip, a tremor, the envelope's ripple) does
# not split it into two.
MAX_DIP_S = 0.3
# Where a contraction starts and ends is judged against its own level: the force must be above this
# share of the way from the floor to the contraction's median force. A person who does not relax
# fully between two grips leaves a residue over the noise thresholds that is not part of either.
_BOUNDARY_SHARE = 0.25
# A contraction shorter than this [s] is a twitch or a movement artefact, not applied force: grasps,
# presses and twists are held for longer.
MIN_DURATION_S = 0.5
# Rest-time activity (small movements, posture) can reach the thresholds; a contraction must stand
# well out of what the person does at rest, outside contractions (kept 0.5 s clear of them): peak
# at least this many times over the 95th percentile of the force there, or hold (``HELD_S``
# running median) this many times over that of its held level. A light grip (18-30 % of full force)
# peaks under three rest ceilings on an armband as noisy as the real ones (36 of 120 missed on the
# synthetic armband at medium noise), but it holds its level where rest only flickers: 95 % of them
# hold over two held ceilings, and the rest-time activity of the real recordings (files 0.txt of
# the Myo data), which peaks under three ceilings, holds under 1.8.
_REST_MARGIN_S = 0.5
_REST_CEILING_PERCENTILE = 95.0
_MIN_PROMINENCE = 3.0
_MIN_HELD_PROMINENCE = 2.0


def detect_contractions(
    values: np.ndarray,
    fps: float,
    *,
    min_duration_s: float = MIN_DURATION_S,
    max_dip_s: float = MAX_DIP_S,
) -> list[ForceEvent]:
    """Periods of muscle contraction in a force signal from EMG.

    Steps: estimate the rest floor and noise spread from the quietest frames; hysteresis thresholds
    over the floor; start each contraction where the force first left the lower threshold; merge
    contractions separated by a dip shorter than ``max_dip_s``; tighten each to where it stands
    above a quarter of its own median level (splitting it where it falls back under that level for longer
    than ``max_dip_s``, as between two grips without full relaxation); drop those shorter than
    ``min_duration_s``; drop those that do not stand out of the rest-time activity, by their peak or
    by the level they hold.

    Args:
        values: (n_frames,) force in [0, 1], frame k at k / fps s.
        fps: frame rate [Hz].
        min_duration_s: shortest contraction kept [s].
        max_dip_s: longest dip [s] that does not split a contraction.

    Returns:
        Contractions in time order, each with start and end [s], peak force and the force held
        (:func:`chain_of_modality.signals.emg.plateau_level`), which sets its tier.
    """
    floor, spread = _rest_floor(values)
    on_level = floor + max(_ON_SIGMAS * spread, _ON_MIN_RISE)
    off_level = floor + max(_OFF_SIGMAS * spread, _OFF_MIN_RISE)
    max_dip = int(np.ceil(max_dip_s * fps - 1e-9))
    held = held_level(values, fps)
    runs = _merge_short_gaps(_hysteresis_runs(values, on_level, off_level), max_dip)
    runs = [
        (a + start, a + end)
        for a, b in runs
        for start, end in _merge_short_gaps(_own_level_runs(values[a:b], floor, on_level, off_level), max_dip)
    ]
    runs = [(a, b) for a, b in runs if (b - a) / fps >= min_duration_s]
    ceiling, held_ceiling = _rest_ceilings((values, held), runs, int(round(_REST_MARGIN_S * fps)), fps, floor)
    return [
        ForceEvent.detected(
            a / fps,
            (b - 1) / fps,
            float(values[a:b].max()),
            plateau_level(values[a:b], fps),
        )
        for a, b in runs
        if values[a:b].max() >= _MIN_PROMINENCE * ceiling
        or held[a:b].max() >= _MIN_HELD_PROMINENCE * held_ceiling
    ]


def _rest_floor(values: np.ndarray) -> tuple[float, float]:
    """(rest level, noise spread) from the quietest frames; the spread is a MAD scaled to a sigma."""
    floor = float(np.percentile(values, _FLOOR_PERCENTILE))
    quiet = values[values <= np.percentile(values, _QUIET_PERCENTILE)]
    spread = 1.4826 * float(np.median(np.abs(quiet - np.median(quiet))))
    return floor, spread


def _hysteresis_runs(values: np.ndarray, on_level: float, off_level: float) -> list[tuple[int, int]]:
    """[start, end) frame runs above ``off_level`` that reach ``on_level`` somewhere."""
    return [(a, b) for a, b in true_runs(values >= off_level) if values[a:b].max() >= on_level]


def _own_level_runs(
    values: np.ndarray, floor: float, on_level: float, off_level: float
) -> list[tuple[int, int]]:
    """Runs of one contraction's frames above its own boundary level that reach ``on_level``."""
    level = max(off_level, floor + _BOUNDARY_SHARE * (float(np.median(values)) - floor))
    return _hysteresis_runs(values, on_level, level)


def _merge_short_gaps(runs: list[tuple[int, int]], max_gap_frames: int) -> list[tuple[int, int]]:
    """Join runs whose gap is shorter than ``max_gap_frames`` frames."""
    merged: list[tuple[int, int]] = []
    for a, b in runs:
        if merged and a - merged[-1][1] < max_gap_frames:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    return merged


def _rest_ceilings(
    series: tuple[np.ndarray, ...], runs: list[tuple[int, int]], margin: int, fps: float, floor: float
) -> list[float]:
    """High percentile of each series away from ``runs``; the floor when less than 1 s of rest is left."""
    rest = np.ones(len(series[0]), dtype=bool)
    for a, b in runs:
        rest[max(0, a - margin) : b + margin] = False
    if rest.sum() < fps:
        return [floor] * len(series)
    return [float(np.percentile(values[rest], _REST_CEILING_PERCENTILE)) for values in series]
