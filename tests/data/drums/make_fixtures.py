"""Regenerate the drum test recordings in this folder from real sampled drum hits.

Needs Debian's ``hydrogen-drumkits`` package (``apt-get install hydrogen-drumkits``), whose
Colombo Acoustic Drumkit (C) 2006 Marcos Guglielmetti, GPL-2+ with a composition exception, holds
real recordings of an acoustic kit. Each beat places hits of those samples at known times, loud ones
near -12 dBFS and soft ones 15-20 dB under them, some closer together (130-150 ms) than a hit's ring
lasts, and mixes mains hum, rumble and room noise under everything. A soft hit never follows a louder
one on the same drum within its ring (a snare rings at -13 to -19 dB 120-250 ms after the stroke, a
tom for a second): there it is masked, and its own loudness cannot be told from the ring's. Each
hit's truth records ``over_mix_db``, the level of its first 30 ms over everything else sounding then
(broadband; a hit in other bands than the ring can be audible below 0 dB). Writes 16 kHz mono 16-bit WAVs and
``beats.json`` with the true onset time and loud/soft label of every hit.

Run from the repository root: ``.venv/bin/python tests/data/drums/make_fixtures.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import av
import numpy as np
from scipy import io, signal

KIT = Path("/usr/share/hydrogen/data/drumkits/ColomboAcousticDrumkit")
OUT = Path(__file__).resolve().parent
RATE = 16000
SEED = 20240607
LOUD_DBFS = -12.0  # peak 10 ms RMS of a loud hit
SOFT_UNDER_DB = (15.0, 20.0)  # a soft hit is this much under a loud one (drawn uniformly)
LOUD_JITTER_DB = 3.0  # loud hits vary by up to this much under LOUD_DBFS
ONSET_FRACTION = 0.1  # a sample's attack starts where |x| first reaches 10 % of its peak

SAMPLES = {
    "snare": "snare-opaque-normal-mic-normal_shot2.flac",
    "snare2": "snare-opaque-normal-mic-normal_shot3.flac",
    "rimshot": "snare-opaque-normal-mic-rimshot6.flac",
    "tom_hi": "tom-hi-1.flac",
    "tom_mid": "tom-mid-1.flac",
    "tom_low": "tom-low-1.flac",
    "kick": "bassdrum-4mics-br-stereo-normal3.flac",
}

# (time [s], sample, "L" loud or "s" soft) per beat; the noise levels are dBFS RMS.
BEATS = {
    "snare_accents": {  # accents and ghost notes on an eighth-note grid of 0.22 s
        "duration": 4.0,
        "noise": {"hum": -42.0, "rumble": -44.0, "room": -52.0},
        "hits": [
            (0.30, "snare", "L"),
            (0.74, "snare", "s"),
            (0.96, "snare2", "s"),
            (1.18, "snare", "L"),
            (1.62, "snare2", "s"),
            (1.84, "snare", "s"),
            (2.06, "rimshot", "L"),
            (2.50, "snare", "s"),
            (2.72, "snare2", "s"),
            (2.94, "snare", "L"),
            (3.38, "snare2", "s"),
            (3.60, "snare", "s"),
        ],
    },
    "fast_roll": {  # strokes 130-150 ms apart, each on the ring of the one before
        "duration": 3.5,
        "noise": {"hum": -40.0, "rumble": -42.0, "room": -50.0},
        "hits": [
            (0.30, "snare", "s"),
            (0.44, "snare2", "s"),
            (0.58, "snare", "s"),
            (0.72, "snare2", "s"),
            (1.20, "snare", "L"),
            (1.33, "snare2", "L"),
            (1.46, "snare", "L"),
            (1.59, "snare2", "L"),
            (2.40, "snare", "s"),
            (2.54, "snare2", "L"),
            (2.90, "tom_hi", "L"),
            (3.05, "tom_hi", "L"),
            (3.20, "tom_mid", "L"),
        ],
    },
    "toms_kick": {  # toms ring for a second: soft hits come before the loud toms
        "duration": 4.0,
        "noise": {"hum": -38.0, "rumble": -40.0, "room": -46.0},
        "hits": [
            (0.35, "kick", "L"),
            (0.80, "tom_hi", "s"),
            (1.05, "tom_mid", "s"),
            (1.50, "kick", "s"),
            (1.80, "tom_low", "L"),
            (2.25, "tom_hi", "L"),
            (2.40, "tom_mid", "L"),
            (2.80, "kick", "L"),
            (3.10, "tom_low", "L"),
            (3.60, "kick", "L"),
        ],
    },
    "hum_noise_only": {
        "duration": 4.0,
        "noise": {"hum": -34.0, "rumble": -36.0, "room": -44.0, "fan_swell": -38.0},
        "hits": [],
    },
}


def read_sample(name: str) -> np.ndarray:
    """A kit sample as 16 kHz mono float64, cut to start 5 ms before its attack."""
    with av.open(str(KIT / SAMPLES[name])) as container:
        stream = container.streams.audio[0]
        rate = stream.rate
        chunks = [frame.to_ndarray() for frame in container.decode(stream)]
    pcm = np.concatenate(chunks, axis=1).astype(np.float64) / 32768.0
    mono = signal.resample_poly(pcm.mean(axis=0), RATE, rate)
    attack = int(np.argmax(np.abs(mono) >= ONSET_FRACTION * np.abs(mono).max()))
    return mono[max(0, attack - int(0.005 * RATE)) :]


def peak_level_db(x: np.ndarray) -> float:
    """Peak of the 10 ms RMS level [dBFS]."""
    window = int(0.01 * RATE)
    mean_square = np.convolve(x * x, np.ones(window) / window, mode="same")
    return 10.0 * np.log10(mean_square.max())


def noise(kind: str, level_dbfs: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """Background sound scaled to ``level_dbfs`` RMS."""
    t = np.arange(n) / RATE
    if kind == "hum":  # 50 Hz mains hum with its odd harmonics
        x = sum(np.sin(2 * np.pi * 50.0 * k * t + rng.uniform(0, 2 * np.pi)) / k for k in (1, 3, 5, 7))
    elif kind == "rumble":  # traffic/building rumble: noise under 40 Hz
        x = signal.sosfilt(signal.butter(4, 40.0, fs=RATE, output="sos"), rng.standard_normal(n))
    elif kind == "room":  # room tone: pink-ish noise (white through a gentle low-pass)
        x = signal.sosfilt(signal.butter(1, 800.0, fs=RATE, output="sos"), rng.standard_normal(n))
    elif kind == "fan_swell":  # a fan spinning up: band noise whose level rises over 2 s
        band = signal.butter(2, [300.0, 3000.0], btype="bandpass", fs=RATE, output="sos")
        x = signal.sosfilt(band, rng.standard_normal(n)) * np.clip((t - 1.0) / 2.0, 0.05, 1.0)
    else:
        raise ValueError(kind)
    return x * 10.0 ** (level_dbfs / 20.0) / np.sqrt(np.mean(x * x))


def make_beat(spec: dict, rng: np.random.Generator) -> tuple[np.ndarray, list[dict]]:
    """Mix one beat; return the samples and the truth of each hit."""
    n = int(spec["duration"] * RATE)
    mix = sum(noise(kind, level, n, rng) for kind, level in spec["noise"].items())
    tracks = []
    truth = []
    for time_s, name, dynamic in spec["hits"]:
        hit = read_sample(name)
        target = LOUD_DBFS - rng.uniform(0.0, LOUD_JITTER_DB)
        if dynamic == "s":
            target = LOUD_DBFS - rng.uniform(*SOFT_UNDER_DB)
        hit = hit * 10.0 ** ((target - peak_level_db(hit)) / 20.0)
        start = int(round(time_s * RATE)) - int(0.005 * RATE)
        end = min(n, start + len(hit))
        track = np.zeros(n)
        track[start:end] = hit[: end - start]
        tracks.append(track)
        truth.append({"time": time_s, "loud": dynamic == "L", "sample": SAMPLES[name], "level_dbfs": target})
    for track, hit_truth in zip(tracks, truth, strict=True):
        onset = slice(int(hit_truth["time"] * RATE), int((hit_truth["time"] + 0.03) * RATE))
        rest = mix + sum(tracks) - track
        margin = 10.0 * np.log10(np.mean(track[onset] ** 2) / np.mean(rest[onset] ** 2))
        hit_truth["over_mix_db"] = round(float(margin), 1)
    return mix + sum(tracks), truth


def main() -> None:
    rng = np.random.default_rng(SEED)
    manifest = {}
    for name, spec in BEATS.items():
        mix, truth = make_beat(spec, rng)
        if np.abs(mix).max() >= 1.0:
            raise SystemExit(f"{name} clips: lower LOUD_DBFS")
        io.wavfile.write(OUT / f"{name}.wav", RATE, np.round(mix * 32767).astype(np.int16))
        manifest[f"{name}.wav"] = {"noise_dbfs": spec["noise"], "hits": truth}
    (OUT / "beats.json").write_text(json.dumps(manifest, indent=1) + "\n")


if __name__ == "__main__":
    main()
