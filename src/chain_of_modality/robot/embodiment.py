"""``Embodiment``: one arm of a robot, named by its parts in the MuJoCo model (robots are data)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Embodiment:
    """One arm of a robot, by the names of its parts in the MuJoCo model.

    Attributes:
        name: the arm's name in programs, e.g. ``"left"``.
        joints: the arm's joints from base to wrist (the ones inverse kinematics moves).
        actuators: position actuators of ``joints``, in the same order.
        end_effector: the site the skills move to a target.
        gripper_actuators: position actuators of the gripper's fingers.
        gripper_open: actuator targets that open the gripper, one per gripper actuator.
        gripper_closed: actuator targets that close the gripper, one per gripper actuator; they may lie
            past the fingers' joint limits, so that a closed gripper pushes with its force limit.
        gripper_force_range: (at force 0, at force 100) of each gripper actuator's force limit [N].
        home: joint positions of the rest pose, one per joint [rad or m].
    """

    name: str
    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    end_effector: str
    gripper_actuators: tuple[str, ...]
    gripper_open: tuple[float, ...]
    gripper_closed: tuple[float, ...]
    gripper_force_range: tuple[float, float]
    home: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.actuators) != len(self.joints) or len(self.home) != len(self.joints):
            raise ValueError(f"arm {self.name!r}: joints, actuators and home must have the same length")
        n = len(self.gripper_actuators)
        if len(self.gripper_open) != n or len(self.gripper_closed) != n:
            raise ValueError(f"arm {self.name!r}: one open and one closed target per gripper actuator")
        low, high = self.gripper_force_range
        if not 0 <= low <= high:
            raise ValueError(
                f"arm {self.name!r}: gripper_force_range {self.gripper_force_range} is not 0 <= low <= high"
            )
