"""Motions every skill is made of: joint-space moves, straight Cartesian lines, gripper orientations.

All of them step the simulation until the motion is done, so a skill reads as the sequence of
motions it is ("approach from above, descend until 10 N, lift").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.ik import plan_motion, solve_ik
from chain_of_modality.robot.world import Robot

JOINT_SPEED = 1.0
"""[rad/s] of the joint that moves furthest in a joint-space move."""

LINEAR_SPEED = 0.15
"""[m/s] default speed of the end effector along a straight line."""

_MIN_MOVE_TIME = 0.4  # [s]
_SETTLE_TIME = 0.2  # [s] held at the end of a joint-space move
_LINE_STEP = 0.005  # [m] between IK waypoints of a straight line


def quat_from_matrix(rotation: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of a 3x3 rotation matrix."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).ravel())
    return quat


def forward(robot: Robot, arm: Embodiment) -> np.ndarray:
    """Unit horizontal vector from the arm's base towards the middle of its workspace (its "front")."""
    base = robot.sim.arm_base(arm)
    toward = np.array([-base[0], 0.0, 0.0]) if abs(base[0]) > 1e-6 else np.array([0.0, 1.0, 0.0])
    return toward / np.linalg.norm(toward)


def top_down(robot: Robot, arm: Embodiment, yaw: float = 0.0) -> np.ndarray:
    """Orientation of a gripper pointing straight down, fingers closing along a horizontal axis.

    At ``yaw`` 0 the fingers close along the horizontal axis square to the arm's front; ``yaw``
    [rad] turns them about the vertical (counterclockwise seen from above).

    The gripper frame's x axis points along the fingers and its y axis is the axis they close
    along (both ViperX and the grippers of other embodiments follow this convention).
    """
    front = forward(robot, arm)
    closing = np.cross([0.0, 0.0, 1.0], front)
    c, s = math.cos(yaw), math.sin(yaw)
    closing = c * closing + s * np.cross([0.0, 0.0, 1.0], closing)
    x = np.array([0.0, 0.0, -1.0])
    return quat_from_matrix(np.column_stack([x, closing, np.cross(x, closing)]))


def side_on(direction: Sequence[float]) -> np.ndarray:
    """Orientation of a gripper pointing horizontally along ``direction``, fingers closing sideways."""
    x = np.array([direction[0], direction[1], 0.0], dtype=float)
    x /= np.linalg.norm(x)
    closing = np.cross([0.0, 0.0, 1.0], x)
    return quat_from_matrix(np.column_stack([x, closing, np.cross(x, closing)]))


def ee_pos(robot: Robot, arm: Embodiment) -> np.ndarray:
    """World position of the arm's end-effector site [m]."""
    return robot.sim.site_pos(arm.end_effector)


def ee_orientation(robot: Robot, arm: Embodiment) -> np.ndarray:
    """World orientation (w, x, y, z) of the arm's end-effector site."""
    return quat_from_matrix(robot.sim.data.site(arm.end_effector).xmat.reshape(3, 3))


def _qpos_at_targets(robot: Robot, arm: Embodiment) -> np.ndarray:
    """The model's qpos with the arm's joints at their current targets (a warm start for IK)."""
    qpos = robot.sim.data.qpos.copy()
    for joint, value in zip(arm.joints, robot.sim.targets(arm.actuators), strict=True):
        qpos[robot.sim.model.joint(joint).qposadr[0]] = value
    return qpos


def move_joints(
    robot: Robot, arm: Embodiment, joints: Sequence[float], duration: float | None = None
) -> None:
    """Move the arm's joints to ``joints`` along a minimum-jerk path, then let it settle."""
    start = robot.sim.targets(arm.actuators)
    if duration is None:
        duration = max(_MIN_MOVE_TIME, float(np.max(np.abs(np.asarray(joints) - start))) / JOINT_SPEED)
    for q in plan_motion(start, joints, duration, robot.sim.control_dt)[1:]:
        robot.sim.set_targets(dict(zip(arm.actuators, q, strict=True)))
        robot.sim.step_control()
    robot.sim.run_for(_SETTLE_TIME)


def move_to_pose(
    robot: Robot, arm: Embodiment, position: Sequence[float], orientation: Sequence[float] | None = None
) -> None:
    """Move the end effector to ``position`` (and ``orientation``) along a smooth joint-space path.

    Raises:
        UnreachableTargetError: out of the arm's reach (checked before anything moves).
    """
    solution = solve_ik(robot.sim.model, arm, _qpos_at_targets(robot, arm), position, orientation)
    move_joints(robot, arm, solution.joints)


def move_linear(
    robot: Robot,
    arm: Embodiment,
    end: Sequence[float],
    orientation: Sequence[float] | None = None,
    speed: float = LINEAR_SPEED,
    until: Callable[[], bool] | None = None,
) -> bool:
    """Move the end effector along a straight line to ``end`` at ``speed``, keeping ``orientation``.

    The targets of the line are solved first, so an unreachable line is refused before anything
    moves. ``until`` is checked after every control period; when it returns True the motion stops
    where it is.

    Returns:
        True if ``until`` stopped the motion, False if it reached ``end``.

    Raises:
        UnreachableTargetError: a point of the line is out of reach.
    """
    start = ee_pos(robot, arm)
    end = np.asarray(end, dtype=float)
    length = float(np.linalg.norm(end - start))
    waypoints = [
        start + (end - start) * s for s in np.linspace(0, 1, max(2, math.ceil(length / _LINE_STEP) + 1))
    ]
    qpos = _qpos_at_targets(robot, arm)
    adr = [robot.sim.model.joint(j).qposadr[0] for j in arm.joints]
    joints = []
    for point in waypoints[1:]:
        solution = solve_ik(robot.sim.model, arm, qpos, point, orientation)
        qpos[adr] = solution.joints
        joints.append(np.array(solution.joints))
    steps = max(1, math.ceil(length / speed / robot.sim.control_dt))
    times = np.linspace(0, len(joints), steps + 1)[1:]
    path = np.vstack([robot.sim.targets(arm.actuators), *joints])
    for t in times:
        k = min(int(t), len(joints) - 1)
        q = path[k] + (path[k + 1] - path[k]) * (t - k)
        robot.sim.set_targets(dict(zip(arm.actuators, q, strict=True)))
        robot.sim.step_control()
        if until is not None and until():
            return True
    return False
