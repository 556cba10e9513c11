import numpy as np
import pytest

from chain_of_modality.robot.aloha import ALOHA_ARMS, attach_aloha
from chain_of_modality.robot.errors import RobotError, UnknownArmError, UnreachableTargetError
from chain_of_modality.robot.sim import Simulation
from chain_of_modality.robot.skills import Skills
from chain_of_modality.tasks.scene import table_spec


@pytest.fixture
def skills():
    sim = Simulation.from_spec(attach_aloha(table_spec()))
    sim.reset_home(ALOHA_ARMS.values())
    return Skills(sim, ALOHA_ARMS)


def test_move_to_reaches_targets_in_simulation(skills):
    for arm, target in [
        ("left", (-0.15, 0.45, 0.1)),
        ("right", (0.1, 0.55, 0.04)),
        ("left", (0.0, 0.6, 0.08)),
    ]:
        skills.Move_to(arm, target)
        assert np.linalg.norm(skills.sim.site_pos(ALOHA_ARMS[arm].end_effector) - target) < 0.02
    assert all(w.number == 0 for w in skills.sim.data.warning)


def test_bad_arm_name_lists_the_arms(skills):
    with pytest.raises(UnknownArmError) as info:
        skills.Move_to("middle", (0.0, 0.5, 0.1))
    assert str(info.value) == "unknown arm 'middle'; the arms are: 'left', 'right'"
    with pytest.raises(UnknownArmError, match="the arms are: 'left', 'right'"):
        skills.Grasp("Left")


def test_unreachable_target_is_refused(skills):
    before = skills.sim.time
    with pytest.raises(UnreachableTargetError, match=r"arm 'right' cannot reach .* m from the arm's base"):
        skills.Move_to("right", (-0.9, 0.5, 0.1))
    assert skills.sim.time == before  # refused before moving


def test_grasp_force_sets_gripper_actuator_force(skills):
    finger = ALOHA_ARMS["left"].gripper_actuators[0]
    skills.Grasp("left", force=0)
    gentle = abs(skills.sim.actuator_force(finger))
    skills.Release("left")
    skills.Grasp("left", force=100)
    firm = abs(skills.sim.actuator_force(finger))
    low, high = ALOHA_ARMS["left"].gripper_force_range
    assert gentle == pytest.approx(low, rel=0.05)
    assert firm == pytest.approx(high, rel=0.05)


def test_release_opens_the_gripper(skills):
    arm = ALOHA_ARMS["right"]
    skills.Grasp("right", force=50)
    closed = skills.sim.joint_pos(arm.gripper_actuators[:1])[0]
    skills.Release("right")
    opened = skills.sim.joint_pos(arm.gripper_actuators[:1])[0]
    assert opened == pytest.approx(arm.gripper_open[0], abs=0.002)
    assert closed < opened - 0.02


def test_grasp_force_out_of_range(skills):
    with pytest.raises(RobotError, match="between 0 and 100, got 150"):
        skills.Grasp("left", force=150)
