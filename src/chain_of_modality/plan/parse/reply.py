"""A whole reply read into a `ParseResult`: its lines classified, the plan's block chosen and read."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.aliases import AliasTable, alias_table
from chain_of_modality.plan.parse.blocks import choose_block
from chain_of_modality.plan.parse.json_plan import find_json
from chain_of_modality.plan.parse.lines import ITEM, Line, read_lines
from chain_of_modality.plan.parse.refusal import looks_like_refusal
from chain_of_modality.plan.parse.repeats import check_repeat_headings
from chain_of_modality.plan.parse.text import MAX_SHOWN
from chain_of_modality.plan.parse.whole import GUESS, drop_approaches, rescale_forces, task_names
from chain_of_modality.plan.schema import TaskPlan


@dataclass(frozen=True)
class ParseResult:
    """A plan read from a model reply.

    Attributes:
        plan: the plan.
        repairs: what was repaired or ignored to read it, one sentence each: first what was
            ignored around the plan, then the repairs of its steps (empty for canonical text).
        lines: the reply line (from 1) each step came from; a loop's steps share their line.
    """

    plan: TaskPlan
    repairs: tuple[str, ...]
    lines: tuple[int, ...]

    @property
    def guesses(self) -> tuple[str, ...]:
        """The repairs that could be wrong (a 0-1 force scale, an approach left out, a name guessed)."""
        return tuple(repair for repair in self.repairs if repair.endswith(GUESS))


def parse_plan(reply: str, aliases: Mapping[str, Sequence[str]] | AliasTable | None = None) -> ParseResult:
    """Read the plan in a model reply (the forms and rules are in the docstring of this package).

    Args:
        reply: the model's reply.
        aliases: the task's object names and their aliases, when the task is known (never during
            analysis, which must work it out): names are then read as the task's.

    Raises:
        PlanParseError: no step at all (``no plan steps found: ...``), or a step that cannot be
            read; the message names the line and the reason.
    """
    if not reply.strip():
        raise PlanParseError("no plan steps found: the reply is empty")
    lines = read_lines(reply)
    check_repeat_headings(lines)
    block, notes = choose_block(lines, find_json(reply, lines))
    if block is None:
        raise PlanParseError(_no_steps_message(reply, lines))
    steps, step_lines, repairs = block.read()
    if not steps:
        raise PlanParseError(f"no plan steps found: {block.where()} holds no step")
    steps = rescale_forces(steps, step_lines, repairs)
    steps, step_lines = drop_approaches(steps, step_lines, repairs)
    if aliases is not None:
        steps = task_names(steps, step_lines, alias_table(aliases), repairs)
    return ParseResult(
        TaskPlan(steps=tuple(steps)), tuple(dict.fromkeys([*notes, *repairs])), tuple(step_lines)
    )


def _no_steps_message(reply: str, lines: list[Line]) -> str:
    if looks_like_refusal(reply):
        opening = reply.strip().splitlines()[0]
        return f"no plan steps found: the reply looks like a refusal ({opening[:MAX_SHOWN]!r})"
    hint = "expected one skill call a line, e.g. Grasp(arm='right', object='cap', force=80), or a JSON list"
    item = next((line for line in lines if line.kind == ITEM), None)
    if item is not None:
        hint += f"; {item.where()} is a list item but not a skill call"
    return f"no plan steps found: {hint}"
