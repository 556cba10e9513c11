import dataclasses

import numpy as np
import pytest

from chain_of_modality.robot.aloha import ALOHA_ARMS
from chain_of_modality.robot.api import SKILL_NAMES, SkillAPI
from chain_of_modality.robot.errors import (
    ObjectNotVisibleError,
    SkillArgumentError,
    UnknownArmError,
    UnknownObjectError,
    UnreachableTargetError,
)
from chain_of_modality.robot.skills import gripper_force
from chain_of_modality.tasks import get_task
from chain_of_modality.trials import build_robot


@pytest.fixture(scope="module")
def bottle_scene():
    task = get_task("open_bottle")
    variation = dataclasses.replace(
        task.variation(np.random.default_rng(1), bottle=0, holding_arm="right"), distractors=()
    )
    robot = build_robot(task, variation)
    yield robot, variation
    robot.close()


def test_namespace_is_the_eleven_skills(bottle_scene):
    robot, _ = bottle_scene
    assert tuple(SkillAPI(robot).namespace()) == SKILL_NAMES
    assert len(SKILL_NAMES) == 11


def test_find_lifts_the_visible_surface_to_3d(bottle_scene):
    robot, variation = bottle_scene
    api = SkillAPI(robot)
    cap = api.Find("cap")
    assert np.hypot(cap[0] - variation.x, cap[1] - variation.y) < 0.005
    assert cap.high[2] == pytest.approx(0.218, abs=0.004)  # the cap's top
    assert not cap.covered
    bottle = api.Find("bottle")
    assert bottle.covered  # the cap stands inside the bottle's box
    assert tuple(api.Find("bottle cap")) == tuple(cap)  # an alias


def test_unknown_object_lists_the_scene(bottle_scene):
    robot, _ = bottle_scene
    with pytest.raises(
        UnknownObjectError, match="the scene has no object 'spoon'; its objects are: 'bottle', 'cap'"
    ):
        SkillAPI(robot).Find("spoon")


def test_move_to_a_raw_point_and_above_an_object(bottle_scene):
    robot, variation = bottle_scene
    api = SkillAPI(robot)
    api.Move_to("left", (-0.15, 0.45, 0.12))
    assert np.linalg.norm(robot.sim.site_pos(ALOHA_ARMS["left"].end_effector) - (-0.15, 0.45, 0.12)) < 0.02
    api.Move_to("left", "cap")
    tip = robot.sim.site_pos(ALOHA_ARMS["left"].end_effector)
    assert np.hypot(tip[0] - variation.x, tip[1] - variation.y) < 0.02
    assert tip[2] > 0.218 + 0.03  # hovering above the cap, not in it
    assert all(w.number == 0 for w in robot.sim.data.warning)


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (
            lambda api: api.Grasp("middle"),
            UnknownArmError,
            "unknown arm 'middle'; the arms are: 'left', 'right'",
        ),
        (
            lambda api: api.Grasp("left", force=120),
            SkillArgumentError,
            "force must be between 0 and 100, got 120",
        ),
        (lambda api: api.Grasp("left", force=True), SkillArgumentError, "force must be a number, got True"),
        (lambda api: api.Grasp("left", force=float("nan")), SkillArgumentError, "force must be finite"),
        (
            lambda api: api.Twist("left", "sideways", 90),
            SkillArgumentError,
            "direction must be one of 'clockwise'",
        ),
        (
            lambda api: api.Twist("left", "clockwise", -5),
            SkillArgumentError,
            "angle must be between 0 and 1080",
        ),
        (lambda api: api.Move_to("left", (1, 2)), SkillArgumentError, "target must be an object's name"),
        (
            lambda api: api.Wipe("left", "cap", 50, "up-ish"),
            SkillArgumentError,
            "direction must be one of 'left'",
        ),
    ],
)
def test_arguments_are_checked_before_anything_moves(bottle_scene, call, error, message):
    robot, _ = bottle_scene
    before = robot.sim.time
    with pytest.raises(error, match=message.replace("(", r"\(").replace(")", r"\)")):
        call(SkillAPI(robot))
    assert robot.sim.time == before


def test_unreachable_target_is_refused_before_moving(bottle_scene):
    robot, _ = bottle_scene
    before = robot.sim.time
    with pytest.raises(UnreachableTargetError, match=r"arm 'right' cannot reach .* m from the arm's base"):
        SkillAPI(robot).Move_to("right", (-0.9, 0.5, 0.1))
    assert robot.sim.time == before


def test_grasp_force_sets_the_finger_force_limit(bottle_scene):
    robot, _ = bottle_scene
    api = SkillAPI(robot)
    finger = ALOHA_ARMS["left"].gripper_actuators[0]
    api.Release("left")
    api.Grasp("left", force=0)
    gentle = abs(robot.sim.actuator_force(finger))
    api.Release("left")
    api.Grasp("left", force=100)
    firm = abs(robot.sim.actuator_force(finger))
    api.Release("left")
    assert gentle == pytest.approx(gripper_force(ALOHA_ARMS["left"], 0), rel=0.05)
    assert firm == pytest.approx(gripper_force(ALOHA_ARMS["left"], 100), rel=0.05)
    assert firm > 10 * gentle


def test_find_reports_an_object_hidden_from_the_camera(bottle_scene, monkeypatch):
    robot, _ = bottle_scene
    model = robot.sim.model
    cap_geoms = [g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name == "cap"]
    saved = model.geom_rgba[cap_geoms, 3].copy()
    groups = model.geom_group[cap_geoms].copy()
    model.geom_group[cap_geoms] = 5  # not drawn: as if hidden
    monkeypatch.setattr(robot.perception, "_last_seen", {})  # never seen before
    try:
        with pytest.raises(ObjectNotVisibleError, match="the 'top' camera does not see 'cap'"):
            SkillAPI(robot).Find("cap")
    finally:
        model.geom_group[cap_geoms] = groups
        model.geom_rgba[cap_geoms, 3] = saved


def test_find_remembers_an_object_its_own_hand_hides(bottle_scene):
    robot, variation = bottle_scene
    api = SkillAPI(robot)
    api.Grasp("left", "cap", force=60)
    api.Release("left")
    view = robot.perception.camera.view(robot.sim.data)
    cap_pixels = np.isin(view.geoms, robot.perception._object_geoms["cap"]).sum()
    cap = api.Find("cap")  # the open hand above the cap hides most of it from the top camera
    assert np.hypot(cap[0] - variation.x, cap[1] - variation.y) < 0.01
    assert cap_pixels < 0.3 * robot.perception._last_seen["cap"][2]
