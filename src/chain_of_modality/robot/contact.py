"""``Press`` and ``Hit`` (placeholder until the pressing and striking controllers land)."""

from __future__ import annotations

from chain_of_modality.robot.aloha import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.perception import Location
from chain_of_modality.robot.world import Robot


def press(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Press down on the object at ``location`` with ``force`` (0-100)."""
    raise RobotError("Press is not implemented on this robot yet")


def hit(robot: Robot, arm: Embodiment, location: Location, force: float) -> None:
    """Strike the object at ``location`` once with ``force`` (0-100)."""
    raise RobotError("Hit is not implemented on this robot yet")
