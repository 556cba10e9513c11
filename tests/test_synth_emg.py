"""Synthetic Myo EMG: alike the real recordings, physiology, noise levels, CSV, detector agreement."""

import math
from dataclasses import asdict

import numpy as np
import pytest
from scipy import signal

from chain_of_modality.demo.emg import read_emg_csv
from chain_of_modality.errors import SignalError
from chain_of_modality.signals.events import detect_force_events
from chain_of_modality.signals.force import emg_force
from chain_of_modality.sim.performance import EFFORT_TIERS, REST_EFFORT
from chain_of_modality.synth.emg import (
    EMG_MAX,
    EMG_MIN,
    MYO_RATE,
    emg_csv_lines,
    emg_statistics,
    fist_protocol_effort,
    rest_protocol_effort,
    synthesize_emg,
    write_emg_csv,
)

FIST_SESSIONS = ("10000-1", "10000-2", "12345-1", "12345-2", "44444-1")
FPS = 30.0

# How far the synthetic statistics may lie outside the range of the five real fist recordings:
# (kind, amount). "ratio": within [min / amount, max * amount]; "plus": within [min - amount,
# max + amount]. Amplitudes differ between people by more than a factor 1.5, so the tolerance on
# levels is that factor; dB figures get 3 dB, times 0.1 s, the spectrum 3 Hz and 0.03 of power.
TOLERANCES = {
    "noise_floor_rms": ("ratio", 1.5),
    "rest_rms": ("ratio", 1.5),
    "contraction_rms": ("ratio", 1.5),
    "contraction_to_rest_db": ("plus", 3.0),
    "channel_spread_db": ("plus", 3.0),
    "rise_time_s": ("plus", 0.1),
    "onset_overshoot": ("ratio", 1.3),
    "spectral_centroid_hz": ("plus", 3.0),
    "low_band_fraction": ("plus", 0.03),
    "clipped_fraction": ("plus", 0.005),
}


def real_fist(myo_dir, session):
    """(n, 8) EMG of a real fist recording (the ninth column, the gesture label, dropped)."""
    return np.loadtxt(myo_dir / session / "7.txt", delimiter=",", dtype=np.int64)[:, :8]


def contraction_profile(rng, tiers, k=8):
    """(effort at 200 Hz, [(start, end, effort, tier)]) of k contractions in shuffled tiers.

    Durations 0.6-3 s, rests 0.5-2 s, ramps of 0.15 s, the rest at the performance's rest
    effort; each contraction's effort is drawn from the performance's range for its tier.
    """
    spans, t = [], 1.0
    for tier in rng.permutation([tiers[i % len(tiers)] for i in range(k)]):
        duration = rng.uniform(0.6, 3.0)
        spans.append((t, t + duration, rng.uniform(*EFFORT_TIERS[tier]), str(tier)))
        t += duration + rng.uniform(0.5, 2.0)
    times = np.arange(int((t + 1.0) * MYO_RATE)) / MYO_RATE
    effort = np.full(len(times), REST_EFFORT)
    for start, end, level, _ in spans:
        ramp = np.clip((times - start) / 0.15, 0, 1) * np.clip((end - times) / 0.15, 0, 1)
        effort = np.maximum(effort, REST_EFFORT + (level - REST_EFFORT) * ramp)
    return effort, spans


def within(value, low, high, tolerance):
    kind, amount = tolerance
    if kind == "ratio":
        return low / amount <= value <= high * amount
    return low - amount <= value <= high + amount


def test_synthetic_statistics_lie_within_the_range_of_the_real_fist_recordings(myo_dir):
    """Medium noise: the typical synthetic wearer (median of five) within the real sessions' range.

    Single wearers vary as people do (their channel spread, for one, spans 8-21 dB where the three
    real participants' fists span 11-14 dB and their wrist flexions 16-24 dB).
    """
    real = [asdict(emg_statistics(real_fist(myo_dir, session))) for session in FIST_SESSIONS]
    synthetic = []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        synthetic.append(asdict(emg_statistics(synthesize_emg(fist_protocol_effort(rng), rng=rng))))
    typical = {name: float(np.median([s[name] for s in synthetic])) for name in TOLERANCES}
    table = "\n".join(
        f"{name:24s} real {min(r[name] for r in real):8.4g}..{max(r[name] for r in real):<8.4g} "
        f"synthetic {typical[name]:.4g} (wearers {', '.join(f'{s[name]:.4g}' for s in synthetic)})"
        for name in TOLERANCES
    )
    for name, tolerance in TOLERANCES.items():
        low, high = min(r[name] for r in real), max(r[name] for r in real)
        assert within(typical[name], low, high, tolerance), f"{name} out of range:\n{table}"


def test_the_detector_counts_the_six_synthetic_fists_and_no_event_at_rest():
    """As on the real recordings (``benchmarks/emg_realism.py`` prints both)."""
    for seed in range(5):
        rng = np.random.default_rng(seed)
        fists = synthesize_emg(fist_protocol_effort(rng), rng=rng)
        assert len(detect_force_events(emg_force(fists, MYO_RATE, FPS))) == 6
        rest = synthesize_emg(rest_protocol_effort(), rng=rng)
        assert detect_force_events(emg_force(rest, MYO_RATE, FPS)) == []


def test_statistics_of_a_known_signal():
    rng = np.random.default_rng(0)
    sigma = np.r_[np.full(2000, 2.0), np.full(1000, 20.0), np.full(2000, 2.0)]
    samples = rng.standard_normal((5000, 8)) * sigma[:, None]
    stats = emg_statistics(samples, 200.0)
    assert stats.n_contractions == 1
    assert stats.noise_floor_rms == pytest.approx(2.0, rel=0.15)
    assert stats.rest_rms == pytest.approx(2.0, rel=0.1)
    assert stats.contraction_rms == pytest.approx(20.0, rel=0.1)
    assert stats.contraction_to_rest_db == pytest.approx(20.0, abs=1.0)
    assert stats.rise_time_s < 0.15  # a step, seen through the 100 ms envelope window
    assert stats.spectral_centroid_hz == pytest.approx(50.0, abs=3.0)  # white noise to 100 Hz
    assert stats.clipped_fraction == 0.0


def test_statistics_reject_bad_input():
    with pytest.raises(SignalError, match="at least 2 s"):
        emg_statistics(np.zeros((100, 8)), 200.0)
    with pytest.raises(SignalError, match=r"\(n, channels\)"):
        emg_statistics(np.zeros(1000), 200.0)


def test_emg_amplitude_is_proportional_to_effort():
    """Holds at effort 20, 40 and 80: EMG RMS (less the rest power) in ratio 1 : 2 : 4."""
    levels = (20.0, 40.0, 80.0)
    effort = np.full(int(16 * MYO_RATE), REST_EFFORT)
    holds = []
    for k, level in enumerate(levels):
        start = int((1 + 5 * k) * MYO_RATE)
        effort[start : start + int(3 * MYO_RATE)] = level
        holds.append(slice(start + int(1.0 * MYO_RATE), start + int(3 * MYO_RATE)))  # after the onset burst
    rng = np.random.default_rng(3)
    x = synthesize_emg(effort, rng=rng, noise="low").astype(float)
    x -= x.mean(axis=0)
    rest_power = (x[: int(0.9 * MYO_RATE)] ** 2).mean()
    rms = [math.sqrt((x[hold] ** 2).mean() - rest_power) for hold in holds]
    assert rms[1] / rms[0] == pytest.approx(2.0, rel=0.2)
    assert rms[2] / rms[0] == pytest.approx(4.0, rel=0.2)


def test_emg_rises_before_the_force_by_the_electromechanical_delay():
    """A step of effort at 5 s: the EMG envelope is already at a tenth of its hold level before it."""
    effort = np.full(int(10 * MYO_RATE), REST_EFFORT)
    effort[int(5 * MYO_RATE) :] = 60.0
    for seed in range(3):
        x = synthesize_emg(effort, rng=np.random.default_rng(seed), noise="low").astype(float)
        power = ((x - x.mean(axis=0)) ** 2).mean(axis=1)
        envelope = np.sqrt(signal.lfilter(np.ones(10) / 10, 1, power))  # causal 50 ms window
        rest, hold = envelope[: int(4 * MYO_RATE)].mean(), envelope[int(7 * MYO_RATE) :].mean()
        onset = np.flatnonzero(envelope > rest + 0.1 * (hold - rest))[0] / MYO_RATE
        assert 4.85 <= onset <= 5.05


def test_noise_levels_scale_the_rest_and_leave_contractions_alone():
    effort = np.full(int(30 * MYO_RATE), 0.0)
    effort[int(10 * MYO_RATE) : int(20 * MYO_RATE)] = 60.0
    stats = {
        noise: emg_statistics(synthesize_emg(effort, rng=np.random.default_rng(5), noise=noise))
        for noise in ("low", "medium", "high")
    }
    assert stats["medium"].noise_floor_rms / stats["low"].noise_floor_rms == pytest.approx(2.0, rel=0.25)
    assert stats["high"].noise_floor_rms / stats["medium"].noise_floor_rms == pytest.approx(2.0, rel=0.25)
    for noise in ("low", "high"):
        assert stats[noise].contraction_rms == pytest.approx(stats["medium"].contraction_rms, rel=0.1)


def test_spectrum_has_the_armbands_mains_notch():
    """The real stream has notches at 50 and 60 Hz (power 0.07 and 0.6 of the 40-45 Hz level)."""
    effort = np.full(int(20 * MYO_RATE), 50.0)
    spectra = []
    for seed in range(4):  # one wearer's loudest channel makes a single spectrum noisy
        x = synthesize_emg(effort, rng=np.random.default_rng(seed)).astype(float)
        frequencies, power = signal.welch(x, fs=MYO_RATE, nperseg=400, axis=0)
        spectra.append(power.mean(axis=1))
    mean = np.mean(spectra, axis=0)
    at = {f: mean[np.argmin(np.abs(frequencies - f))] for f in (42.5, 50.0, 55.0, 60.0)}
    assert at[50.0] < 0.2 * min(at[42.5], at[55.0])
    assert at[60.0] < 0.8 * at[55.0]


def test_output_is_deterministic_signed_bytes_that_clip_at_full_effort():
    effort = np.r_[np.full(400, REST_EFFORT), np.full(1000, 100.0), np.full(400, REST_EFFORT)]
    first = synthesize_emg(effort, rng=np.random.default_rng(7))
    again = synthesize_emg(effort, rng=np.random.default_rng(7))
    other = synthesize_emg(effort, rng=np.random.default_rng(8))
    assert first.shape == (1800, 8) and np.issubdtype(first.dtype, np.integer)
    assert np.array_equal(first, again) and not np.array_equal(first, other)
    assert first.min() >= EMG_MIN and first.max() <= EMG_MAX
    assert ((first == EMG_MIN) | (first == EMG_MAX)).any()  # a maximal contraction saturates the bytes
    assert synthesize_emg(effort, rng=np.random.default_rng(7), channels=3).shape == (1800, 3)


@pytest.mark.parametrize(
    ("effort", "message"),
    [
        (np.array([]), "non-empty"),
        (np.zeros((10, 2)), "non-empty"),
        (np.array([1.0, np.nan]), "NaN"),
        (np.array([-1.0, 5.0]), "0..100"),
        (np.array([50.0, 101.0]), "0..100"),
    ],
)
def test_bad_effort_is_rejected(effort, message):
    with pytest.raises(SignalError, match=message):
        synthesize_emg(effort, rng=np.random.default_rng(0))


def test_bad_noise_level_and_channel_count_are_rejected():
    with pytest.raises(SignalError, match="unknown noise level 'loud': choose one of low, medium, high"):
        synthesize_emg(np.zeros(10), rng=np.random.default_rng(0), noise="loud")
    with pytest.raises(SignalError, match="at least 1"):
        synthesize_emg(np.zeros(10), rng=np.random.default_rng(0), channels=0)


def test_csv_lines_are_myo_style_with_occasional_malformed_lines():
    rng = np.random.default_rng(0)
    samples = synthesize_emg(np.full(4000, 30.0), rng=rng)
    lines = emg_csv_lines(samples, rng=rng, malformed_rate=0.05)
    assert len(lines) == len(samples)
    malformed = 0
    for line, row in zip(lines, samples, strict=True):
        fields = line.split(",")
        if len(fields) == 8 and all(fields):
            assert [int(f) for f in fields] == row.tolist()
        else:
            malformed += 1
            assert len(fields) == 7 or (len(fields) == 8 and fields.count("") == 1)
    assert 140 <= malformed <= 260  # 200 expected
    clean = emg_csv_lines(samples, rng=rng, malformed_rate=0.0)
    assert clean == [",".join(map(str, row)) for row in samples.tolist()]


def test_written_csv_reads_back_through_the_demo_reader(tmp_path):
    rng = np.random.default_rng(1)
    samples = synthesize_emg(np.full(2000, 40.0), rng=rng)
    path = tmp_path / "emg.csv"
    write_emg_csv(path, samples, rng=rng, malformed_rate=0.01)
    text = path.read_text(encoding="ascii")
    assert text.endswith("\n") and text.count("\n") == len(samples)
    bad = [
        i for i, line in enumerate(text.splitlines()) if len(line.split(",")) != 8 or "" in line.split(",")
    ]
    assert bad
    with pytest.warns(UserWarning, match="malformed"):
        recording = read_emg_csv(path, rate=MYO_RATE)
    assert recording.n_samples == len(samples) and recording.n_channels == 8
    assert recording.skipped_lines == len(bad)
    good = np.setdiff1d(np.arange(len(samples)), bad)
    assert np.array_equal(recording.samples[good], samples[good])


@pytest.mark.parametrize(
    ("samples", "rate", "message"),
    [
        (np.zeros((5, 8)), 0.01, "integer"),  # float samples
        (np.full((5, 8), 200, dtype=np.int16), 0.01, r"\[-128, 127\]"),
        (np.zeros((5, 8), dtype=np.int16), 1.5, r"\[0, 1\]"),
    ],
)
def test_csv_rejects_bad_samples_and_rates(samples, rate, message):
    with pytest.raises(SignalError, match=message):
        emg_csv_lines(samples, rng=np.random.default_rng(0), malformed_rate=rate)


def detector_agreement(tiers, noise, seeds):
    """Per demo: (true contractions, events found, [(onset error [s] of the nearest event, tier)])."""
    results = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        effort, spans = contraction_profile(rng, tiers)
        events = detect_force_events(emg_force(synthesize_emg(effort, rng=rng, noise=noise), MYO_RATE, FPS))
        errors = [
            (min((abs(e.start - start) for e in events), default=math.inf), tier) for start, *_, tier in spans
        ]
        results.append((len(spans), len(events), errors))
    return results


def missed_tiers(results) -> list[str]:
    """The tiers of the contractions with no event starting within 0.3 s of them."""
    return [tier for *_, errors in results for error, tier in errors if error > 0.3]


@pytest.mark.parametrize("noise", ["low", "medium"])
def test_detector_finds_every_medium_and_firm_contraction_and_invents_none(noise):
    """8 medium/firm contractions a demo (rests >= 0.5 s, 0.6-3 s long), onsets within 0.3 s."""
    results = detector_agreement(("medium", "firm"), noise, seeds=range(8))
    assert all(n_found == n_true for n_true, n_found, _ in results)
    assert missed_tiers(results) == []


@pytest.mark.parametrize(("noise", "most_missed"), [("low", 0), ("medium", 10)])
def test_detector_misses_only_light_grips_and_invents_none(noise, most_missed):
    """A light grip (18-30 % of maximum: 3-6 noise floors) can sink into what the arm does at rest,
    as large on the synthetic armband as on the real ones: of 96 contractions in shuffled tiers,
    none (low noise) and 10 (medium), all light, are missed."""
    results = detector_agreement(("light", "medium", "firm"), noise, seeds=range(12))
    assert all(n_found <= n_true for n_true, n_found, _ in results)
    missed = missed_tiers(results)
    assert set(missed) <= {"light"}
    assert len(missed) <= most_missed, f"{len(missed)} of {sum(n for n, _, _ in results)} contractions missed"


def _calibrated_errors(reference: bool, seeds) -> np.ndarray:
    """Log error of the force held in each contraction of a demo, calibrated by a squeeze after it."""
    from chain_of_modality.signals.emg import emg_activation, held_level
    from chain_of_modality.signals.force import emg_full_scale

    levels = [20.0, 40.0, 60.0, 85.0]
    rest, hold = int(2 * MYO_RATE), int(MYO_RATE)
    demo = np.concatenate(
        [np.full(rest, REST_EFFORT)] + [np.r_[np.full(hold, v), np.full(rest, REST_EFFORT)] for v in levels]
    )
    squeeze = np.r_[np.full(rest, REST_EFFORT), np.full(3 * hold, 100.0), np.full(rest, REST_EFFORT)]
    errors = []
    for seed in seeds:
        session = synthesize_emg(np.r_[demo, squeeze], rng=np.random.default_rng(seed))
        samples = session[: len(demo)]
        scale = emg_full_scale(session[len(demo) :], MYO_RATE, reference=samples if reference else None)
        held = held_level(emg_activation(samples, MYO_RATE), MYO_RATE) / scale
        starts = rest + np.arange(len(levels)) * (hold + rest)
        errors += [
            math.log(held[a : a + hold].max() / (v / 100)) for a, v in zip(starts, levels, strict=True)
        ]
    return np.array(errors)


def test_a_calibration_in_the_demos_noise_floors_reads_forces_closer():
    """The floors of two recordings differ with the rest activity under each electrode (and a
    squeeze's after-activity lifts the calibration's own): measured in the demo's, the error a
    session shares over its contractions (the calibration's) shrinks, 0.17 to 0.10 (log-std)."""
    own = _calibrated_errors(False, range(12)).reshape(12, -1).mean(axis=1)
    shared = _calibrated_errors(True, range(12)).reshape(12, -1).mean(axis=1)
    assert np.std(shared) < 0.7 * np.std(own)
    assert abs(np.mean(shared)) < 0.05


def test_a_reference_of_another_channel_count_is_refused():
    from chain_of_modality.signals.force import emg_full_scale

    squeeze = synthesize_emg(
        np.r_[np.full(400, REST_EFFORT), np.full(600, 100.0)], rng=np.random.default_rng(0)
    )
    with pytest.raises(SignalError, match="noise floors for EMG of 8 channels"):
        emg_full_scale(squeeze, MYO_RATE, reference=squeeze[:, :4])
