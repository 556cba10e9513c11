"""``Twist``: turning the wrist (placeholder until the bottle-opening controller lands)."""

from __future__ import annotations

from chain_of_modality.robot.aloha import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.world import Robot


def twist(robot: Robot, arm: Embodiment, direction: str, angle: float) -> None:
    """Rotate the wrist by ``angle`` degrees in ``direction`` seen from above."""
    raise RobotError("Twist is not implemented on this robot yet")
