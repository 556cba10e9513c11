"""``Insert`` and ``Push_towards`` (placeholder until the insertion controller lands)."""

from __future__ import annotations

from chain_of_modality.robot.aloha import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.perception import Location
from chain_of_modality.robot.world import Robot


def insert(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Insert the held object into the receptacle at ``location`` with ``force`` (0-100)."""
    raise RobotError("Insert is not implemented on this robot yet")


def push_towards(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Push the held or touched object towards ``location`` with ``force`` (0-100)."""
    raise RobotError("Push_towards is not implemented on this robot yet")
