"""Repeats: ``for _ in range(N):`` loops unrolled; a repeat only in words (``x3``, ``twice``) refused."""

from __future__ import annotations

import re

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse.lines import CALL, ITEM, LOOP, PROSE, Line

MAX_LOOP_REPEATS = 100
"""Most repeats of a ``for _ in range(N):`` loop that are unrolled."""

_REPEAT_IN_REMARK = re.compile(  # "Twist(...) x3", "# three times": a count the plan would lose
    r"\b(?:\d+|two|three|four|five|six)\s+times\b|\btwice\b|(?:^|[\s(])[x×]\s?\d+\b|\brepeat\b", re.I
)
_REPEAT_IN_PROSE = re.compile(  # "Repeat steps 2-5 three times"
    r"\brepeat(?:ed|ing)?\b.*\b(?:steps?|lines?|above|previous)\b"
    r"|\bsteps?\s*\d+\s*(?:-|–|to|and)\s*\d+\b.*\b(?:times|twice|again|repeat)",
    re.I,
)


def check_repeat_in_words(line: Line, first: int) -> None:
    """Refuse a repeat written only in words: after a call, or in prose after the first step (line ``first``).

    Raises:
        PlanParseError: the line holds such a repeat, which the plan would lose.
    """
    repeat = _REPEAT_IN_REMARK.search(line.remark) if line.kind == CALL else None
    if line.kind in (PROSE, ITEM) and line.number > first:
        repeat = _REPEAT_IN_PROSE.search(line.raw)
    if repeat:
        raise PlanParseError(
            f"{line.where()}: a repeat in words ({repeat.group(0).strip()!r}) is not read; "
            "write every repeat as its own step, or use 'for _ in range(N):'"
        )


def unroll(lines: list[Line], repairs: list[str]) -> list[Line]:
    """The call lines in the order they run, ``for _ in range(N):`` loops unrolled by indentation.

    Raises:
        PlanParseError: a loop's count is not a number or above :data:`MAX_LOOP_REPEATS`, or it has no body.
    """
    ordered: list[Line] = []
    index = 0
    while index < len(lines):
        line = lines[index]
        index += 1
        if line.kind == CALL:
            ordered.append(line)
            continue
        count_text = LOOP.fullmatch(line.text).group(1)
        if not count_text.isdigit():
            raise PlanParseError(f"{line.where()}: the loop count must be a number, not {count_text!r}")
        count = int(count_text)
        if count > MAX_LOOP_REPEATS:
            raise PlanParseError(f"{line.where()}: the loop runs {count} times; at most {MAX_LOOP_REPEATS}")
        body = []
        while index < len(lines) and lines[index].indent > line.indent:
            body.append(lines[index])
            index += 1
        if not body:
            raise PlanParseError(f"{line.where()}: the loop has no indented steps under it")
        ordered.extend(unroll(body, repairs) * count)
        repairs.append(f"line {line.number}: unrolled the loop ({count} times)")
    return ordered
