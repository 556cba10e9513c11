"""The robots programs can run on, by name (``--robot aloha``, ``--robot kuka``)."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import mujoco

from chain_of_modality.robot.aloha import ALOHA_ARMS, aloha_spec
from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.kuka import KUKA_ARMS, kuka_assets, kuka_spec


class UnknownRobotError(RobotError):
    """A robot name is not one of :data:`ROBOTS`; the message lists them."""


@dataclass(frozen=True)
class RobotModel:
    """A robot: its arms, and how its bodies go into a scene.

    Attributes:
        name: as on the command line.
        summary: one line for listings.
        arms: the arms by program name.
        spec: ``() -> MjSpec`` of the robot alone, in the scene's frame (table top at z = 0).
        assets: ``() -> object`` that finds the robot's installed assets and raises a ``RobotError``
            saying what to install when they are missing; None when they come with the package's
            own dependencies.
    """

    name: str
    summary: str
    arms: Mapping[str, Embodiment]
    spec: Callable[[], mujoco.MjSpec]
    assets: Callable[[], object] | None = None

    def attach(self, scene: mujoco.MjSpec) -> frozenset[str]:
        """Attach the robot into ``scene`` (changed in place); returns the names of its bodies."""
        robot = self.spec()
        names = frozenset(body.name for body in robot.bodies if body.name)
        frame = scene.worldbody.add_frame(name=self.name)
        scene.attach(robot, frame=frame, prefix="")
        return names


ROBOTS: dict[str, RobotModel] = {
    "aloha": RobotModel(
        "aloha", "bimanual ViperX 300 S (ALOHA), from gym-aloha's MJCF", ALOHA_ARMS, aloha_spec
    ),
    "kuka": RobotModel(
        "kuka",
        "bimanual KUKA LBR iiwa 7 R800 with parallel grippers, from pybullet_data's URDF",
        KUKA_ARMS,
        kuka_spec,
        kuka_assets,
    ),
}
"""Every robot by name."""

DEFAULT_ROBOT = "aloha"
"""The robot programs run on unless told otherwise (``--robot``)."""


def get_robot(name: str) -> RobotModel:
    """The robot called ``name``.

    Raises:
        UnknownRobotError: no such robot; the message lists the robots.
        RobotError: the robot's assets are not installed; the message says what to install.
    """
    if name in ROBOTS:
        robot = ROBOTS[name]
        if robot.assets is not None:
            robot.assets()
        return robot
    close = difflib.get_close_matches(name, list(ROBOTS), n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    raise UnknownRobotError(f"unknown robot {name!r}; {hint}robots are {', '.join(sorted(ROBOTS))}")
