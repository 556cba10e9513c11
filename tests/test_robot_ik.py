import mujoco
import numpy as np
import pytest

from chain_of_modality.robot.aloha import ALOHA_ARMS
from chain_of_modality.robot.errors import UnreachableTargetError
from chain_of_modality.robot.ik import plan_motion, solve_ik
from robot_support import table_with

TARGETS = [
    ("left", (-0.15, 0.45, 0.1)),
    ("left", (0.0, 0.6, 0.05)),
    ("left", (-0.2, 0.5, 0.3)),
    ("right", (0.2, 0.4, 0.15)),
    ("right", (0.05, 0.55, 0.03)),
]


@pytest.fixture(scope="module")
def sim():
    sim = table_with()
    sim.reset_home(ALOHA_ARMS.values())
    return sim


@pytest.mark.parametrize(("arm", "target"), TARGETS)
def test_ik_reaches_workspace_targets_within_limits(sim, arm, target):
    embodiment = ALOHA_ARMS[arm]
    solution = solve_ik(sim.model, embodiment, sim.data.qpos, target)
    assert solution.position_error < 0.01
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.data.qpos
    for joint, value in zip(embodiment.joints, solution.joints, strict=True):
        low, high = sim.model.joint(joint).range
        assert low - 1e-6 <= value <= high + 1e-6
        data.joint(joint).qpos = value
    mujoco.mj_kinematics(sim.model, data)
    assert np.linalg.norm(data.site(embodiment.end_effector).xpos - target) < 0.01


def test_ik_moves_only_the_arm(sim):
    before = sim.data.qpos.copy()
    solve_ik(sim.model, ALOHA_ARMS["left"], sim.data.qpos, (-0.1, 0.5, 0.1))
    np.testing.assert_array_equal(sim.data.qpos, before)


def test_ik_with_orientation(sim):
    down = (np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0)  # gripper x axis pointing down (-z)
    arm = ALOHA_ARMS["left"]
    solution = solve_ik(sim.model, arm, sim.data.qpos, (-0.15, 0.5, 0.12), down)
    assert solution.position_error < 0.01
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.data.qpos
    for joint, value in zip(arm.joints, solution.joints, strict=True):
        data.joint(joint).qpos = value
    mujoco.mj_kinematics(sim.model, data)
    gripper_x = data.site(arm.end_effector).xmat.reshape(3, 3)[:, 0]
    assert gripper_x @ [0.0, 0.0, -1.0] > 0.99


def test_unreachable_target_is_refused_with_distance(sim):
    with pytest.raises(
        UnreachableTargetError, match=r"arm 'left' cannot reach \(0\.600, 0\.500, 0\.200\)"
    ) as info:
        solve_ik(sim.model, ALOHA_ARMS["left"], sim.data.qpos, (0.6, 0.5, 0.2))
    assert "1.076 m from the arm's base" in str(info.value)


def test_plan_motion_is_min_jerk():
    q0, q1 = np.array([0.0, 1.0]), np.array([1.0, -1.0])
    path = plan_motion(q0, q1, duration=1.0, dt=0.01)
    assert path.shape == (101, 2)
    np.testing.assert_allclose(path[0], q0)
    np.testing.assert_allclose(path[-1], q1)
    np.testing.assert_allclose(path[50], (q0 + q1) / 2)
    velocity = np.diff(path, axis=0)
    assert np.all(velocity[:, 0] >= 0) and np.all(velocity[:, 1] <= 0)  # monotonic
    assert abs(velocity[0, 0]) < 1e-4 and abs(velocity[-1, 0]) < 1e-4  # at rest at both ends


def test_plan_motion_rejects_bad_duration():
    with pytest.raises(ValueError, match="must be > 0"):
        plan_motion([0.0], [1.0], duration=0.0, dt=0.01)
