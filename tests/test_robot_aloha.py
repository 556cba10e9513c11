import mujoco
import numpy as np
import pytest

from chain_of_modality.robot.aloha import ALOHA_ARMS, aloha_spec
from chain_of_modality.robot.embodiment import Embodiment
from robot_support import table_with


def test_aloha_spec_has_named_arms_actuators_and_sites():
    model = aloha_spec().compile()
    assert model.nu == 16
    actuators = {model.actuator(i).name for i in range(model.nu)}
    joints = {model.joint(i).name for i in range(model.njnt)}
    for arm in ALOHA_ARMS.values():
        assert set(arm.actuators) <= actuators
        assert set(arm.gripper_actuators) <= actuators
        assert set(arm.joints) <= joints
        model.site(arm.end_effector)  # raises KeyError when missing
    assert "" not in actuators


def test_attached_scene_compiles_and_steps_without_warnings():
    sim = table_with()
    sim.reset_home(ALOHA_ARMS.values())
    start = {name: sim.site_pos(arm.end_effector) for name, arm in ALOHA_ARMS.items()}
    sim.run_for(1.0)
    assert all(w.number == 0 for w in sim.data.warning)
    for name, arm in ALOHA_ARMS.items():
        # the home pose holds (gravity-compensated arms, position actuators)
        assert np.linalg.norm(sim.site_pos(arm.end_effector) - start[name]) < 0.005
        assert start[name][2] > 0.1  # above the table top (z = 0)
    np.testing.assert_allclose(sim.body_pos("vx300s_left"), [-0.469, 0.5, 0.0], atol=1e-6)
    np.testing.assert_allclose(sim.body_pos("vx300s_right"), [0.469, 0.5, 0.0], atol=1e-6)
    sim.model.body("table")  # the scene is still there


def test_embodiment_checks_lengths():
    arm = ALOHA_ARMS["left"]
    with pytest.raises(ValueError, match="same length"):
        Embodiment(
            name="bad",
            joints=arm.joints,
            actuators=arm.actuators[:2],
            end_effector=arm.end_effector,
            gripper_actuators=arm.gripper_actuators,
            gripper_open=arm.gripper_open,
            gripper_closed=arm.gripper_closed,
            gripper_force_range=arm.gripper_force_range,
            home=arm.home,
            reach=arm.reach,
        )


def test_gripper_force_limit_is_in_the_model():
    model = aloha_spec().compile()
    for arm in ALOHA_ARMS.values():
        for name in arm.gripper_actuators:
            assert model.actuator_forcelimited[model.actuator(name).id]
            assert model.actuator_forcerange[model.actuator(name).id][1] == arm.gripper_force_range[1]
    assert isinstance(model, mujoco.MjModel)
