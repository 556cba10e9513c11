"""The Twist controller on the bottle scene: its sign seen from above, and what it refuses."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import dataclasses
import math

import numpy as np
import pytest

from chain_of_modality.robot.api import SkillAPI
from chain_of_modality.robot.twist import TwistLimitError, TwistOrientationError
from chain_of_modality.tasks import get_task
from chain_of_modality.trials import build_robot


@pytest.fixture(scope="module")
def gripped_cap():
    """The left hand holds the bottle from the side, the right one grips the cap from above."""
    task = get_task("open_bottle")
    variation = dataclasses.replace(
        task.variation(np.random.default_rng(3), bottle=0, twists=3, holding_arm="left"),
        twist_angle=120.0,
        distractors=(),
    )
    robot = build_robot(task, variation)
    api = SkillAPI(robot)
    api.Grasp("left", "bottle", 85)
    api.Grasp("right", "cap", 60)
    yield robot, api
    robot.close()


def _degrees(robot, joint: str) -> float:
    return math.degrees(robot.sim.joint_pos([joint])[0])


def test_a_turn_past_the_wrist_limit_is_refused_before_moving(gripped_cap):
    robot, api = gripped_cap
    before = robot.sim.time
    with pytest.raises(TwistLimitError, match=r"past its joint limit: it can turn at most \d+ deg clockwise"):
        api.Twist("right", "clockwise", 360)
    assert robot.sim.time == before


def test_a_hand_held_sideways_cannot_twist(gripped_cap):
    robot, api = gripped_cap
    before = robot.sim.time
    with pytest.raises(TwistOrientationError, match="Twist needs the left hand pointing down"):
        api.Twist("left", "counterclockwise", 90)
    assert robot.sim.time == before


def test_counterclockwise_seen_from_above_unscrews_the_cap(gripped_cap):
    robot, api = gripped_cap
    wrist = robot.arms["right"].joints[-1]
    wrist_before, cap_before = _degrees(robot, wrist), _degrees(robot, "cap_hinge")
    api.Twist("right", "counterclockwise", 90)
    # The hand points down, so its wrist axis points along -z: a turn about +z lowers the joint.
    assert _degrees(robot, wrist) - wrist_before == pytest.approx(-90, abs=3)
    assert _degrees(robot, "cap_hinge") - cap_before > 60  # the cap turned with the hand, up its thread
    assert robot.sim.data.body("bottle").xmat[8] > 0.99  # the bottle still stands
