"""Physics and rendering speed of the robot scenes.

Usage: ``python benchmarks/physics.py [--seconds 5] [--robot aloha]``

For every task scene with the robot in it: simulated seconds per wall second of the physics alone
(arms holding their pose, objects settling: the cost every skill pays), and the milliseconds of one
``Find`` view (colour + depth + segmentation, 640x480) and of one 480x360 video frame.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from chain_of_modality.robot.video import TrialVideo  # noqa: E402
from chain_of_modality.tasks import TASKS  # noqa: E402
from chain_of_modality.trials import build_robot  # noqa: E402


def main() -> None:
    """Print one row a task scene."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="physics time simulated per scene")
    parser.add_argument("--robot", default="aloha")
    parser.add_argument("--frames", type=int, default=20, help="views rendered per scene")
    args = parser.parse_args()
    print(f"| task | physics (x real time) | Find view [ms] | video frame [ms] | robot: {args.robot}")
    print("|---|---|---|---|")
    for name, task in sorted(TASKS.items()):
        variation = task.variation(np.random.default_rng(0))
        robot = build_robot(task, variation, args.robot)
        robot.sim.run_for(args.seconds)
        factor = robot.sim.real_time_factor
        started = time.perf_counter()
        for _ in range(args.frames):
            robot.find(task.objects[0])
        find_ms = (time.perf_counter() - started) / args.frames * 1000
        video = TrialVideo(robot.sim, fps=1e6)  # films a frame every control period from now on
        started = time.perf_counter()
        for _ in range(args.frames):
            robot.sim.step_control()
        video_ms = ((time.perf_counter() - started) / args.frames - robot.sim.control_dt / factor) * 1000
        video.close()
        robot.close()
        print(f"| {name} | {factor:.0f} | {find_ms:.1f} | {video_ms:.1f} |", flush=True)


if __name__ == "__main__":
    main()
