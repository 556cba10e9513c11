"""Repeats: ``for _ in range(N):`` loops unrolled; a repeat only in words (``x3``, ``twice``) refused."""

from __future__ import annotations

import re

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse.lines import BLANK, CALL, FENCE, ITEM, LOOP, MARK, PROSE, Line

MAX_LOOP_REPEATS = 100
"""Most repeats of a ``for _ in range(N):`` loop that are unrolled."""

_REPEAT_IN_REMARK = re.compile(  # "Twist(...) x3", "# three times": a count the plan would lose
    r"\b(?:\d+|two|three|four|five|six)\s+times\b|\btwice\b|(?:^|[\s(])[x×]\s?\d+\b|\brepeat\b", re.I
)
_REPEAT_IN_PROSE = re.compile(  # "Repeat steps 2-5 three times", "repeat 3 more times"
    r"\brepeat(?:ed|ing)?\b.*?\b(?:steps?|lines?|above|previous|times?|twice|once|again|cycle|sequence)\b"
    r"|\bsteps?\s*\d+\s*(?:-|–|to|and)\s*\d+\b.*\b(?:times|twice|again|repeat)",
    re.I,
)


def check_repeat_in_words(line: Line, first: int, last: int) -> None:
    """Refuse a repeat written only in words about the steps of lines ``first``-``last``.

    Such a repeat is a count after a call (``x3``), prose after the first step (``Repeat steps
    2-5``), or a heading, label or list item over steps with a count (``### Twist cycle (x2)``,
    ``- **Twice:**``).

    Raises:
        PlanParseError: the line holds such a repeat, which the plan would lose.
    """
    repeat = _REPEAT_IN_REMARK.search(line.remark) if line.kind == CALL else None
    if line.kind in (PROSE, ITEM) and line.number > first:
        repeat = _REPEAT_IN_PROSE.search(line.raw)
    if line.kind in (MARK, ITEM) and line.number < last:
        repeat = repeat or _REPEAT_IN_REMARK.search(line.label or line.text)
    if repeat:
        _refuse(line, repeat)


def check_repeat_headings(lines: list[Line]) -> None:
    """Refuse a heading or label with a count right over steps (``### Twist cycle (x2)``) anywhere.

    Raises:
        PlanParseError: such a heading, whose count the plan would lose.
    """
    present = [line for line in lines if line.kind not in (BLANK, FENCE)]
    for line, after in zip(present, present[1:], strict=False):
        repeat = _REPEAT_IN_REMARK.search(line.label) if line.kind == MARK else None
        if repeat and after.kind == CALL:
            _refuse(line, repeat)


def _refuse(line: Line, repeat: re.Match[str]) -> None:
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
