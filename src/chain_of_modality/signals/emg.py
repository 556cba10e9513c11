"""Surface-EMG processing: per-channel linear envelope and its rise above each channel's noise floor."""

from __future__ import annotations

import numpy as np

from chain_of_modality.errors import SignalError
from chain_of_modality.signals._clock import require_finite, require_positive

# High-pass corner [Hz] before rectifying (SENIAM / De Luca 2010 recommend 10-20 Hz for surface
# EMG): removes each channel's DC offset, electrode drift and movement artefacts, which all lie
# below it, while the motor-unit potentials (20-500 Hz) pass.
_HIGHPASS_HZ = 20.0
# Low-pass corner [Hz] of the linear envelope: muscle force follows EMG like a low-pass of a few Hz
# (the twitch dynamics), so this keeps what force does and smooths the stochastic EMG carrier.
_ENVELOPE_LOWPASS_HZ = 4.0
# Electrode pops, cable knocks and motion artefacts are spikes of one or a few samples, far above
# the EMG. Before filtering (whose ringing would spread them), a sample further than _SPIKE_MADS
# robust spreads from the running median over _SPIKE_SPAN_S [s] around it is replaced by that
# median (a Hampel filter: the spread is local, so the dense EMG of a contraction passes); then a
# running median of the rectified signal over the same span removes what is left, while it only
# rescales the dense EMG carrier (uniformly, so the ratio to the noise floor below is unchanged).
_SPIKE_SPAN_S = 0.05
_SPIKE_MADS = 6.0
# Butterworth order of each filter; run forward and backward (zero phase, so onsets are not delayed).
_FILTER_ORDER = 2
# The lowest rate [Hz] at which the high-pass is meaningful (its corner well under Nyquist).
_MIN_RATE_HZ = 2.5 * _HIGHPASS_HZ
# Shortest recording [s]: the envelope and its noise floor need a few of the low-pass's time constants.
_MIN_DURATION_S = 1.0
# A channel's noise floor is this low percentile of its envelope: the level when the muscle under
# the electrode is quiet. It needs only 5 % of the recording at rest, anywhere in it.
_FLOOR_PERCENTILE = 5.0
# A channel's floor is at least this share of the median channel floor, so that a dead or
# extremely quiet electrode cannot turn its quantisation steps into huge ratios, and at least this
# share of the largest envelope (60 dB, more than any surface EMG spans).
_MIN_FLOOR_SHARE = 0.1
_MIN_FLOOR_OF_MAX = 1e-3


def emg_envelope(samples: np.ndarray, rate: float) -> np.ndarray:
    """Linear envelope of each EMG channel: high-passed, rectified, despiked, low-passed (zero phase).

    Args:
        samples: (n_samples, n_channels) raw EMG in any unit (Myo: signed bytes), sample i at i / rate s.
        rate: sample rate [Hz], at least ``_MIN_RATE_HZ``.

    Returns:
        (n_samples, n_channels) float64 envelope >= 0, in the unit of ``samples``.

    Raises:
        SignalError: wrong shape, too few samples, NaN/infinite samples, too low a rate, or every
            channel flat.
    """
    from scipy import ndimage, signal

    raw = _checked_samples(samples, rate)
    span = 2 * int(round(_SPIKE_SPAN_S * rate / 2)) + 1
    raw = _despiked(raw, span)
    highpass = signal.butter(_FILTER_ORDER, _HIGHPASS_HZ, btype="highpass", fs=rate, output="sos")
    lowpass = signal.butter(_FILTER_ORDER, _ENVELOPE_LOWPASS_HZ, btype="lowpass", fs=rate, output="sos")
    rectified = np.abs(signal.sosfiltfilt(highpass, raw, axis=0))
    rectified = ndimage.median_filter(rectified, size=(span, 1), mode="nearest")
    envelope = np.maximum(signal.sosfiltfilt(lowpass, rectified, axis=0), 0.0)
    if not envelope.any():
        raise SignalError("EMG is flat on every channel (no activity at all): check the sensor and its file")
    return envelope


def _despiked(raw: np.ndarray, span: int) -> np.ndarray:
    """``raw`` with the samples far out of their running median's spread replaced by that median."""
    from scipy import ndimage

    median = ndimage.median_filter(raw, size=(span, 1), mode="nearest")
    deviation = np.abs(raw - median)
    spread = 1.4826 * ndimage.median_filter(deviation, size=(span, 1), mode="nearest")
    return np.where(deviation > _SPIKE_MADS * spread + 1e-9, median, raw)


def emg_activation(samples: np.ndarray, rate: float, floors: np.ndarray | None = None) -> np.ndarray:
    """Muscle activation per sample: the mean rise of the channels' envelopes over their noise floors.

    Each channel's envelope is divided by that channel's noise floor (a low percentile of it), so the
    activation is a signal-to-noise ratio: 0 at rest, 10 when the channels stand ten floors above
    their floors on average. This makes it independent of electrode gain, skin contact and the
    person, and keeps a channel that is busy at rest (a muscle holding the resting posture, which
    relaxes in a grip) from masking the muscles that do the work, as a sum of raw envelopes would.

    The paper takes the maximum over channels; the mean is used here because it averages the
    muscles under the ring, whose shares of a held force wobble independently: the maximum follows
    whichever muscle is up. On the synthetic armband (medium noise, 60 demos of each of the five
    EMG tasks) the mean finds the exact contraction count in 300 of 300 demos against 291 for the
    maximum, and misreads the tier of 10 of 878 contractions against 34 of 850; on the real Myo
    recordings of the development set (40 files, no calibration) it counts exactly in 31 against 29.

    Args:
        samples: (n_samples, n_channels) raw EMG, sample i at i / rate s.
        rate: sample rate [Hz].
        floors: (n_channels,) noise floors to divide by, from :func:`noise_floors` of another
            recording of the same session (a calibration is then in the demo's unit); None: this
            recording's own.

    Returns:
        (n_samples,) float64 activation >= 0 [multiples of the noise floor], mean over channels.

    Raises:
        SignalError: as :func:`emg_envelope`, or ``floors`` of another channel count.
    """
    envelope = emg_envelope(samples, rate)
    if floors is None:
        floors = _floors_of(envelope)
    elif np.shape(floors) != (envelope.shape[1],):
        raise SignalError(
            f"{np.size(floors)} noise floors for EMG of {envelope.shape[1]} channels: "
            "take the floors of a recording of the same armband"
        )
    return np.maximum(envelope / floors - 1.0, 0.0).mean(axis=1)


def noise_floors(samples: np.ndarray, rate: float) -> np.ndarray:
    """(n_channels,) each channel's noise floor in the unit of ``samples``: its envelope at rest.

    Raises:
        SignalError: as :func:`emg_envelope`.
    """
    return _floors_of(emg_envelope(samples, rate))


def _floors_of(envelope: np.ndarray) -> np.ndarray:
    floors = np.percentile(envelope, _FLOOR_PERCENTILE, axis=0)
    floors = np.maximum(floors, _MIN_FLOOR_SHARE * np.median(floors))
    return np.maximum(floors, _MIN_FLOOR_OF_MAX * envelope.max())


def _checked_samples(samples: np.ndarray, rate: float) -> np.ndarray:
    """``samples`` as a float64 (n_samples, n_channels) array after checking shape, values and rate."""
    rate = require_positive(rate, "EMG rate", "Hz")
    try:
        raw = np.asarray(samples, dtype=np.float64)
    except (TypeError, ValueError):
        raise SignalError("EMG samples must be numbers in an (n_samples, n_channels) array") from None
    if raw.ndim != 2 or raw.shape[1] < 1:
        raise SignalError(
            f"EMG samples must be a 2-D array (n_samples, n_channels), got shape {raw.shape}; "
            "a single channel is samples[:, None]"
        )
    if raw.shape[1] > raw.shape[0]:
        raise SignalError(
            f"EMG samples of shape {raw.shape} have more channels than samples: pass (n_samples, "
            "n_channels), e.g. samples.T"
        )
    if rate < _MIN_RATE_HZ:
        raise SignalError(
            f"EMG rate {rate:g} Hz is too low for surface EMG (needs >= {_MIN_RATE_HZ:g} Hz; Myo: 200 Hz)"
        )
    duration_s = raw.shape[0] / rate
    if duration_s < _MIN_DURATION_S:
        raise SignalError(
            f"EMG is too short: {raw.shape[0]} samples at {rate:g} Hz = {duration_s:.2f} s, "
            f"needs >= {_MIN_DURATION_S:g} s"
        )
    require_finite(raw, "EMG")
    return raw


PRIOR_FULL_SCALE = 10.0
"""Activation [noise floors] that a firm fist holds on the Myo armband: full force without calibration.

The median plateau (10.1) of the 18 fists of the development sessions (10000-1, 10000-2, 12345-1;
quartiles 8.4-15.8):
``benchmarks/emg_events.py --prior`` fits it."""

HELD_S = 0.5
"""A force counts as held when it lasts this long [s]: longer than a contraction's onset burst."""

# A contraction's level is the highest mean of its activation over LEVEL_WINDOW_S, from SETTLE_S
# after it starts (the onset burst of a quick contraction overshoots by about a third and fades
# within ~0.3 s) to RELEASE_S before it ends (where the force falls). A mean over a second
# averages the slow wobble of each muscle's share, which the highest 0.5 s running median follows
# (on the synthetic armband, tier errors over 878 contractions fell from 21 to 10); taking the
# highest window keeps a long grip that fades (a real 5 s fist) at the force it was made with. A
# calibration squeeze is read by the mean over its whole plateau.
SETTLE_S = 0.3
RELEASE_S = 0.1
LEVEL_WINDOW_S = 1.0
# A contraction too short to keep this much [s] between the two is averaged whole.
_MIN_PLATEAU_S = 0.2


def held_level(values: np.ndarray, rate: float) -> np.ndarray:
    """(n,) running median of ``values`` over ``HELD_S``: the level held, without onset bursts."""
    from scipy.ndimage import median_filter

    size = max(1, int(round(HELD_S * rate))) | 1
    return median_filter(np.asarray(values, dtype=np.float64), size=size, mode="nearest")


def plateau_level(values: np.ndarray, rate: float, window_s: float | None = LEVEL_WINDOW_S) -> float:
    """One contraction's level from its ``values`` (sampled at ``rate``): see ``LEVEL_WINDOW_S``.

    ``window_s`` None: the mean over the whole plateau (a calibration squeeze's).
    """
    values = np.asarray(values, dtype=np.float64)
    start, end = round(SETTLE_S * rate), len(values) - round(RELEASE_S * rate)
    if end - start < max(1, round(_MIN_PLATEAU_S * rate)):
        return float(values.mean())
    plateau = values[start:end]
    return float(plateau.mean() if window_s is None else window_means(plateau, rate, window_s).max())


def window_means(values: np.ndarray, rate: float, window_s: float = LEVEL_WINDOW_S) -> np.ndarray:
    """Means of ``values`` (sampled at ``rate``) over each ``window_s`` window; the whole if shorter."""
    values = np.asarray(values, dtype=np.float64)
    window = min(len(values), max(1, round(window_s * rate)))
    sums = np.cumsum(np.concatenate([[0.0], values]))
    return (sums[window:] - sums[:-window]) / window
