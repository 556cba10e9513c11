"""The built-in compiler: a plan becomes a robot program like the paper's listings.

Three things happen beyond one call a step:

- repeats fold into loops: the longest run of a group of steps repeated back to back becomes
  ``for _ in range(n):`` (steps count as repeats when they match as the metrics match steps: same
  skill, arm and object, same force tier, angles within 45 degrees; the loop uses their mean values);
- the hand is brought to an object before it grasps it: ``obj = Find('obj')`` and
  ``Move_to(arm, obj)`` go before a ``Grasp`` unless that arm is already at the object or holds it;
- every call names its parameters after the arm and the object, so the program reads as the plan.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.metrics import steps_match
from chain_of_modality.plan.skills import SKILLS_BY_NAME
from chain_of_modality.robot.api import SKILL_NAMES

_INDENT = "    "
_HEADER = "# Robot program compiled from a Chain-of-Modality plan by the built-in compiler.\n"


@dataclass(frozen=True)
class _Loop:
    count: int
    body: tuple[Step, ...]


def compile_plan(plan: TaskPlan) -> str:
    """The program for ``plan``: imports, then the steps with loops, ``Find`` and ``Move_to``."""
    blocks = _fold(list(plan.steps))
    lines: list[str] = []
    state = _HandState()
    for block in blocks:
        if isinstance(block, _Loop):
            entry = state.copy()
            state.run(block.body)  # the state a second pass through the body starts from
            body_state = entry.after_loop_entry(state)
            body: list[str] = []
            for step in block.body:
                body.extend(body_state.lines_for(step))
            lines.append(f"for _ in range({block.count}):")
            lines.extend(_INDENT + line for line in body)
        else:
            lines.extend(state.lines_for(block))
    used = [name for name in SKILL_NAMES if any(f"{name}(" in line for line in lines)]
    return f"{_HEADER}from skills import {', '.join(used)}\n\n" + "\n".join(lines) + "\n"


class _HandState:
    """Where each arm's hand is (the object it last worked at) and what it holds, while compiling."""

    def __init__(self) -> None:
        self.at: dict[str, str | None] = {}
        self.holding: dict[str, str | None] = {}

    def copy(self) -> _HandState:
        other = _HandState()
        other.at, other.holding = dict(self.at), dict(self.holding)
        return other

    def after_loop_entry(self, end_of_body: _HandState) -> _HandState:
        """The state a loop body is compiled from.

        A Find/Move_to goes in the body whenever the first pass or a later one needs it: the
        body's lines are the same for every pass.
        """
        merged = self.copy()
        for arm in set(self.at) | set(end_of_body.at):
            if self.at.get(arm) != end_of_body.at.get(arm):
                merged.at[arm] = None
            if self.holding.get(arm) != end_of_body.holding.get(arm):
                merged.holding[arm] = None
        return merged

    def run(self, steps: Sequence[Step]) -> None:
        for step in steps:
            self._update(step)

    def lines_for(self, step: Step) -> list[str]:
        lines = []
        if step.skill == "Grasp" and step.object is not None:
            at_it = self.at.get(step.arm) == step.object or self.holding.get(step.arm) == step.object
            if not at_it:
                variable = step.object
                lines.append(f"{variable} = Find({step.object!r})")
                lines.append(f"Move_to({step.arm!r}, {variable})")
        lines.append(_call(step))
        self._update(step)
        return lines

    def _update(self, step: Step) -> None:
        place = step.object or step.target
        if step.skill == "Grasp":
            self.at[step.arm] = place or self.at.get(step.arm)
            self.holding[step.arm] = step.object
        elif step.skill == "Release":
            self.holding[step.arm] = None
        elif step.skill in ("Twist", "Lift"):
            pass  # the hand stays over what it worked at
        elif place is not None:
            self.at[step.arm] = place


def _call(step: Step) -> str:
    """``Grasp('right', 'cap', force=80)``: arm and object positional, the rest by keyword."""
    skill = SKILLS_BY_NAME[step.skill]
    positional = [repr(step.arm)]
    keywords = []
    for param in skill.params[1:]:
        value = getattr(step, param.name)
        if value is None:
            continue
        shown = repr(value) if isinstance(value, str) else f"{round(value):d}"
        if param.kind == "name" and not keywords:
            positional.append(shown)
        else:
            keywords.append(f"{param.name}={shown}")
    return f"{step.skill}({', '.join(positional + keywords)})"


def _fold(steps: list[Step]) -> list[Step | _Loop]:
    """Steps with the longest back-to-back repeated groups folded into loops, left to right."""
    blocks: list[Step | _Loop] = []
    i = 0
    while i < len(steps):
        best_length, best_count = 0, 1
        for length in range(1, (len(steps) - i) // 2 + 1):
            count = _repeats(steps, i, length)
            if count > 1 and length * count > best_length * best_count:
                best_length, best_count = length, count
        if best_count > 1:
            groups = [steps[i + k * best_length : i + (k + 1) * best_length] for k in range(best_count)]
            blocks.append(
                _Loop(best_count, tuple(_mean_step(column) for column in zip(*groups, strict=True)))
            )
            i += best_length * best_count
        else:
            blocks.append(steps[i])
            i += 1
    return blocks


def _repeats(steps: list[Step], start: int, length: int) -> int:
    group = steps[start : start + length]
    count = 1
    while start + (count + 1) * length <= len(steps) and all(
        steps_match(a, b) and steps_match(b, a)
        for a, b in zip(group, steps[start + count * length : start + (count + 1) * length], strict=True)
    ):
        count += 1
    return count


def _mean_step(column: Sequence[Step]) -> Step:
    """One step for a loop: the first repeat's, with forces and angles averaged over all repeats."""
    first = column[0]
    update = {}
    for name in ("force", "angle"):
        values = [getattr(step, name) for step in column if getattr(step, name) is not None]
        if values:
            update[name] = float(round(sum(values) / len(values)))
    return first.model_copy(update={**update, "start": None, "end": None})
