"""The reaching and gripping skills: ``Move_to``, ``Grasp``, ``Release``, ``Lift``.

Each is a short controller made of the motions in ``motion``: find the object, choose how to
approach it from what the camera sees (from above, or from the side when something stands on
it, as a cap on a bottle), move, close the fingers with the asked force.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import UnreachableTargetError
from chain_of_modality.robot.ik import solve_ik
from chain_of_modality.robot.motion import (
    ee_orientation,
    ee_pos,
    move_linear,
    move_to_pose,
    side_on,
    top_down,
)
from chain_of_modality.robot.perception import CAMERA, Location
from chain_of_modality.robot.world import Robot

HOVER = 0.06
"""[m] ``Move_to`` an object stops this far above its top."""

LIFT_HEIGHT = 0.1
"""[m] ``Lift`` raises the hand this much."""

_GRIPPER_TIME = 0.6  # [s] for the fingers to close or open
_TOP_GRIP_DEPTH = 0.012  # [m] the pads' centre below an object's top in a grasp from above
_SIDE_GRIP_HEIGHT = 0.45  # share of an object's height where a side grasp holds it
_SIDE_APPROACH = 0.08  # [m] a side grasp starts this far back from the object
_ROUND_WIDTH = 0.065  # [m] an object up to this wide and as wide as long is grasped at any yaw
_ROUND_TOLERANCE = 0.12  # share by which its seen width and length may differ
_START_CLEARANCE = 0.03  # [m] a grasp's start beside an object is reached from this far above its top
_WRIST_YAWS = tuple(np.radians([0, 45, -45, 90, -90, 135, -135, 180]))  # candidate yaws of a round grasp
_START_STEP = 0.02  # [m] or from lower, in these steps, where the arm does not reach so high
_AT_OBJECT = 0.015  # [m] the hand is already at an object when its pads are this close to the grasp point


def gripper_force(arm: Embodiment, force: float) -> float:
    """Force limit of each finger actuator [N] for a ``Grasp`` force on the 0-100 scale."""
    low, high = arm.gripper_force_range
    return low + (high - low) * force / 100


def close_gripper(robot: Robot, arm: Embodiment, force: float) -> None:
    """Close the fingers, each pushing with at most ``gripper_force(arm, force)``."""
    for actuator in arm.gripper_actuators:
        robot.sim.set_force_limit(actuator, gripper_force(arm, force))
    robot.sim.set_targets(dict(zip(arm.gripper_actuators, arm.gripper_closed, strict=True)))
    robot.sim.run_for(_GRIPPER_TIME)


def open_gripper(robot: Robot, arm: Embodiment) -> None:
    """Open the fingers fully."""
    for actuator in arm.gripper_actuators:
        robot.sim.set_force_limit(actuator, arm.gripper_force_range[1])
    robot.sim.set_targets(dict(zip(arm.gripper_actuators, arm.gripper_open, strict=True)))
    robot.sim.run_for(_GRIPPER_TIME)


def best_orientation(
    robot: Robot, arm: Embodiment, position: Sequence[float], yaw: float = 0.0
) -> np.ndarray | None:
    """Pointing down if the arm can reach ``position`` so, else None (any orientation)."""
    orientation = top_down(robot, arm, yaw)
    try:
        solve_ik(robot.sim.model, arm, robot.sim.data.qpos, position, orientation)
    except UnreachableTargetError:
        return None
    return orientation


def move_to(robot: Robot, arm: Embodiment, target: Location | Sequence[float]) -> None:
    """Bring the end effector to where a grasp of an object starts, or to a raw point.

    For an object that is ``HOVER`` above its top, pointing down (or, for an object something
    stands on, ``_SIDE_APPROACH`` back from its side): a ``Grasp`` that follows goes straight in.
    """
    if isinstance(target, Location):
        start, _, orientation = _approach(robot, arm, target)
        _reach_start(robot, arm, target, start, orientation)
        return
    goal = np.asarray(target, dtype=float)
    move_to_pose(robot, arm, goal, best_orientation(robot, arm, goal))


def grasp(robot: Robot, arm: Embodiment, location: Location | None, force: float) -> None:
    """Close the gripper with ``force`` (0-100), first reaching ``location``'s object if given.

    The hand reaches the object from above, or from the side when something stands on it (a cap
    on a bottle); from where a ``Move_to`` of the object left it, it goes straight in.
    """
    if location is not None:
        start, point, orientation = _approach(robot, arm, location)
        here = ee_pos(robot, arm)
        if np.linalg.norm(here - point) >= _AT_OBJECT:
            open_gripper(robot, arm)
            if np.linalg.norm(here - start) >= _AT_OBJECT:
                _reach_start(robot, arm, location, start, orientation)
            move_linear(robot, arm, point, orientation)
    close_gripper(robot, arm, force)


def _reach_start(
    robot: Robot, arm: Embodiment, location: Location, start: np.ndarray, orientation: np.ndarray
) -> None:
    """Bring the hand to a grasp's start from above the object's top, where the arm reaches so high.

    A joint-space move straight to a start beside an object sweeps the hand low across the table,
    through the object itself on a long arm; arriving above the start and going straight down to it
    keeps the hand clear.
    """
    top = max(start[2], location.high[2] + _START_CLEARANCE)
    for height in np.arange(top, start[2], -_START_STEP):  # as high as the arm reaches so far out
        try:
            move_to_pose(robot, arm, [start[0], start[1], height], orientation)
        except UnreachableTargetError:
            continue
        move_linear(robot, arm, start, orientation)
        return
    move_to_pose(robot, arm, start, orientation)


def _approach(robot: Robot, arm: Embodiment, location: Location) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(start, grasp point, orientation) of a grasp of the object at ``location``."""
    if location.covered:
        return _approach_side(robot, arm, location)
    return _approach_top(robot, arm, location)


def _approach_top(
    robot: Robot, arm: Embodiment, location: Location
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From above, fingers closing across the object's narrow side, centred on its seen extent."""
    middle = _middle(location)
    point = np.array([middle[0], middle[1], max(location.high[2] - _TOP_GRIP_DEPTH, 0.01)])
    yaw = _mid_wrist_yaw(robot, arm, point) if _round(location) else _across_yaw(robot, arm, location)
    return point + [0, 0, HOVER], point, top_down(robot, arm, yaw)


def _mid_wrist_yaw(robot: Robot, arm: Embodiment, point: np.ndarray) -> float:
    """The yaw (of a few) that grasps at ``point`` with the wrist's last joint nearest mid-range.

    A round object may be grasped at any yaw; this one leaves the wrist the most room to twist
    either way (a wrist with less than a turn of range, as the iiwa's, needs it for a half-turn).
    """
    model = robot.sim.model
    joint = model.joint(arm.joints[-1])
    middle = float(np.mean(model.jnt_range[joint.id]))
    best, best_offset = 0.0, np.inf
    for yaw in _WRIST_YAWS:
        try:
            solution = solve_ik(model, arm, robot.sim.data.qpos, point, top_down(robot, arm, yaw))
        except UnreachableTargetError:
            continue
        offset = abs(solution.joints[-1] - middle)
        if offset < best_offset - 1e-3:
            best, best_offset = yaw, offset
    return best


def _across_yaw(robot: Robot, arm: Embodiment, location: Location) -> float:
    """The hand's yaw that closes the fingers across the object's long axis."""
    across = np.arctan2(location.axis[1], location.axis[0]) + np.pi / 2
    closing = _closing_axis(top_down(robot, arm))
    return _wrap_half_turn(across - np.arctan2(closing[1], closing[0]))


def _round(location: Location) -> bool:
    """Whether the object is as wide as long and small: the fingers may close across it any way.

    Its long axis is then noise, and the hand keeps its natural yaw (the wrist mid-range, room to
    twist half a turn either way). A long object lying diagonally also has a square extent, but
    the objects grasped from above that are so long do not fit ``_ROUND_WIDTH``.
    """
    width = (location.high - location.low)[:2]
    return width.max() <= _ROUND_WIDTH and width.min() >= (1 - _ROUND_TOLERANCE) * width.max()


def _approach_side(
    robot: Robot, arm: Embodiment, location: Location
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From the arm's side, horizontally, at ``_SIDE_GRIP_HEIGHT`` of the object's height."""
    middle = _covered_middle(robot, location)
    point = np.array([middle[0], middle[1], location.high[2] * _SIDE_GRIP_HEIGHT])
    direction = point[:2] - robot.sim.arm_base(arm)[:2]
    direction /= np.linalg.norm(direction)
    start = point - _SIDE_APPROACH * np.array([direction[0], direction[1], 0.0])
    return start, point, side_on(direction)


def _middle(location: Location) -> np.ndarray:
    """The middle of the seen extent, the axis of an upright object.

    The camera sees an object's top and the sides facing away from it, whose points lie within
    the footprint but all on one side: their mean is off the axis by millimetres, enough for a
    twisted cap to rub round in the fingers.
    """
    return (location.low + location.high) / 2


def _covered_middle(robot: Robot, location: Location) -> np.ndarray:
    """The axis of an upright object whose top is hidden (a wide cap on a jar).

    The camera then sees only the side facing it: the seen extent is the full width across the
    line of sight but half of it along, so the middle is off the axis by up to a radius. Along the
    horizontal axis nearer the line of sight, the axis lies half the width back from the face
    towards the camera; across it, in the middle.
    """
    middle = _middle(location)
    towards = robot.sim.data.cam(CAMERA).xpos[:2] - middle[:2]
    along = int(abs(towards[1]) > abs(towards[0]))
    half_width = (location.high - location.low)[1 - along] / 2
    face = location.high[along] if towards[along] > 0 else location.low[along]
    middle[along] = face - np.sign(towards[along]) * half_width
    return middle


def lift(robot: Robot, arm: Embodiment, height: float = LIFT_HEIGHT) -> None:
    """Raise the end effector straight up by ``height``, keeping its orientation."""
    move_linear(robot, arm, ee_pos(robot, arm) + [0, 0, height], ee_orientation(robot, arm))


def _closing_axis(orientation: np.ndarray) -> np.ndarray:
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, orientation)
    return matrix.reshape(3, 3)[:, 1]


def _wrap_half_turn(angle: float) -> float:
    """The angle in [-pi/2, pi/2): a parallel gripper closes the same way at angle and angle + pi."""
    return float((angle + np.pi / 2) % np.pi - np.pi / 2)
