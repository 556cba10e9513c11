import itertools
import math

import mujoco
import numpy as np
import pytest

from chain_of_modality.robot import kuka
from chain_of_modality.robot.api import SkillAPI
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.ik import solve_ik
from chain_of_modality.robot.kuka import KUKA_ARMS
from chain_of_modality.robot.motion import top_down
from chain_of_modality.robot.robots import get_robot
from chain_of_modality.robot.sim import Simulation
from chain_of_modality.robot.skills import gripper_force
from chain_of_modality.robot.world import Robot
from chain_of_modality.sim.scene import table_spec
from chain_of_modality.tasks import get_task
from chain_of_modality.trials import build_robot

# LBR iiwa 7 R800 data sheet: axis ranges [deg] and maximum torques [N m]
DATA_SHEET_RANGE = (170, 120, 170, 120, 170, 120, 175)
DATA_SHEET_TORQUE = (176, 176, 110, 110, 110, 40, 40)
# Schunk WSG 50 data sheet: 5-80 N grip force, the sum of both fingers' pushes; 110 mm stroke
WSG_FINGER_FORCE = (2.5, 40.0)
WSG_STROKE = 0.11


@pytest.fixture(scope="module")
def cube_scene():
    task = get_task("press_cube")
    variation = task.variation(np.random.default_rng(3), cubes=3)
    robot = build_robot(task, variation, "kuka")
    yield robot, variation
    robot.close()


def _down(sim: Simulation, site: str) -> float:
    """The site's x axis (along the fingers) against the world's -z: 1 is pointing straight down."""
    return -float(sim.data.site(site).xmat.reshape(3, 3)[2, 0])


def test_task_scene_compiles_steps_and_holds_home(cube_scene):
    robot, _ = cube_scene
    sim = robot.sim
    start = {name: sim.site_pos(arm.end_effector) for name, arm in KUKA_ARMS.items()}
    sim.run_for(1.0)
    assert all(w.number == 0 for w in sim.data.warning)
    for name, arm in KUKA_ARMS.items():
        assert np.linalg.norm(sim.site_pos(arm.end_effector) - start[name]) < 0.002
        assert start[name][2] > 0.2  # above the table top (z = 0)
        assert _down(sim, arm.end_effector) > 0.99
        np.testing.assert_allclose(sim.joint_pos(arm.joints), arm.home, atol=0.005)
    np.testing.assert_allclose(sim.body_pos("iiwa_left/link_0"), [-0.7, 0.5, 0.0], atol=1e-9)
    np.testing.assert_allclose(sim.body_pos("iiwa_right/link_0"), [0.7, 0.5, 0.0], atol=1e-9)
    sim.model.body("table")  # the scene is still there


def test_joint_limits_and_torques_are_the_data_sheets():
    model = kuka.kuka_spec().compile()
    assert model.nu == 18  # 7 axes and 2 fingers per arm
    for arm in KUKA_ARMS.values():
        for joint, actuator, degrees, torque in zip(
            arm.joints, arm.actuators, DATA_SHEET_RANGE, DATA_SHEET_TORQUE, strict=True
        ):
            np.testing.assert_allclose(model.joint(joint).range, np.radians([-degrees, degrees]))
            np.testing.assert_allclose(model.actuator(actuator).forcerange, [-torque, torque])
        for finger in arm.gripper_actuators:
            assert model.actuator(finger).forcerange[1] == WSG_FINGER_FORCE[1]
            assert model.joint(finger).range[1] == pytest.approx(WSG_STROKE / 2)
    arm_bodies = [i for i in range(model.nbody) if model.body(i).name.startswith("iiwa_left/link_")]
    assert model.body_mass[arm_bodies].sum() == pytest.approx(23.9)


def test_top_camera_finds_every_cube_past_the_arms(cube_scene):
    robot, variation = cube_scene
    api = SkillAPI(robot)
    for colour, (x, y) in zip(variation.cubes, variation.positions, strict=True):
        cube = api.Find(f"{colour}_cube")
        assert math.hypot(cube[0] - x, cube[1] - y) < 0.01


@pytest.mark.parametrize(("name", "xs"), [("left", (-0.22, -0.11, 0.0)), ("right", (0.0, 0.11, 0.22))])
def test_ik_reaches_top_down_targets_over_the_workspace(cube_scene, name, xs):
    robot, _ = cube_scene
    arm = KUKA_ARMS[name]
    orientation = top_down(robot, arm)
    qpos = robot.sim.data.qpos.copy()
    for arm_ in KUKA_ARMS.values():  # start from home, whatever the other tests did
        for joint, value in zip(arm_.joints, arm_.home, strict=True):
            qpos[robot.sim.model.joint(joint).qposadr[0]] = value
    for target in itertools.product(xs, (0.36, 0.51, 0.66), (0.03, 0.14, 0.25)):
        solution = solve_ik(robot.sim.model, arm, qpos, target, orientation)
        assert solution.position_error < 0.002, target


def test_move_to_reaches_a_point_and_the_joints_track(cube_scene):
    robot, _ = cube_scene
    arm = KUKA_ARMS["left"]
    SkillAPI(robot).Move_to("left", (-0.1, 0.45, 0.12))
    assert np.linalg.norm(robot.sim.site_pos(arm.end_effector) - (-0.1, 0.45, 0.12)) < 0.01
    np.testing.assert_allclose(robot.sim.joint_pos(arm.joints), robot.sim.targets(arm.actuators), atol=0.005)
    assert _down(robot.sim, arm.end_effector) > 0.99
    assert all(w.number == 0 for w in robot.sim.data.warning)


def test_grasp_force_gives_the_gripper_force_range(cube_scene):
    robot, _ = cube_scene
    api = SkillAPI(robot)
    arm = KUKA_ARMS["right"]
    finger = arm.gripper_actuators[0]
    api.Grasp("right", force=0)
    gentle = abs(robot.sim.actuator_force(finger))
    api.Release("right")
    api.Grasp("right", force=100)
    firm = abs(robot.sim.actuator_force(finger))
    closed = robot.sim.joint_pos(list(arm.gripper_actuators))  # each actuator is named after its joint
    api.Release("right")
    assert (
        gentle
        == pytest.approx(gripper_force(arm, 0), rel=0.02)
        == pytest.approx(WSG_FINGER_FORCE[0], rel=0.02)
    )
    assert (
        firm
        == pytest.approx(gripper_force(arm, 100), rel=0.02)
        == pytest.approx(WSG_FINGER_FORCE[1], rel=0.02)
    )
    # the stop holds a full squeeze: the pads meet within a millimetre of the closed limit
    assert np.all(np.abs(closed) < 0.001)
    np.testing.assert_allclose(robot.sim.joint_pos(list(arm.gripper_actuators)), arm.gripper_open, atol=0.002)


def test_twist_turns_the_flange(cube_scene):
    robot, _ = cube_scene
    arm = KUKA_ARMS["right"]
    api = SkillAPI(robot)
    api.Move_to("right", (0.1, 0.5, 0.15))
    before = robot.sim.joint_pos(arm.joints)
    closing = robot.sim.data.site(arm.end_effector).xmat.reshape(3, 3)[:, 1].copy()
    api.Twist("right", "counterclockwise", 60)
    after = robot.sim.joint_pos(arm.joints)
    turned = robot.sim.data.site(arm.end_effector).xmat.reshape(3, 3)[:, 1]
    np.testing.assert_allclose(after[:-1], before[:-1], atol=0.005)  # only A7 moves
    assert abs(after[-1] - before[-1]) == pytest.approx(math.radians(60), abs=0.01)
    # seen from above, the closing axis turned 60 deg counterclockwise
    angle = math.atan2(np.cross(closing, turned)[2], float(np.dot(closing[:2], turned[:2])))
    assert angle == pytest.approx(math.radians(60), abs=0.02)


def test_firm_grasp_holds_a_block_while_lifting():
    spec = table_spec()
    block = spec.worldbody.add_body(name="block", pos=[-0.1, 0.5, 0.03])
    block.add_freejoint()
    block.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.03, 0.03], mass=0.2, rgba=[0.8, 0.2, 0.2, 1])
    model = get_robot("kuka")
    bodies = model.attach(spec)
    sim = Simulation.from_spec(spec)
    sim.reset_home(model.arms.values())
    robot = Robot(sim, model.arms, {"block": ()}, bodies)
    try:
        api = SkillAPI(robot)
        api.Grasp("left", "block", force=100)
        grasped = sim.body_pos("block")
        fingers = sim.joint_pos(list(KUKA_ARMS["left"].gripper_actuators))
        api.Lift("left")
        api.Move_to("left", (-0.05, 0.45, 0.25))
        lifted = sim.body_pos("block")
        site = sim.site_pos(KUKA_ARMS["left"].end_effector)
    finally:
        robot.close()
    assert fingers.sum() > 0.037  # the pads stopped on the faces of the block (4 cm across), not in it
    assert lifted[2] - grasped[2] > 0.15
    # still between the pads: the grasp holds the block 12 mm below its top
    assert np.linalg.norm((lifted - site)[:2]) < 0.01
    assert abs(lifted[2] - site[2]) < 0.03
    assert all(w.number == 0 for w in sim.data.warning)


def test_missing_pybullet_data_names_the_extra(monkeypatch):
    found = kuka.importlib.util.find_spec
    monkeypatch.setattr(
        kuka.importlib.util,
        "find_spec",
        lambda name, *a: None if name == "pybullet_data" else found(name, *a),
    )
    with pytest.raises(RobotError, match=r"pip install 'chain-of-modality\[kuka\]'"):
        get_robot("kuka")


def test_the_plug_keeps_its_own_contact_in_the_pads_and_sits_between_them():
    task = get_task("insert_plug")
    variation = task.robot.reference()
    robot = build_robot(task, variation, "kuka")
    try:
        SkillAPI(robot).Grasp(variation.arm, "plug", variation.grasp_force)
        model, data = robot.sim.model, robot.sim.data
        arm = KUKA_ARMS[variation.arm]
        prefix = arm.end_effector.rsplit("/", 1)[0]
        pads = {model.geom(f"{prefix}/pad_{side}").id for side in ("left", "right")}
        plug = model.body("plug").id
        touching = [
            contact
            for contact in data.contact[: data.ncon]
            if {contact.geom1, contact.geom2} & pads
            and plug in model.geom_bodyid[[contact.geom1, contact.geom2]]
        ]
        left, right = robot.sim.joint_pos(list(arm.gripper_actuators))
    finally:
        robot.close()
    assert touching
    # the plug's friction (its priority), not the pads' 1.5: a light grip lets it slide on the box
    plug_friction = model.geom("plug_body_0").friction[0]
    assert plug_friction < kuka._PAD_FRICTION[0]
    assert all(contact.friction[0] == pytest.approx(plug_friction) for contact in touching)
    assert abs(left - right) < 0.0005  # the fingers are driven together: the plug is centred


def test_a_medium_grip_carries_the_cap_round_with_the_twist():
    task = get_task("open_bottle")
    variation = task.robot.reference()
    robot = build_robot(task, variation, "kuka")
    try:
        api = SkillAPI(robot)
        api.Grasp(variation.holding_arm, "bottle", variation.hold_force)
        api.Grasp(variation.twisting_arm, "cap", 50)
        before = float(robot.sim.data.joint("cap_hinge").qpos[0])
        api.Twist(variation.twisting_arm, "counterclockwise", 120)
        turned = math.degrees(float(robot.sim.data.joint("cap_hinge").qpos[0]) - before)
    finally:
        robot.close()
    # the thread's torque takes a 12 N grip: at 21 N the pads creep round the cap by 2% (11% with the
    # pads' former contact impedance, too much for the bottles that need five twists)
    assert 0.95 * 120 < turned < 121, turned
