"""Render one frame of a synthetic demonstration per task into docs/frames/<task>.png, for eyeballing.

Run from the repository root: ``MUJOCO_GL=egl .venv/bin/python docs/frames/make_frames.py``.
Each frame is taken in the middle of the task's most telling step (seed and camera fixed below),
at 640 x 480, and saved as a palette PNG (well under 150 kB).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402  (after MUJOCO_GL: mujoco reads it when imported)
from PIL import Image  # noqa: E402

from chain_of_modality.synth.look import sample_look
from chain_of_modality.synth.render import render_performance
from chain_of_modality.tasks import TASKS, get_task

OUT = Path(__file__).parent
FPS = 10.0
SIZE = (640, 480)
# task -> (seed, viewpoint, skill of the step shown, which occurrence of it)
SHOTS = {
    "open_bottle": (11, "chest", "Twist", 0),
    "insert_plug": (0, "chest", "Insert", 0),
    "wipe_board": (3, "chest", "Wipe", 0),
    "play_drum": (2, "chest", "Hit", 1),
    "press_cube": (4, "tripod", "Press", 1),
    "example_apple_can": (1, "chest", "Twist", 0),
}


def shoot(name: str) -> Path:
    """Render the task's shot and save it; return the PNG's path."""
    seed, viewpoint, skill, occurrence = SHOTS[name]
    task = get_task(name)
    rng = np.random.default_rng(seed)
    variation = task.variation(rng)
    performance = task.perform(variation, rng)
    look = sample_look(rng, viewpoint)
    step = [s for s in performance.plan.steps if s.skill == skill][occurrence]
    wanted = int(round((step.start + step.end) / 2 * FPS))
    with render_performance(task, variation, performance, FPS, SIZE, look=look) as rendering:
        for frame in rendering.frames():
            if frame.index == wanted:
                image = Image.fromarray(frame.rgb).quantize(colors=192, method=Image.Quantize.MEDIANCUT)
                break
    path = OUT / f"{name}.png"
    image.save(path, optimize=True)
    return path


def main() -> None:
    """Shoot the tasks named on the command line, or all of them."""
    names = sys.argv[1:] or sorted(TASKS)
    for name in names:
        path = shoot(name)
        print(f"{path}: {path.stat().st_size / 1000:.0f} kB")


if __name__ == "__main__":
    main()
