"""``Embodiment``: one arm of a robot, named by its parts in the MuJoCo model (robots are data)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmReach:
    """Where an arm stands and how far its hand reaches, as trial scenes are laid out around them.

    Attributes:
        base: (x, y) of the arm's base on the table [m], the centre of the room it needs.
        clearance: radius around the base kept free of objects [m]: an object there blocks the shoulder.
        shoulder_z: height of the shoulder above the table top [m].
        radius: how far from the shoulder the hand reaches pointing down [m].
    """

    base: tuple[float, float]
    clearance: float
    shoulder_z: float
    radius: float

    @property
    def disc(self) -> tuple[float, float, float]:
        """(x, y, radius) [m] of the base's keep-out disc, as ``sim.scene.sample_positions`` takes them."""
        return (*self.base, self.clearance)

    def reaches(self, point: Sequence[float]) -> bool:
        """Whether the hand, pointing down, reaches ``point`` (x, y, z) [m]."""
        x, y = self.base
        return bool(np.linalg.norm(np.asarray(point) - [x, y, self.shoulder_z]) <= self.radius)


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
        reach: where the arm stands and how far it reaches, for laying out trial scenes.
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
    reach: ArmReach

    @classmethod
    def prefixed(
        cls,
        name: str,
        prefix: str,
        joints: Sequence[str],
        fingers: Sequence[str],
        gripper_open: tuple[float, ...],
        gripper_closed: tuple[float, ...],
        gripper_force_range: tuple[float, float],
        home: tuple[float, ...],
        reach: ArmReach,
    ) -> Embodiment:
        """An arm whose parts are all named ``<prefix>/<part>``, as on both ALOHA and the KUKA.

        Each actuator is named after the joint it drives; the end effector is ``<prefix>/gripper``.
        """
        named = tuple(f"{prefix}/{joint}" for joint in joints)
        return cls(
            name=name,
            joints=named,
            actuators=named,
            end_effector=f"{prefix}/gripper",
            gripper_actuators=tuple(f"{prefix}/{finger}" for finger in fingers),
            gripper_open=gripper_open,
            gripper_closed=gripper_closed,
            gripper_force_range=gripper_force_range,
            home=home,
            reach=reach,
        )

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
