"""The task interface, task variations and the errors of both.

A task is one module of ``tasks/`` that knows everything about one manipulation task: the scene
objects it adds to the table, how they are randomised, the ground-truth plan and how a person
performs it. The module publishes a :class:`Task` named ``TASK``; ``tasks/__init__.py`` collects
them into the registry, keyed by module name (dm_control's ``suite`` pattern).
"""

from __future__ import annotations

import dataclasses
import difflib
import sys
import typing
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from chain_of_modality.errors import UnknownTaskError, VariationError
from chain_of_modality.jsonfile import STRICT, validate_document
from chain_of_modality.plan import TaskPlan

if TYPE_CHECKING:
    import mujoco

    from chain_of_modality.robot.sim import Simulation
    from chain_of_modality.sim.performance import Performance

ForceModality = typing.Literal["emg", "audio"]


@dataclass(frozen=True, kw_only=True)
class Variation:
    """Base of every task's variation: the random choices that make one scene and demonstration.

    Subclasses are frozen dataclasses of JSON-friendly fields (numbers, strings, booleans,
    tuples of them, nested variation dataclasses); ``synth.json`` stores :meth:`to_json` and a
    later stage rebuilds the very scene with :meth:`from_json`.
    """

    # Read by pydantic when it validates a subclass, and passed on to the dataclasses inside it.
    __pydantic_config__ = STRICT

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types (tuples become lists)."""
        return _to_json(self)

    @classmethod
    def from_json(cls, document: Mapping[str, Any]) -> Variation:
        """Rebuild a variation from :meth:`to_json` output.

        Raises:
            VariationError: a field is missing, unknown or of the wrong type; the message names it.
        """
        return validate_document(document, cls, VariationError, label=cls.__name__)


@dataclass(frozen=True)
class Outcome:
    """Whether a robot did the task, read from the physics.

    Attributes:
        success: the task's success check passed.
        detail: one line for people: what was measured against what was needed.
        measures: the measured quantities by name (JSON-able), e.g. ``{"cap_turn_deg": 212.0}``.
    """

    success: bool
    detail: str
    measures: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types."""
        return {"success": self.success, "detail": self.detail, "measures": _to_json(dict(self.measures))}


class Judge(typing.Protocol):
    """A task's success check on one robot trial.

    It is made before the program runs, so that it can watch the physics while it does
    (``Simulation.observers``), and is asked for the outcome at the end.
    """

    def outcome(self) -> Outcome:
        """The trial's outcome, from what the physics did."""
        ...


@dataclass(frozen=True)
class RobotTask:
    """What a task adds for robots: its trial scenes, success check and hand-written oracle.

    Attributes:
        reference: ``() -> Variation``, the task's reference demonstration (fixed control
            parameters); ``com oracle`` and ``com execute`` without a demo use it.
        trial_variation: ``(variation, rng, unseen, robot=DEFAULT_ROBOT) -> Variation``, a new scene
            for one robot trial: the control parameters of ``variation`` (what the program encodes:
            counts, forces, directions, order) with a fresh draw of what the paper randomises
            (placement, bottle types, marker shapes and colours; ``unseen`` asks for the unseen
            objects), laid out for the robot's arms (``Embodiment.reach``, by robot name); it raises
            ``MissingArmError`` for a robot without an arm the task needs.
        judge: ``(variation, sim) -> Judge``, the success check of one trial.
        oracle: ``(variation) -> str``, the hand-written program (imports only from ``skills``).
    """

    reference: Callable[[], Variation]
    trial_variation: Callable[..., Variation]
    judge: Callable[[Any, Simulation], Judge]
    oracle: Callable[[Any], str]


@dataclass(frozen=True)
class Override:
    """One variation value that a user may set (``com synth --twists 3``).

    Declaring it is all it takes: ``com synth`` builds its task options from the registry's overrides.

    Attributes:
        name: keyword of ``sample_variation`` and, with dashes, the CLI option.
        kind: ``int``, ``str`` or ``bool`` (a flag).
        help: one line: meaning and valid values (``--help`` shows it after the task's name).
    """

    name: str
    kind: type
    help: str


@dataclass(frozen=True)
class Task:
    """A registered task: its knowledge, as the functions of its module.

    Attributes:
        name: the module name (``open_bottle``).
        summary: one line for listings.
        tags: experiment subsets the task belongs to (``analysis``, ``robot``, ``prompt_example``).
        force_modality: the force sensor of the paper's demonstrations of this task.
        objects: names of the task's scene objects (bodies), as plans and ``Find`` use them.
        aliases: object name -> other names a model may use for it.
        overrides: the variation values a user may set.
        variation_type: the module's :class:`Variation` subclass.
        sample_variation: ``(rng, **overrides) -> Variation``.
        add_objects: ``(spec, variation) -> None``, adds the objects to a scene.
        ground_truth_plan: ``(variation) -> TaskPlan``, the human-level plan without spans.
        perform: ``(variation, rng) -> Performance``, the scripted human demonstration.
        robot: the robot side (trials, success, oracle); None for a task robots do not do.
    """

    name: str
    summary: str
    tags: frozenset[str]
    force_modality: ForceModality
    objects: tuple[str, ...]
    aliases: Mapping[str, tuple[str, ...]]
    overrides: tuple[Override, ...]
    variation_type: type[Variation]
    sample_variation: Callable[..., Variation]
    add_objects: Callable[[mujoco.MjSpec, Any], None]
    ground_truth_plan: Callable[[Any], TaskPlan]
    perform: Callable[[Any, np.random.Generator], Performance]
    robot: RobotTask | None = None

    def variation(self, rng: np.random.Generator, **overrides: Any) -> Variation:
        """Sample a variation with some values fixed, checking the override names first.

        Raises:
            VariationError: an override is not one of this task's, or its value is invalid.
        """
        known = {override.name for override in self.overrides}
        for name in overrides:
            if name not in known:
                valid = ", ".join(sorted(known)) or "none"
                raise VariationError(f"task {self.name!r} has no override {name!r}; valid overrides: {valid}")
        return self.sample_variation(rng, **overrides)

    def variation_from_json(self, document: Mapping[str, Any]) -> Variation:
        """The variation stored in ``synth.json``."""
        return self.variation_type.from_json(document)


def lookup(tasks: Mapping[str, Task], name: str) -> Task:
    """The task called ``name``.

    Raises:
        UnknownTaskError: no such task; the message suggests the closest name.
    """
    if name in tasks:
        return tasks[name]
    close = difflib.get_close_matches(name, list(tasks), n=1, cutoff=0.4)
    hint = f"did you mean {close[0]!r}? " if close else ""
    raise UnknownTaskError(f"unknown task {name!r}; {hint}tasks are {', '.join(sorted(tasks))}")


def task_name(module_name: str) -> str:
    """A task's registry name, the last part of its module name (``open_bottle``)."""
    return module_name.rsplit(".", 1)[-1]


def module_task(
    module_name: str, judge: Callable[[Any, Simulation], Judge] | None = None, **about: Any
) -> Task:
    """The ``TASK`` of the task module ``module_name``, wired to the module's functions by their names.

    Every task module defines ``sample_variation``, ``add_objects``, ``ground_truth_plan`` and
    ``perform``; one robots do (``judge`` given) also ``reference``, ``trial_variation`` and ``oracle``.

    Args:
        module_name: the module's ``__name__``; the task's name is its last part.
        judge: the robot trials' success check (:class:`RobotTask`); None for a task robots do not do.
        **about: the rest of :class:`Task`'s fields: ``summary``, ``tags``, ``force_modality``,
            ``objects``, ``aliases``, ``overrides`` and ``variation_type``.
    """
    module = sys.modules[module_name]
    robot = None
    if judge is not None:
        robot = RobotTask(
            reference=module.reference,
            trial_variation=module.trial_variation,
            judge=judge,
            oracle=module.oracle,
        )
    return Task(
        name=task_name(module_name),
        sample_variation=module.sample_variation,
        add_objects=module.add_objects,
        ground_truth_plan=module.ground_truth_plan,
        perform=module.perform,
        robot=robot,
        **about,
    )


def skill_program(skill: str, calls: Iterable[str]) -> str:
    """An oracle's text: the import of ``skill`` from ``skills``, then one call a line."""
    return "\n".join([f"from skills import {skill}", *calls]) + "\n"


def choose_int(name: str, value: int | None, low: int, high: int, rng: np.random.Generator) -> int:
    """An override if given (checked against [low, high]), else a uniform draw from [low, high].

    Raises:
        VariationError: the override is not an integer in range.
    """
    if value is None:
        return int(rng.integers(low, high + 1))
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not low <= value <= high:
        raise VariationError(f"{name} must be an integer from {low} to {high}, got {value!r}")
    return int(value)


def choose_str(name: str, value: str | None, choices: tuple[str, ...], rng: np.random.Generator) -> str:
    """An override if given (checked against ``choices``), else a uniform draw from them.

    Raises:
        VariationError: the override is not one of ``choices``.
    """
    if value is None:
        return str(choices[int(rng.integers(len(choices)))])
    if value not in choices:
        raise VariationError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return value


def _to_json(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _to_json(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [_to_json(item) for item in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
