"""Readings over the whole plan: a 0-1 force scale, approach steps a skill already makes, the task's names.

Each looks at all the steps at once, since one step alone cannot tell: ``force=0.85`` is 85 on a
0-1 scale only if every force of the plan is on it; ``Move_to`` is an approach only when the next
step of that arm acts on what it moved to; ``bottle body`` is the bottle only among the task's
objects. A reading that could be wrong says so in its repair (``(a guess)``).
"""

from __future__ import annotations

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.aliases import AliasTable, normalise_name
from chain_of_modality.plan.schema import Step

GUESS = "(a guess)"
"""How a repair that could be wrong ends."""

_ACTS_ON = ("object", "target")


def rescale_forces(steps: list[Step], lines: list[int], repairs: list[str]) -> list[Step]:
    """Forces on a 0-1 scale read as 0-100 when every force of the plan is on it.

    Raises:
        PlanParseError: forces of both scales in one plan (``force=0.5`` beside ``force=85``).
    """
    forced = [(step, line) for step, line in zip(steps, lines, strict=True) if step.force]
    unit = [(step, line) for step, line in forced if step.force <= 1.0]
    if not unit:
        return steps
    if len(unit) < len(forced):
        (small, small_line), (big, big_line) = unit[0], next(p for p in forced if p[0].force > 1.0)
        raise PlanParseError(
            f"line {small_line}: force={small.force:g} beside force={big.force:g} (line {big_line}): "
            "the forces mix a 0-1 and a 0-100 scale; write every force 0-100"
        )
    repairs.append(f"forces read on a 0-1 scale, times 100 (every force of the plan is at most 1) {GUESS}")
    return [
        step.model_copy(update={"force": round(step.force * 100, 1)}) if step.force else step
        for step in steps
    ]


def drop_approaches(steps: list[Step], lines: list[int], repairs: list[str]) -> tuple[list[Step], list[int]]:
    """Without ``Move_to`` steps that only approach what the arm's next step grasps, presses or pushes.

    A ``Move_to`` without force whose target the same arm's next step acts on is the approach that
    step makes itself (the paper's listings write it out); kept, it would be a step of its own.
    """
    kept: list[tuple[Step, int]] = []
    for index, (step, line) in enumerate(zip(steps, lines, strict=True)):
        after = next((later for later in steps[index + 1 :] if later.arm == step.arm), None)
        approach = step.skill == "Move_to" and step.force is None and after is not None
        approach = approach and after.skill != "Move_to"
        if approach and step.target in (getattr(after, key) for key in _ACTS_ON):
            repairs.append(
                f"line {line}: left out {step.to_text()}, the approach that {after.skill} makes {GUESS}"
            )
            continue
        kept.append((step, line))
    return [step for step, _ in kept], [line for _, line in kept]


def task_names(steps: list[Step], lines: list[int], table: AliasTable, repairs: list[str]) -> list[Step]:
    """Object names as the task names them: aliases mapped, a name holding one object's name guessed.

    ``bottle_cap`` (an alias of ``cap``) is read as ``cap``; ``bottle_body``, which holds the word
    ``bottle`` and no other object's, is guessed to be the bottle; other names stay as written.
    """
    read = []
    for step, line in zip(steps, lines, strict=True):
        update = {}
        for key in _ACTS_ON:
            name = getattr(step, key)
            if name is None:
                continue
            canonical, how = _task_name(name, table)
            if canonical != name:
                update[key] = canonical
                repairs.append(f"line {line}: {key} {name!r} read as the task's {canonical!r}{how}")
        read.append(step.model_copy(update=update) if update else step)
    return read


def _task_name(name: str, table: AliasTable) -> tuple[str, str]:
    """The task's name for ``name`` and how it was found (``""``, an alias; `` (a guess)``)."""
    if table.knows(name):
        return table.canonical(name), ""
    words = set(normalise_name(name).split("_"))
    holding = {table.canonical(known) for known in table.names() if known in words}
    if len(holding) == 1:
        return holding.pop(), f" {GUESS}"
    return name, ""
