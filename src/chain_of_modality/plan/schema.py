"""`TaskPlan` / `Step`: the plan schema, its canonical text form and the ``plan.json`` file."""

from __future__ import annotations

import ast
import json
from collections.abc import Callable, Collection
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    StrictInt,
    ValidationError,
    model_validator,
)

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.errors import PlanParseError
from chain_of_modality.jsonfile import known_version, load_json, validate_document
from chain_of_modality.plan.skills import (
    ANGLE_RANGE,
    ARMS,
    FORCE_RANGE,
    MOTION_DIRECTIONS,
    SKILLS_BY_NAME,
    TWIST_DIRECTIONS,
)

PLAN_FORMAT = "chain-of-modality-plan"
PLAN_VERSION = 1
_VALUE_FIELDS = ("object", "target", "force", "direction", "angle")


def _one_of(names: Collection[str], complaint: Callable[[str], str]) -> AfterValidator:
    """A check that a name is one of ``names``; ``complaint(value)`` says what is wrong otherwise."""

    def check(value: str) -> str:
        if value not in names:
            raise ValueError(complaint(value))
        return value

    return AfterValidator(check)


class Step(BaseModel):
    """One step of a plan: a skill, the arm that performs it and the skill's control parameters.

    ``start``/``end`` are the step's time span in the demonstration [s], when known.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    skill: Annotated[
        str, _one_of(SKILLS_BY_NAME, lambda v: f"unknown skill {v!r}; skills are {', '.join(SKILLS_BY_NAME)}")
    ]
    arm: Annotated[str, _one_of(ARMS, lambda v: f"arm must be 'left' or 'right', not {v!r}")]
    object: str | None = None
    target: str | None = None
    force: float | None = None
    direction: str | None = None
    angle: float | None = None
    start: float | None = None
    end: float | None = None

    @model_validator(mode="after")
    def _fits_skill(self) -> Step:
        skill = SKILLS_BY_NAME[self.skill]
        for name in _VALUE_FIELDS:
            param = skill.param(name)
            value = getattr(self, name)
            if param is None and value is not None:
                raise ValueError(f"{self.skill} takes no {name!r}")
            if param is not None and param.required and value is None:
                raise ValueError(f"{self.skill} needs {name!r}")
            if value is None or param is None:
                continue
            if param.kind == "force" and not FORCE_RANGE[0] <= value <= FORCE_RANGE[1]:
                raise ValueError(f"force must be within 0-100, not {value:g}")
            if param.kind == "angle" and not ANGLE_RANGE[0] <= value <= ANGLE_RANGE[1]:
                raise ValueError(f"angle must be within 0-{ANGLE_RANGE[1]:g} degrees, not {value:g}")
            if param.kind == "twist" and value not in TWIST_DIRECTIONS:
                raise ValueError(f"twist direction must be one of {TWIST_DIRECTIONS}, not {value!r}")
            if param.kind == "motion" and value not in MOTION_DIRECTIONS:
                raise ValueError(f"motion direction must be one of {MOTION_DIRECTIONS}, not {value!r}")
        if self.start is not None and self.end is not None and self.end < self.start:
            raise ValueError(f"time span ends ({self.end:g} s) before it starts ({self.start:g} s)")
        return self

    def to_text(self) -> str:
        """Canonical text, e.g. ``Grasp(arm='right', object='cap', force=80)``."""
        parts = [f"arm={self.arm!r}"]
        for param in SKILLS_BY_NAME[self.skill].params[1:]:
            value = getattr(self, param.name)
            if value is not None:
                parts.append(f"{param.name}={_format_value(value)}")
        return f"{self.skill}({', '.join(parts)})"

    @classmethod
    def from_text(cls, line: str) -> Step:
        """Parse one canonical call line (strict; the tolerant reader of model replies is `plan.parse`)."""
        try:
            call = ast.parse(line.strip(), mode="eval").body
        except SyntaxError as error:
            raise PlanParseError(f"not a call: {line.strip()!r} ({error.msg})") from None
        if not isinstance(call, ast.Call) or not isinstance(call.func, ast.Name) or call.args:
            raise PlanParseError(f"expected Skill(name=value, ...), got {line.strip()!r}")
        fields: dict[str, Any] = {"skill": call.func.id}
        for keyword in call.keywords:
            if keyword.arg is None or not isinstance(keyword.value, ast.Constant):
                raise PlanParseError(f"arguments must be name=literal in {line.strip()!r}")
            fields[keyword.arg] = keyword.value.value
        return _build_step(fields, where=repr(line.strip()))


def _format_value(value: str | float) -> str:
    if isinstance(value, str):
        return repr(value)
    return str(int(value)) if float(value).is_integer() else f"{value:.4g}"


def _build_step(fields: dict[str, Any], *, where: str) -> Step:
    try:
        return Step(**fields)
    except ValidationError as error:
        reasons = "; ".join(item["msg"].removeprefix("Value error, ") for item in error.errors())
        raise PlanParseError(f"{where}: {reasons}") from None


class TaskPlan(BaseModel):
    """A task plan: the ordered steps with their control parameters."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    steps: tuple[Step, ...]

    def __len__(self) -> int:
        return len(self.steps)

    def to_text(self) -> str:
        """Canonical text, one step a line."""
        return "\n".join(step.to_text() for step in self.steps)

    @classmethod
    def from_text(cls, text: str) -> TaskPlan:
        """Parse canonical text (one call a line; blank lines and ``#`` comments ignored)."""
        lines = [line.split("#", 1)[0] for line in text.splitlines()]
        return cls(steps=tuple(Step.from_text(line) for line in lines if line.strip()))

    def to_json(self) -> dict[str, Any]:
        """The ``plan.json`` document."""
        return {
            "format": PLAN_FORMAT,
            "version": PLAN_VERSION,
            "steps": [step.model_dump(exclude_none=True) for step in self.steps],
        }

    @classmethod
    def from_json(cls, document: Any, *, source: str = "plan.json") -> TaskPlan:
        """Read a ``plan.json`` document (or a bare list of step objects).

        Raises:
            PlanParseError: the document is not a plan; one line naming ``source`` and the field.
        """
        if isinstance(document, list):
            document = {"steps": document}
        return cls(steps=validate_document(document, _PlanDocument, PlanParseError, label=source).steps)


class _PlanDocument(BaseModel):
    """The ``plan.json`` document: format, version and the steps."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    format: Literal["chain-of-modality-plan"] = PLAN_FORMAT
    version: Annotated[StrictInt, known_version(PLAN_VERSION)] = PLAN_VERSION
    steps: tuple[Step, ...]


def load_plan(path: str | Path) -> TaskPlan:
    """Read a ``plan.json`` file.

    Raises:
        PlanParseError: the file is missing, unreadable, not JSON or not a plan; the message names it.
    """
    return TaskPlan(steps=load_json(path, _PlanDocument, PlanParseError).steps)


def save_plan(plan: TaskPlan, path: str | Path) -> Path:
    """Write a ``plan.json`` file atomically (temporary file, then rename)."""
    return write_text_atomic(path, json.dumps(plan.to_json(), indent=2) + "\n")
