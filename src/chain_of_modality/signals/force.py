"""Force signal on the video's frame clock, from EMG (muscle activity) or audio (loudness)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from chain_of_modality.errors import SignalError
from chain_of_modality.signals import audio as _audio
from chain_of_modality.signals import emg as _emg
from chain_of_modality.signals._clock import frame_count, require_positive
from chain_of_modality.signals._span import true_runs

ForceKind = Literal["emg", "audio"]
FORCE_KINDS: tuple[ForceKind, ...] = ("emg", "audio")

# A recording's strongest held level is the level that only the strongest 1 % of frames exceed (a
# robust maximum, immune to a few artefact frames), the level being the running mean over
# LEVEL_WINDOW_S that a contraction's tier is read by.
_ROBUST_MAX_PERCENTILE = 99.0
# Full force is the mean activation over the plateau of a calibration squeeze: its longest run
# above _SQUEEZE_SHARE of its strongest held level, without the onset burst and release.
_SQUEEZE_SHARE = 0.5
# A maximal squeeze holds at least this many noise floors even on a noisy armband (the synthetic
# one at high noise: 4.1 or more in 300 squeezes), while rest holds 1-3.4 (the real recordings);
# less means the calibration recording holds no real contraction.
_MIN_CALIBRATION = 3.0
# Audio: the loudest moment is force 1 and DEFAULT_DB_RANGE dB under it is force 0, linear in dB, so
# each tier (light < 0.34 <= medium < 0.67 <= firm) is a 7 dB band: firm hits lie within 7 dB of the
# loudest, medium ones 7-14 dB under it, light ones more than 14 dB under it. Hit sound grows steeply
# with hit force (peak pressure ~ force**1.7 for a stick or fingertip on a drum head: Hertz contact),
# so force 30 vs 90 is ~16 dB: a soft hit 15-20 dB under a loud one reads light, the loud one firm.
DEFAULT_DB_RANGE = 21.0
# Sound under this level [dBFS] is silence (force 0) whatever the clip's loudest moment, so that
# digital silence or a muted microphone is not stretched to full force.
_SILENCE_DBFS = -90.0


@dataclass(frozen=True)
class OnsetEnvelope:
    """Sound envelopes at a hop much finer than the video frames, which hit detection needs.

    Attributes:
        rate: hops per second [Hz]; hop t is at t / rate seconds on the video clock.
        strength: (n_hops,) spectral flux >= 0 [dB, mean rise over frequency bands].
        level_db: (n_hops,) loudness over a 32 ms window centred on each hop, in dB relative to the
            level that means force 1 (the clip's loudest moment).
        db_range: dB under the loudest moment that map to force 0 (as in ``ForceSignal.values``).
    """

    rate: float
    strength: np.ndarray
    level_db: np.ndarray
    db_range: float = DEFAULT_DB_RANGE

    def force_of(self, level_db: np.ndarray | float) -> np.ndarray:
        """Map loudness [dB re. the loudest moment] to force in [0, 1], as the frame values are."""
        return np.clip(1.0 + np.asarray(level_db, dtype=np.float64) / self.db_range, 0.0, 1.0)


@dataclass(frozen=True)
class ForceSignal:
    """One force value per video frame, normalised to 0..1.

    Attributes:
        values: (n_frames,) float64 in [0, 1]; frame k is at time k / fps seconds.
        fps: frame rate of the video clock [Hz].
        kind: which sensor the force comes from.
        onsets: audio only: fine-hop onset strength and loudness for hit detection; None otherwise
            (hits are then found on the frame values alone, less precisely).
        full_scale: EMG only: the activation [noise floors] that force 1 means, so that contractions
            are judged in the device's noise floors; None: a force from no sensor (see
            :data:`~chain_of_modality.signals.contractions.NOISE_FREE_FULL_SCALE`).
        calibrated: EMG only: whether full force comes from a calibration recording (a maximal
            squeeze: tiers are fractions of it) or, False, from the armband's prior (what a firm fist
            reaches: tiers are estimates).
    """

    values: np.ndarray
    fps: float
    kind: ForceKind
    onsets: OnsetEnvelope | None = None
    full_scale: float | None = None
    calibrated: bool = True

    def __post_init__(self) -> None:
        values = np.asarray(self.values, dtype=np.float64)
        if values.ndim != 1 or len(values) == 0:
            raise SignalError(f"ForceSignal values must be a non-empty (n_frames,) array, got {values.shape}")
        if not np.isfinite(values).all() or values.min() < 0.0 or values.max() > 1.0:
            raise SignalError("ForceSignal values must be finite and in [0, 1]: clip or normalise them")
        if self.kind not in FORCE_KINDS:
            raise SignalError(f"ForceSignal kind must be one of {FORCE_KINDS}, got {self.kind!r}")
        object.__setattr__(self, "fps", require_positive(self.fps, "ForceSignal fps", "Hz"))
        if self.full_scale is not None:
            full_scale = require_positive(self.full_scale, "EMG full scale", "floors")
            object.__setattr__(self, "full_scale", full_scale)
        object.__setattr__(self, "values", values)

    @property
    def scale_note(self) -> str:
        """What force 1 means, for reports: ``calibrated`` or ``uncalibrated (...)``; audio: ``relative``."""
        if self.kind == "audio":
            return "relative: 1 is the loudest moment"
        if self.calibrated:
            return "calibrated: 1 is the maximal squeeze of the calibration recording"
        prior = f"what a firm fist holds on the Myo armband ({_emg.PRIOR_FULL_SCALE:.3g} noise floors)"
        if self.full_scale is not None and self.full_scale > _emg.PRIOR_FULL_SCALE:
            full = f"this recording's strongest hold ({self.full_scale:.3g} noise floors), more than {prior}"
        else:
            full = prior
        return f"uncalibrated: 1 is {full}; tiers are estimates"

    @property
    def times(self) -> np.ndarray:
        """(n_frames,) frame times [s]."""
        return np.arange(len(self.values)) / self.fps


def emg_force(
    samples: np.ndarray,
    rate: float,
    fps: float,
    n_frames: int | None = None,
    scale: float | None = None,
) -> ForceSignal:
    """Force from raw multi-channel EMG, as in the paper, on the video's frame clock.

    Per channel: high-pass (DC offset, drift and movement artefacts out), rectify, low-pass envelope,
    divided by the channel's noise floor; then the mean over channels (the paper takes the
    maximum: see :func:`chain_of_modality.signals.emg.emg_activation` for why), sampled at each
    frame (frame k at k / fps s; EMG sample 0 is at 0 s) and normalised to 0..1.

    Normalisation: with ``scale`` (a calibration: the activation held in a maximal squeeze,
    :func:`emg_full_scale`), force = activation / scale, so tiers mean fractions of full force; onset
    bursts over it are clipped at 1. Without, full force is the armband's prior,
    :data:`~chain_of_modality.signals.emg.PRIOR_FULL_SCALE` noise floors (what a firm fist holds on
    the Myo), and the signal is marked uncalibrated: a demo of gentle grasps reads light or medium
    instead of having its strongest grasp stretched to full force. Only a recording that holds more
    than the prior (the robust maximum of its one-second running mean) is read relative to that
    maximum, so that its strongest grasps, harder than a firm fist, read firm and are not clipped.

    Args:
        samples: (n_samples, n_channels) raw EMG, any unit (Myo: 8 signed-byte channels at ~200 Hz).
        rate: EMG sample rate [Hz].
        fps: video frame rate [Hz].
        n_frames: the video's frame count; None for as many frames as the EMG covers.
        scale: activation meaning full force [multiples of the noise floor], e.g.
            :func:`emg_full_scale` of a maximum-voluntary-contraction recording of the same session.

    Returns:
        ForceSignal of kind ``"emg"``, one value per frame in [0, 1], with its ``full_scale`` and
        whether it is ``calibrated``.

    Raises:
        SignalError: NaN/inf samples, wrong shape, too short, too low a rate, flat EMG, bad ``fps``,
            ``n_frames`` or ``scale``.
    """
    fps = require_positive(fps, "fps", "Hz")
    activation = _emg.emg_activation(samples, rate)
    rate = float(rate)
    duration_s = (len(activation) - 1) / rate
    frames = frame_count(duration_s, fps, n_frames)
    per_frame = np.interp(np.arange(frames) / fps, np.arange(len(activation)) / rate, activation)
    if scale is None:
        held = _emg.window_means(per_frame, fps)
        full = max(float(np.percentile(held, _ROBUST_MAX_PERCENTILE)), _emg.PRIOR_FULL_SCALE)
    else:
        full = require_positive(scale, "EMG scale", "noise floors")
    return ForceSignal(
        np.clip(per_frame / full, 0.0, 1.0), fps, "emg", full_scale=full, calibrated=scale is not None
    )


def emg_full_scale(samples: np.ndarray, rate: float, reference: np.ndarray | None = None) -> float:
    """Calibration for :func:`emg_force`: the activation a maximal squeeze holds, over its plateau.

    Record a maximum voluntary contraction (squeeze as hard as possible for a few seconds, with rest
    before and after) and pass the result as ``scale`` when computing the force of the demo.

    Args:
        samples: (n_samples, n_channels) raw EMG of the calibration recording.
        rate: sample rate [Hz].
        reference: (m, n_channels) raw EMG of the demo it calibrates, recorded with the same armband
            at the same rate: the scale is then in the demo's unit, its noise floors. Pass it: the
            floors of two recordings differ with the rest activity under each electrode (and a
            squeeze's lingering after-activity lifts the calibration's own), which misreads the
            forces of a synthetic session by a share they all have in common.

    Returns:
        Activation meaning full force [multiples of the noise floor].

    Raises:
        SignalError: as :func:`emg_force`, or the recording holds no contraction at all.
    """
    floors = None if reference is None else _emg.noise_floors(reference, rate)
    activation = _emg.emg_activation(samples, rate, floors)
    held = _emg.held_level(activation, rate)
    strongest = float(np.percentile(held, _ROBUST_MAX_PERCENTILE))
    if strongest < _MIN_CALIBRATION:
        raise SignalError(
            f"calibration EMG holds at most {strongest:.1f} noise floors, under the {_MIN_CALIBRATION:g} of "
            "any real maximal contraction: record a hard squeeze with rest before and after"
        )
    start, end = max(true_runs(held >= _SQUEEZE_SHARE * strongest), key=lambda run: run[1] - run[0])
    return _emg.plateau_level(activation[start:end], rate, window_s=None)


def audio_force(
    samples: np.ndarray,
    rate: float,
    fps: float,
    n_frames: int | None = None,
    db_range: float = DEFAULT_DB_RANGE,
) -> ForceSignal:
    """Force from sound: loudness per video frame, plus the onset envelopes that hit detection needs.

    Loudness of frame k is the RMS over a frame-length window centred on k / fps s, in dB; the clip's
    loudest moment maps to 1 and ``db_range`` dB under it to 0 (linear in dB between); sound under
    ``_SILENCE_DBFS`` is 0 in any case.

    Args:
        samples: (n,) or (n, n_channels) sound, int PCM or float in [-1, 1]; sample 0 at 0 s.
        rate: sample rate [Hz].
        fps: video frame rate [Hz].
        n_frames: the video's frame count; None for as many frames as the sound covers.
        db_range: loudness range [dB] mapped onto 0..1 (default ``DEFAULT_DB_RANGE``).

    Returns:
        ForceSignal of kind ``"audio"`` with ``onsets`` set.

    Raises:
        SignalError: NaN/inf, wrong shape, empty or too short sound, bad ``rate``, ``fps``,
            ``n_frames`` or ``db_range``.
    """
    fps = require_positive(fps, "fps", "Hz")
    rate = require_positive(rate, "audio rate", "Hz")
    db_range = require_positive(db_range, "db_range", "dB")
    mono = _audio.as_mono(samples)
    strength, onset_rate = _audio.onset_strength(mono, rate)
    frames = frame_count((len(mono) - 1) / rate, fps, n_frames)
    frame_db = _audio.window_level_db(mono, rate, np.arange(frames) / fps, 1.0 / fps)
    hop_db = _audio.window_level_db(
        mono, rate, np.arange(len(strength)) / onset_rate, _audio.HIT_LEVEL_WINDOW_S
    )
    loudest = max(float(frame_db.max()), float(hop_db.max()))
    reference = max(loudest, _SILENCE_DBFS + db_range)
    onsets = OnsetEnvelope(onset_rate, strength, hop_db - reference, db_range)
    return ForceSignal(onsets.force_of(frame_db - reference), fps, "audio", onsets)
