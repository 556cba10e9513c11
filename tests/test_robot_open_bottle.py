"""The bottle on the robot: Twist's sign and refusals, and that the program's parameters matter.

The oracle opens the bottle; the same program with a light grip on the cap, a light hold on the
bottle, the twists the wrong way round, one twist fewer or a much smaller angle leaves the cap on,
each for its physical reason (read from the outcome's measures).
"""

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
from chain_of_modality.tasks.open_bottle import SEEN_BOTTLE
from chain_of_modality.trials import build_robot, trial_variations
from robot_support import run_here

TASK = get_task("open_bottle")
REFERENCE = TASK.robot.reference()
ORACLE = TASK.robot.oracle(REFERENCE)


@pytest.fixture(scope="module")
def gripped_cap():
    """The left hand holds the bottle from the side, the right one grips the cap from above."""
    variation = dataclasses.replace(
        TASK.variation(np.random.default_rng(3), bottle=0, twists=3, holding_arm="left"),
        twist_angle=120.0,
        distractors=(),
    )
    robot = build_robot(TASK, variation)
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
    assert _degrees(robot, "cap_hinge") - cap_before > 80  # the medium grip turned the cap on its thread
    assert robot.sim.data.body("bottle").xmat[8] > 0.99  # the bottle still stands


def test_a_turn_ending_a_hair_past_the_wrist_limit_stops_at_it(gripped_cap):
    robot, api = gripped_cap
    api.Release("right")
    wrist = robot.sim.model.joint(robot.arms["right"].joints[-1])
    room = math.degrees(wrist.range[1] - robot.sim.targets(robot.arms["right"].actuators)[-1])
    api.Twist("right", "clockwise", round(room) + 5)  # the hand points down: clockwise raises the joint
    assert robot.sim.targets(robot.arms["right"].actuators)[-1] == pytest.approx(wrist.range[1])


def test_trial_variation_keeps_the_program_and_moves_the_bottle():
    seen, unseen = (trial_variations(TASK, 4, 1, flag) for flag in (False, True))
    for variation in seen + unseen:
        for name in ("twists", "twist_angle", "hold_force", "cap_force", "holding_arm"):
            assert getattr(variation, name) == getattr(REFERENCE, name)
    assert len({(v.x, v.y) for v in seen}) == 4
    assert {v.bottle for v in seen} == {SEEN_BOTTLE}
    assert all(v.unseen for v in unseen)


@pytest.mark.parametrize("scene", ["reference", "trial", "unseen"])
def test_the_oracle_twists_the_cap_off(scene: str):
    variation = {
        "reference": REFERENCE,
        "trial": trial_variations(TASK, 1, 5, False)[0],
        "unseen": trial_variations(TASK, 1, 5, True)[0],
    }[scene]
    outcome = run_here(ORACLE, "open_bottle", variation)
    assert outcome["success"], outcome["detail"]
    assert outcome["measures"]["cap_turn_deg"] >= outcome["measures"]["needed_deg"]


def _swap_directions(source: str) -> str:
    return (
        source.replace("'counterclockwise'", "'ccw'")
        .replace("'clockwise'", "'counterclockwise'")
        .replace("'ccw'", "'clockwise'")
    )


def test_a_light_grip_slips_round_the_cap():
    light = ORACLE.replace(f"'cap', {REFERENCE.cap_force:g}", "'cap', 25")
    assert light != ORACLE
    outcome = run_here(light, "open_bottle", REFERENCE)
    assert not outcome["success"]
    assert outcome["measures"]["cap_turn_deg"] < 60  # the fingers slipped: a few degrees per twist
    assert abs(outcome["measures"]["bottle_turn_deg"]) < 20


def test_a_light_hold_lets_the_bottle_turn_with_the_cap():
    light = ORACLE.replace(f"'bottle', {REFERENCE.hold_force:g}", "'bottle', 25")
    assert light != ORACLE
    outcome = run_here(light, "open_bottle", REFERENCE)
    assert not outcome["success"]
    assert outcome["measures"]["bottle_turn_deg"] > 180
    assert outcome["measures"]["cap_turn_deg"] < 90


def test_twisting_clockwise_runs_into_the_closed_thread():
    outcome = run_here(_swap_directions(ORACLE), "open_bottle", REFERENCE)
    assert not outcome["success"]
    assert outcome["measures"]["cap_turn_deg"] < 5


@pytest.mark.parametrize(
    ("change", "at_most"), [(("range(3)", "range(2)"), 2 / 3), ((", 120)", ", 60)"), 1 / 2)]
)
def test_fewer_or_smaller_twists_leave_the_cap_on(change: tuple[str, str], at_most: float):
    program = ORACLE.replace(*change)
    assert program != ORACLE
    outcome = run_here(program, "open_bottle", REFERENCE)
    assert not outcome["success"]
    assert 0.3 * REFERENCE.open_angle < outcome["measures"]["cap_turn_deg"] <= at_most * REFERENCE.open_angle
