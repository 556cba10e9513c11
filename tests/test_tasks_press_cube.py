"""The cube task: order, forces of distinct tiers, the hand on each cube's side."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np
import pytest

from chain_of_modality.signals.events import tier_of
from chain_of_modality.tasks import get_task

TASK = get_task("press_cube")


@pytest.mark.parametrize("cubes", [2, 3, 4])
def test_cubes_are_pressed_in_order_with_tiers_as_different_as_possible(cubes: int) -> None:
    variation = TASK.variation(np.random.default_rng(cubes), cubes=cubes)
    plan = TASK.ground_truth_plan(variation)
    assert [s.object for s in plan.steps] == [f"{c}_cube" for c in variation.cubes]
    tiers = [tier_of(s.force / 100) for s in plan.steps]
    assert len(set(tiers)) == min(cubes, 3)


def test_the_nearest_hand_presses_each_cube() -> None:
    variation = TASK.variation(np.random.default_rng(5), cubes=4, arm="nearest")
    for (x, _), arm in zip(variation.positions, variation.arms, strict=True):
        assert arm == ("left" if x < 0 else "right")


def test_a_press_sinks_the_cube_by_its_force_and_is_held() -> None:
    variation = TASK.variation(np.random.default_rng(6), cubes=3)
    performance = TASK.perform(variation, np.random.default_rng(6))
    for step in performance.plan.steps:
        travel = performance.joints[f"{step.object}_press"].values[:, 0]
        assert travel.min() == pytest.approx(-0.008 * step.force / 100)
        assert step.end - step.start > 0.6
