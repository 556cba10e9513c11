"""Muscle contractions in an EMG force signal, judged in noise floors: held level over a moving baseline."""

from __future__ import annotations

import numpy as np

from chain_of_modality.signals._span import ForceEvent, true_runs
from chain_of_modality.signals.emg import held_level, plateau_level

# The baseline a contraction rises from is a low percentile (not the lowest: the first frames of a
# recording dip under the rest, the filters' edge) of the held activation over the BASELINE_S [s]
# before its onset (in the first second: over that second), kept for the whole contraction. It
# follows a baseline that shifts (electrode drift, a gain change, an arm that never fully relaxes,
# a posture held for a while) within a second or two, and a grasp of any length is judged against
# the rest before it.
BASELINE_S = 1.0
_BASELINE_PERCENTILE = 20.0
# A contraction is decided by absolute evidence, in noise floors (the activation's unit), never by
# the recording's strongest: its held level (0.5 s running median, so spikes of a few samples and
# the burst of a release are out) must reach ON_RATIO times the envelope of the baseline (envelope
# over floor, i.e. activation + 1) and rise ON_RISE floors over it; it lasts while it stays
# OFF_RATIO times and OFF_RISE floors over (the floors keep a baseline near 0, as at the start of a
# recording, from leaving it in the noise). On the development sessions (10000-1, 10000-2,
# 12345-1) a fist holds at least 4.8 times its baseline's envelope; in the rest-only file 12345-1
# 0.txt a posture held for 5 s reaches 2.8 times (3.5 floors) and a brief movement 3.2 times (5
# floors), so that with ON_RATIO at 3.0 that file has events. Weaker grips are found by the
# recording's own rest activity (below).
_ON_RATIO = 3.5
_ON_RISE = 3.0
# A rise this large [noise floors] is a contraction over any baseline (a grip right after a posture
# held a while, which lifts the baseline): rest movements rise at most 4.1 floors in 12345-1 0.txt.
_ON_RISE_ALONE = 6.0
_OFF_RATIO = 1.6
_OFF_RISE = 1.0
# A recording that holds a contraction by the evidence above may hold weaker ones too, judged
# against what this arm does at rest in this recording: a run that reaches WEAK_RATIO times and
# WEAK_RISE floors over its baseline counts when its held level peaks WEAK_PROMINENCE times over the
# 95th percentile of the held level away from (0.5 s clear of) every run. A recording without a
# contraction by the absolute evidence never gets one this way, so a rest-only file stays empty.
# On the synthetic armband at medium noise, with rest movements as large as the real ones, 10 of 96
# contractions of mixed tiers are missed, all light (tests/test_synth_emg.py); on the development
# sessions one event too many is found in 21 gesture files.
_WEAK_RATIO = 1.8
_WEAK_RISE = 1.5
_WEAK_PROMINENCE = 2.0
_REST_MARGIN_S = 0.5
_REST_CEILING_PERCENTILE = 95.0
# A contraction reaches its strong level within this long [s] of leaving the off level; a run that
# does not is a baseline that stepped up (a gain change, a new posture), and the frames after its
# start are judged again, against the baseline that follows the step.
_MAX_RISE_S = 1.0
# A dip shorter than this [s] inside a contraction (a regrip, a tremor, the envelope's ripple) does
# not split it into two.
MAX_DIP_S = 0.3
# Where a contraction starts and ends is judged against its own level: the rise must be above this
# share of the contraction's median rise over the baseline. A person who does not relax fully
# between two grips leaves a residue over the thresholds that is not part of either.
_BOUNDARY_SHARE = 0.25
# A contraction shorter than this [s] is a twitch or a movement artefact, not applied force: grasps,
# presses and twists are held for longer.
MIN_DURATION_S = 0.5

NOISE_FREE_FULL_SCALE = 100.0
"""Full scale [noise floors] of a force that comes from no sensor (a planned effort, a test's plateaus):
with no noise floor of its own it is read as from an armband of this range, so that a force of
a few percent is a contraction."""


def detect_contractions(
    values: np.ndarray,
    fps: float,
    full_scale: float | None = None,
    *,
    min_duration_s: float = MIN_DURATION_S,
    max_dip_s: float = MAX_DIP_S,
) -> list[ForceEvent]:
    """Periods of muscle contraction in a force signal from EMG.

    Steps: back to noise floors (``values * full_scale``); the held level (running median over
    ``HELD_S``); runs that stay ``_OFF_RATIO`` times (and ``_OFF_RISE`` floors) over the envelope of
    the baseline before them and, within ``_MAX_RISE_S``, reach ``_ON_RATIO`` times and
    ``_ON_RISE`` floors over it; merge runs separated by a dip shorter than ``max_dip_s``; tighten
    each to where its rise stays above a quarter of its own median rise (splitting it where it
    falls back under for longer than ``max_dip_s``, as between two grips without full
    relaxation); drop those shorter than
    ``min_duration_s``. If any is left, add the runs found at the weak thresholds that stand out
    of the recording's rest activity (``_WEAK_PROMINENCE``). Nothing depends on the strongest
    contraction of the recording, and a recording with no contraction at all gives none.

    Args:
        values: (n_frames,) force in [0, 1], frame k at k / fps s.
        fps: frame rate [Hz].
        full_scale: activation [noise floors] that force 1 means (``ForceSignal.full_scale``); None: a
            noise-free signal's (:data:`NOISE_FREE_FULL_SCALE`).
        min_duration_s: shortest contraction kept [s].
        max_dip_s: longest dip [s] that does not split a contraction.

    Returns:
        Contractions in time order, each with start and end [s], peak force and the force held
        (:func:`chain_of_modality.signals.emg.plateau_level`), which sets its tier.
    """
    from scipy.ndimage import percentile_filter

    values = np.asarray(values, dtype=np.float64)
    full_scale = NOISE_FREE_FULL_SCALE if full_scale is None else full_scale
    held = held_level(values * full_scale, fps)
    window = max(1, int(round(BASELINE_S * fps)))
    # The percentile over the window ending at each frame.
    before = percentile_filter(
        held, _BASELINE_PERCENTILE, size=window, mode="nearest", origin=(window - 1) // 2
    )
    # In the first window there is no second before: its frames share the first second's baseline.
    before[: window - 1] = np.percentile(held[:window], _BASELINE_PERCENTILE)
    max_dip = int(np.ceil(max_dip_s * fps - 1e-9))
    min_frames = min_duration_s * fps
    strong = [
        run for run in _runs(held, before, fps, _ON_RATIO, _ON_RISE, max_dip) if run[1] - run[0] >= min_frames
    ]
    runs = list(strong)
    if strong:
        weak = [
            (a, b)
            for a, b in _runs(held, before, fps, _WEAK_RATIO, _WEAK_RISE, max_dip)
            if b - a >= min_frames and not any(a < d and c < b for c, d in strong)
        ]
        ceiling = _rest_ceiling(held, strong + weak, int(round(_REST_MARGIN_S * fps)), fps)
        runs += [(a, b) for a, b in weak if held[a:b].max() >= _WEAK_PROMINENCE * ceiling]
    return [
        ForceEvent.detected(a / fps, (b - 1) / fps, float(values[a:b].max()), plateau_level(values[a:b], fps))
        for a, b in sorted(runs)
    ]


def _runs(
    held: np.ndarray, before: np.ndarray, fps: float, on_ratio: float, on_rise: float, max_dip: int
) -> list[tuple[int, int]]:
    """[start, end) frame runs of contraction at the ``on_ratio`` and ``on_rise`` thresholds."""
    max_rise = max(1, int(round(_MAX_RISE_S * fps)))
    rise = np.zeros_like(held)
    strong = np.zeros(len(held), dtype=bool)
    candidates = []
    start = 0
    while start < len(held):
        off = max(_OFF_RATIO * (before[start] + 1.0) - 1.0, before[start] + _OFF_RISE)
        if held[start] < off:
            start += 1
            continue
        base, end = before[start], start + 1
        while end < len(held) and held[end] >= off:
            end += 1
        run_rise = held[start:end] - base
        run_strong = ((held[start:end] + 1.0 >= on_ratio * (base + 1.0)) & (run_rise >= on_rise)) | (
            run_rise >= _ON_RISE_ALONE
        )
        if not run_strong[:max_rise].any():
            start += 1  # a baseline that rose: judge the next frame against its own
            continue
        rise[start:end], strong[start:end] = run_rise, run_strong
        candidates.append((start, end))
        start = end
    return [
        (a + start, a + end)
        for a, b in _merge_short_gaps(candidates, max_dip)
        for start, end in _merge_short_gaps(_own_level_runs(rise[a:b], strong[a:b]), max_dip)
    ]


def _rest_ceiling(held: np.ndarray, runs: list[tuple[int, int]], margin: int, fps: float) -> float:
    """High percentile of ``held`` away from ``runs``: what the arm does at rest; inf with under 1 s."""
    rest = np.ones(len(held), dtype=bool)
    for a, b in runs:
        rest[max(0, a - margin) : b + margin] = False
    if rest.sum() < fps:
        return np.inf
    return float(np.percentile(held[rest], _REST_CEILING_PERCENTILE))


def _own_level_runs(rise: np.ndarray, strong: np.ndarray) -> list[tuple[int, int]]:
    """Runs of one contraction's frames above its own boundary level that hold a strong frame."""
    level = _BOUNDARY_SHARE * float(np.median(rise))
    return [(a, b) for a, b in true_runs(rise >= level) if strong[a:b].any()]


def _merge_short_gaps(runs: list[tuple[int, int]], max_gap_frames: int) -> list[tuple[int, int]]:
    """Join runs whose gap is shorter than ``max_gap_frames`` frames."""
    merged: list[tuple[int, int]] = []
    for a, b in runs:
        if merged and a - merged[-1][1] < max_gap_frames:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    return merged
