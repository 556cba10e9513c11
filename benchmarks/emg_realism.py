"""Synthetic Myo EMG against the real recordings: the same figures, side by side.

Real: the fist (7.txt) and rest-only (0.txt) recordings in ``tests/data/myo-emg``. Synthetic: the
same protocol (six 5 s fists, and 60 s at rest) through :func:`chain_of_modality.synth.emg.synthesize_emg`
for several wearers at medium noise. Each row gives the real recordings' range (their own spread
between people and sessions) and the synthetic wearers' median and range, and whether the synthetic
median lies inside the real range:

- rest level and noise floor per channel [LSB]: median over channels of the envelope at rest and of
  its 5th percentile (the floor the activation is measured in), and the spread between channels;
- firm grip: the activation a fist holds [noise floors], and 20 log10 of contraction over rest RMS;
- amplitude distribution: 50th, 95th and 99th percentiles of |sample - channel mean| [LSB];
- spectrum: shares of power in 0-20, 20-50 and 50-100 Hz;
- channel cross-correlation: median correlation of neighbouring electrodes' envelopes;
- onset rise time (10-90 %) and onset overshoot;
- detection (``benchmarks/emg_events.py``'s detector): exact counts of the six fists, median onset
  error, and events found in the rest-only recordings.

    .venv/bin/python benchmarks/emg_realism.py [--wearers 8] [--noise medium]
"""

from __future__ import annotations

import argparse
import math
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy import signal

from chain_of_modality.demo.emg import read_emg_csv
from chain_of_modality.signals import detect_force_events, emg_force
from chain_of_modality.signals.emg import emg_activation, emg_envelope, noise_floors, plateau_level
from chain_of_modality.synth.emg import (
    MYO_RATE,
    emg_statistics,
    fist_protocol_effort,
    rest_protocol_effort,
    synthesize_emg,
)

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "myo-emg"
FPS = 30.0
CHANNELS = 8
BANDS_HZ = ((0.0, 20.0), (20.0, 50.0), (50.0, 100.0))
FIST_ONSETS_S = tuple(5.0 + 10.0 * k for k in range(6))  # the protocol's cues
HOLD_S = 5.0


def read_myo(path: Path) -> np.ndarray:
    """(n, 8) raw EMG of a Myo file."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_emg_csv(path, channels=CHANNELS, rate=MYO_RATE).samples


def fist_figures(samples: np.ndarray) -> dict[str, float]:
    """The figures of one fist recording (six fists cued at ``FIST_ONSETS_S``)."""
    envelope = emg_envelope(samples, MYO_RATE)
    floors = noise_floors(samples, MYO_RATE)
    activation = emg_activation(samples, MYO_RATE)
    cue = (np.arange(len(samples)) / MYO_RATE) % 10.0
    rest = (cue > 1.5) & (cue < 4.5)  # well inside the rests
    held = [
        plateau_level(activation[round(t * MYO_RATE) : round((t + HOLD_S) * MYO_RATE)], MYO_RATE)
        for t in FIST_ONSETS_S
    ]
    centred = np.abs(samples - samples.mean(axis=0))
    frequencies, power = signal.welch(samples - samples.mean(axis=0), fs=MYO_RATE, nperseg=256, axis=0)
    power = power.mean(axis=1)
    shares = [power[(frequencies >= a) & (frequencies < b)].sum() / power.sum() for a, b in BANDS_HZ]
    neighbours = [np.corrcoef(envelope[:, c], envelope[:, (c + 1) % CHANNELS])[0, 1] for c in range(CHANNELS)]
    stats = emg_statistics(samples, MYO_RATE)
    events = detect_force_events(emg_force(samples, MYO_RATE, FPS))
    starts = np.array([e.start for e in events])
    errors = [np.min(np.abs(starts - t)) for t in FIST_ONSETS_S] if len(starts) else [math.inf]
    rest_level = np.median(envelope[rest], axis=0)
    return {
        "rest level [LSB]": float(np.median(rest_level)),
        "rest level, max/min channel": float(rest_level.max() / rest_level.min()),
        "noise floor [LSB]": float(np.median(floors)),
        "noise floor, max/min channel": float(floors.max() / floors.min()),
        "fist held [noise floors]": float(np.median(held)),
        "fist over rest [dB]": stats.contraction_to_rest_db,
        "|amplitude| p50 [LSB]": float(np.percentile(centred, 50)),
        "|amplitude| p95 [LSB]": float(np.percentile(centred, 95)),
        "|amplitude| p99 [LSB]": float(np.percentile(centred, 99)),
        "power 0-20 Hz": shares[0],
        "power 20-50 Hz": shares[1],
        "power 50-100 Hz": shares[2],
        "neighbour envelope corr.": float(np.median(neighbours)),
        "onset rise time [s]": stats.rise_time_s,
        "onset overshoot": stats.onset_overshoot,
        "fists counted (of 6)": float(len(events)),
        "onset error [s]": float(np.median(errors)),
    }


def rest_figures(samples: np.ndarray) -> dict[str, float]:
    """The figures of one rest-only recording."""
    envelope = emg_envelope(samples, MYO_RATE)
    activation = emg_activation(samples, MYO_RATE)
    return {
        "rest-only: level [LSB]": float(np.median(envelope)),
        "rest-only: p99 activation [floors]": float(np.percentile(activation, 99)),
        "rest-only: events": float(len(detect_force_events(emg_force(samples, MYO_RATE, FPS)))),
    }


def table(real: list[dict[str, float]], synthetic: list[dict[str, float]]) -> list[str]:
    """Rows: figure, real range, synthetic median and range, whether the median is in the real range."""
    rows = [f"{'figure':<36}{'real (range)':>22}{'synthetic median (range)':>34}  in range"]
    for name in real[0]:
        r = [f[name] for f in real]
        s = [f[name] for f in synthetic]
        median = float(np.median(s))
        inside = min(r) <= median <= max(r)
        rows.append(
            f"{name:<36}{f'{min(r):.3g} .. {max(r):.3g}':>22}"
            f"{f'{median:.3g} ({min(s):.3g} .. {max(s):.3g})':>34}  {'yes' if inside else 'NO'}"
        )
    return rows


def synthetic_figures(
    effort: Callable[[np.random.Generator], np.ndarray], figures, wearers: int, noise: str
) -> list[dict[str, float]]:
    """``figures`` of ``wearers`` synthetic recordings of the ``effort`` protocol."""
    results = []
    for seed in range(wearers):
        rng = np.random.default_rng(seed)
        results.append(figures(synthesize_emg(effort(rng), rng=rng, noise=noise)))
    return results


def main() -> None:
    """Print the realism table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wearers", type=int, default=8, help="synthetic wearers (seeds)")
    parser.add_argument("--noise", default="medium", help="synthetic noise level: low, medium, high")
    args = parser.parse_args()
    fists = sorted(DATA.glob("*/7.txt"))
    rests = sorted(DATA.glob("*/0.txt"))
    print(f"real: {len(fists)} fist and {len(rests)} rest-only recordings from {DATA}")
    print(f"synthetic: {args.wearers} wearers at {args.noise} noise, same protocol\n")
    rows = table(
        [fist_figures(read_myo(p)) for p in fists],
        synthetic_figures(fist_protocol_effort, fist_figures, args.wearers, args.noise),
    )
    rows += table(
        [rest_figures(read_myo(p)) for p in rests],
        synthetic_figures(lambda _: rest_protocol_effort(), rest_figures, args.wearers, args.noise),
    )[1:]
    print("\n".join(rows))


if __name__ == "__main__":
    main()
