"""A block of call lines read into steps: one or more calls a line, in lists or code, prose around them."""

from __future__ import annotations

import re

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse.calls import read_call
from chain_of_modality.plan.parse.lines import CALL, CODE_LINE, IMPORT, ITEM, LOOP, PROSE, Line
from chain_of_modality.plan.parse.repeats import check_repeat_in_words, unroll
from chain_of_modality.plan.parse.steps import resolve_skill
from chain_of_modality.plan.schema import Step

_WORDS_BEFORE_PAREN = re.compile(r"((?:[A-Za-z]\w*[ \-]){0,2}[A-Za-z]\w*)\s*\(")


def read_call_lines(lines: list[Line]) -> tuple[list[Step], list[int], list[str]]:
    """The steps of a block of lines, the line of each, and the repairs.

    Raises:
        PlanParseError: a step cannot be read or would be dropped; the message names the line.
    """
    calls = [line for line in lines if line.kind == CALL]
    _check_nothing_dropped(lines, calls)
    repairs: list[str] = []
    program: list[Line] = []
    for line in lines:
        if line.kind == CODE_LINE and IMPORT.fullmatch(line.text):
            repairs.append(f"line {line.number}: ignored the import")
        elif line.kind == CODE_LINE and not LOOP.fullmatch(line.text):
            raise PlanParseError(f"{line.where()}: not a plan step; write skill calls, one a line")
        elif line.kind in (CALL, CODE_LINE):
            program.append(line)
    steps: list[Step] = []
    step_lines: list[int] = []
    for line in unroll(program, repairs):
        for index, call in enumerate(line.calls):
            span = call.span or (line.span if index == 0 else None)
            steps.append(read_call(call, span, line.where(), f"line {line.number}", repairs))
            step_lines.append(line.number)
    return steps, step_lines, repairs


def _check_nothing_dropped(lines: list[Line], calls: list[Line]) -> None:
    """Steps that cannot be read: a list item or a sentence with a call between steps, a repeat in words."""
    first, last = calls[0].number, calls[-1].number
    indent = min(line.indent for line in calls)
    numbers = [line.marker_number for line in calls if line.marker == "number" and line.marker_number]
    for line in lines:
        check_repeat_in_words(line, first, last)
        between = first < line.number < last
        if line.kind == ITEM and line.indent <= indent:
            continues = bool(numbers) and line.marker == "number" and line.marker_number == max(numbers) + 1
            if between or (continues and line.number > last):
                raise PlanParseError(
                    f"{line.where()}: not a skill call; write the step as Skill(arm=..., ...)"
                )
        if line.kind == PROSE and between and _mentions_call(line.text):
            raise PlanParseError(
                f"{line.where()}: a skill call inside a sentence; put each step on its own line"
            )


def _mentions_call(text: str) -> bool:
    """Whether prose holds a skill call, or starts like a call (``Rotate(right, 90)``)."""
    if re.match(r"\w+\s*\(", text):
        return True
    for match in _WORDS_BEFORE_PAREN.finditer(text):
        words = re.split(r"[ \-]", match.group(1))
        if any(resolve_skill(" ".join(words[first:])) for first in range(len(words))):
            return True
    return False
