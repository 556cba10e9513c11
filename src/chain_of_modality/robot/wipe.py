"""``Wipe`` (placeholder until the wiping controller lands)."""

from __future__ import annotations

from chain_of_modality.robot.aloha import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.perception import Location
from chain_of_modality.robot.world import Robot


def wipe(robot: Robot, arm: Embodiment, location: Location, force: float, direction: str | None) -> None:
    """One stroke of the held tool across the surface at ``location``."""
    raise RobotError("Wipe is not implemented on this robot yet")
