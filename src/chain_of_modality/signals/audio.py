"""Sound processing: windowed loudness (RMS in dB) and onset strength (spectral flux over bands)."""

from __future__ import annotations

import numpy as np

from chain_of_modality.errors import SignalError
from chain_of_modality.signals._clock import require_finite, require_positive

# Loudness is 10*log10(mean square + this) relative to digital full scale: -120 dBFS, far under
# any real microphone's noise, so digital silence gives a finite level.
_POWER_FLOOR = 1e-12
# Onset analysis: a hop of 5 ms places onsets far more finely than any video frame, and a 32 ms
# Hann window resolves hits 50 ms apart (a fast drum roll) while covering an attack.
_ONSET_HOP_S = 0.005
_ONSET_WINDOW_S = 0.032
# Bands for the flux: third-octave wide from 40 Hz (a kick drum's body) up to 12 kHz or Nyquist,
# merged where needed so that each holds at least 5 FFT bins (~150 Hz with a 32 ms window): the
# power of a band of a few bins fluctuates by several dB in plain noise, which would read as onsets.
# Averaging the rise over many bands is what makes a hit (broadband) stand out from hum (one band)
# and rumble (the lowest bands).
_BAND_LOW_HZ = 40.0
_BAND_HIGH_HZ = 12000.0
_BANDS_PER_OCTAVE = 3
_MIN_BINS_PER_BAND = 5
# Each band's noise floor is this low percentile of its power over time (hum, rumble, room noise).
_BAND_FLOOR_PERCENTILE = 20.0
# Loudness around each onset hop is measured over this window [s] whatever the video's frame rate,
# so that a hit's loudness and its jump over what came before do not depend on the fps.
HIT_LEVEL_WINDOW_S = _ONSET_WINDOW_S
# Shortest clip [s] the onset analysis can work on (a few analysis windows).
_MIN_DURATION_S = 0.1


def as_mono(samples: np.ndarray) -> np.ndarray:
    """Float64 mono samples in [-1, 1] from (n,) or (n, n_channels) PCM of any common dtype.

    Integer PCM is scaled by its type's full scale (int16: 32768); float samples are taken as they
    are (full scale 1.0). Channels are averaged.

    Raises:
        SignalError: not numbers, wrong shape (also a transposed (n_channels, n) array), or NaN/inf.
    """
    array = np.asarray(samples)
    if array.dtype.kind not in "iuf":
        raise SignalError(f"audio samples must be numbers, got dtype {array.dtype}")
    if array.ndim == 2 and array.shape[0] < array.shape[1] and array.shape[0] <= 8:
        raise SignalError(
            f"audio samples of shape {array.shape} look transposed: pass (n_samples,) or "
            "(n_samples, n_channels), e.g. samples.T"
        )
    if array.ndim not in (1, 2) or array.size == 0:
        raise SignalError(
            f"audio samples must be (n_samples,) or (n_samples, n_channels) and not empty, got shape "
            f"{array.shape}"
        )
    if array.dtype.kind == "u":
        half = 2.0 ** (8 * array.dtype.itemsize - 1)
        mono = (array.astype(np.float64) - half) / half
    elif array.dtype.kind == "i":
        mono = array.astype(np.float64) / 2.0 ** (8 * array.dtype.itemsize - 1)
    else:
        mono = array.astype(np.float64)
        require_finite(mono, "audio")
    return mono if mono.ndim == 1 else mono.mean(axis=1)


def window_level_db(mono: np.ndarray, rate: float, centres_s: np.ndarray, window_s: float) -> np.ndarray:
    """Loudness [dBFS] of a rectangular window of ``window_s`` centred on each time.

    Args:
        mono: (n,) samples in [-1, 1], sample i at i / rate s.
        rate: sample rate [Hz].
        centres_s: (m,) window centres [s]; windows are cut at the clip's ends.
        window_s: window length [s].

    Returns:
        (m,) RMS level in dB re. full scale, 10*log10(mean square).
    """
    cumulative = np.concatenate([[0.0], np.cumsum(mono * mono)])
    half = max(window_s * rate / 2.0, 0.5)
    lo = np.clip(np.round(centres_s * rate - half), 0, len(mono)).astype(int)
    hi = np.clip(np.round(centres_s * rate + half), 0, len(mono)).astype(int)
    hi = np.maximum(hi, np.minimum(lo + 1, len(mono)))
    lo = np.minimum(lo, hi - 1)
    mean_square = (cumulative[hi] - cumulative[lo]) / (hi - lo)
    return 10.0 * np.log10(mean_square + _POWER_FLOOR)


def onset_strength(mono: np.ndarray, rate: float) -> tuple[np.ndarray, float]:
    """Spectral flux: the rise of energy across frequency bands, every ``_ONSET_HOP_S``.

    Each band's power is taken in dB over that band's own noise floor, so stationary sound (mains
    hum, rumble, fan or room noise) sits at about 0 dB whatever its level, and only a change counts.
    The flux at hop t is the mean over bands of the positive rise from half a window earlier to t,
    which peaks when an attack reaches the centre of the analysis window, i.e. at the onset.

    Args:
        mono: (n,) samples in [-1, 1], sample i at i / rate s.
        rate: sample rate [Hz].

    Returns:
        ((n_hops,) flux [dB, mean over bands] with hop t centred at t * hop_s, hops per second).

    Raises:
        SignalError: the clip is shorter than ``_MIN_DURATION_S`` or its rate is too low for any band.
    """
    rate = require_positive(rate, "audio rate", "Hz")
    if len(mono) < _MIN_DURATION_S * rate:
        raise SignalError(
            f"audio is too short: {len(mono)} samples at {rate:g} Hz, needs >= {_MIN_DURATION_S:g} s"
        )
    hop = max(1, int(round(_ONSET_HOP_S * rate)))
    window = max(4, int(round(_ONSET_WINDOW_S * rate)))
    band_of_bin = _band_of_bin(window, rate)
    n_bands = int(band_of_bin.max()) + 1
    if n_bands < 1:
        raise SignalError(f"audio rate {rate:g} Hz is too low to analyse sound above {_BAND_LOW_HZ:g} Hz")

    padded = np.pad(mono, (window // 2, window // 2), mode="reflect")
    n_hops = 1 + (len(padded) - window) // hop
    frames = np.lib.stride_tricks.sliding_window_view(padded, window)[::hop][:n_hops]
    spectrum = np.abs(np.fft.rfft(frames * np.hanning(window), axis=1)) ** 2
    band_power = spectrum @ (band_of_bin[:, None] == np.arange(n_bands)[None, :]).astype(np.float64)

    floors = np.percentile(band_power, _BAND_FLOOR_PERCENTILE, axis=0) + _POWER_FLOOR
    level = 10.0 * np.log10(1.0 + band_power / floors)
    lag = max(1, int(round(window / 2 / hop)))
    rise = np.zeros_like(level)
    rise[lag:] = np.maximum(level[lag:] - level[:-lag], 0.0)
    return rise.mean(axis=1), rate / hop


def _band_of_bin(window: int, rate: float) -> np.ndarray:
    """(window // 2 + 1,) band index of each FFT bin, -1 outside the bands.

    Third-octave bands are merged upwards until each holds ``_MIN_BINS_PER_BAND`` bins; a narrow
    remainder at the top joins the band below it.
    """
    bin_hz = np.fft.rfftfreq(window, 1.0 / rate)
    high = min(_BAND_HIGH_HZ, 0.95 * rate / 2.0)
    band = np.full(len(bin_hz), -1)
    if high <= _BAND_LOW_HZ:
        return band
    third_octave = np.floor(np.log2(np.maximum(bin_hz, 1e-9) / _BAND_LOW_HZ) * _BANDS_PER_OCTAVE)
    inside = np.flatnonzero((bin_hz >= _BAND_LOW_HZ) & (bin_hz < high))
    current, count = 0, 0
    for position, index in enumerate(inside):
        new_third = position > 0 and third_octave[index] != third_octave[inside[position - 1]]
        if count >= _MIN_BINS_PER_BAND and new_third:
            current, count = current + 1, 0
        band[index] = current
        count += 1
    if 0 < count < _MIN_BINS_PER_BAND and current > 0:
        band[band == current] = current - 1
    return band
