"""Synthetic demo generation speed: seconds to generate a 20 s demonstration, per task.

Each task's performance is slowed or sped up to last 20 s, then rendered (640x480 RGB + labels),
sensed (EMG with calibration, sound), encoded (H.264 + AAC) and written as a demo folder.

    .venv/bin/python benchmarks/synth.py [--tasks open_bottle,play_drum] [--seconds 20] [--fps 30]
        [--tracks mediapipe|simulated]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from chain_of_modality.synth.generate import _STREAMS, TRACKERS, SynthOptions, generate_demo  # noqa: E402
from chain_of_modality.tasks import get_task, task_names  # noqa: E402


def natural_duration(task_name: str, seed: int) -> float:
    """How long the seed's performance lasts at the person's own tempo [s]."""
    task = get_task(task_name)
    streams = dict(zip(_STREAMS, np.random.default_rng(seed).spawn(len(_STREAMS)), strict=True))
    return task.perform(task.variation(streams["variation"]), streams["performance"]).duration


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(task_names()), help="comma-separated task names")
    parser.add_argument("--seconds", type=float, default=20.0, help="demo length [s]")
    parser.add_argument("--fps", type=float, default=30.0, help="video frame rate: 30 or 60")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tracks", choices=TRACKERS, default="mediapipe", help="what tracks the hands")
    args = parser.parse_args()

    print(f"{'task':<20}{'demo [s]':>9}{'frames':>8}{'generate [s]':>14}{'x real time':>13}")
    totals = []
    with tempfile.TemporaryDirectory() as folder:
        for name in args.tasks.split(","):
            scale = float(np.clip(args.seconds / natural_duration(name, args.seed), 0.5, 3.0))
            options = SynthOptions(fps=args.fps, duration_scale=scale, tracks=args.tracks)
            start = time.perf_counter()
            path = generate_demo(name, Path(folder) / name, seed=args.seed, options=options)
            elapsed = time.perf_counter() - start
            duration = natural_duration(name, args.seed) * scale
            frames = int(np.floor(duration * args.fps)) + 1
            totals.append(elapsed / duration)
            print(f"{name:<20}{duration:>9.1f}{frames:>8d}{elapsed:>14.1f}{duration / elapsed:>13.2f}")
            assert (path / "video.mp4").is_file()
    print(f"mean: {np.mean(totals) * args.seconds:.1f} s to generate {args.seconds:g} s of demonstration")


if __name__ == "__main__":
    main()
