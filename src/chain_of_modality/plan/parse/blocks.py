"""Which part of a reply is the plan: blocks of call lines or JSON, the final plan chosen over drafts."""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

from chain_of_modality.plan.parse.call_lines import read_call_lines
from chain_of_modality.plan.parse.json_plan import JsonPlan, read_json_plan
from chain_of_modality.plan.parse.lines import BLANK, CALL, CODE_LINE, FENCE, JSON, LOOP, MARK, Line
from chain_of_modality.plan.schema import Step


@dataclass
class Block:
    """A run of reply lines that may hold the plan: call lines (with prose around), or a JSON document."""

    lines: list[Line]
    json: JsonPlan | None = None

    @property
    def has_steps(self) -> bool:
        """Whether the block holds a JSON document or a call line."""
        return self.json is not None or any(line.kind == CALL for line in self.lines)

    @property
    def is_program(self) -> bool:
        """Robot code rather than a plan: imports, definitions, assignments or ``Find`` calls."""
        code = any(line.kind == CODE_LINE and not LOOP.fullmatch(line.text) for line in self.lines)
        finds = any(re.search(r"\bFind\s*\(", line.text) for line in self.lines if line.kind == CALL)
        return code or finds

    def span(self) -> tuple[int, int]:
        """The first and last line of its steps."""
        if self.json is not None:
            return self.json.first, self.json.last
        steps = [line.number for line in self.lines if line.kind in (CALL, CODE_LINE)]
        return steps[0], steps[-1]

    def where(self) -> str:
        """``line 3`` or ``lines 3-7``, for messages."""
        first, last = self.span()
        return f"line {first}" if first == last else f"lines {first}-{last}"

    def read(self) -> tuple[list[Step], list[int], list[str]]:
        """The steps, the line of each, and the repairs."""
        if self.json is not None:
            return read_json_plan(self.json)
        return read_call_lines(self.lines)


def choose_block(lines: list[Line], documents: dict[int, JsonPlan]) -> tuple[Block | None, list[str]]:
    """The block holding the plan (rules in the package docstring) and notes on what was ignored.

    Args:
        lines: the reply's lines.
        documents: its JSON plan documents by first line (:func:`~.json_plan.find_json`).
    """
    for mark in reversed([line for line in lines if line.final]):
        start = mark.number - 1 if mark.kind == CALL else mark.number
        blocks = [b for b in _split(lines[start:], documents, split_at_marks=False) if b.has_steps]
        if any(not b.is_program for b in blocks):
            earlier = [line for line in lines[:start] if line.kind in (CALL, JSON)]
            return _pick(blocks, lines, mark, earlier)
    blocks = [b for b in _split(lines, documents, split_at_marks=True) if b.has_steps]
    return _pick(blocks, lines, None, []) if blocks else (None, [])


def _split(lines: list[Line], documents: dict[int, JsonPlan], *, split_at_marks: bool) -> list[Block]:
    blocks: list[Block] = []
    current: list[Line] = []
    for line in lines:
        document = documents.get(line.number)
        if line.kind == FENCE or document is not None or (split_at_marks and line.kind == MARK):
            blocks.append(Block(current))
            current = []
        if line.kind == JSON and document is None:
            continue
        if document is not None:
            blocks.append(Block([line], document))
        elif line.kind != FENCE:
            current.append(line)
    blocks.append(Block(current))
    return blocks


def _pick(
    blocks: list[Block], lines: list[Line], mark: Line | None, earlier: list[Line]
) -> tuple[Block, list[str]]:
    plans = [block for block in blocks if not block.is_program]
    chosen = (plans or blocks)[-1]
    notes = []
    first, last = chosen.span()
    outside = [
        line
        for line in lines
        if line.kind not in (BLANK, FENCE) and not first <= line.number <= last and line is not mark
    ]
    if outside:
        after = f" after {mark.label.strip()!r} (line {mark.number})" if mark is not None else ""
        others = f"{len(outside)} other non-empty line" + ("s" if len(outside) > 1 else "")
        notes.append(f"read the plan from {chosen.where()}{after}; ignored {others}")
    if earlier:
        notes.append(f"ignored steps before the final plan at {_line_list(earlier)}")
    for block in blocks:
        if block is not chosen:
            kind = "a program, not a plan" if block.is_program else "an earlier draft"
            notes.append(f"ignored the steps at {block.where()} ({kind})")
    return chosen, notes


def _line_list(lines: Iterable[Line]) -> str:
    numbers = sorted({line.number for line in lines})
    runs: list[list[int]] = []
    for number in numbers:
        if runs and number == runs[-1][-1] + 1:
            runs[-1].append(number)
        else:
            runs.append([number])
    text = ", ".join(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]) for run in runs)
    return ("line " if len(numbers) == 1 else "lines ") + text
