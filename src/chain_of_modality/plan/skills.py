"""The skill vocabulary: one list, used by prompts, the plan parser, the compiler and the robot API."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

Arm = Literal["left", "right"]
"""An arm of the robot, and the hand of the person in the demonstration that it stands for."""
TwistDirection = Literal["clockwise", "counterclockwise"]
"""Which way a ``Twist`` turns, seen from above."""

ARMS: tuple[Arm, ...] = get_args(Arm)
TWIST_DIRECTIONS: tuple[TwistDirection, ...] = get_args(TwistDirection)
MOTION_DIRECTIONS = ("left", "right", "forward", "backward", "up", "down")
FORCE_RANGE = (0.0, 100.0)
ANGLE_RANGE = (0.0, 1080.0)


@dataclass(frozen=True)
class Param:
    """One parameter of a skill.

    Attributes:
        name: keyword in the canonical text (``force``, ``object``, ...).
        kind: ``"arm"``, ``"name"`` (a scene object), ``"force"`` (0-100), ``"angle"`` (degrees),
            ``"twist"`` (a twist direction) or ``"motion"`` (a motion direction).
        required: whether every step of the skill must carry it.
        meaning: one line for prompts and docs.
    """

    name: str
    kind: str
    required: bool
    meaning: str


@dataclass(frozen=True)
class Skill:
    """A primitive skill: its name, its parameters in canonical order, and what it does."""

    name: str
    params: tuple[Param, ...]
    meaning: str

    def param(self, name: str) -> Param | None:
        """The parameter called ``name``, or None."""
        return next((p for p in self.params if p.name == name), None)


_ARM = Param("arm", "arm", True, "which arm/hand acts: 'left' or 'right'")


def _object(required: bool, meaning: str) -> Param:
    return Param("object", "name", required, meaning)


def _force(required: bool, meaning: str) -> Param:
    return Param("force", "force", required, meaning + " (0-100)")


SKILLS: tuple[Skill, ...] = (
    Skill(
        "Move_to",
        (
            _ARM,
            Param("target", "name", True, "scene object to move the hand to"),
            _force(False, "contact force when pushing against the target"),
        ),
        "move the hand to an object; with a force, push against it",
    ),
    Skill(
        "Grasp",
        (_ARM, _object(False, "object grasped"), _force(True, "grip force")),
        "close the hand on an object with a grip force",
    ),
    Skill("Release", (_ARM, _object(False, "object released")), "open the hand and let go"),
    Skill(
        "Twist",
        (
            _ARM,
            Param("direction", "twist", True, "'clockwise' or 'counterclockwise' seen from above"),
            Param("angle", "angle", True, "rotation of the wrist in degrees"),
        ),
        "rotate the wrist, turning what the hand holds; with the hand open (after a Release) it turns "
        "only the hand, e.g. back to its start before grasping again, as in turning a cap in several "
        "twists",
    ),
    Skill(
        "Push_towards",
        (_ARM, Param("target", "name", True, "object pushed towards"), _force(True, "pushing force")),
        "push the held or touched object towards a target",
    ),
    Skill(
        "Insert",
        (_ARM, Param("target", "name", True, "receptacle inserted into"), _force(True, "insertion force")),
        "insert the held object into a receptacle",
    ),
    Skill(
        "Press",
        (_ARM, _object(True, "object pressed"), _force(True, "pressing force")),
        "press down on an object and let go",
    ),
    Skill(
        "Hit",
        (_ARM, _object(True, "object struck"), _force(True, "strike force (loudness)")),
        "strike an object once",
    ),
    Skill(
        "Wipe",
        (
            _ARM,
            _object(True, "surface wiped"),
            _force(True, "pressing force while wiping"),
            Param("direction", "motion", False, "stroke direction, e.g. 'left' or 'right'"),
        ),
        "wipe across a surface while pressing on it",
    ),
    Skill("Lift", (_ARM, _object(False, "object lifted")), "lift the hand (and what it holds) up"),
)

SKILLS_BY_NAME: dict[str, Skill] = {skill.name: skill for skill in SKILLS}

PROGRAM_SKILLS: tuple[str, ...] = ("Find", *SKILLS_BY_NAME)
"""The names a robot program may import from ``skills``: ``Find`` (perception), then every plan skill."""
