"""Synthetic sound: impact levels and timbre, friction, room noise, no clipping, detector agreement."""

import numpy as np
import pytest
from scipy import signal

from chain_of_modality.errors import SignalError
from chain_of_modality.signals.events import detect_force_events
from chain_of_modality.signals.force import audio_force
from chain_of_modality.sim.performance import SoundEvent
from chain_of_modality.synth.audio import AUDIO_RATE, MATERIALS, synthesize_audio

RATE = AUDIO_RATE
FPS = 30.0


def impact(time, loudness, material="drum"):
    return SoundEvent(time, "impact", loudness, 0.0, material)


def level_db(x, start_s, length_s):
    """Peak level [dBFS] of x in [start_s, start_s + length_s)."""
    segment = x[round(start_s * RATE) : round((start_s + length_s) * RATE)]
    return 20 * np.log10(np.abs(segment).max())


def ring_time(x, onset_s, drop_db=20.0):
    """Time [s] from the onset until the 10 ms RMS envelope falls drop_db under its peak for good.

    Looks at the 0.9 s after the onset (the sounds of a test are 1 s apart).
    """
    clip = x[round(onset_s * RATE) : round((onset_s + 0.9) * RATE)].astype(float)
    envelope = 10 * np.log10(np.convolve(clip**2, np.ones(160) / 160, mode="same") + 1e-20)
    above = np.flatnonzero(envelope > envelope.max() - drop_db)
    return above[-1] / RATE


@pytest.mark.parametrize("seed", range(4))
def test_loud_drum_hits_peak_15_to_20_db_over_soft_ones(seed):
    x = synthesize_audio(
        [impact(0.5, 0.3), impact(1.5, 0.9)], 3.0, rng=np.random.default_rng(seed), noise="low"
    )
    difference = level_db(x, 1.5, 0.05) - level_db(x, 0.5, 0.05)
    assert 15.0 <= difference <= 20.0


def test_drums_ring_for_a_few_hundred_ms_and_clicks_are_short():
    materials = ("drum", "wood", "plastic")
    sounds = [impact(0.5 + k, 0.8, material) for k, material in enumerate(materials)]
    x = synthesize_audio(sounds, 4.0, rng=np.random.default_rng(0), noise="low")
    rings = {material: ring_time(x, 0.5 + k) for k, material in enumerate(materials)}  # 20 dB decay
    assert 0.08 <= rings["drum"] <= 0.3  # a membrane: T60 of 0.2-0.9 s
    assert rings["wood"] < 0.08 and rings["plastic"] < 0.08  # mostly the room's reverberation
    assert rings["drum"] > 2 * max(rings["wood"], rings["plastic"])


@pytest.mark.parametrize("material", ["drum", "wood", "plastic", "board", "metal", "glass", "rubber"])
def test_an_impact_sounds_at_its_materials_pitch(material):
    """The strongest spectral line of a hit is the material's fundamental (its lowest mode)."""
    x = synthesize_audio([impact(0.1, 0.7, material)], 1.0, rng=np.random.default_rng(2), noise="low")
    frequencies, power = signal.periodogram(x[round(0.1 * RATE) :], fs=RATE)
    strongest = frequencies[np.argmax(power * (frequencies > 60))]  # above mains hum and rumble
    low, high = MATERIALS[material].fundamental_hz
    assert 0.97 * low <= strongest <= 1.03 * high


def test_hits_on_one_object_keep_its_pitch():
    x = synthesize_audio(
        [impact(0.2, 0.5, "wood"), impact(1.2, 0.9, "wood")], 2.0, rng=np.random.default_rng(4)
    )
    lines = []
    for onset in (0.2, 1.2):
        frequencies, power = signal.periodogram(x[round(onset * RATE) : round((onset + 0.5) * RATE)], fs=RATE)
        lines.append(frequencies[np.argmax(power * (frequencies > 60))])
    assert lines[0] == pytest.approx(lines[1], abs=4.0)  # 2 Hz bins


def test_friction_is_band_limited_and_quieter_than_an_impact():
    sounds = [SoundEvent(0.5, "friction", 0.9, 2.0, "board"), impact(3.0, 0.9, "board")]
    x = synthesize_audio(sounds, 4.0, rng=np.random.default_rng(1), noise="low").astype(float)
    stroke = x[round(0.7 * RATE) : round(2.3 * RATE)]
    frequencies, power = signal.welch(stroke, fs=RATE, nperseg=1024)
    band = (frequencies >= 1500) & (frequencies <= 6000)
    assert power[band].sum() > 0.8 * power.sum()
    hit_rms = np.sqrt(np.mean(x[round(3.0 * RATE) : round(3.033 * RATE)] ** 2))
    assert 20 * np.log10(hit_rms / np.sqrt(np.mean(stroke**2))) > 10.0


def test_room_noise_grows_6_db_a_noise_level_and_hums_at_the_mains_frequency():
    rms = {}
    for noise in ("low", "medium", "high"):
        x = synthesize_audio([], 5.0, rng=np.random.default_rng(9), noise=noise).astype(float)
        rms[noise] = 20 * np.log10(np.sqrt(np.mean(x**2)))
    assert rms["medium"] - rms["low"] == pytest.approx(6.0, abs=0.5)
    assert rms["high"] - rms["medium"] == pytest.approx(6.0, abs=0.5)
    assert -56.0 <= rms["medium"] <= -44.0  # a quiet room: about -50 dBFS
    frequencies, power = signal.welch(x, fs=RATE, nperseg=RATE)  # 1 Hz bins
    mains = 50 if power[50] > power[60] else 60
    assert power[mains] > 8 * np.median(power[mains - 8 : mains + 9])  # over rumble and pink noise
    assert power[2 * mains] > 5 * np.median(power[2 * mains - 8 : 2 * mains + 9])


def test_overlapping_loud_hits_never_clip_and_keep_their_relative_level():
    sounds = [impact(0.1, 1.0, "metal")] * 10 + [impact(2.0, 0.3, "metal")]  # ten hits at once
    x = synthesize_audio(sounds, 3.0, rng=np.random.default_rng(0))
    assert x.dtype == np.float32
    assert np.abs(x).max() <= 0.98 + 1e-6
    alone = synthesize_audio([impact(2.0, 0.3, "metal")], 3.0, rng=np.random.default_rng(0))
    assert level_db(x, 2.0, 0.05) < level_db(alone, 2.0, 0.05) - 10  # the whole track was turned down


def test_equal_seeds_give_equal_sound():
    sounds = [impact(0.2, 0.6), SoundEvent(0.8, "friction", 0.5, 1.0, "plastic")]
    first = synthesize_audio(sounds, 2.0, rng=np.random.default_rng(3))
    assert first.shape == (2 * RATE,)
    assert np.array_equal(first, synthesize_audio(sounds, 2.0, rng=np.random.default_rng(3)))
    assert not np.array_equal(first, synthesize_audio(sounds, 2.0, rng=np.random.default_rng(4)))


@pytest.mark.parametrize(
    ("sound", "message"),
    [
        (SoundEvent(0.1, "squeak", 0.5, 0.0, "wood"), "unknown sound kind 'squeak'"),
        (SoundEvent(0.1, "impact", 0.5, 0.0, "jelly"), "unknown sound material 'jelly'.*drum, wood"),
        (SoundEvent(0.1, "impact", 1.5, 0.0, "wood"), "loudness must lie in 0..1"),
        (SoundEvent(2.5, "impact", 0.5, 0.0, "wood"), r"outside the track \[0, 2.0\)"),
        (SoundEvent(0.1, "friction", 0.5, -1.0, "wood"), "duration must be >= 0"),
    ],
)
def test_bad_sound_events_are_rejected(sound, message):
    with pytest.raises(SignalError, match=message):
        synthesize_audio([sound], 2.0, rng=np.random.default_rng(0))


def test_bad_track_settings_are_rejected():
    rng = np.random.default_rng(0)
    with pytest.raises(SignalError, match="positive number of seconds"):
        synthesize_audio([], 0.0, rng=rng)
    with pytest.raises(SignalError, match="at least 8000 Hz"):
        synthesize_audio([], 1.0, rng=rng, rate=4000)
    with pytest.raises(SignalError, match="unknown noise level"):
        synthesize_audio([], 1.0, rng=rng, noise="deafening")


def drum_pattern(rng, k=10):
    """K drum hits, half soft (0.25-0.35) and half loud (0.8-1.0), a third of them 150 ms apart."""
    hits, t = [], 0.5
    for _ in range(k):
        loud = rng.random() < 0.5
        hits.append(impact(t, rng.uniform(0.8, 1.0) if loud else rng.uniform(0.25, 0.35)))
        t += 0.15 if rng.random() < 0.3 else rng.uniform(0.4, 1.0)
    return hits, t + 0.8


@pytest.mark.parametrize("noise", ["low", "medium"])
def test_detector_finds_every_drum_hit_and_tells_loud_from_soft(noise):
    """K hits give K events within 30 ms, loud ones firm and soft ones not, and nothing else."""
    for seed in range(5):
        rng = np.random.default_rng(seed)
        hits, duration = drum_pattern(rng)
        x = synthesize_audio(hits, duration, rng=rng, noise=noise)
        events = detect_force_events(audio_force(x, RATE, FPS))
        matched = [min(events, key=lambda e, hit=hit: abs(e.start - hit.time)) for hit in hits]
        assert len(set(map(id, matched))) == len(hits), f"seed {seed}: two hits share one event"
        for event, hit in zip(matched, hits, strict=True):
            assert abs(event.start - hit.time) <= 0.03, f"seed {seed}: no event for {hit}"
            assert (event.tier == "firm") == (hit.loudness > 0.5), f"seed {seed}: {event} for {hit}"
        extra = [e for e in events if all(e is not m for m in matched)]
        assert not extra, f"seed {seed}: {extra}"


def test_room_noise_alone_gives_no_force_event():
    for seed in range(5):
        x = synthesize_audio([], 20.0, rng=np.random.default_rng(seed), noise="medium")
        assert detect_force_events(audio_force(x, RATE, FPS)) == []


@pytest.mark.xfail(
    strict=True,
    reason="the audio detector finds hits only: a wipe gives one hit per stroke and a cap twist one "
    "per thread crackle, where the plan (sim.performance.contractions) counts one audible event",
)
@pytest.mark.parametrize(("material", "seed"), [("board", 0), ("plastic", 0)])
def test_a_friction_stroke_is_one_force_event(material, seed):
    sounds = [SoundEvent(1.0, "friction", 0.6, 2.0, material)]
    x = synthesize_audio(sounds, 4.0, rng=np.random.default_rng(seed), noise="low")
    assert len(detect_force_events(audio_force(x, RATE, FPS))) == 1
