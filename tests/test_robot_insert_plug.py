"""``Move_to`` with a force and ``Insert``: the force-limited press and the checks of the insertion.

The plug task has no robot trials yet; these tests check the controllers on its scene: a press
stops at the asked force, and Insert refuses what it cannot do.
"""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np
import pytest

from chain_of_modality.robot.api import SkillAPI
from chain_of_modality.robot.insert import NoOpeningError, NothingHeldError, push_newtons
from chain_of_modality.tasks import get_task
from chain_of_modality.trials import build_robot

TASK = get_task("insert_plug")
VARIATION = TASK.variation(np.random.default_rng(3), arm="right")  # the box: left arm side, in reach


def _press(force: float) -> tuple[float, float, float]:
    """Peak contact force [N] of the empty left hand pressed on the box, hand and box top heights [m]."""
    robot = build_robot(TASK, VARIATION)
    sim = robot.sim
    arm = robot.arms["left"]
    hand, box = sim.gripper_bodies(arm), sim.subtree(["box"])
    peak = [0.0]
    sim.control_observers.append(lambda s: peak.__setitem__(0, max(peak[0], s.contact_force(hand, box))))
    top = robot.find("box").high[2]
    SkillAPI(robot).Move_to("left", "box", force=force)
    height = float(sim.site_pos(arm.end_effector)[2])
    robot.close()
    return peak[0], height, float(top)


@pytest.fixture(scope="module")
def presses() -> dict[float, tuple[float, float, float]]:
    return {force: _press(force) for force in (20, 60)}


def test_a_press_stops_near_its_force_and_backs_off(presses) -> None:
    for force, (peak, height, top) in presses.items():
        assert push_newtons(force) * 0.8 < peak < push_newtons(force) * 1.6, (force, peak)
        assert height > top  # the hand is back above the box, not sunk into it


def test_a_firmer_press_pushes_harder(presses) -> None:
    assert presses[60][0] > 2 * presses[20][0]


def test_insert_needs_something_held() -> None:
    robot = build_robot(TASK, VARIATION)
    try:
        with pytest.raises(NothingHeldError, match="Grasp it first"):
            SkillAPI(robot).Insert("right", "power_strip", 80)
    finally:
        robot.close()


def test_insert_needs_a_tip_on_the_held_object() -> None:
    robot = build_robot(TASK, VARIATION)
    robot.held["right"] = "plug"  # as after a Grasp: the scene's plug marks no tip to lead with
    try:
        with pytest.raises(NoOpeningError, match="no tip"):
            SkillAPI(robot).Insert("right", "power_strip", 80)
    finally:
        robot.close()
