"""``Robot``: one robot in one scene, the state every skill reads and moves.

It holds the simulation, the robot's arms, the scene's object names (with their aliases, so that a
program may say ``bottle cap`` for ``cap``), perception for ``Find``, and what each gripper holds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from chain_of_modality.plan.aliases import AliasTable, normalise_name
from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import UnknownArmError, UnknownObjectError
from chain_of_modality.robot.perception import BoxSource, Location, Perception
from chain_of_modality.robot.sim import Simulation


class Robot:
    """A robot in a scene.

    Args:
        sim: the simulation of the scene with the robot in it.
        arms: the robot's arms by name.
        objects: the scene objects a program may name (body names), with their aliases.
        robot_bodies: the robot's own bodies (dropped from the camera's points).
        box_source: where ``Find`` gets boxes; None uses the segmentation.

    Attributes:
        held: per arm, the object its gripper closed on (None: empty or unknown).
    """

    def __init__(
        self,
        sim: Simulation,
        arms: Mapping[str, Embodiment],
        objects: Mapping[str, Sequence[str]],
        robot_bodies: frozenset[str],
        box_source: BoxSource | None = None,
    ) -> None:
        self.sim = sim
        self.arms = dict(arms)
        self.objects = tuple(objects)
        self._names = AliasTable(objects)
        self.perception = Perception(sim.model, self.objects, robot_bodies, box_source)
        self.held: dict[str, str | None] = dict.fromkeys(self.arms)

    def close(self) -> None:
        """Free the camera's OpenGL context."""
        self.perception.close()

    def arm(self, name: object) -> Embodiment:
        """The arm called ``name``.

        Raises:
            UnknownArmError: no such arm; the message lists the arms.
        """
        if isinstance(name, str) and name in self.arms:
            return self.arms[name]
        valid = ", ".join(repr(arm) for arm in self.arms)
        raise UnknownArmError(f"unknown arm {name!r}; the arms are: {valid}")

    def object_name(self, name: object) -> str:
        """The scene name of the object a program calls ``name`` (through the task's aliases).

        Raises:
            UnknownObjectError: neither a scene object nor an alias; the message lists the names.
        """
        if isinstance(name, str):
            canonical = self._names.canonical(name)
            if canonical in self.objects:
                return canonical
        valid = ", ".join(repr(o) for o in self.objects)
        shown = normalise_name(name) if isinstance(name, str) else name
        raise UnknownObjectError(f"the scene has no object {shown!r}; its objects are: {valid}")

    def find(self, name: object) -> Location:
        """Where the object is now, seen from the robot's camera (see ``perception``)."""
        return self.perception.find(self.sim.data, self.object_name(name))
