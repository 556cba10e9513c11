"""The robots programs can run on, by name (``--robot aloha``, ``--robot kuka``, ``--robot viperx``).

A robot is data: one module with its arms (``Embodiment``) and its spec, and one line here.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import mujoco

from chain_of_modality.robot.aloha import ALOHA_ARMS, aloha_spec
from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import RobotError
from chain_of_modality.robot.kuka import KUKA_ARMS, kuka_assets, kuka_spec
from chain_of_modality.robot.viperx import VIPERX_ARMS, viperx_spec


class UnknownRobotError(RobotError):
    """A robot name is not one of :data:`ROBOTS`; the message lists them."""


class MissingArmError(RobotError):
    """A task needs an arm the robot does not have; the message names both."""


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

    @property
    def base_discs(self) -> tuple[tuple[float, float, float], ...]:
        """(x, y, radius) [m] around the arms' bases, kept free of objects in trial scenes."""
        return tuple(arm.reach.disc for arm in self.arms.values())

    def require_arms(self, arms: Iterable[str], task: str) -> None:
        """Refuse ``task`` on this robot unless it has every arm in ``arms``.

        Raises:
            MissingArmError: an arm is missing; the message names the arms needed and those there are.
        """
        needed = sorted(set(arms))
        if not set(needed) <= set(self.arms):
            raise MissingArmError(
                f"task {task!r} needs the arms {', '.join(map(repr, needed))}; "
                f"robot {self.name!r} has {', '.join(map(repr, self.arms))}"
            )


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
    "viperx": RobotModel("viperx", "one ViperX 300 S, ALOHA's right arm alone", VIPERX_ARMS, viperx_spec),
}
"""Every robot by name."""

TABLE_II_ROBOTS = ("aloha", "kuka")
"""The two robots of the paper's Table II, which ``com bench robot`` compares unless told otherwise."""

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
