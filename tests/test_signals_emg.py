"""EMG force and contraction detection, on real Myo recordings and on synthetic EMG with known truth."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chain_of_modality.errors import SignalError
from chain_of_modality.signals import LIGHT_BELOW, detect_force_events, emg_force, emg_full_scale
from chain_of_modality.signals.emg import PRIOR_FULL_SCALE

MYO = Path(__file__).parent / "data" / "myo-emg"
MYO_RATE = 200.0
FPS = 30.0
FIST_FILES = ["10000-1/7.txt", "10000-2/7.txt", "12345-1/7.txt", "12345-2/7.txt", "44444-1/7.txt"]
MAX_MEDIAN_ONSET_ERROR_S = 0.4


def read_myo(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(samples (n, 8), labels (n,)) of a Myo text file, skipping malformed lines."""
    rows = []
    with path.open(newline="") as handle:
        for fields in csv.reader(handle):
            if len(fields) != 9:
                continue
            try:
                rows.append([int(field) for field in fields])
            except ValueError:
                continue
    table = np.array(rows, dtype=np.float64)
    return table[:, :8], table[:, 8].astype(int)


def label_onsets(labels: np.ndarray) -> np.ndarray:
    """Times [s] where the instructed gesture starts (label 0 -> gesture)."""
    return (np.flatnonzero((labels[:-1] == 0) & (labels[1:] > 0)) + 1) / MYO_RATE


def onset_errors(starts: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Signed error [s] of the detected onset nearest to each true onset."""
    return np.array([starts[np.argmin(np.abs(starts - t))] - t for t in truth])


@pytest.fixture(scope="module")
def fist_results() -> dict[str, tuple[int, int, np.ndarray]]:
    results = {}
    for name in FIST_FILES:
        samples, labels = read_myo(MYO / name)
        events = detect_force_events(emg_force(samples, MYO_RATE, FPS))
        truth = label_onsets(labels)
        results[name] = (len(events), len(truth), onset_errors(np.array([e.start for e in events]), truth))
    return results


def test_fist_recordings_give_the_exact_number_of_contractions(fist_results):
    exact = [name for name, (found, expected, _) in fist_results.items() if found == expected]
    counts = {name: f"{found}/{expected}" for name, (found, expected, _) in fist_results.items()}
    assert len(exact) >= 0.9 * len(FIST_FILES), counts
    assert all(expected == 6 for _, expected, _ in fist_results.values())


def test_fist_onsets_follow_the_labels_within_a_reaction_time(fist_results):
    errors = np.concatenate([errors for _, _, errors in fist_results.values()])
    assert np.median(np.abs(errors)) < MAX_MEDIAN_ONSET_ERROR_S
    # People react after the instruction: detections lag the label, they do not lead it.
    assert np.median(errors) > 0


def test_fist_events_are_firm_and_last_about_the_instructed_five_seconds():
    samples, _ = read_myo(MYO / "12345-1/7.txt")
    events = detect_force_events(emg_force(samples, MYO_RATE, FPS))
    durations = np.array([e.end - e.start for e in events])
    assert all(e.tier == "firm" for e in events)
    assert np.all((durations > 3.5) & (durations < 7.0)), durations


def test_contractions_end_when_the_person_relaxes_not_at_the_next_grip():
    # In the first 20 s of this session the hand does not fully relax after the first fist: a
    # residue over the noise thresholds lingers until the second fist. It belongs to neither. The
    # fist ends within a reaction time and the envelope's decay of the instructed end (the residue
    # keeps about 0.15 of the fist's level for a second after it, so the end is not sharp).
    samples, labels = read_myo(MYO / "12345-1/7.txt")
    clip = int(20 * MYO_RATE)
    events = detect_force_events(emg_force(samples[:clip], MYO_RATE, FPS))
    offsets = (np.flatnonzero((labels[:clip][:-1] > 0) & (labels[:clip][1:] == 0)) + 1) / MYO_RATE
    assert len(events) == 2, events
    assert abs(events[0].end - offsets[0]) < 1.5, (events[0], offsets)
    assert events[1].start > offsets[0] + 4.0, events[1]


@pytest.mark.parametrize("name", ["10000-1/0.txt", "12345-1/0.txt"])
def test_rest_recordings_give_no_event(name):
    # 12345-1/0.txt holds small hand movements and a posture held for seconds (up to 3.5 noise
    # floors held): activity at rest, not applied force.
    samples, labels = read_myo(MYO / name)
    assert not labels.any()
    force = emg_force(samples, MYO_RATE, FPS)
    assert detect_force_events(force) == []
    # Without contractions nothing is stretched to full force; without calibration it says so.
    assert np.percentile(force.values, 95) < LIGHT_BELOW
    assert not force.calibrated and force.full_scale == PRIOR_FULL_SCALE


def test_flexion_recording_gives_its_six_contractions():
    samples, labels = read_myo(MYO / "12345-1/1.txt")
    events = detect_force_events(emg_force(samples, MYO_RATE, FPS))
    assert len(events) == len(label_onsets(labels)) == 6


def test_force_is_on_the_frame_clock_of_the_video():
    samples, _ = read_myo(MYO / "44444-1/7.txt")
    duration_s = (len(samples) - 1) / MYO_RATE
    force = emg_force(samples, MYO_RATE, 60.0)
    assert len(force.values) == int(duration_s * 60.0) + 1
    assert force.kind == "emg"
    # With a fixed calibration, the first frames do not depend on how many frames are asked for.
    full = emg_force(samples, MYO_RATE, 60.0, scale=30.0)
    first = emg_force(samples, MYO_RATE, 60.0, n_frames=100, scale=30.0)
    np.testing.assert_allclose(first.values, full.values[:100])


# --- synthetic EMG: known contractions under drift, gain changes, dips and spikes -------------------

SYNTH_RATE = 200.0


def synthetic_emg(
    rng: np.random.Generator,
    contractions: list[tuple[float, float, float]],
    duration_s: float = 30.0,
    n_channels: int = 8,
    drift: float = 0.0,
    gain_change_at_s: float | None = None,
    dips: list[tuple[float, float]] = (),
    spikes: int = 0,
    tone: float = 0.0,
) -> np.ndarray:
    """Surface EMG model: Gaussian carrier times an activation, per channel with its own gain.

    ``contractions`` are (start [s], end [s], level in multiples of the noise); ``dips`` are
    (start, end) spans where the activation drops to a tenth; ``drift`` is the amplitude of a slow
    baseline wander plus DC offset, in noise units; ``spikes`` single-sample electrode pops of 127;
    ``tone`` the activation the arm keeps between contractions (it never fully relaxes).
    """
    n = int(duration_s * SYNTH_RATE)
    t = np.arange(n) / SYNTH_RATE
    activation = np.zeros(n)
    for start, end, level in contractions:
        activation[(t >= start) & (t < end)] = level
    for start, end in dips:
        activation[(t >= start) & (t < end)] *= 0.1
    activation = np.maximum(activation, tone)
    gains = rng.uniform(0.3, 1.0, n_channels)
    noise_sd = rng.uniform(0.8, 1.5, n_channels)
    carrier = rng.standard_normal((n, n_channels))
    samples = carrier * (noise_sd + activation[:, None] * gains)
    if drift:
        samples += drift * (1.0 + np.sin(2 * np.pi * t / 17.0)[:, None] + t[:, None] / duration_s)
    if gain_change_at_s is not None:
        samples[t >= gain_change_at_s] *= 2.5
    if spikes:
        where = rng.choice(n, spikes, replace=False)
        samples[where, rng.integers(0, n_channels, spikes)] = 127.0
    return samples


CONTRACTIONS = [
    (3.0, 6.0, 20.0),
    (9.0, 11.0, 12.0),
    (14.5, 18.0, 30.0),
    (22.0, 23.5, 15.0),
    (26.0, 28.0, 25.0),
]


def events_of(samples: np.ndarray) -> list:
    return detect_force_events(emg_force(samples, SYNTH_RATE, FPS))


def assert_matches_truth(events, truth, tolerance_s: float = 0.25):
    assert len(events) == len(truth), [(round(e.start, 2), round(e.end, 2)) for e in events]
    for event, (start, end, _) in zip(events, truth, strict=True):
        assert abs(event.start - start) < tolerance_s
        assert abs(event.end - end) < tolerance_s


def test_synthetic_contractions_are_found_with_their_timing():
    assert_matches_truth(events_of(synthetic_emg(np.random.default_rng(1), CONTRACTIONS)), CONTRACTIONS)


def test_baseline_drift_and_dc_offset_do_not_create_or_hide_contractions():
    samples = synthetic_emg(np.random.default_rng(2), CONTRACTIONS, drift=60.0)
    assert_matches_truth(events_of(samples), CONTRACTIONS)


def test_a_gain_change_mid_recording_keeps_every_contraction():
    samples = synthetic_emg(np.random.default_rng(3), CONTRACTIONS, gain_change_at_s=12.5)
    assert_matches_truth(events_of(samples), CONTRACTIONS)


def test_a_short_dip_inside_a_contraction_does_not_split_it():
    samples = synthetic_emg(np.random.default_rng(4), CONTRACTIONS, dips=[(4.4, 4.55), (16.0, 16.15)])
    assert_matches_truth(events_of(samples), CONTRACTIONS)


def test_a_full_relaxation_of_over_half_a_second_splits_contractions():
    truth = [(3.0, 5.0, 20.0), (5.6, 9.0, 20.0)]
    samples = synthetic_emg(np.random.default_rng(5), truth, duration_s=14.0)
    assert_matches_truth(events_of(samples), truth)


def test_isolated_electrode_spikes_are_not_contractions():
    samples = synthetic_emg(np.random.default_rng(6), CONTRACTIONS, spikes=12)
    assert_matches_truth(events_of(samples), CONTRACTIONS)


def test_light_and_firm_contractions_get_their_tiers_with_a_calibration():
    rng = np.random.default_rng(7)
    mvc = synthetic_emg(rng, [(2.0, 5.0, 40.0)], duration_s=8.0)
    demo = synthetic_emg(rng, [(2.0, 4.0, 8.0), (6.0, 8.0, 20.0), (10.0, 12.0, 38.0)], duration_s=14.0)
    force = emg_force(demo, SYNTH_RATE, FPS, scale=emg_full_scale(mvc, SYNTH_RATE))
    assert [e.tier for e in detect_force_events(force)] == ["light", "medium", "firm"]


def test_a_dead_and_a_noisy_channel_keep_every_contraction():
    samples = synthetic_emg(np.random.default_rng(12), CONTRACTIONS)
    samples[:, 0] = 0.0
    samples[:, 1] += 20.0 * np.random.default_rng(13).standard_normal(len(samples))
    assert_matches_truth(events_of(samples), CONTRACTIONS)


def test_motion_artefacts_of_a_few_samples_are_not_contractions():
    samples = synthetic_emg(np.random.default_rng(14), [], duration_s=20.0)
    for at in np.random.default_rng(15).integers(0, len(samples) - 5, 20):
        samples[at : at + 4, :3] = 127.0
    assert events_of(samples) == []


def test_an_arm_that_never_relaxes_keeps_its_grips_apart():
    samples = synthetic_emg(np.random.default_rng(16), CONTRACTIONS, tone=2.0)
    assert_matches_truth(events_of(samples), CONTRACTIONS)


def test_without_calibration_gentle_grips_are_not_read_as_firm():
    """The strongest grip of a gentle demo is not stretched to full force: the prior sets it."""
    gentle = [(start, end, 5.0) for start, end, _ in CONTRACTIONS]
    force = emg_force(synthetic_emg(np.random.default_rng(17), gentle), SYNTH_RATE, FPS)
    events = detect_force_events(force)
    assert len(events) == len(gentle)
    assert not force.calibrated
    assert all(e.tier != "firm" for e in events), [e.strength for e in events]


def test_rest_only_synthetic_recording_has_no_event():
    samples = synthetic_emg(np.random.default_rng(8), [], duration_s=20.0)
    force = emg_force(samples, SYNTH_RATE, FPS)
    assert detect_force_events(force) == []
    assert force.values.max() < 0.34


@settings(max_examples=25, deadline=None)
@given(
    n_samples=st.integers(200, 3000),
    n_channels=st.integers(1, 8),
    rate=st.floats(60.0, 2000.0),
    fps=st.floats(5.0, 120.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_force_values_lie_in_0_1_with_one_per_frame(n_samples, n_channels, rate, fps, seed):
    rng = np.random.default_rng(seed)
    if n_samples / rate < 1.0:
        n_samples = int(rate) + 1
    samples = rng.standard_normal((n_samples, n_channels)) * rng.uniform(0.1, 50.0, n_channels)
    samples[n_samples // 3 : n_samples // 2] *= rng.uniform(1.0, 40.0)
    force = emg_force(samples, rate, fps)
    assert len(force.values) == int(np.floor((n_samples - 1) / rate * fps + 1e-9)) + 1
    assert force.values.min() >= 0.0 and force.values.max() <= 1.0
    for event in detect_force_events(force):
        assert 0.0 <= event.start <= event.end <= force.times[-1]
        assert 0.0 <= event.peak <= 1.0


# --- bad input: one clear SignalError each ------------------------------------------------------


@pytest.mark.parametrize(
    ("samples", "rate", "message"),
    [
        (np.zeros((1000,)), 200.0, "must be a 2-D array (n_samples, n_channels)"),
        (np.zeros((0, 8)), 200.0, "more channels than samples"),
        (np.ones((8, 1000)), 200.0, "more channels than samples"),
        (np.ones((100, 8)), 200.0, "too short"),
        (np.ones((1000, 8)), 20.0, "too low"),
        (np.ones((1000, 8)), float("nan"), "positive number of Hz"),
        (np.zeros((1000, 8)), 200.0, "flat on every channel"),
    ],
)
def test_bad_emg_gets_a_one_line_signal_error(samples, rate, message):
    with pytest.raises(SignalError, match=re.escape(message)) as raised:
        emg_force(samples, rate, FPS)
    assert "\n" not in str(raised.value)


def test_nan_ridden_emg_names_how_many_and_where():
    samples = np.random.default_rng(9).standard_normal((2000, 8))
    samples[500:520, 3] = np.nan
    samples[700, 0] = np.inf
    with pytest.raises(SignalError, match=r"holds 21 NaN/infinite values \(first at sample 500\)"):
        emg_force(samples, 200.0, FPS)


def test_frames_far_past_the_recording_are_refused():
    samples = np.random.default_rng(10).standard_normal((2000, 8))
    with pytest.raises(SignalError, match="recording ends at 9.99 s"):
        emg_force(samples, 200.0, 30.0, n_frames=400)
    assert len(emg_force(samples, 200.0, 30.0, n_frames=310).values) == 310


def test_bad_scale_is_refused():
    samples = np.random.default_rng(11).standard_normal((2000, 8))
    with pytest.raises(SignalError, match="EMG scale must be a positive number"):
        emg_force(samples, 200.0, FPS, scale=0.0)
    with pytest.raises(SignalError, match="calibration EMG holds at most"):
        emg_full_scale(samples, 200.0)
