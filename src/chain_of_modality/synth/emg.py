"""Synthetic Myo-armband surface EMG from an effort profile, matched to real armband recordings.

The model, from the muscle to the file:

1. Neural drive. The effort profile (force the arm applies, 0..100, 100 = the person's maximum) is
   shifted earlier by the electromechanical delay (EMG precedes force by 50-100 ms) and passed
   through first-order activation dynamics (faster to activate than to relax). An onset burst
   (the initial agonist burst of a quick contraction) and a small residual tone after contractions
   (incomplete relaxation, more in some people than in others) are added; small postural
   adjustments happen at rest.
   Each muscle's share of a held force wobbles slowly (force steadiness is never perfect).
2. Muscles to electrodes. A few muscle sources at random places around the forearm each feed the
   eight electrodes of the ring with a von Mises spatial gain, plus a local share per electrode, so
   channels differ by 10-15 dB and neighbours are correlated. Each source is amplitude-modulated
   Gaussian noise whose RMS is proportional to the drive (EMG amplitude ~ force).
3. Rest. Amplifier noise and tonic rest activity (a different level on each channel, slowly
   fluctuating) are always there.
4. Armband front end. Everything passes through a linear-phase FIR filter whose magnitude response is
   the measured spectrum of the real 200 Hz Myo stream (aliased EMG rising to 90 Hz, with the
   notches at 50 and 60 Hz). After it come baseline drift, motion artefacts (low-frequency bursts on
   neighbouring channels) and single-sample spikes; the result is floored to integers (the real
   stream's mean sits below zero the same way) and clipped to signed bytes.

The noise level (``low``, ``medium``, ``high``) multiplies by :data:`NOISE_SCALES` the amplifier
noise, tonic rest activity, drift, the amplitude and rate of postural adjustments and motion
artefacts, and the rate of spikes; the effort-driven EMG is unchanged. ``medium`` matches the real recordings
(see :func:`emg_statistics` and ``tests/test_synth_emg.py`` for the comparison).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage, signal

from chain_of_modality.errors import SignalError
from chain_of_modality.signals._span import true_runs
from chain_of_modality.sim.performance import REST_EFFORT

MYO_RATE = 200.0
"""Sample rate [Hz] of the Myo armband's EMG stream, and of the effort profiles."""

MYO_CHANNELS = 8
"""Electrodes on the Myo armband's ring."""

NOISE_SCALES = {"low": 0.5, "medium": 1.0, "high": 2.0}
"""Factor on every noise source of the synthetic sensors (EMG here, audio in ``synth.audio``)."""

EMG_MIN, EMG_MAX = -128, 127
"""Range of the armband's signed-byte samples."""

DEFAULT_MALFORMED_RATE = 5e-4
"""Fraction of CSV lines written malformed by default (about one every 10 s at 200 Hz)."""

# Mean power spectrum of the real 200 Hz Myo stream (all 40 recordings of the five dev sessions,
# Welch, each normalised to mean 1): relative power density at these frequencies [Hz]. It is the
# EMG's own spectrum as the armband delivers it (aliased, with the 50/60 Hz notch filters). At 50 Hz
# the table holds the notch's zero: the 0.07 measured there is the Welch window's leakage.
_SPECTRUM_HZ = (
    0.0, 2.5, 5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0, 22.5, 25.0, 27.5, 30.0, 32.5, 35.0, 37.5, 40.0,
    42.5, 45.0, 47.5, 48.0, 49.0, 50.0, 51.0, 52.0, 52.5, 55.0, 57.5, 59.0, 60.0, 61.0, 62.5, 65.0,
    67.5, 70.0, 72.5, 75.0, 77.5, 80.0, 82.5, 85.0, 87.5, 90.0, 92.5, 95.0, 97.5, 99.0, 100.0,
)  # fmt: skip
_SPECTRUM_POWER = (
    0.01, 0.23, 0.34, 0.39, 0.44, 0.45, 0.49, 0.43, 0.34, 0.55, 0.70, 0.80, 0.92, 0.98, 1.06, 1.10,
    1.14, 1.17, 1.08, 0.75, 0.60, 0.26, 0.00, 0.27, 0.66, 0.81, 1.17, 1.03, 0.77, 0.62, 0.76, 1.14,
    1.51, 1.59, 1.66, 1.71, 1.70, 1.52, 1.10, 1.47, 1.73, 1.74, 1.78, 1.74, 1.60, 1.01, 0.36, 0.05,
)  # fmt: skip
_FRONT_END_TAPS = 201  # 1 s linear-phase FIR: resolves the 2 Hz wide 50/60 Hz notches

# Physiology of the drive (seconds unless stated).
_EMD_RANGE_S = (0.05, 0.10)  # electromechanical delay: EMG leads force by this much
_ACTIVATION_TAU_S = 0.04
_DEACTIVATION_TAU_S = 0.08
_ONSET_BURST_GAIN = 0.3  # extra drive per unit of (drive - its 0.35 s average) on the way up
_ONSET_BURST_TAU_S = 0.35
_RESIDUAL_GAIN = (0.0, 0.08)  # incomplete relaxation, a trait of the wearer: share of the ...
_RESIDUAL_TAU_S = 1.0  # ... drive's average over this time constant that lingers
_FORCE_FLUCTUATION_SIGMA = 0.15  # log-normal wobble of each muscle's share while holding a force
_FORCE_FLUCTUATION_HZ = 1.5
_POSTURAL_RATE_HZ = 0.15  # small adjustments at rest, at medium noise
_POSTURAL_EFFORT = (0.03, 0.12)  # their drive, fraction of maximum, at medium noise
_POSTURAL_DURATION_S = (0.5, 3.0)

# Electrodes and people.
_MVC_RMS_LSB = 34.0  # channel-mean EMG RMS [LSB] at effort 100 for a typical wearer
_PERSON_GAIN_SIGMA = 0.3  # log-normal spread of that level between wearers (about +-2.6 dB)
_MUSCLES = 4
_MUSCLE_WEIGHT_SIGMA = 0.4
_SPATIAL_KAPPA = 3.0  # von Mises concentration of a muscle's pick-up around the ring
_LOCAL_SHARE = 0.5  # per-electrode independent share of the EMG (fibres under one electrode)

# Noise at medium level [LSB, after the front end unless stated].
_AMPLIFIER_RMS_LSB = 1.0
_TONIC_RMS_LSB = 2.5  # median per-channel tonic rest activity
_TONIC_CHANNEL_SIGMA = 1.0  # log-normal spread of it between channels ...
_TONIC_CHANNEL_LIMITS = (0.2, 8.0)  # ... within these factors (real: 1-17 LSB)
_TONIC_MODULATION_SIGMA = 0.3  # log-normal slow fluctuation of it
_SLOW_CUTOFF_HZ = 0.3
_DRIFT_RMS_LSB = 0.4
_DRIFT_CUTOFF_HZ = 0.1
_ARTEFACT_RATE_HZ = 1.0 / 30.0
_ARTEFACT_PEAK_LSB = (2.0, 5.0)
_ARTEFACT_DURATION_S = (0.2, 0.6)
_ARTEFACT_BAND_HZ = (1.0, 10.0)
_ARTEFACT_KAPPA = 2.0
_SPIKE_RATE_HZ = 2.0 / 60.0  # per channel
_SPIKE_PEAK_LSB = (8.0, 25.0)

# The real recordings' protocol (myo-readings-dataset): files of 60 s.
_PROTOCOL_S = 60.0

# emg_statistics: windows and thresholds.
_ENVELOPE_WINDOW_S = 0.1
_FLOOR_WINDOW_S = 0.25
_FLOOR_PERCENTILE = 10.0
_SEGMENT_PERCENTILES = (5.0, 95.0)  # threshold = their geometric mean
_SEGMENT_MERGE_GAP_S = 0.3
_SEGMENT_MIN_S = 0.5
_REST_GUARD_S = 0.5
_RISE_LOOKBACK_S = 0.5
_RISE_LOOKAHEAD_S = 1.0
_RISE_LEVEL_PERCENTILE = 50.0
_LOW_BAND_HZ = 20.0
_MIN_STATISTICS_S = 2.0


@dataclass(frozen=True)
class EmgStatistics:
    """Summary of a multichannel EMG recording, computed the same way for real and synthetic data.

    Contractions are found in the recording itself (channel-mean RMS envelope above the geometric
    mean of its 5th and 95th percentiles, gaps under 0.3 s merged, runs of at least 0.5 s), so no
    labels are needed. Amplitudes are in LSB (armband units) after removing each channel's mean.

    Attributes:
        n_contractions: contractions found.
        noise_floor_rms: median over channels of the 10th percentile of 250 ms window RMS [LSB].
        rest_rms: mean over channels of the RMS more than 0.5 s away from any contraction [LSB].
        contraction_rms: mean over channels of the RMS inside contractions [LSB].
        contraction_to_rest_db: 20 log10(contraction_rms / rest_rms) [dB].
        channel_spread_db: strongest over weakest channel's RMS inside contractions [dB].
        rise_time_s: median 10-90 % rise time of the channel-mean envelope at contraction onsets,
            up to the contraction's level (the median of its first second) [s].
        onset_overshoot: median ratio of a contraction's envelope peak to its median level.
        spectral_centroid_hz: power-weighted mean frequency inside contractions [Hz].
        low_band_fraction: share of power below 20 Hz inside contractions (drift, motion).
        clipped_fraction: share of samples at the ends of the signed-byte range.
    """

    n_contractions: int
    noise_floor_rms: float
    rest_rms: float
    contraction_rms: float
    contraction_to_rest_db: float
    channel_spread_db: float
    rise_time_s: float
    onset_overshoot: float
    spectral_centroid_hz: float
    low_band_fraction: float
    clipped_fraction: float


@dataclass(frozen=True)
class _Wearer:
    """Per-demonstration draw of the person and the armband's fit.

    Attributes:
        gain_lsb: channel-mean EMG RMS at effort 100 [LSB].
        emd_samples: electromechanical delay [samples].
        residual_gain: share of the drive's recent average that lingers after a contraction.
        muscle_gains: (channels, muscles) pick-up of each muscle by each electrode.
        local_gains: (channels,) weight of each electrode's own share.
        tonic_lsb: (channels,) tonic rest activity RMS at medium noise [LSB].
    """

    gain_lsb: float
    emd_samples: int
    residual_gain: float
    muscle_gains: np.ndarray
    local_gains: np.ndarray
    tonic_lsb: np.ndarray


def noise_scale(noise: str) -> float:
    """Factor on every noise source for a named noise level.

    Args:
        noise: one of :data:`NOISE_SCALES` (``low``, ``medium``, ``high``).

    Returns:
        The factor (0.5, 1 or 2).

    Raises:
        SignalError: for an unknown level.
    """
    try:
        return NOISE_SCALES[noise]
    except KeyError:
        raise SignalError(f"unknown noise level {noise!r}: choose one of {', '.join(NOISE_SCALES)}") from None


def synthesize_emg(
    effort: np.ndarray,
    *,
    rng: np.random.Generator,
    noise: str = "medium",
    channels: int = MYO_CHANNELS,
) -> np.ndarray:
    """Myo-like raw EMG of the arm wearing the armband, from that arm's effort.

    Args:
        effort: (n,) effort of the arm, 0..100 (100 = the person's maximum), sampled at
            :data:`MYO_RATE` from t = 0; at least one sample.
        rng: source of every random draw (the wearer, the noise); equal seeds give equal output.
        noise: ``low``, ``medium`` (like the real recordings) or ``high``; see :data:`NOISE_SCALES`.
        channels: electrodes on the ring (at least 1).

    Returns:
        (n, channels) int16 samples in [-128, 127] (the armband's signed bytes) at :data:`MYO_RATE`.

    Raises:
        SignalError: for an effort that is not 1-D, empty, non-finite or outside 0..100, a channel
            count below 1, or an unknown noise level.
    """
    scale = noise_scale(noise)
    effort = _validated_effort(effort)
    if channels < 1:
        raise SignalError(f"EMG channel count must be at least 1, got {channels}")
    n = len(effort)
    wearer = _draw_wearer(rng, channels)
    drive = _neural_drive(effort / 100.0 + _postural_adjustments(n, rng, scale), wearer)

    amplitude = wearer.gain_lsb * drive  # (n,) channel-mean RMS [LSB]
    steadiness = np.exp(_FORCE_FLUCTUATION_SIGMA * _lowpassed_noise(n, _MUSCLES, _FORCE_FLUCTUATION_HZ, rng))
    muscles = (amplitude[:, None] * steadiness * rng.standard_normal((n, _MUSCLES))) @ wearer.muscle_gains.T
    local = amplitude[:, None] * rng.standard_normal((n, channels)) * wearer.local_gains
    tonic = scale * wearer.tonic_lsb * _slow_lognormal(n, channels, rng) * rng.standard_normal((n, channels))
    amplifier = scale * _AMPLIFIER_RMS_LSB * rng.standard_normal((n, channels))
    raw = _front_end(muscles + local + tonic + amplifier)

    raw += scale * _DRIFT_RMS_LSB * _lowpassed_noise(n, 1, _DRIFT_CUTOFF_HZ, rng)
    raw += _motion_artefacts(n, channels, rng, scale)
    raw += _spikes(n, channels, rng, scale)
    return np.clip(np.floor(raw), EMG_MIN, EMG_MAX).astype(np.int16)


def fist_protocol_effort(rng: np.random.Generator) -> np.ndarray:
    """(12000,) effort of the real recordings' protocol: 5 s rest, 5 s fist, six times, 60 s at 200 Hz.

    The person reacts 0.2-0.45 s after each cue, closes the fist in 0.1 s to a firm 90 and settles
    into a hold at half of that (0.8 s time constant), as the real envelopes show (an onset peak
    1.6-2.7 times the hold); the arm rests at the performance's rest effort.
    """
    t = np.arange(round(_PROTOCOL_S * MYO_RATE)) / MYO_RATE
    effort = np.zeros_like(t)
    for k in range(6):
        on = 5.0 + 10.0 * k + rng.uniform(0.2, 0.45)
        off = 10.0 + 10.0 * k + rng.uniform(0.2, 0.45)
        ramp = np.clip((t - on) / 0.1, 0, 1) * np.clip((off - t) / 0.1, 0, 1)
        effort += ramp * (45.0 + 45.0 * np.exp(-np.clip(t - on, 0, None) / 0.8))
    return np.maximum(effort, REST_EFFORT)


def rest_protocol_effort() -> np.ndarray:
    """(12000,) effort of the protocol's rest-only file (0.txt): the arm at rest for 60 s."""
    return np.full(round(_PROTOCOL_S * MYO_RATE), REST_EFFORT)


def emg_csv_lines(
    samples: np.ndarray, *, rng: np.random.Generator, malformed_rate: float = DEFAULT_MALFORMED_RATE
) -> list[str]:
    """Myo-style CSV lines: one sample a line, comma-separated integers, no header, no time column.

    A fraction of lines is corrupted the way real recordings are: a field missing or a field
    empty. The corrupted line stands in place of its sample, so a reader that skips bad lines
    loses that one sample (5 ms) and keeps the clock of the others.

    Args:
        samples: (n, channels) integers in [-128, 127], as from :func:`synthesize_emg`.
        rng: chooses the corrupted lines and how.
        malformed_rate: fraction of lines to corrupt, in [0, 1].

    Returns:
        n lines without line endings.

    Raises:
        SignalError: for samples that are not a 2-D integer array in range, or a rate outside [0, 1].
    """
    samples = _validated_samples(samples)
    if not 0.0 <= malformed_rate <= 1.0:
        raise SignalError(f"malformed_rate must lie in [0, 1], got {malformed_rate}")
    lines = [",".join(map(str, row)) for row in samples.tolist()]
    channels = samples.shape[1]
    for index in np.flatnonzero(rng.random(len(lines)) < malformed_rate):
        fields = lines[index].split(",")
        field = int(rng.integers(channels))
        if channels > 1 and rng.random() < 0.5:
            del fields[field]  # wrong field count
        else:
            fields[field] = ""  # empty field
        lines[index] = ",".join(fields)
    return lines


def write_emg_csv(
    path: str | Path,
    samples: np.ndarray,
    *,
    rng: np.random.Generator,
    malformed_rate: float = DEFAULT_MALFORMED_RATE,
) -> None:
    """Write :func:`emg_csv_lines` to a file, one line each, newline-terminated.

    Args:
        path: file to create or overwrite (usually a demo folder's ``emg.csv``).
        samples: (n, channels) integers in [-128, 127].
        rng: chooses the corrupted lines.
        malformed_rate: fraction of lines to corrupt, in [0, 1].

    Raises:
        SignalError: as :func:`emg_csv_lines`.
    """
    lines = emg_csv_lines(samples, rng=rng, malformed_rate=malformed_rate)
    Path(path).write_text("".join(line + "\n" for line in lines), encoding="ascii")


def emg_statistics(samples: np.ndarray, rate: float = MYO_RATE) -> EmgStatistics:
    """Levels, noise floor, contraction shape and spectrum of a multichannel EMG recording.

    Meant to compare synthetic EMG with real recordings by one procedure; see
    :class:`EmgStatistics` for the definitions. Statistics that need a contraction (or rest) are NaN
    when the recording has none.

    Args:
        samples: (n, channels) raw EMG [LSB], at least 2 s.
        rate: sample rate [Hz].

    Returns:
        The statistics.

    Raises:
        SignalError: for samples that are not 2-D and finite, shorter than 2 s, or a rate <= 0.
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim != 2 or not np.isfinite(x).all():
        raise SignalError(f"EMG samples must be a finite (n, channels) array, got shape {x.shape}")
    if rate <= 0 or len(x) < _MIN_STATISTICS_S * rate:
        raise SignalError(
            f"EMG statistics need at least {_MIN_STATISTICS_S:g} s of samples at a positive rate, "
            f"got {len(x)} samples at {rate} Hz"
        )
    clipped = float(np.mean((x <= EMG_MIN) | (x >= EMG_MAX)))
    x = x - x.mean(axis=0)
    window = max(1, round(_ENVELOPE_WINDOW_S * rate))
    envelope = np.sqrt(ndimage.uniform_filter1d(x**2, window, axis=0, mode="nearest").mean(axis=1))
    segments = _contraction_segments(envelope, rate)
    inside = np.zeros(len(x), dtype=bool)
    near = np.zeros(len(x), dtype=bool)
    guard = round(_REST_GUARD_S * rate)
    for start, end in segments:
        inside[start:end] = True
        near[max(0, start - guard) : end + guard] = True

    channel_contraction = _rms(x[inside])
    rest_rms = float(_rms(x[~near]).mean())
    contraction_rms = float(channel_contraction.mean())
    centroid, low_fraction = _spectrum_shape(x[inside], rate)
    return EmgStatistics(
        n_contractions=len(segments),
        noise_floor_rms=_noise_floor(x, rate),
        rest_rms=rest_rms,
        contraction_rms=contraction_rms,
        contraction_to_rest_db=_db(contraction_rms / rest_rms),
        channel_spread_db=_db(channel_contraction.max() / channel_contraction.min()),
        rise_time_s=_median_or_nan([_rise_time(envelope, start, rate) for start, _ in segments]),
        onset_overshoot=_median_or_nan(
            [envelope[start:end].max() / np.median(envelope[start:end]) for start, end in segments]
        ),
        spectral_centroid_hz=centroid,
        low_band_fraction=low_fraction,
        clipped_fraction=clipped,
    )


def _validated_effort(effort: np.ndarray) -> np.ndarray:
    effort = np.asarray(effort, dtype=np.float64)
    if effort.ndim != 1 or len(effort) == 0:
        raise SignalError(f"effort must be a non-empty (n,) array at 200 Hz, got shape {effort.shape}")
    if not np.isfinite(effort).all():
        raise SignalError("effort contains NaN or infinite values: give effort 0..100 at every sample")
    if effort.min() < 0.0 or effort.max() > 100.0:
        raise SignalError(
            f"effort must lie in 0..100, got {effort.min():.3g}..{effort.max():.3g}: clip or rescale it"
        )
    return effort


def _validated_samples(samples: np.ndarray) -> np.ndarray:
    samples = np.asarray(samples)
    if samples.ndim != 2 or samples.shape[1] < 1 or not np.issubdtype(samples.dtype, np.integer):
        raise SignalError(
            f"EMG samples must be an integer (n, channels) array, got {samples.dtype} {samples.shape}"
        )
    if samples.size and (samples.min() < EMG_MIN or samples.max() > EMG_MAX):
        raise SignalError(
            f"EMG samples must lie in [{EMG_MIN}, {EMG_MAX}], got {samples.min()}..{samples.max()}"
        )
    return samples


def _draw_wearer(rng: np.random.Generator, channels: int) -> _Wearer:
    electrode_angles = 2 * np.pi * np.arange(channels) / channels
    # One muscle in each sector of the ring: the forearm's flexors and extensors surround it.
    muscle_angles = 2 * np.pi * (np.arange(_MUSCLES) + rng.uniform(0, 1, _MUSCLES)) / _MUSCLES
    weights = rng.lognormal(0.0, _MUSCLE_WEIGHT_SIGMA, _MUSCLES)
    muscle_gains = weights * np.exp(_SPATIAL_KAPPA * (np.cos(electrode_angles[:, None] - muscle_angles) - 1))
    local_gains = _LOCAL_SHARE * np.sqrt((muscle_gains**2).sum(axis=1))
    channel_rms = np.sqrt((muscle_gains**2).sum(axis=1) + local_gains**2)
    norm = channel_rms.mean()  # so that the channel-mean RMS equals gain_lsb * drive
    emd_s = rng.uniform(*_EMD_RANGE_S)
    return _Wearer(
        gain_lsb=_MVC_RMS_LSB * rng.lognormal(0.0, _PERSON_GAIN_SIGMA),
        emd_samples=round(emd_s * MYO_RATE),
        residual_gain=rng.uniform(*_RESIDUAL_GAIN),
        muscle_gains=muscle_gains / norm,
        local_gains=local_gains / norm,
        tonic_lsb=_TONIC_RMS_LSB
        * np.clip(rng.lognormal(0.0, _TONIC_CHANNEL_SIGMA, channels), *_TONIC_CHANNEL_LIMITS),
    )


def _neural_drive(effort_fraction: np.ndarray, wearer: _Wearer) -> np.ndarray:
    """(n,) drive in fractions of maximum from (n,) effort fractions; see the module docstring."""
    n = len(effort_fraction)
    lead = min(wearer.emd_samples, n - 1)
    target = np.concatenate([effort_fraction[lead:], np.full(lead, effort_fraction[-1])])
    rise = 1.0 - math.exp(-1.0 / (_ACTIVATION_TAU_S * MYO_RATE))
    fall = 1.0 - math.exp(-1.0 / (_DEACTIVATION_TAU_S * MYO_RATE))
    activation = np.empty(n)
    level = target[0]
    for i, goal in enumerate(target.tolist()):
        level += (rise if goal > level else fall) * (goal - level)
        activation[i] = level
    burst = np.maximum(activation - _first_order(activation, _ONSET_BURST_TAU_S), 0.0)
    residual = _first_order(activation, _RESIDUAL_TAU_S)
    return activation + _ONSET_BURST_GAIN * burst + wearer.residual_gain * residual


def _first_order(x: np.ndarray, tau_s: float) -> np.ndarray:
    """Causal first-order low-pass of (n,) x at MYO_RATE, starting settled at x[0]."""
    alpha = 1.0 - math.exp(-1.0 / (tau_s * MYO_RATE))
    b, a = [alpha], [1.0, alpha - 1.0]
    y, _ = signal.lfilter(b, a, x, zi=signal.lfilter_zi(b, a) * x[0])
    return y


def _postural_adjustments(n: int, rng: np.random.Generator, scale: float) -> np.ndarray:
    """(n,) small smooth efforts (fractions of maximum) at random times: fidgeting at rest."""
    effort = np.zeros(n)
    for _ in range(rng.poisson(scale * _POSTURAL_RATE_HZ * n / MYO_RATE)):
        length = max(2, round(rng.uniform(*_POSTURAL_DURATION_S) * MYO_RATE))
        start = int(rng.integers(max(1, n - length + 1)))
        bump = scale * rng.uniform(*_POSTURAL_EFFORT) * np.hanning(length)[: n - start]
        effort[start : start + len(bump)] += bump
    return effort


def _slow_lognormal(n: int, channels: int, rng: np.random.Generator) -> np.ndarray:
    """(n, channels) slowly fluctuating positive factors with median 1."""
    return np.exp(_TONIC_MODULATION_SIGMA * _lowpassed_noise(n, channels, _SLOW_CUTOFF_HZ, rng))


def _lowpassed_noise(n: int, channels: int, cutoff_hz: float, rng: np.random.Generator) -> np.ndarray:
    """(n, channels) Gaussian noise low-passed at cutoff_hz, scaled to unit standard deviation."""
    sos = signal.butter(2, cutoff_hz, fs=MYO_RATE, output="sos")
    pad = round(3 * MYO_RATE / cutoff_hz)  # let the filter settle outside the returned span
    noise = signal.sosfilt(sos, rng.standard_normal((n + pad, channels)), axis=0)[pad:]
    return noise / max(float(noise.std()), 1e-12)


def _front_end(x: np.ndarray) -> np.ndarray:
    """The armband's measured spectral shaping of (n, channels) x, with unit power gain."""
    taps = _front_end_taps()
    half = len(taps) // 2
    padded = np.pad(x, ((half, half), (0, 0)), mode="reflect" if len(x) > half else "edge")
    return signal.fftconvolve(padded, taps[:, None], mode="valid", axes=0)


def _front_end_taps() -> np.ndarray:
    gain = np.sqrt(np.asarray(_SPECTRUM_POWER))
    taps = signal.firwin2(_FRONT_END_TAPS, _SPECTRUM_HZ, gain, fs=MYO_RATE)
    return taps / np.sqrt((taps**2).sum())


def _motion_artefacts(n: int, channels: int, rng: np.random.Generator, scale: float) -> np.ndarray:
    """(n, channels) low-frequency bursts from cable and skin movement, on neighbouring channels."""
    artefacts = np.zeros((n, channels))
    sos = signal.butter(2, _ARTEFACT_BAND_HZ, btype="bandpass", fs=MYO_RATE, output="sos")
    angles = 2 * np.pi * np.arange(channels) / channels
    for _ in range(rng.poisson(scale * _ARTEFACT_RATE_HZ * n / MYO_RATE)):
        length = max(2, round(rng.uniform(*_ARTEFACT_DURATION_S) * MYO_RATE))
        start = int(rng.integers(max(1, n - length + 1)))
        wave = signal.sosfiltfilt(sos, rng.standard_normal(length + 64))[32 : 32 + length] * np.hanning(
            length
        )
        wave *= scale * rng.uniform(*_ARTEFACT_PEAK_LSB) / max(float(np.abs(wave).max()), 1e-12)
        pickup = np.exp(_ARTEFACT_KAPPA * (np.cos(angles - rng.uniform(0, 2 * np.pi)) - 1))
        stop = min(n, start + length)
        artefacts[start:stop] += wave[: stop - start, None] * pickup
    return artefacts


def _spikes(n: int, channels: int, rng: np.random.Generator, scale: float) -> np.ndarray:
    """(n, channels) isolated one-sample spikes (contact glitches)."""
    spikes = np.zeros((n, channels))
    hits = rng.random((n, channels)) < scale * _SPIKE_RATE_HZ / MYO_RATE
    count = int(hits.sum())
    spikes[hits] = rng.choice([-1.0, 1.0], count) * rng.uniform(*_SPIKE_PEAK_LSB, count)
    return spikes


def _contraction_segments(envelope: np.ndarray, rate: float) -> list[tuple[int, int]]:
    """[start, end) sample spans where the (n,) envelope shows a contraction."""
    low, high = np.percentile(envelope, _SEGMENT_PERCENTILES)
    above = envelope > math.sqrt(max(low, 1e-12) * max(high, 1e-12))
    spans: list[list[int]] = []
    for start, end in true_runs(above):
        if spans and start - spans[-1][1] < _SEGMENT_MERGE_GAP_S * rate:
            spans[-1][1] = end
        else:
            spans.append([start, end])
    return [(start, end) for start, end in spans if end - start >= _SEGMENT_MIN_S * rate]


def _rise_time(envelope: np.ndarray, start: int, rate: float) -> float:
    """10-90 % rise time [s] of the (n,) envelope into the contraction starting at sample start.

    From the rest level before the onset to the contraction's level (the median of its first second,
    robust to the fluctuation of a held force's envelope): the time from the last moment under 10 %
    of the rise to the first moment over 90 % of it.
    """
    before = round(_RISE_LOOKBACK_S * rate)
    if start < before:
        return math.nan
    baseline = float(np.median(envelope[start - before : start - round(0.1 * rate)]))
    level = float(
        np.percentile(envelope[start : start + round(_RISE_LOOKAHEAD_S * rate)], _RISE_LEVEL_PERCENTILE)
    )
    window = envelope[start - before : start + round(_RISE_LOOKAHEAD_S * rate)]
    over_90 = np.flatnonzero(window >= baseline + 0.9 * (level - baseline))
    if level <= baseline or len(over_90) == 0:
        return math.nan
    under_10 = np.flatnonzero(window[: over_90[0]] < baseline + 0.1 * (level - baseline))
    if len(under_10) == 0:
        return math.nan
    return float(over_90[0] - under_10[-1]) / rate


def _noise_floor(x: np.ndarray, rate: float) -> float:
    window = max(1, round(_FLOOR_WINDOW_S * rate))
    usable = (len(x) // window) * window
    window_rms = np.sqrt((x[:usable] ** 2).reshape(-1, window, x.shape[1]).mean(axis=1))
    return float(np.median(np.percentile(window_rms, _FLOOR_PERCENTILE, axis=0)))


def _spectrum_shape(x: np.ndarray, rate: float) -> tuple[float, float]:
    """Spectral centroid [Hz] and share of power below 20 Hz of (n, channels) x; NaN when too short."""
    segment = 128
    if len(x) < segment:
        return math.nan, math.nan
    frequencies, power = signal.welch(x, fs=rate, nperseg=segment, axis=0)
    total = power.mean(axis=1)
    return (
        float((frequencies * total).sum() / total.sum()),
        float(total[frequencies < _LOW_BAND_HZ].sum() / total.sum()),
    )


def _rms(x: np.ndarray) -> np.ndarray:
    """(channels,) RMS of (n, channels) x; NaN where n is 0."""
    if len(x) == 0:
        return np.full(x.shape[1], math.nan)
    return np.sqrt((x**2).mean(axis=0))


def _db(ratio: float) -> float:
    return 20.0 * math.log10(ratio) if ratio > 0 else math.nan


def _median_or_nan(values: Sequence[float]) -> float:
    finite = [v for v in values if math.isfinite(v)]
    return float(np.median(finite)) if finite else math.nan
