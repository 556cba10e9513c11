"""JSON (or Python-literal) plans: a list of step objects or call strings, or ``{"plan": [...]}``."""

from __future__ import annotations

import ast
import json
import re
from dataclasses import dataclass, field
from typing import Any

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse.calls import read_call
from chain_of_modality.plan.parse.lines import BLANK, CALL, FENCE, JSON, Line, text_line
from chain_of_modality.plan.parse.steps import build_step
from chain_of_modality.plan.parse.text import clip, closing_paren, outside_quotes
from chain_of_modality.plan.schema import Step
from chain_of_modality.plan.skills import SKILLS_BY_NAME

_JSON_START = re.compile(r"[\[{]\s*(?:[\[{\"']|$)")  # how a JSON plan document opens
_JSON_SKILL_KEYS = ("skill", "action", "primitive", "function")
_JSON_PARAM_KEYS = ("params", "parameters", "args", "arguments")
_JSON_PLAN_KEYS = ("plan", "steps", "final_plan", "task_plan", "actions")
_JSON_NOTE_KEYS = frozenset(
    {"description", "reason", "reasoning", "note", "notes", "comment", "explanation", "purpose", "why"}
    | {"id", "step", "index", "number", "order", "step_number"}
)


@dataclass
class JsonPlan:
    """A JSON (or Python-literal) plan document in the reply, decoded or with the reason it is not."""

    first: int  # line numbers
    last: int
    steps: list[Any] | None
    step_lines: list[int]
    problem: str | None = None
    repairs: list[str] = field(default_factory=list)


def find_json(reply: str, lines: list[Line]) -> dict[int, JsonPlan]:
    """Every JSON plan document by its first line's number; the lines it covers are marked ``JSON``."""
    offsets = [0]
    for line in reply.splitlines(keepends=True):
        offsets.append(offsets[-1] + len(line))
    documents: dict[int, JsonPlan] = {}
    index = 0
    while index < len(lines):
        line = lines[index]
        stripped = line.raw.lstrip()
        if line.kind in (FENCE, BLANK) or not _JSON_START.match(stripped):
            index += 1
            continue
        start = offsets[index] + len(line.raw) - len(stripped)
        document = _decode_json_plan(reply, start, offsets)
        if document is None:
            index += 1
            continue
        for covered in lines[index : document.last]:
            covered.kind = JSON
        documents[line.number] = document
        index = document.last
    return documents


def read_json_plan(document: JsonPlan) -> tuple[list[Step], list[int], list[str]]:
    """The steps of a JSON plan document, the line of each, and the repairs.

    Raises:
        PlanParseError: the document is broken, or a step cannot be read; the message names the line.
    """
    if document.problem is not None:
        raise PlanParseError(f"line {document.first}: {document.problem}")
    repairs = list(document.repairs)
    steps: list[Step] = []
    for index, (item, number) in enumerate(zip(document.steps, document.step_lines, strict=True), 1):
        where = f"line {number} (JSON step {index} {clip(json.dumps(item, default=str))})"
        if isinstance(item, str):
            line = text_line(number, item)
            if line.kind != CALL or len(line.calls) != 1:
                raise PlanParseError(f"{where}: {item!r} is not one skill call")
            call = line.calls[0]
            steps.append(read_call(call, call.span or line.span, line.where(), f"line {number}", repairs))
            continue
        if not isinstance(item, dict):
            raise PlanParseError(f"{where}: a step must be an object with 'skill', not {item!r}")
        steps.append(_json_step(item, where, f"line {number}", repairs))
    return steps, list(document.step_lines), repairs


def _decode_json_plan(reply: str, start: int, offsets: list[int]) -> JsonPlan | None:
    end = closing_paren(reply, start)
    first = _line_at(offsets, start)
    looks_like_plan = re.search(r"['\"](?:skill|action)['\"]\s*:", reply[start : end or len(reply)])
    if end is None:
        if looks_like_plan:
            return JsonPlan(first, len(offsets) - 1, None, [], "the JSON plan is not closed")
        return None
    text = reply[start : end + 1]
    document, problem, repairs = _load_literal(text)
    steps = _json_step_list(document) if problem is None else None
    if steps is None:
        if not looks_like_plan:
            return None
        if problem is None:
            problem = "expected a list of steps, or an object with 'plan' or 'steps' holding one"
        return JsonPlan(first, _line_at(offsets, end), None, [], problem)
    step_lines = [_line_at(offsets, start + offset) for offset in _element_offsets(text, document)]
    if len(step_lines) != len(steps):
        step_lines = [first] * len(steps)
    return JsonPlan(first, _line_at(offsets, end), steps, step_lines, None, repairs)


def _load_literal(text: str) -> tuple[Any, str | None, list[str]]:
    """Decode JSON, tolerating trailing commas and Python literals; (document, problem, repairs)."""
    try:
        return json.loads(text), None, []
    except json.JSONDecodeError as error:
        first_error = error
    without_commas = re.sub(r",(\s*[\]}])", r"\1", text)
    try:
        return json.loads(without_commas), None, ["removed trailing commas from the JSON plan"]
    except json.JSONDecodeError:
        pass
    try:
        return ast.literal_eval(text), None, ["read the plan as a Python literal (not JSON)"]
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        pass
    return None, f"the JSON plan is not valid JSON: {first_error.msg} (line {first_error.lineno} of it)", []


def _json_step_list(document: Any) -> list[Any] | None:
    if isinstance(document, dict):
        key = next((k for k in document if str(k).lower() in _JSON_PLAN_KEYS), None)
        document = document[key] if key is not None else None
    if not isinstance(document, list) or not document:
        return None
    plan_like = any(
        (isinstance(item, dict) and any(str(k).lower() in _JSON_SKILL_KEYS for k in item))
        or (isinstance(item, str) and text_line(0, item).kind == CALL)
        for item in document
    )
    return document if plan_like else None


def _element_offsets(text: str, document: Any) -> list[int]:
    """Offsets in ``text`` where the elements of the step list start (bracket depth 1, or 2 in a wrapper)."""
    depth_of_steps = 2 if isinstance(document, dict) else 1
    offsets, expect = [], False
    for index, char, depth in outside_quotes(text, escapes=True):
        if expect and not char.isspace():
            offsets.append(index)
            expect = False
        if char in "[{":
            expect = depth == depth_of_steps and char == "["
        elif char in "]}":
            expect = False
        elif char == "," and depth == depth_of_steps:
            expect = True
    return [offset for offset in offsets if text[offset] not in "]}"]


def _line_at(offsets: list[int], position: int) -> int:
    low, high = 0, len(offsets) - 1
    while low < high - 1:
        middle = (low + high) // 2
        low, high = (middle, high) if offsets[middle] <= position else (low, middle)
    return low + 1


def _json_step(item: dict[Any, Any], where: str, at: str, repairs: list[str]) -> Step:
    fields = {str(key).strip().lower(): value for key, value in item.items()}
    skill_key = next((key for key in _JSON_SKILL_KEYS if key in fields), None)
    if skill_key is None or not isinstance(fields[skill_key], str):
        raise PlanParseError(f"{where}: the step has no 'skill' (one of {', '.join(SKILLS_BY_NAME)})")
    skill_name = fields.pop(skill_key)
    arguments: list[tuple[str | None, Any]] = []
    for key in _JSON_PARAM_KEYS:
        nested = fields.pop(key, None)
        if isinstance(nested, dict):
            arguments.extend(nested.items())
        elif isinstance(nested, list):
            arguments.extend((None, value) for value in nested)
        elif nested is not None:
            raise PlanParseError(f"{where}: {key!r} must be an object or a list, not {nested!r}")
    for key, value in fields.items():
        if key in _JSON_NOTE_KEYS:
            repairs.append(f"ignored the JSON key {key!r} (not a skill parameter)")
        else:
            arguments.append((key, value))
    return build_step(skill_name, arguments, where, at, repairs)
