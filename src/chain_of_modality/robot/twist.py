"""``Twist``: turning the wrist, and with it what the hand holds (a cap on its thread).

Only the last joint of the arm (``wrist_rotate``) moves, along a minimum-jerk path; the rest of the
arm keeps its targets, so a gripped cap turns about the wrist's axis where the hand is. The
direction is seen from above: 'counterclockwise' is a positive turn about the world's +z axis.
With the hand pointing down the wrist's axis points along -z, so a counterclockwise twist there
lowers the joint angle; the sign is read from the axis each time, not assumed.
"""

from __future__ import annotations

import math

import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.motion import move_joints
from chain_of_modality.robot.world import Robot

TWIST_SPEED = 1.5
"""[rad/s] mean speed of the wrist during a twist."""

_MIN_VERTICAL = math.cos(math.radians(45))  # the wrist's axis must be within 45 deg of vertical
_MIN_TWIST_TIME = 0.3  # [s]
# [rad] a turn ending this little past the wrist's limit stops at the limit: the joint's range is a
# hair under a half turn either way of its middle (175 deg on the iiwa), where a hand grasping a round
# object sits, and a half-turn twist then falls short by a few degrees rather than not at all
_LIMIT_SLACK = math.radians(12)


class TwistLimitError(RobotError):
    """A twist would take the wrist past its joint limit; the message says how far it can turn."""


class TwistOrientationError(RobotError):
    """The hand does not point up or down, so a turn seen from above is not a wrist turn."""


def twist(robot: Robot, arm: Embodiment, direction: str, angle: float) -> None:
    """Rotate the wrist by ``angle`` degrees, 'clockwise' or 'counterclockwise' seen from above.

    Raises:
        TwistOrientationError: the wrist's axis is more than 45 deg from vertical.
        TwistLimitError: the turn would end more than ``_LIMIT_SLACK`` (12 deg) past the wrist's
            joint limit (checked before moving); one ending closer to it stops at the limit.
    """
    model, data = robot.sim.model, robot.sim.data
    joint = model.joint(arm.joints[-1])
    vertical = float(data.xaxis[joint.id][2])  # the joint's axis in the world, +z component
    if abs(vertical) < _MIN_VERTICAL:
        tilt = math.degrees(math.acos(min(1.0, abs(vertical))))
        raise TwistOrientationError(
            f"Twist needs the {arm.name} hand pointing down (its wrist axis is {tilt:.0f} deg from "
            "vertical); Grasp the object from above first"
        )
    about_z = 1.0 if direction == "counterclockwise" else -1.0
    targets = robot.sim.targets(arm.actuators)
    start = float(targets[-1])
    goal = start + about_z * math.copysign(math.radians(angle), vertical)
    low, high = (float(v) for v in joint.range)
    if low - _LIMIT_SLACK <= goal <= high + _LIMIT_SLACK:
        goal = min(max(goal, low), high)  # a half turn from the wrist's middle ends at its stop
    else:
        room = math.degrees(high - start if goal > high else start - low)
        raise TwistLimitError(
            f"Twist {direction} by {angle:g} deg would take the {arm.name} wrist past its joint limit: "
            f"it can turn at most {max(room, 0.0):.0f} deg {direction} from where it is"
        )
    targets[-1] = goal
    duration = max(_MIN_TWIST_TIME, math.radians(angle) / TWIST_SPEED)
    move_joints(robot, arm, np.asarray(targets), duration)
