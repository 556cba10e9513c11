"""``com synth`` tracks its own video with MediaPipe, as ``com hands`` would, and the plan reads from it.

The one end-to-end test of real hand tracking in CI: a short rendered opening of a bottle at
640 x 480, MediaPipe Hands on its encoded video, the built-in reasoner on the result.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from chain_of_modality.hands.tracks import load_hands_json  # noqa: E402
from chain_of_modality.plan import load_plan  # noqa: E402
from chain_of_modality.synth.generate import HANDS_TRUE_FILE, load_synth  # noqa: E402
from chain_of_modality.synth.tracks import TRUTH_SOURCE  # noqa: E402


def com(*args: object) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "chain_of_modality.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_synth_writes_mediapipe_tracks_that_com_hands_repeats_and_the_plan_reads(tmp_path):
    made = com("synth", "open_bottle", tmp_path, "--seed", "3", "--duration-scale", "0.6", "--twists", "1")
    assert made.returncode == 0, made.stderr
    demo = tmp_path / "open_bottle-0000"
    tracks, truth = load_hands_json(demo / "hands.json"), load_hands_json(demo / HANDS_TRUE_FILE)
    assert tracks.source.startswith("mediapipe-hands-") and truth.source == TRUTH_SOURCE
    assert load_synth(demo / "synth.json").tracks == "mediapipe"

    again = com("hands", demo, "--json")  # what `com hands` writes for the demo's video
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout.splitlines()[-1]) == tracks.to_json()

    # Both hands are seen through most of the demo, near their true tips.
    visible = truth.seen & (truth.confidence > 0)
    both = visible & tracks.seen
    assert both.sum(axis=0).min() >= 0.8 * visible.sum(axis=0).min()
    in_sight = both & (truth.confidence == 1.0)  # neither tip behind the bottle
    error = np.linalg.norm(tracks.points[in_sight] - truth.points[in_sight], axis=-1)
    assert np.median(error) < 20.0  # the goal is 8 px (benchmarks/tracking.py measures it)

    analysed = com("analyze", demo, "--vlm", "builtin")
    assert analysed.returncode == 0, analysed.stderr
    plan_lines = analysed.stdout.split("== plan ==")[-1].strip().splitlines()
    steps = [line.split("(")[0] for line in plan_lines if "(" in line and not line.startswith("0 model")]
    truth_plan = load_plan(demo / "plan.json")
    assert steps == [step.skill for step in truth_plan.steps]
    for line, step in zip(plan_lines, truth_plan.steps, strict=False):
        assert f"arm='{step.arm}'" in line
        if step.object is not None:
            assert f"object='{step.object}'" in line
