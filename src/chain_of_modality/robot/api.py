"""The skill API that robot programs call: the same eleven skills on every robot.

A program sees only the functions of :meth:`SkillAPI.namespace` (``from skills import Grasp``);
each checks its arguments, then runs its controller on the robot, blocking until the motion is done
in simulation time. The docstrings below are the API's documentation for programs: the model that
writes code is shown them as they are.
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Callable, Sequence

import numpy as np

from chain_of_modality.plan.skills import (
    ANGLE_RANGE,
    FORCE_RANGE,
    MOTION_DIRECTIONS,
    PROGRAM_SKILLS,
    TWIST_DIRECTIONS,
)
from chain_of_modality.robot import contact, insert, skills, twist, wipe
from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import SkillArgumentError, UnreachableTargetError
from chain_of_modality.robot.perception import Location
from chain_of_modality.robot.world import Robot

Target = str | Sequence[float]
"""An object's name (or alias), or a position ``(x, y, z)`` [m] such as ``Find`` returns."""

SKILL_NAMES = PROGRAM_SKILLS
"""The names a program may import from ``skills``."""

WORKSPACE_SLACK = 3.0
"""A raw point target farther than this many reaches from the arm's shoulder (past the table) is
refused before any inverse kinematics (a point 100 km away would have it plan ~2e7 waypoints)."""

_NAME_CHARS = 100  # longest arm or object name passed on (longer ones are refused, quoted shortly)
_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60


class SkillAPI:
    """The skills of one robot in one scene, as programs call them.

    Args:
        robot: the robot they move.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    def namespace(self) -> dict[str, Callable[..., object]]:
        """The skills by name, for a program's ``from skills import ...``."""
        return {name: getattr(self, name) for name in SKILL_NAMES}

    def Find(self, name: str) -> Location:
        """Locate an object by name with the robot's camera.

        Returns the mean (x, y, z) [m] of the object's visible surface, a 3-tuple that can be
        indexed or passed as the ``target`` of other skills. Raises an error if the object is not
        seen or not in the scene (the message lists the scene's objects).
        """
        return self.robot.find(_name(name))

    def Move_to(self, arm: str, target: Target, force: float | None = None) -> None:
        """Move the arm's hand to a target.

        The target is an object (by name or ``Find`` result: the hand stops above it) or a raw
        (x, y, z) point [m]. With a ``force`` (0-100) the hand, or what it holds, is pushed
        against the target with that force.
        """
        embodiment = self._arm(arm)
        if force is None:
            goal = self.robot.find(_name(target)) if isinstance(target, str) else target
            skills.move_to(self.robot, embodiment, self._point_or_location(goal, embodiment))
        else:
            insert.push_towards(self.robot, embodiment, self._location(target, embodiment), _force(force))

    def Grasp(self, arm: str, object: str | None = None, force: float = 50) -> None:
        """Close the arm's gripper with a grip ``force`` (0-100: light < 34 <= medium < 67 <= firm).

        With an ``object`` the hand first reaches it (from above, or from the side if something
        stands on it); without one, or when the hand holds that object already, it closes where
        it is.
        """
        embodiment = self._arm(arm)
        grip = _force(force)
        name = None if object is None else self.robot.object_name(_name(object))
        if name is not None and self.robot.held[arm] == name:
            skills.close_gripper(self.robot, embodiment, grip)  # already in hand: a new grip in place
            return
        location = None if name is None else self.robot.find(name)
        skills.grasp(self.robot, embodiment, location, grip)
        self.robot.held[arm] = name

    def Release(self, arm: str, object: str | None = None) -> None:
        """Open the arm's gripper and let go of what it holds (``object`` is only documentation)."""
        embodiment = self._arm(arm)
        if object is not None:
            self.robot.object_name(_name(object))
        skills.open_gripper(self.robot, embodiment)
        self.robot.held[arm] = None

    def Twist(self, arm: str, direction: str, angle: float) -> None:
        """Rotate the arm's wrist by ``angle`` degrees, turning what the hand holds.

        ``direction`` is 'clockwise' or 'counterclockwise', seen from above.
        """
        embodiment = self._arm(arm)
        twist.twist(self.robot, embodiment, _choice(direction, TWIST_DIRECTIONS, "direction"), _angle(angle))

    def Push_towards(self, arm: str, target: Target, force: float) -> None:
        """Push the held or touched object towards a target with a ``force`` (0-100)."""
        self._with_force(insert.push_towards, arm, target, force)

    def Insert(self, arm: str, target: Target, force: float) -> None:
        """Insert the held object into a receptacle (``target``), pushing with ``force`` (0-100)."""
        self._with_force(insert.insert, arm, target, force)

    def Press(self, arm: str, object: Target, force: float) -> None:
        """Press down on an object with the closed hand with ``force`` (0-100), then let go."""
        self._with_force(contact.press, arm, object, force)

    def Hit(self, arm: str, object: Target, force: float) -> None:
        """Strike an object once from above; ``force`` (0-100) sets the strike's peak force (loudness)."""
        self._with_force(contact.hit, arm, object, force)

    def Wipe(self, arm: str, object: Target, force: float, direction: str | None = None) -> None:
        """Wipe the held tool across a surface (``object``), pressing with ``force`` (0-100).

        One stroke towards ``direction``: 'left', 'right', 'forward' or 'backward', as seen by
        the person facing the table.
        """
        embodiment = self._arm(arm)
        chosen = None if direction is None else _choice(direction, MOTION_DIRECTIONS, "direction")
        wipe.wipe(self.robot, embodiment, self._location(object, embodiment), _force(force), chosen)

    def Lift(self, arm: str, object: str | None = None) -> None:
        """Raise the arm's hand (and what it holds) straight up by 10 cm."""
        embodiment = self._arm(arm)
        if object is not None:
            self.robot.object_name(_name(object))
        skills.lift(self.robot, embodiment)

    def _with_force(self, skill: Callable[..., None], arm: str, target: object, force: float) -> None:
        """Run a controller that takes the arm, the target's location and a force, checked in that order."""
        embodiment = self._arm(arm)
        skill(self.robot, embodiment, self._location(target, embodiment), _force(force))

    def _arm(self, arm: object) -> Embodiment:
        return self.robot.arm(_name(arm, "arm"))

    def _location(self, target: object, arm: Embodiment) -> Location:
        if isinstance(target, str):
            return self.robot.find(_name(target))
        point = self._point_or_location(target, arm)
        return point if isinstance(point, Location) else Location(np.array([point]), "point")

    def _point_or_location(self, target: object, arm: Embodiment) -> Location | np.ndarray:
        """A ``Find`` result as it is, or a raw point checked to lie in the arm's workspace."""
        if isinstance(target, Location):
            return target
        if isinstance(target, Sequence) and not isinstance(target, str) and len(target) == 3:
            point = np.array([_number(v, "target") for v in target])
            reach = arm.reach
            distance = math.dist(point.tolist(), [*reach.base, reach.shoulder_z])  # no overflow at 1e300
            if distance > WORKSPACE_SLACK * reach.radius:
                shown = ", ".join(f"{v:.3g}" for v in point)
                raise UnreachableTargetError(
                    f"the target ({shown}) is {distance:.3g} m from the {arm.name} arm's shoulder, "
                    f"outside the robot's workspace (it reaches about {reach.radius:.2f} m)"
                )
            return point
        raise SkillArgumentError(
            "target must be an object's name or an (x, y, z) position such as Find returns, "
            f"got {_shown(target)}"
        )


def _shown(value: object) -> str:
    """A repr a few dozen characters long, whatever the value (a program may pass a 6 MB string)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of {value.bit_length()} bits"
    return _REPR.repr(value)


def _name(value: object, what: str = "object") -> str:
    """``value`` if it is a string of sane length (names are looked up, and quoted in errors).

    Checked here, in a bounded repr, so that no error down the line quotes a 6 MB string or a
    nested list of a billion items in full.
    """
    if not isinstance(value, str):
        raise SkillArgumentError(f"{what} names are strings, got {_shown(value)}")
    if len(value) > _NAME_CHARS:
        raise SkillArgumentError(f"{what} names have at most {_NAME_CHARS} characters, got {_shown(value)}")
    return value


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise SkillArgumentError(f"{what} must be a number, got {_shown(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise SkillArgumentError(f"{what} must be finite, got {_shown(value)}")
    return number


def _within(value: object, what: str, bounds: tuple[float, float], unit: str = "") -> float:
    number = _number(value, what)
    low, high = bounds
    if not low <= number <= high:
        raise SkillArgumentError(f"{what} must be between {low:g} and {high:g}{unit}, got {number:g}")
    return number


def _force(value: object) -> float:
    return _within(value, "force", FORCE_RANGE)


def _angle(value: object) -> float:
    return _within(value, "angle", ANGLE_RANGE, " degrees")


def _choice(value: object, choices: tuple[str, ...], what: str) -> str:
    if value not in choices:
        raise SkillArgumentError(
            f"{what} must be one of {', '.join(map(repr, choices))}, got {_shown(value)}"
        )
    return str(value)
