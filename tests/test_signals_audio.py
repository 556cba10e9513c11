"""Sound force and hit detection, on beats mixed from real sampled drum hits (see data/drums/README.md)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.io import wavfile

from chain_of_modality.errors import SignalError
from chain_of_modality.signals import ForceSignal, audio_force, detect_force_events

DRUMS = Path(__file__).parent / "data" / "drums"
TRUTH = json.loads((DRUMS / "beats.json").read_text())
BEATS = [name for name, beat in TRUTH.items() if beat["hits"]]
ONSET_TOLERANCE_S = 0.03


def load(name: str, fps: float = 30.0) -> ForceSignal:
    rate, samples = wavfile.read(DRUMS / name)
    return audio_force(samples, rate, fps)


@pytest.mark.parametrize("fps", [30.0, 60.0])
@pytest.mark.parametrize("name", BEATS)
def test_every_hit_is_found_once_near_its_onset(name, fps):
    events = detect_force_events(load(name, fps))
    truth = np.array([hit["time"] for hit in TRUTH[name]["hits"]])
    starts = np.array([event.start for event in events])
    assert len(events) == len(truth), np.round(starts, 3)
    assert np.abs(starts - truth).max() < ONSET_TOLERANCE_S, np.round(starts - truth, 3)


@pytest.mark.parametrize("name", BEATS)
def test_loud_hits_are_firm_and_soft_hits_light(name):
    events = detect_force_events(load(name))
    expected = ["firm" if hit["loud"] else "light" for hit in TRUTH[name]["hits"]]
    assert [event.tier for event in events] == expected


def test_soft_hits_right_after_each_other_keep_their_own_loudness():
    # fast_roll opens with four soft strokes 140 ms apart, each on the ring of the one before.
    events = detect_force_events(load("fast_roll.wav"))
    soft = [e.peak for e, hit in zip(events, TRUTH["fast_roll.wav"]["hits"], strict=True) if not hit["loud"]]
    loud = [e.peak for e, hit in zip(events, TRUTH["fast_roll.wav"]["hits"], strict=True) if hit["loud"]]
    assert max(soft) < 0.34 <= 0.67 <= min(loud)


def test_hit_spans_run_from_onset_to_the_loudest_moment():
    for event in detect_force_events(load("toms_kick.wav")):
        assert event.start <= event.end <= event.start + 0.05


def test_hum_rumble_and_room_noise_alone_give_no_event():
    force = load("hum_noise_only.wav")
    assert detect_force_events(force) == []


def test_frame_values_are_loudness_on_the_frame_clock():
    rate, samples = wavfile.read(DRUMS / "snare_accents.wav")
    force = audio_force(samples, rate, 30.0)
    assert len(force.values) == int((len(samples) - 1) / rate * 30.0) + 1
    first_hit_frame = round(TRUTH["snare_accents.wav"]["hits"][0]["time"] * 30.0)
    assert force.values[first_hit_frame : first_hit_frame + 2].max() > 0.9  # the loud first stroke
    assert np.median(force.values[:5]) < 0.1  # the room before it
    # Stereo int16 and the same sound as float give the same force.
    stereo = audio_force(np.stack([samples, samples], axis=1), rate, 30.0)
    as_float = audio_force(samples / 32768.0, rate, 30.0)
    np.testing.assert_allclose(stereo.values, force.values)
    np.testing.assert_allclose(as_float.values, force.values, atol=1e-9)


def test_a_synthetic_audio_force_without_onsets_still_gives_its_hits():
    fps = 30.0
    values = np.zeros(90)
    for frame, level in [(10, 1.0), (30, 0.3), (50, 0.95), (70, 0.25)]:
        values[frame : frame + 4] = level * np.array([1.0, 0.7, 0.45, 0.2])
    events = detect_force_events(ForceSignal(values, fps, "audio"))
    assert [round(e.start * fps) for e in events] == [10, 30, 50, 70]
    assert [e.tier for e in events] == ["firm", "light", "firm", "light"]


def test_digital_silence_is_zero_force_and_no_event():
    force = audio_force(np.zeros(16000, dtype=np.int16), 16000, 30.0)
    assert not force.values.any()
    assert detect_force_events(force) == []


@settings(max_examples=20, deadline=None)
@given(
    n_samples=st.integers(2000, 40000),
    rate=st.sampled_from([8000, 16000, 22050, 44100, 48000]),
    fps=st.floats(5.0, 120.0),
    stereo=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
)
def test_audio_force_lies_in_0_1_with_one_value_per_frame(n_samples, rate, fps, stereo, seed):
    rng = np.random.default_rng(seed)
    n_samples = max(n_samples, int(0.1 * rate) + 1)
    sound = rng.standard_normal((n_samples, 2) if stereo else n_samples) * rng.uniform(1e-4, 0.3)
    force = audio_force(sound, rate, fps)
    assert len(force.values) == int(np.floor((n_samples - 1) / rate * fps + 1e-9)) + 1
    assert force.values.min() >= 0.0 and force.values.max() <= 1.0
    for event in detect_force_events(force):
        assert 0.0 <= event.peak <= 1.0 and event.start <= event.end


@pytest.mark.parametrize(
    ("samples", "message"),
    [
        (np.zeros(0), "not empty"),
        (np.zeros((2, 16000)), "look transposed"),
        (np.zeros((10, 10, 10)), "must be"),
        (np.array(["a", "b"]), "must be numbers"),
        (np.zeros(100), "too short"),
    ],
)
def test_bad_audio_gets_a_one_line_signal_error(samples, message):
    with pytest.raises(SignalError, match=message) as raised:
        audio_force(samples, 16000, 30.0)
    assert "\n" not in str(raised.value)


def test_nan_audio_and_bad_rates_are_refused():
    sound = np.zeros(16000)
    sound[100] = np.nan
    with pytest.raises(SignalError, match=r"audio holds 1 NaN/infinite values \(first at sample 100\)"):
        audio_force(sound, 16000, 30.0)
    with pytest.raises(SignalError, match="fps must be a positive number"):
        audio_force(np.zeros(16000), 16000, 0.0)
    with pytest.raises(SignalError, match="audio rate must be a positive number"):
        audio_force(np.zeros(16000), -1, 30.0)
