"""The robot wiping the board: the oracle wipes the ink off; a medium press, a stroke short or a
stroke the wrong way leave ink on the board, as the felt's press and position say."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import dataclasses
import math

import pytest

from chain_of_modality.robot.api import SkillAPI
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.robot.wipe import WipeToolError, press_newtons
from chain_of_modality.tasks import get_task
from chain_of_modality.tasks.wipe_board import DRY_INK_NEWTONS, ink_newtons, ink_segments, lane_count
from chain_of_modality.trials import build_robot, trial_variations
from robot_support import run_here

TASK = get_task("wipe_board")
REFERENCE = TASK.robot.reference()
ORACLE = TASK.robot.oracle(REFERENCE)
LAST_STROKE = "Wipe('right', 'board', 85, 'right')\nRelease"


@pytest.fixture(scope="module")
def outcomes() -> dict[str, dict]:
    variants = {
        "oracle": ORACLE,
        "medium": ORACLE.replace(", 85,", ", 50,"),
        "one_stroke_short": ORACLE.replace(LAST_STROKE, "Release"),
        "all_to_the_right": ORACLE.replace("'left')", "'right')"),
    }
    assert all(source != ORACLE for name, source in variants.items() if name != "oracle")
    return {name: run_here(source, TASK.name, REFERENCE) for name, source in variants.items()}


def test_the_oracle_wipes_the_reference_drawing_off(outcomes: dict[str, dict]) -> None:
    assert ORACLE.count("Wipe(") == len(REFERENCE.wipe_forces) == 3
    outcome = outcomes["oracle"]
    assert outcome["success"], outcome["detail"]
    assert outcome["measures"]["wiped_share"] >= 0.9
    assert outcome["measures"]["peak_press_newtons"] >= DRY_INK_NEWTONS


def test_a_medium_press_leaves_the_dry_ink(outcomes: dict[str, dict]) -> None:
    measures = outcomes["medium"]["measures"]
    assert not outcomes["medium"]["success"]
    assert measures["wiped_share"] < 0.5
    assert press_newtons(50) < measures["peak_press_newtons"] + 1.0  # it did press, as asked
    assert measures["peak_press_newtons"] < measures["ink_newtons"] == DRY_INK_NEWTONS


def test_a_stroke_short_leaves_the_far_band(outcomes: dict[str, dict]) -> None:
    measures = outcomes["one_stroke_short"]["measures"]
    assert not outcomes["one_stroke_short"]["success"]
    assert measures["wiped_share"] < 0.9
    assert measures["peak_press_newtons"] >= DRY_INK_NEWTONS  # pressed hard enough, but not there
    far_side = max(y for _, y, _, _ in ink_segments(REFERENCE))
    assert measures["ink_left_y"][0] > far_side - 0.04  # what is left lies in the last band


def test_a_stroke_the_wrong_way_runs_off_the_drawing(outcomes: dict[str, dict]) -> None:
    measures = outcomes["all_to_the_right"]["measures"]
    assert not outcomes["all_to_the_right"]["success"]
    assert measures["wiped_share"] < 0.9
    assert measures["peak_press_newtons"] >= DRY_INK_NEWTONS


def test_the_oracle_wipes_a_new_drawing_in_a_new_place() -> None:
    variation = trial_variations(TASK, 1, seed=3, unseen=False)[0]
    assert (variation.shape, variation.centre) != (REFERENCE.shape, REFERENCE.centre)
    outcome = run_here(TASK.robot.oracle(variation), TASK.name, variation)
    assert outcome["success"], outcome["detail"]


def test_trial_scenes_keep_the_strokes_and_move_the_drawing() -> None:
    scenes = trial_variations(TASK, 12, seed=1, unseen=False)
    for scene in scenes:
        assert (scene.arm, scene.grasp_force, scene.wipe_forces, scene.passes) == (
            REFERENCE.arm,
            REFERENCE.grasp_force,
            REFERENCE.wipe_forces,
            REFERENCE.passes,
        )
        assert lane_count(scene) == lane_count(REFERENCE)  # as many strokes needed as the program makes
        assert ink_newtons(scene) == ink_newtons(REFERENCE)
        assert (
            min(x for x, _, _, _ in ink_segments(scene)) >= -0.031
        )  # in the right hand's reach, pointing down
        for x, y, radius in get_robot(DEFAULT_ROBOT).base_discs:
            assert math.hypot(scene.eraser_xy[0] - x, scene.eraser_xy[1] - y) > radius + 0.05
    assert len({scene.centre for scene in scenes}) == len(scenes)
    assert len({scene.shape for scene in scenes}) > 2
    assert {scene.marker for scene in scenes} == {"red", "blue"}


def test_wipe_needs_a_tool_in_the_hand() -> None:
    robot = build_robot(TASK, dataclasses.replace(REFERENCE, distractors=()))
    try:
        with pytest.raises(WipeToolError, match="Wipe needs a tool in the right hand: Grasp"):
            SkillAPI(robot).Wipe("right", "board", 85, "right")
    finally:
        robot.close()
