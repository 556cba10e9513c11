"""Synthetic microphone sound of a demonstration: impacts, friction and the room, 16 kHz mono.

Impacts (hits, presses, insertion clicks) are modal synthesis: a material's vibration modes, each a
damped sinusoid, excited by a contact pulse, plus the short noise burst of the contact itself.
Harder contacts are shorter (Hertz contact), so they excite the high modes more and sound brighter;
their peak level grows as loudness**1.8, so a hit at loudness 0.3 peaks about 17 dB below one at
0.9 (the numeric force tiers span a wider range of hand speeds than their ratio). Drum hits also
glide down in pitch (the membrane's tension relaxes after the strike).

Friction (wiping, twisting) is noise band-passed to the material's band, with the slow amplitude
modulation of strokes and, for materials that crackle (threads of a plastic cap), sparse grains.
It stays well below impacts of the same loudness.

The room adds a short reverberation to those sounds and its own noise: pink noise, rumble below
40 Hz and mains hum (50 or 60 Hz with harmonics), all multiplied by the noise level's factor
(``synth.emg.NOISE_SCALES``: low 0.5, medium 1, high 2). Every random choice comes from ``rng``, so a
seed gives the same sound; the output never clips (if overlapping sounds would, the whole track is
turned down, keeping every relative level).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import signal

from chain_of_modality.errors import SignalError
from chain_of_modality.synth.emg import noise_scale

if TYPE_CHECKING:
    from chain_of_modality.sim.performance import SoundEvent

AUDIO_RATE = 16000
"""Default sample rate [Hz] of synthetic sound."""

SOUND_KINDS = ("impact", "friction")
"""Kinds of sound event the synthesis knows."""

_MIN_RATE = 8000  # the friction bands reach 4 kHz and more
_MAX_PEAK = 0.98

# Levels, in full-scale units, before the microphone gain.
_IMPACT_PEAK_AT_FULL = 0.5  # peak of an impact at loudness 1 (-6 dBFS)
_LOUDNESS_EXPONENT = 1.8  # peak ~ loudness**1.8: 0.3 vs 0.9 is 17 dB
_HIT_JITTER_DB = 0.5  # a person never hits twice the same
_FRICTION_RMS_AT_FULL = 0.04  # RMS of friction at loudness 1 (-28 dBFS)
_MIC_GAIN_DB = (-3.0, 0.0)

# Contact pulse: half-sine force of this length at loudness 1 [s], longer for soft contacts.
_CONTACT_HERTZ_EXPONENT = -0.2  # Hertz contact: duration ~ velocity**(-1/5)
_GLIDE_TAU_S = 0.05  # a struck membrane's pitch glide relaxes over this time
_RING_T60S = 1.5  # an impact lasts this many T60s of its slowest mode (-90 dB: under 16 bits), ...
_MAX_RING_S = 3.0  # ... at most this long

# Friction.
_FRICTION_EDGE_S = 0.04  # raised-cosine fade in and out
_STROKE_HZ = (1.5, 3.5)  # wiping back and forth
_GRAIN_DECAY_S = 0.003
_GRAIN_MEAN = 1.5  # mean gain of a grain over the rubbing noise, ...
_GRAIN_MAX = 4.0  # ... bounded so that crackle stays below impacts

# Room.
_REVERB_T60_S = (0.2, 0.5)
_REVERB_WET = 0.25  # reverberant over direct amplitude
_ROOM_RMS = 10 ** (-52 / 20)  # pink noise at medium level
_RUMBLE_RMS = 10 ** (-50 / 20)
_RUMBLE_CUTOFF_HZ = 40.0
_HUM_RMS = 10 ** (-58 / 20)
_MAINS_HZ = (50.0, 60.0)
_HUM_HARMONICS = (1.0, 0.5, 0.35, 0.2, 0.1)  # amplitude of the fundamental and its harmonics
_PINK_LOW_HZ = 20.0


@dataclass(frozen=True)
class Material:
    """How a material sounds.

    Attributes:
        fundamental_hz: range of the lowest mode's frequency (object size varies).
        mode_ratios: frequencies of the modes over the fundamental.
        mode_amplitudes: relative amplitude of each mode.
        t60_s: decay time of the fundamental to -60 dB; mode k decays in t60_s / ratio**damping.
        damping: how much faster the higher modes die.
        contact_s: contact pulse length at loudness 1 [s] (stick or fingertip on this surface).
        burst_level: contact noise burst peak over the modal peak.
        burst_s: decay time of the burst [s].
        friction_band_hz: band of its friction noise.
        grains_hz: crackle grains a second in its friction (threads, ratchets); 0 for smooth.
        pitch_glide: relative pitch drop right after a loudness-1 hit (membranes); 0 for solids.
    """

    fundamental_hz: tuple[float, float]
    mode_ratios: tuple[float, ...]
    mode_amplitudes: tuple[float, ...]
    t60_s: float
    damping: float
    contact_s: float
    burst_level: float
    burst_s: float
    friction_band_hz: tuple[float, float]
    grains_hz: float
    pitch_glide: float = 0.0


_BESSEL_MEMBRANE = (1.0, 1.594, 2.136, 2.296, 2.653, 2.918, 3.156, 3.501)  # circular membrane modes
_FREE_BAR = (1.0, 2.756, 5.404, 8.933, 13.344)  # free-free beam modes

MATERIALS: dict[str, Material] = {
    "drum": Material((110.0, 180.0), _BESSEL_MEMBRANE, (1.0, 0.6, 0.45, 0.35, 0.3, 0.22, 0.18, 0.12),
                     0.35, 0.7, 0.0015, 0.25, 0.008, (300.0, 3000.0), 0.0, pitch_glide=0.03),
    "wood": Material((600.0, 1200.0), _FREE_BAR[:4], (1.0, 0.5, 0.25, 0.12),
                      0.06, 0.5, 0.0008, 0.3, 0.003, (400.0, 3000.0), 40.0),
    "plastic": Material((900.0, 1800.0), (1.0, 1.7, 2.9, 4.3, 5.8), (1.0, 0.7, 0.5, 0.3, 0.2),
                         0.04, 0.4, 0.0005, 0.5, 0.002, (800.0, 5000.0), 150.0),
    "board": Material((180.0, 320.0), (1.0, 1.6, 2.3, 3.1, 4.2), (1.0, 0.6, 0.4, 0.25, 0.15),
                       0.08, 0.5, 0.002, 0.3, 0.004, (1500.0, 6000.0), 0.0),
    "metal": Material((700.0, 1400.0), _FREE_BAR, (1.0, 0.6, 0.4, 0.2, 0.1),
                       0.8, 0.5, 0.0004, 0.2, 0.002, (2000.0, 7000.0), 60.0),
    "glass": Material((1200.0, 2400.0), (1.0, 2.32, 4.25, 6.63), (1.0, 0.5, 0.3, 0.15),
                       0.5, 0.6, 0.0003, 0.2, 0.001, (1500.0, 7000.0), 20.0),
    "rubber": Material((150.0, 300.0), (1.0, 1.9), (1.0, 0.3),
                        0.03, 0.3, 0.006, 0.5, 0.005, (200.0, 1500.0), 0.0),
    "cardboard": Material((250.0, 450.0), (1.0, 1.6, 2.4), (1.0, 0.4, 0.2),
                           0.03, 0.4, 0.003, 0.5, 0.004, (300.0, 2500.0), 30.0),
    "foam": Material((80.0, 160.0), (1.0, 1.5), (1.0, 0.2),
                      0.015, 0.25, 0.010, 0.7, 0.008, (100.0, 800.0), 0.0),
    "fruit": Material((100.0, 200.0), (1.0, 1.7), (1.0, 0.25),
                       0.02, 0.3, 0.008, 0.6, 0.006, (150.0, 1200.0), 0.0),
}  # fmt: skip
"""Materials the synthesis knows, by the name a sound event gives."""


def synthesize_audio(
    sounds: Sequence[SoundEvent],
    duration: float,
    *,
    rng: np.random.Generator,
    noise: str = "medium",
    rate: int = AUDIO_RATE,
) -> np.ndarray:
    """Microphone track of a demonstration from its sound events.

    Args:
        sounds: events with ``time`` [s], ``kind`` (``impact`` or ``friction``), ``loudness``
            (0..1, the step's force / 100), ``duration`` [s] and ``material`` (a key of
            :data:`MATERIALS`); onsets within [0, duration).
        duration: length of the track [s], > 0.
        rng: source of every random draw; equal seeds give equal tracks.
        noise: ``low``, ``medium`` or ``high``: factor on the room's noise (see module docstring).
        rate: sample rate [Hz], at least 8000.

    Returns:
        (round(duration * rate),) float32 samples in [-1, 1].

    Raises:
        SignalError: for a bad duration, rate or noise level, or an event with an unknown kind or
            material, a loudness outside 0..1, a negative duration or an onset outside the track.
    """
    scale = noise_scale(noise)
    if int(rate) != rate or rate < _MIN_RATE:
        raise SignalError(f"audio rate must be an integer of at least {_MIN_RATE} Hz, got {rate}")
    rate = int(rate)
    if not (math.isfinite(duration) and duration * rate >= 1):
        raise SignalError(f"audio duration must be a positive number of seconds, got {duration}")
    for sound in sounds:
        _validate_sound(sound, duration)
    n = round(duration * rate)

    events = np.zeros(n)
    tunings: dict[str, np.ndarray] = {}  # one object of each material: its modes keep their pitch
    for sound in sorted(sounds, key=lambda s: s.time):
        start = min(n - 1, round(sound.time * rate))
        material = MATERIALS[sound.material]
        if sound.kind == "impact":
            if sound.material not in tunings:
                tunings[sound.material] = _tuning(material, rng)
            clip = _impact(material, tunings[sound.material], sound.loudness, rate, rng)
        else:
            clip = _friction(material, sound.loudness, sound.duration, rate, rng)
        stop = min(n, start + len(clip))
        events[start:stop] += clip[: stop - start]

    track = _reverberate(events, rate, rng) + scale * _room_noise(n, rate, rng)
    track *= 10 ** (rng.uniform(*_MIC_GAIN_DB) / 20)
    peak = float(np.abs(track).max())
    if peak > _MAX_PEAK:
        track *= _MAX_PEAK / peak
    return track.astype(np.float32)


def _validate_sound(sound: SoundEvent, duration: float) -> None:
    if sound.kind not in SOUND_KINDS:
        raise SignalError(f"unknown sound kind {sound.kind!r} at {sound.time} s: choose one of {SOUND_KINDS}")
    if sound.material not in MATERIALS:
        raise SignalError(
            f"unknown sound material {sound.material!r} at {sound.time} s: "
            f"choose one of {', '.join(MATERIALS)}"
        )
    if not 0.0 <= sound.loudness <= 1.0:
        raise SignalError(f"sound loudness must lie in 0..1, got {sound.loudness} at {sound.time} s")
    if not 0.0 <= sound.time < duration:
        raise SignalError(f"sound onset {sound.time} s lies outside the track [0, {duration}) s")
    if not sound.duration >= 0.0:
        raise SignalError(f"sound duration must be >= 0 s, got {sound.duration} at {sound.time} s")


def _tuning(material: Material, rng: np.random.Generator) -> np.ndarray:
    """(modes,) mode frequencies [Hz] of one object of the material (its size and make vary)."""
    ratios = np.asarray(material.mode_ratios) * rng.uniform(0.98, 1.02, len(material.mode_ratios))
    ratios[0] = 1.0
    return rng.uniform(*material.fundamental_hz) * ratios


def _impact(
    material: Material, tuning: np.ndarray, loudness: float, rate: int, rng: np.random.Generator
) -> np.ndarray:
    """One contact's sound: the object's damped modes excited by a half-sine pulse, plus its noise burst.

    Each mode is an impulse response, A sin(2 pi f t) exp(-t / tau), so hits on one object share their
    waveform; they differ by the contact (loudness: level and brightness) and by where it lands
    (mode amplitudes within about a decibel).
    """
    if loudness <= 0.0:
        return np.zeros(1)
    keep = tuning < 0.45 * rate
    frequencies = tuning[keep]
    ratios = frequencies / tuning[0]
    t60 = material.t60_s / ratios**material.damping
    length = round(min(_MAX_RING_S, _RING_T60S * float(t60.max())) * rate)
    t = np.arange(length) / rate

    contact_s = material.contact_s * loudness**_CONTACT_HERTZ_EXPONENT
    amplitudes = (
        np.asarray(material.mode_amplitudes)[keep]
        * _half_sine_spectrum(frequencies, contact_s)
        * 10 ** (rng.normal(0.0, _HIT_JITTER_DB, len(frequencies)) / 20)
    )
    phase = 2 * np.pi * np.outer(t, frequencies)
    if material.pitch_glide:  # f(t) = f (1 + g exp(-t / tau)): integrate for the phase
        glide = material.pitch_glide * loudness * _GLIDE_TAU_S * (1 - np.exp(-t / _GLIDE_TAU_S))
        phase += 2 * np.pi * np.outer(glide, frequencies)
    decay = np.exp(-np.outer(t, 6.9078 / t60))  # 6.9078 = ln(1000): -60 dB at t60
    modes = (np.sin(phase) * decay) @ amplitudes
    modes *= 1.0 - np.exp(-t / (contact_s / 3))  # the pulse takes its contact time to build up
    modes /= max(float(np.abs(modes).max()), 1e-12)

    burst = rng.standard_normal(length) * np.exp(-t / material.burst_s)
    burst = signal.sosfilt(
        signal.butter(2, min(1000.0, 0.4 * rate), "highpass", fs=rate, output="sos"), burst
    )
    burst *= material.burst_level / max(float(np.abs(burst).max()), 1e-12)
    clip = modes + burst
    level = _IMPACT_PEAK_AT_FULL * loudness**_LOUDNESS_EXPONENT * 10 ** (rng.normal(0, _HIT_JITTER_DB) / 20)
    return clip * (level / max(float(np.abs(clip).max()), 1e-12))


def _half_sine_spectrum(frequencies: np.ndarray, contact_s: float) -> np.ndarray:
    """|F(f)| / F(0) of a half-sine force pulse lasting contact_s: a low-pass with a 1/contact_s corner."""
    x = 2 * frequencies * contact_s
    with np.errstate(divide="ignore", invalid="ignore"):
        spectrum = np.abs(np.cos(np.pi * frequencies * contact_s) / (1 - x**2))
    return np.where(np.isclose(x, 1.0), np.pi / 4, spectrum)


def _friction(
    material: Material, loudness: float, duration: float, rate: int, rng: np.random.Generator
) -> np.ndarray:
    """Band-limited rubbing noise with stroke modulation and, for crackly materials, grains."""
    length = max(2, round(duration * rate))
    t = np.arange(length) / rate
    low, high = material.friction_band_hz
    band = signal.butter(2, (low, min(high, 0.45 * rate)), "bandpass", fs=rate, output="sos")
    rubbing = signal.sosfilt(band, rng.standard_normal(length))
    grains = np.where(
        rng.random(length) < material.grains_hz / rate, rng.exponential(_GRAIN_MEAN, length), 0.0
    )
    if grains.any():  # crackle: each grain briefly multiplies the rubbing noise
        decay = np.exp(-np.arange(round(8 * _GRAIN_DECAY_S * rate)) / (_GRAIN_DECAY_S * rate))
        rubbing *= 1.0 + signal.fftconvolve(np.minimum(grains, _GRAIN_MAX), decay)[:length]
    rubbing /= max(float(np.sqrt(np.mean(rubbing**2))), 1e-12)

    strokes = 1.0 - 0.3 * (1 - np.cos(2 * np.pi * rng.uniform(*_STROKE_HZ) * t + rng.uniform(0, 2 * np.pi)))
    edge = min(round(_FRICTION_EDGE_S * rate), length // 2)
    fade = np.ones(length)
    if edge:
        ramp = 0.5 - 0.5 * np.cos(np.pi * np.arange(edge) / edge)
        fade[:edge], fade[length - edge :] = ramp, ramp[::-1]
    return _FRICTION_RMS_AT_FULL * loudness * rubbing * strokes * fade


def _reverberate(dry: np.ndarray, rate: int, rng: np.random.Generator) -> np.ndarray:
    """Dry sound plus a room's diffuse tail (exponentially decaying noise impulse response)."""
    t60 = rng.uniform(*_REVERB_T60_S)
    t = np.arange(round(t60 * rate)) / rate
    response = rng.standard_normal(len(t)) * np.exp(-6.9078 * t / t60)
    response *= _REVERB_WET / max(float(np.sqrt((response**2).sum())), 1e-12)
    delay = round(0.005 * rate)  # first reflections arrive after the direct sound
    tail = signal.fftconvolve(dry, response)[: len(dry) - delay] if len(dry) > delay else np.zeros(0)
    wet = dry.copy()
    wet[delay:] += tail
    return wet


def _room_noise(n: int, rate: int, rng: np.random.Generator) -> np.ndarray:
    """(n,) room noise at medium level: pink noise, rumble and mains hum."""
    spectrum = np.fft.rfft(rng.standard_normal(n))
    frequencies = np.fft.rfftfreq(n, 1 / rate)
    spectrum /= np.sqrt(np.maximum(frequencies, _PINK_LOW_HZ))
    pink = np.fft.irfft(spectrum, n)
    rumble = signal.sosfilt(
        signal.butter(2, _RUMBLE_CUTOFF_HZ, fs=rate, output="sos"), rng.standard_normal(n)
    )
    mains = float(rng.choice(_MAINS_HZ))
    t = np.arange(n) / rate
    hum = sum(
        amplitude * np.sin(2 * np.pi * mains * (k + 1) * t + rng.uniform(0, 2 * np.pi))
        for k, amplitude in enumerate(_HUM_HARMONICS)
    )
    return _ROOM_RMS * _unit_rms(pink) + _RUMBLE_RMS * _unit_rms(rumble) + _HUM_RMS * _unit_rms(hum)


def _unit_rms(x: np.ndarray) -> np.ndarray:
    return x / max(float(np.sqrt(np.mean(x**2))), 1e-12)
