"""The plug on the robot: squared on the box in a light grip, held firmly, pushed past the latch.

Each variant of the oracle changes one parameter and fails for its physical reason, read from
the judge's measures: where the prongs end against the socket and how far its latch gave.
"""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import dataclasses
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import pytest

from chain_of_modality.robot.api import SkillAPI
from chain_of_modality.robot.insert import NoOpeningError, NothingHeldError, push_newtons
from chain_of_modality.tasks import get_task
from chain_of_modality.tasks.insert_plug import INSERTION_DEPTH
from chain_of_modality.trials import build_robot, trial_variations
from robot_support import run_here

TASK = get_task("insert_plug")
REFERENCE = TASK.robot.reference()
LATCH_MM = 8.0  # the prongs reach the latch this deep [mm]: the plate and the gap behind it


def _program(variation, grasp=None, firm=None, insert=None, steps=(0, 1, 2, 3)) -> str:
    """The oracle's program with other forces, or only some of its steps in another order."""
    head, *lines = TASK.robot.oracle(variation).splitlines()
    arm = variation.arm
    forces = (grasp, None, firm, insert)
    for k, (line, force) in enumerate(zip(lines, forces, strict=True)):
        if force is not None:
            skill, target = ("Insert", "power_strip") if k == 3 else ("Grasp", "plug")
            lines[k] = f"{skill}({arm!r}, {target!r}, {force:g})"
            assert line.startswith(skill)
    return "\n".join([head, *(lines[k] for k in steps)]) + "\n"


def _measures(source: str, variation=REFERENCE) -> dict:
    outcome = run_here(source, "insert_plug", variation)
    assert "the program stopped" not in outcome["detail"], outcome["detail"]
    return outcome["measures"]


@pytest.fixture(scope="module")
def trial_scenes():
    return trial_variations(TASK, 2, seed=5, unseen=False)


def test_the_oracle_seats_the_plug_past_the_latch(trial_scenes) -> None:
    for variation in (REFERENCE, *trial_scenes):
        measures = _measures(TASK.robot.oracle(variation), variation)
        assert measures["seated"], measures
        assert measures["depth_mm"] >= INSERTION_DEPTH * 1000 and measures["latch_mm"] > 3.0


def test_a_medium_insert_stops_on_the_latch() -> None:
    measures = _measures(_program(REFERENCE, insert=50))
    assert not measures["seated"]
    assert abs(measures["height_error_mm"]) < 2.0  # the prongs are in the opening, on the latch
    assert measures["depth_mm"] < LATCH_MM and measures["latch_mm"] < 1.0


def test_a_light_regrasp_slips_back_against_the_latch() -> None:
    measures = _measures(_program(REFERENCE, firm=25))
    assert not measures["seated"]
    assert abs(measures["height_error_mm"]) < 2.0
    assert measures["depth_mm"] < LATCH_MM and measures["latch_mm"] < 1.0


def test_inserting_before_the_firm_regrasp_slips_the_light_grip() -> None:
    measures = _measures(_program(REFERENCE, steps=(0, 1, 3, 2)))
    assert not measures["seated"]
    assert measures["depth_mm"] < LATCH_MM and measures["latch_mm"] < 1.0


def test_a_firm_first_grasp_keeps_the_plug_low_in_the_hand_and_the_prongs_miss() -> None:
    measures = _measures(_program(REFERENCE, grasp=85))
    assert not measures["seated"]
    assert measures["height_error_mm"] < -5.0 and measures["depth_mm"] < 1.0  # on the face, below


def test_without_the_push_on_the_box_the_prongs_miss() -> None:
    measures = _measures(_program(REFERENCE, steps=(0, 2, 3)))
    assert not measures["seated"]
    assert measures["height_error_mm"] < -5.0 and measures["depth_mm"] < 1.0


def test_a_trial_keeps_the_forces_and_moves_the_objects(trial_scenes) -> None:
    for variation in trial_scenes:
        for field in ("arm", "grasp_force", "push_force", "firm_force", "insert_force"):
            assert getattr(variation, field) == getattr(REFERENCE, field)
        assert variation.plug_xy != REFERENCE.plug_xy and variation.box_xy != REFERENCE.box_xy
        assert variation.strip_xy != REFERENCE.strip_xy
    assert trial_scenes[0].plug_xy != trial_scenes[1].plug_xy


def _press(force: float) -> tuple[float, float, float]:
    """Peak contact force [N] of the empty left hand pressed on the box, hand and box top heights [m].

    The box is moved to the middle, in the left arm's reach pointing down.
    """
    robot = build_robot(TASK, dataclasses.replace(REFERENCE, box_xy=(0.0, 0.5)))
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
    robot = build_robot(TASK, REFERENCE)
    try:
        with pytest.raises(NothingHeldError, match="Grasp it first"):
            SkillAPI(robot).Insert("right", "power_strip", 80)
    finally:
        robot.close()


def test_insert_needs_a_tip_on_the_held_object() -> None:
    robot = build_robot(TASK, REFERENCE)
    robot.held["right"] = "box"  # as after a Grasp of the box: it has no tip to lead with
    try:
        with pytest.raises(NoOpeningError, match="no tip"):
            SkillAPI(robot).Insert("right", "power_strip", 80)
    finally:
        robot.close()
