"""The prompt example: task-irrelevant objects, every skill signature once."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np
import pytest

from chain_of_modality.tasks import TASKS, get_task, task_names

TASK = get_task("example_apple_can")


def test_the_example_shares_no_object_with_a_test_task() -> None:
    assert task_names("prompt_example") == ("example_apple_can",)
    others = {o for name, task in TASKS.items() if name != TASK.name for o in task.objects}
    assert not set(TASK.objects) & others


def test_the_example_presses_turns_and_releases() -> None:
    variation = TASK.variation(np.random.default_rng(0))
    plan = TASK.ground_truth_plan(variation)
    assert [s.skill for s in plan.steps] == ["Press", "Grasp", "Twist", "Release", "Press"]
    assert plan.steps[0].arm == plan.steps[4].arm != plan.steps[1].arm
    performance = TASK.perform(variation, np.random.default_rng(0))
    can = performance.attachments[0]
    assert can.joint == "can_free" and can.hand == plan.steps[1].arm
    grasp, twist, release = performance.plan.steps[1:4]
    assert can.start == pytest.approx(grasp.end, abs=1e-3) and can.end == pytest.approx(
        release.start, abs=1e-3
    )
    assert twist.start >= grasp.end
