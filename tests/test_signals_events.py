"""Force tiers, the ForceSignal contract and the event detector's options."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from chain_of_modality.errors import SignalError
from chain_of_modality.signals import (
    FIRM_FROM,
    LIGHT_BELOW,
    ForceSignal,
    detect_force_events,
    tier_of,
)


@pytest.mark.parametrize(
    ("peak", "tier"),
    [(0.0, "light"), (0.3399, "light"), (0.34, "medium"), (0.6699, "medium"), (0.67, "firm"), (1.0, "firm")],
)
def test_tiers_match_the_plan_metrics_boundaries(peak, tier):
    assert tier_of(peak) == tier


@given(st.floats(0.0, 1.0))
def test_tiers_are_monotonic_in_force(peak):
    order = ["light", "medium", "firm"]
    assert order.index(tier_of(peak)) <= order.index(tier_of(min(1.0, peak + 0.1)))
    assert (tier_of(peak) == "light") == (peak < LIGHT_BELOW)
    assert (tier_of(peak) == "firm") == (peak >= FIRM_FROM)


def plateau_signal(fps: float = 30.0) -> ForceSignal:
    """Clean force: a light, a medium and a firm plateau, and a 0.2 s twitch."""
    values = np.zeros(int(12 * fps))
    for start_s, end_s, level in [(1.0, 2.5, 0.2), (4.0, 5.0, 0.5), (7.0, 9.0, 0.9), (10.5, 10.7, 0.8)]:
        values[int(start_s * fps) : int(end_s * fps)] = level
    return ForceSignal(values, fps, "emg")


def test_noise_free_plateaus_give_their_spans_and_tiers():
    events = detect_force_events(plateau_signal())
    assert [(e.start, round(e.end, 2), e.peak, e.tier) for e in events] == [
        (1.0, 2.47, 0.2, "light"),
        (4.0, 4.97, 0.5, "medium"),
        (7.0, 8.97, 0.9, "firm"),
    ]


def test_minimum_duration_is_an_option():
    events = detect_force_events(plateau_signal(), min_duration_s=1.2)
    assert [e.tier for e in events] == ["light", "firm"]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            {"min_interval_s": 0.1},
            "unknown force-event option 'min_interval_s'; valid: min_duration_s, max_dip_s",
        ),
        ({"min_duration_s": -1.0}, "force-event option min_duration_s must be a positive number, got -1.0"),
        ({"max_dip_s": "long"}, "force-event option max_dip_s must be a positive number, got 'long'"),
    ],
)
def test_bad_options_get_a_signal_error_naming_the_valid_ones(options, message):
    with pytest.raises(SignalError) as raised:
        detect_force_events(plateau_signal(), **options)
    assert str(raised.value) == message


@pytest.mark.parametrize(
    ("values", "fps", "kind", "message"),
    [
        (np.array([0.1, 1.2]), 30.0, "emg", "finite and in [0, 1]"),
        (np.array([0.1, np.nan]), 30.0, "emg", "finite and in [0, 1]"),
        (np.zeros((2, 2)), 30.0, "emg", "non-empty (n_frames,) array"),
        (np.zeros(3), 0.0, "emg", "fps must be a positive number"),
        (np.zeros(3), 30.0, "force", "kind must be one of"),
    ],
)
def test_force_signal_validates_its_contract(values, fps, kind, message):
    with pytest.raises(SignalError, match=re.escape(message)):
        ForceSignal(values, fps, kind)


def test_force_signal_keeps_its_short_form_and_frame_times():
    force = ForceSignal([0.0, 0.5, 1.0], 30, "audio")
    assert force.onsets is None
    assert force.values.dtype == np.float64
    np.testing.assert_allclose(force.times, [0.0, 1 / 30, 2 / 30])
