"""Tolerant reading of model replies into a `TaskPlan`, saying what it repaired; errors name the line.

This is the one lenient spot of the package (all else is strict): a model's reply is read as kindly as it
can be without guessing, every liberty taken is listed in :attr:`ParseResult.repairs`, and what
cannot be understood raises :class:`~chain_of_modality.errors.PlanParseError` with the line and
the reason, e.g. ``line 3 'Twist(arm=right, angle=180)': Twist needs 'direction' (clockwise or
counterclockwise)``, precise enough to be sent back to the model. A step is never dropped silently.

Forms of a step:

- A call line, ``Grasp(arm='right', object='cap', force=80)``: keyword or positional arguments
  (positional in the skill's parameter order, as the paper's listings write them; a positional
  value that does not fit an optional parameter goes to the next one it fits, so
  ``Grasp('right', 80)`` has no object); single, double or no quotes; skill names in any case,
  with spaces, hyphens or underscores (``move to``, ``Move_To``); ``Find('bottle')`` as a name is
  read as ``bottle``; several calls on one line joined by ``;``, ``,``, ``->``, ``then`` or ``and``.
- A JSON list of step objects (``{"skill": "Grasp", "arm": "right", ...}``, parameters possibly
  under ``"params"`` or as an ``"args"`` list, or a list of call strings), or ``{"plan": [...]}`` /
  ``{"steps": [...]}``; trailing commas and Python literals are accepted, and keys that only
  comment (``"reason"``, ``"step"``) are ignored.
- Around the steps: markdown fences, inline code and bold, numbered or bulleted lists (``1.``,
  ``-``, ``Step 3:``), a label (``Final plan: Grasp(...)``), ``#`` and ``//`` comments, remarks
  after the call (``Grasp(...) - hold the bottle``), and a time span before or after the call,
  ``[1.2-3.4 s]`` or ``(t=1.2-3.4s)``, or as ``span='1.2-3.4 s'`` / ``start=1.2, end=3.4``, which
  fills ``start``/``end``. ``for _ in range(N):`` loops are unrolled. A repeat only in words
  (``Twist(...) x3``, ``# three times``, ``Repeat steps 2-5 twice``) is an error, since the plan
  would lose the count.

Values:

- ``force``: a number 0-100, ``80%``, ``80/100``, a number as a string, or a word standing for
  its tier: light/soft/gentle/low -> 20, medium/moderate/normal -> 50, firm/hard/strong/high -> 85
  (:data:`chain_of_modality.tiers.TIER_FORCE`, one value well inside each tier).
  A remark in parentheses is left out (``85 (firm)``), unless it names another tier (``60 (firm)``
  is an error).
- Twist ``direction``: cw/clockwise, ccw/counterclockwise/counter-clockwise/anticlockwise/
  anti-clockwise; motion directions: left, right, forward(s), back(ward)(s), up(ward), down(ward).
- ``angle``: ``180``, ``180 deg``, ``180°``, ``3.14 rad``, ``half turn``, ``2 turns``.
- ``arm``: left/right, also ``right hand``, ``R``.
- Object names in their normal form (:func:`~chain_of_modality.plan.aliases.normalise_name`):
  ``the Bottle Cap`` -> ``bottle_cap``.

Which part of a reply is the plan: models write an analysis, then the plan, sometimes a program
after it. A line announcing the final answer (a heading, a bold or ``...:`` label with the word
*final*, *plan* or *answer*, such as ``**Final plan:**``) starts the plan: everything after the
last such line that holds steps is the plan's part, where only fences and JSON documents separate
blocks (so sub-headings such as ``**Left arm:**`` keep the plan whole). Without such a line,
headings and labels also separate blocks. Of the candidate blocks, programs (with ``import``,
``def``, assignments or ``Find`` calls) are set aside when a plain plan exists, and the last plan
block is taken. If that block cannot be read, its error is raised: an earlier draft is never taken
in place of a broken final plan, since that would return a plan the model did not mean. Inside
the block, a list item or a sentence between steps that is not a skill call is an error (a
dropped step), while prose before and after the steps is ignored.
"""

from __future__ import annotations

import ast
import difflib
import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.aliases import NAME_PATTERN, normalise_name
from chain_of_modality.plan.schema import Step, TaskPlan
from chain_of_modality.plan.skills import SKILLS_BY_NAME, Param, Skill
from chain_of_modality.tiers import TIER_FORCE, force_tier

"""The force [0-100] a force word stands for: one value inside each tier."""

MAX_LOOP_REPEATS = 100
"""Most repeats of a ``for _ in range(N):`` loop that are unrolled."""

_FORCE_WORDS = {
    **dict.fromkeys(("light", "soft", "gentle", "low", "weak", "slight"), "light"),
    **dict.fromkeys(("medium", "moderate", "normal", "mid", "intermediate"), "medium"),
    **dict.fromkeys(("firm", "hard", "strong", "high", "tight", "heavy", "full"), "firm"),
}
_FORCE_FILLERS = frozenset({"force", "grip", "pressure", "level", "very", "a", "with", "amount", "of"})
_TWIST_WORDS = {
    **dict.fromkeys(("clockwise", "cw"), "clockwise"),
    **dict.fromkeys(("counterclockwise", "ccw", "anticlockwise", "acw"), "counterclockwise"),
}
_MOTION_WORDS = {
    **dict.fromkeys(("left", "leftward", "leftwards"), "left"),
    **dict.fromkeys(("right", "rightward", "rightwards"), "right"),
    **dict.fromkeys(("forward", "forwards", "front", "ahead"), "forward"),
    **dict.fromkeys(("backward", "backwards", "back"), "backward"),
    **dict.fromkeys(("up", "upward", "upwards"), "up"),
    **dict.fromkeys(("down", "downward", "downwards"), "down"),
}
_ARM_WORDS = {"left": "left", "l": "left", "right": "right", "r": "right"}
_ARM_FILLERS = frozenset({"hand", "arm", "gripper", "side", "the"})
_TURN_COUNTS = {"a": 1.0, "one": 1.0, "full": 1.0, "two": 2.0, "three": 3.0, "half": 0.5, "quarter": 0.25}
_KIND_HINTS = {
    "arm": "left or right",
    "name": "an object name",
    "force": "0-100 or light/medium/firm",
    "angle": "degrees, e.g. 180",
    "twist": "clockwise or counterclockwise",
    "motion": "left, right, forward, backward, up or down",
}
_KEY_SYNONYMS = {
    **dict.fromkeys(("hand", "gripper"), "arm"),
    **dict.fromkeys(("obj", "object_name"), "object"),
    **dict.fromkeys(("target_name", "target_object"), "target"),
    "dir": "direction",
    "degrees": "angle",
}
_SPAN_KEYS = frozenset({"span", "time", "t", "time_span", "timespan", "interval"})
_START_KEYS = frozenset({"start", "start_time", "t_start", "begin"})
_END_KEYS = frozenset({"end", "end_time", "t_end", "stop"})
_JSON_SKILL_KEYS = ("skill", "action", "primitive", "function")
_JSON_PARAM_KEYS = ("params", "parameters", "args", "arguments")
_JSON_PLAN_KEYS = ("plan", "steps", "final_plan", "task_plan", "actions")
_JSON_NOTE_KEYS = frozenset(
    {"description", "reason", "reasoning", "note", "notes", "comment", "explanation", "purpose", "why"}
    | {"id", "step", "index", "number", "order", "step_number"}
)
_ABSENT = frozenset({"none", "null", "nil", "n/a", "-"})
_MAX_SHOWN = 80

_NUMBER = r"\d+(?:\.\d+)?"
_SECONDS = r"(?:s|sec|secs|seconds)"
_SPAN = rf"(?:t\s*=\s*|from\s+)?({_NUMBER})\s*{_SECONDS}?\s*(?:-|–|—|to|\.\.)\s*({_NUMBER})\s*{_SECONDS}?"
_BRACKETED_SPAN = re.compile(rf"[\[(]\s*{_SPAN}\s*[\])]")
_SPAN_ONLY = re.compile(rf"\s*{_SPAN}\s*")
_LEADING_SPANS = (
    re.compile(rf"[\[(]\s*{_SPAN}\s*[\])]\s*[:\-–—]?\s*"),
    re.compile(rf"t\s*=\s*{_SPAN}\s*[:\-–—]?\s*"),
    re.compile(rf"({_NUMBER})\s*{_SECONDS}?\s*(?:-|–|—|to)\s*({_NUMBER})\s*{_SECONDS}\s*[:\-–—]\s*"),
)
_LIST_MARKER = re.compile(r"(?:([-*+•])\s+|(\d+)[.)]\s+|\((\d+)\)\s+|(step)\s*(\d+)\s*[:.)\-–]\s*)", re.I)
_CONNECTIVE = re.compile(r"(?:then|next|finally|first|afterwards|after that|and)\s*[,:]?\s+", re.I)
_LABEL_PREFIX = re.compile(r"[A-Za-z][\w ()'/-]{0,40}?:\s+")
_CALL_HEAD = re.compile(r"([A-Za-z][A-Za-z0-9_]*(?:[ \-][A-Za-z][A-Za-z0-9_]*){0,2})\s*\(")
_WORDS_BEFORE_PAREN = re.compile(r"((?:[A-Za-z]\w*[ \-]){0,2}[A-Za-z]\w*)\s*\(")
_CALL_SEPARATOR = re.compile(r"(?:;|,|->|→|=>)\s*(?:(?:and\s+)?then\s+)?|(?:and\s+)?then\s+|and\s+", re.I)
_TAIL_COMMENT = re.compile(r"[^\w\s]")
_FINAL_WORDS = re.compile(r"\b(?:final|plan|answer)\b", re.I)
_LOOP = re.compile(r"for\s+\w+\s+in\s+range\s*\(\s*(\w+)\s*\)\s*:")
_IMPORT = re.compile(r"(?:import\s+[\w.]+|from\s+[\w.]+\s+import\s+.+)$")
_CODE = re.compile(  # a Python statement, inside a fence
    r"(?:(?:for|while|if|elif|with)\b.*:|else\s*:|def\s+\w+\s*\(.*\)\s*:|return\b.*"
    r"|[A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*\s*=(?!=).+|print\s*\(.*)$"
)
_ASSIGNED_CALL = re.compile(r"[A-Za-z_]\w*\s*=\s*[A-Za-z_]\w*\s*\(.*")  # a Python statement in prose
_FIND = re.compile(r"Find\s*\(\s*(.+?)\s*\)$", re.I)
_JSON_START = re.compile(r"[\[{]\s*(?:[\[{\"']|$)")  # how a JSON plan document opens
_HEADING = re.compile(r"#{1,6}\s+(.*)")
_BOLD_LEAD = re.compile(r"(?:\*\*|__)(.+?)(?:\*\*|__)\s*:?\s*(.*)")
_ANGLE = re.compile(rf"(-?{_NUMBER})\s*(°|º|deg|degs|degree|degrees|rad|rads|radian|radians)?")
_TURNS = re.compile(
    rf"(?:({_NUMBER}|a|one|two|three)\s+)?(?:(half|quarter|full)\s+(?:a\s+)?)?(?:turns?|rotations?|revolutions?)"
)
_PERCENT = re.compile(rf"(-?{_NUMBER})\s*(%|percent|/\s*100)?")
_TIME = re.compile(rf"({_NUMBER})\s*{_SECONDS}?")
_REPEAT_IN_REMARK = re.compile(  # "Twist(...) x3", "# three times": a count the plan would lose
    r"\b(?:\d+|two|three|four|five|six)\s+times\b|\btwice\b|(?:^|[\s(])[x×]\s?\d+\b|\brepeat\b", re.I
)
_REPEAT_IN_PROSE = re.compile(  # "Repeat steps 2-5 three times"
    r"\brepeat(?:ed|ing)?\b.*\b(?:steps?|lines?|above|previous)\b"
    r"|\bsteps?\s*\d+\s*(?:-|–|to|and)\s*\d+\b.*\b(?:times|twice|again|repeat)",
    re.I,
)
_REMARK = re.compile(r"(.*?)\s*\(([^()]*)\)")  # "85 (firm)": a value and a remark
_REFUSAL = re.compile(
    r"\b(?:I'?m sorry|I am sorry|I apologi[sz]e"
    r"|I (?:can(?:'|no)?t|cannot|won'?t) (?:help|assist|comply|provide|do that|analy[sz]e|process|fulfil)"
    r"|I'?m (?:not able|unable) to|I am (?:not able|unable) to"
    r"|as an AI)",
    re.I,
)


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


def parse_plan(reply: str) -> ParseResult:
    """Read the plan in a model reply (the forms and rules are in the module docstring).

    Raises:
        PlanParseError: no step at all (``no plan steps found: ...``), or a step that cannot be
            read; the message names the line and the reason.
    """
    if not reply.strip():
        raise PlanParseError("no plan steps found: the reply is empty")
    lines = _read_lines(reply)
    block, notes = _choose_block(lines)
    if block is None:
        raise PlanParseError(_no_steps_message(reply, lines))
    steps, step_lines, repairs = block.read()
    if not steps:
        raise PlanParseError(f"no plan steps found: {block.where()} holds no step")
    return ParseResult(TaskPlan(steps=tuple(steps)), _unique([*notes, *repairs]), tuple(step_lines))


def looks_like_refusal(text: str) -> bool:
    """Whether a reply opens like a refusal ("I'm sorry, I can't ..."), for replies that held no plan."""
    return bool(_REFUSAL.search(text[:400]))


# --- lines -------------------------------------------------------------------------------------------

_BLANK, _FENCE, _MARK, _CALL, _CODE_LINE, _ITEM, _COMMENT, _PROSE, _JSON = (
    "blank",
    "fence",
    "mark",
    "call",
    "code",
    "item",
    "comment",
    "prose",
    "json",
)


@dataclass
class _Call:
    """One skill call found on a line: its name, its argument text, and a time span [s] if given."""

    name: str
    args: str | None  # None: the parenthesis is not closed
    span: tuple[float, float] | None = None
    remark: str = ""  # text after the call, a comment


@dataclass
class _Line:
    """One line of the reply and what it is."""

    number: int
    raw: str
    kind: str = _PROSE
    in_fence: bool = False
    indent: int = 0
    text: str = ""  # cleaned text (quotes straightened, backticks and bold marks removed)
    calls: list[_Call] = field(default_factory=list)
    label: str = ""  # a mark's text, or the label before a call ("Final plan: Grasp(...)")
    final: bool = False  # a mark (or labelled call) announcing the final plan
    marker: str | None = None  # list marker kind: "bullet", "number", "step"
    marker_number: int | None = None
    span: tuple[float, float] | None = None  # a time span [s] written before the first call
    json: _JsonPlan | None = None  # the JSON plan document starting on this line
    remark: str = ""  # a call line's comments and text after its calls

    def shown(self) -> str:
        text = self.raw.strip()
        return repr(text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "...")

    def where(self) -> str:
        return f"line {self.number} {self.shown()}"


def _read_lines(reply: str) -> list[_Line]:
    """Every line of the reply, classified (call, mark, code, list item, prose, ...)."""
    lines: list[_Line] = []
    in_fence = False
    for number, raw in enumerate(reply.splitlines(), 1):
        raw = raw.expandtabs(4)
        stripped = raw.strip()
        line = _Line(number, raw, in_fence=in_fence, indent=len(raw) - len(raw.lstrip()))
        if stripped.startswith(("```", "~~~")):
            line.kind, in_fence = _FENCE, not in_fence
        elif not stripped:
            line.kind = _BLANK
        else:
            _classify(line, stripped)
        lines.append(line)
    _settle_marks(lines)
    _find_json(reply, lines)
    return lines


def _classify(line: _Line, stripped: str) -> None:
    text = _straighten(stripped)
    line.text = text.replace("`", "")
    heading = None if line.in_fence else _HEADING.fullmatch(text)
    if heading or (line.in_fence and text.startswith("#")) or text.startswith("//"):
        line.kind, line.label = _MARK if heading else _COMMENT, text.lstrip("#/ ")
        line.final = bool(heading and _FINAL_WORDS.search(line.label))
        return
    code, comment = _split_comment(line.text.replace("**", ""))
    body, line.label, line.marker, line.marker_number, line.span = _strip_prefixes(code)
    calls = _scan_calls(body)
    if calls is not None:
        line.kind, line.calls = _CALL, calls
        line.remark = " ".join([*(call.remark for call in calls), comment]).strip()
        line.final = bool(_FINAL_WORDS.search(line.label))
        return
    code = _strip_comment(line.text)
    statement = _CODE if line.in_fence else _ASSIGNED_CALL
    if _LOOP.fullmatch(code) or _IMPORT.fullmatch(code) or statement.fullmatch(code):
        line.kind, line.text = _CODE_LINE, code
        return
    bold = None if line.in_fence else _BOLD_LEAD.fullmatch(line.text)
    line.kind, line.text = _PROSE, body
    if line.marker is not None:
        is_title = line.marker == "step" and len(body.split()) <= 4
        line.kind = _MARK if not line.in_fence and (body.endswith(":") or is_title) else _ITEM
        line.label = body
    elif bold:
        line.kind, line.label = _MARK, bold.group(1).rstrip(":")
    elif not line.in_fence and body.endswith(":") and len(body.split()) <= 12:
        line.kind, line.label = _MARK, body[:-1]
    line.final = line.kind == _MARK and bool(_FINAL_WORDS.search(line.label))


def _settle_marks(lines: list[_Line]) -> None:
    """Between two call lines, a ``# text`` line is a comment and a ``Step N: ...`` title a list item.

    Such lines do not end the block of steps around them: a Python comment outside a fence (one
    ``#``; ``##`` and more are markdown headings), and a step written in words in a ``Step N:``
    list (which is then reported, not dropped).
    """
    present = [line for line in lines if line.kind != _BLANK]
    for before, line, after in zip(present, present[1:], present[2:], strict=False):
        if line.kind != _MARK or line.final or before.kind != _CALL or after.kind != _CALL:
            continue
        if re.match(r"#\s", line.raw.lstrip()):
            line.kind = _COMMENT
        elif line.marker is not None:
            line.kind = _ITEM


def _text_line(number: int, text: str) -> _Line:
    """One piece of text (a JSON string) classified as a line of its own."""
    line = _Line(number, text)
    if text.strip():
        _classify(line, text.strip())
    return line


def _straighten(text: str) -> str:
    return text.translate(str.maketrans({"“": '"', "”": '"', "‘": "'", "’": "'", "′": "'"}))


def _strip_comment(text: str) -> str:
    """``text`` without a ``#`` or ``//`` comment outside quotes."""
    return _split_comment(text)[0]


def _split_comment(text: str) -> tuple[str, str]:
    """``text`` before a ``#`` or ``//`` comment outside quotes, and the comment."""
    quote = None
    for index, char in enumerate(text):
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char == "#" or text.startswith("//", index):
            return text[:index].rstrip(), text[index:]
    return text.rstrip(), ""


def _strip_prefixes(text: str) -> tuple[str, str, str | None, int | None, tuple[float, float] | None]:
    """Strip list markers, a leading time span, a label and connectives before a call.

    Returns:
        The rest, the label (``Final plan``), the list marker kind and its number, the time span [s].
    """
    label, marker, number, span = "", None, None, None
    while True:
        before = text
        match = _LIST_MARKER.match(text)
        if match:
            marker = "bullet" if match.group(1) else "step" if match.group(4) else "number"
            digits = match.group(2) or match.group(3) or match.group(5)
            number = int(digits) if digits else None
            text = text[match.end() :]
        for pattern in _LEADING_SPANS:
            match = pattern.match(text)
            if match:
                span, text = (float(match.group(1)), float(match.group(2))), text[match.end() :]
        match = _CONNECTIVE.match(text)
        if match:
            text = text[match.end() :]
        match = _LABEL_PREFIX.match(text)
        if match and _CALL_HEAD.match(text[match.end() :]) and not _CALL_HEAD.match(text):
            label, text = match.group(0).rstrip(": "), text[match.end() :]
        if text == before:
            return text, label, marker, number, span


def _scan_calls(body: str) -> list[_Call] | None:
    """The skill calls a line consists of, or None when the line is not a call line."""
    calls: list[_Call] = []
    rest = body
    while True:
        head = _CALL_HEAD.match(rest)
        if not head:
            return None
        name = head.group(1)
        skill = _resolve_skill(name)
        close = _closing_paren(rest, head.end() - 1)
        if close is None:
            return [*calls, _Call(name, None)] if skill else None
        args = rest[head.end() : close]
        if not _looks_like_arguments(args) or (skill is None and not re.fullmatch(r"\w+", name)):
            return None
        call = _Call(name, args)
        calls.append(call)
        tail = rest[close + 1 :].strip()
        span = _BRACKETED_SPAN.match(tail)
        if span:
            call.span, tail = (float(span.group(1)), float(span.group(2))), tail[span.end() :].strip()
        separator = _CALL_SEPARATOR.match(tail)
        if separator and _CALL_HEAD.match(tail[separator.end() :]):
            rest = tail[separator.end() :]
            continue
        if skill is None and tail.strip(".;,") and not _TAIL_COMMENT.match(tail):
            return None
        call.remark = tail
        return calls


def _looks_like_arguments(args: str) -> bool:
    """Call arguments rather than a remark in parentheses: ``=``, quotes, commas, one word or nothing."""
    return bool(re.search(r"[=,'\"]", args)) or re.fullmatch(r"\s*\w*\s*", args) is not None


def _closing_paren(text: str, opening: int) -> int | None:
    """Index of the bracket closing ``text[opening]``, skipping quoted text; None if unclosed."""
    depth, quote, escaped = 0, None, False
    for index in range(opening, len(text)):
        char = text[index]
        if quote:
            quote = None if char == quote and not escaped else quote
            escaped = char == "\\" and not escaped
        elif char in "'\"":
            quote = char
        elif char in "([{":
            depth += 1
        elif char in ")]}":
            depth -= 1
            if depth == 0:
                return index
    return None


def _resolve_skill(name: str) -> Skill | None:
    key = re.sub(r"[\s_\-]", "", name).lower()
    return _SKILL_KEYS.get(key)


_SKILL_KEYS = {re.sub(r"_", "", name).lower(): skill for name, skill in SKILLS_BY_NAME.items()}


# --- JSON documents ----------------------------------------------------------------------------------


@dataclass
class _JsonPlan:
    """A JSON (or Python-literal) plan document in the reply, decoded or with the reason it is not."""

    first: int  # line numbers
    last: int
    steps: list[Any] | None
    step_lines: list[int]
    problem: str | None = None
    repairs: list[str] = field(default_factory=list)


def _find_json(reply: str, lines: list[_Line]) -> None:
    """Mark the lines of every JSON plan document, attaching the decoded document to its first line."""
    offsets = [0]
    for line in reply.splitlines(keepends=True):
        offsets.append(offsets[-1] + len(line))
    index = 0
    while index < len(lines):
        line = lines[index]
        stripped = line.raw.lstrip()
        if line.kind in (_FENCE, _BLANK) or not _JSON_START.match(stripped):
            index += 1
            continue
        start = offsets[index] + len(line.raw) - len(stripped)
        document = _decode_json_plan(reply, start, offsets)
        if document is None:
            index += 1
            continue
        for covered in lines[index : document.last]:
            covered.kind = _JSON
        line.json = document
        index = document.last


def _decode_json_plan(reply: str, start: int, offsets: list[int]) -> _JsonPlan | None:
    end = _closing_paren(reply, start)
    first = _line_at(offsets, start)
    looks_like_plan = re.search(r"['\"](?:skill|action)['\"]\s*:", reply[start : end or len(reply)])
    if end is None:
        if looks_like_plan:
            return _JsonPlan(first, len(offsets) - 1, None, [], "the JSON plan is not closed")
        return None
    text = reply[start : end + 1]
    document, problem, repairs = _load_literal(text)
    steps = _json_step_list(document) if problem is None else None
    if steps is None:
        if not looks_like_plan:
            return None
        if problem is None:
            problem = "expected a list of steps, or an object with 'plan' or 'steps' holding one"
        return _JsonPlan(first, _line_at(offsets, end), None, [], problem)
    step_lines = [_line_at(offsets, start + offset) for offset in _element_offsets(text, document)]
    if len(step_lines) != len(steps):
        step_lines = [first] * len(steps)
    return _JsonPlan(first, _line_at(offsets, end), steps, step_lines, None, repairs)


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
        or (isinstance(item, str) and _text_line(0, item).kind == _CALL)
        for item in document
    )
    return document if plan_like else None


def _element_offsets(text: str, document: Any) -> list[int]:
    """Offsets in ``text`` where the elements of the step list start (bracket depth 1, or 2 in a wrapper)."""
    depth_of_steps = 2 if isinstance(document, dict) else 1
    offsets, depth, quote, expect = [], 0, None, False
    for index, char in enumerate(text):
        if quote:
            quote = None if char == quote and text[index - 1] != "\\" else quote
            continue
        if expect and not char.isspace():
            offsets.append(index)
            expect = False
        if char in "'\"":
            quote = char
        elif char in "[{":
            depth += 1
            expect = depth == depth_of_steps and char == "["
        elif char in "]}":
            depth -= 1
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


# --- blocks: which part of the reply is the plan -------------------------------------------------------


@dataclass
class _Block:
    """A run of reply lines that may hold the plan: call lines (with prose around), or a JSON document."""

    lines: list[_Line]

    @property
    def json(self) -> _JsonPlan | None:
        return self.lines[0].json if len(self.lines) == 1 else None

    @property
    def has_steps(self) -> bool:
        return self.json is not None or any(line.kind == _CALL for line in self.lines)

    @property
    def is_program(self) -> bool:
        """Robot code rather than a plan: imports, definitions, assignments or ``Find`` calls."""
        code = any(line.kind == _CODE_LINE and not _LOOP.fullmatch(line.text) for line in self.lines)
        finds = any(re.search(r"\bFind\s*\(", line.text) for line in self.lines if line.kind == _CALL)
        return code or finds

    def span(self) -> tuple[int, int]:
        if self.json is not None:
            return self.json.first, self.json.last
        steps = [line.number for line in self.lines if line.kind in (_CALL, _CODE_LINE)]
        return steps[0], steps[-1]

    def where(self) -> str:
        first, last = self.span()
        return f"line {first}" if first == last else f"lines {first}-{last}"

    def read(self) -> tuple[list[Step], list[int], list[str]]:
        """The steps, the line of each, and the repairs."""
        if self.json is not None:
            return _read_json_plan(self.json)
        return _read_call_lines(self.lines)


def _choose_block(lines: list[_Line]) -> tuple[_Block | None, list[str]]:
    """The block holding the plan (rules in the module docstring) and notes on what was ignored."""
    for mark in reversed([line for line in lines if line.final]):
        start = mark.number - 1 if mark.kind == _CALL else mark.number
        blocks = [b for b in _split(lines[start:], split_at_marks=False) if b.has_steps]
        if any(not b.is_program for b in blocks):
            earlier = [line for line in lines[:start] if line.kind in (_CALL, _JSON)]
            return _pick(blocks, lines, mark, earlier)
    blocks = [b for b in _split(lines, split_at_marks=True) if b.has_steps]
    return _pick(blocks, lines, None, []) if blocks else (None, [])


def _split(lines: list[_Line], *, split_at_marks: bool) -> list[_Block]:
    blocks: list[_Block] = []
    current: list[_Line] = []
    for line in lines:
        starts_json = line.json is not None
        if line.kind == _FENCE or starts_json or (split_at_marks and line.kind == _MARK):
            blocks.append(_Block(current))
            current = []
        if line.kind == _JSON and not starts_json:
            continue
        if starts_json:
            blocks.append(_Block([line]))
        elif line.kind != _FENCE:
            current.append(line)
    blocks.append(_Block(current))
    return blocks


def _pick(
    blocks: list[_Block], lines: list[_Line], mark: _Line | None, earlier: list[_Line]
) -> tuple[_Block, list[str]]:
    plans = [block for block in blocks if not block.is_program]
    chosen = (plans or blocks)[-1]
    notes = []
    first, last = chosen.span()
    outside = [
        line
        for line in lines
        if line.kind not in (_BLANK, _FENCE) and not first <= line.number <= last and line is not mark
    ]
    if outside:
        where = f"lines {first}-{last}" if first != last else f"line {first}"
        after = f" after {mark.label.strip()!r} (line {mark.number})" if mark is not None else ""
        others = f"{len(outside)} other non-empty line" + ("s" if len(outside) > 1 else "")
        notes.append(f"read the plan from {where}{after}; ignored {others}")
    if earlier:
        notes.append(f"ignored steps before the final plan at {_line_list(earlier)}")
    for block in blocks:
        if block is not chosen:
            kind = "a program, not a plan" if block.is_program else "an earlier draft"
            notes.append(f"ignored the steps at {block.where()} ({kind})")
    return chosen, notes


def _line_list(lines: Iterable[_Line]) -> str:
    numbers = sorted({line.number for line in lines})
    runs: list[list[int]] = []
    for number in numbers:
        if runs and number == runs[-1][-1] + 1:
            runs[-1].append(number)
        else:
            runs.append([number])
    text = ", ".join(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]) for run in runs)
    return ("line " if len(numbers) == 1 else "lines ") + text


def _no_steps_message(reply: str, lines: list[_Line]) -> str:
    if looks_like_refusal(reply):
        opening = reply.strip().splitlines()[0]
        return f"no plan steps found: the reply looks like a refusal ({opening[:_MAX_SHOWN]!r})"
    hint = "expected one skill call a line, e.g. Grasp(arm='right', object='cap', force=80), or a JSON list"
    item = next((line for line in lines if line.kind == _ITEM), None)
    if item is not None:
        hint += f"; {item.where()} is a list item but not a skill call"
    return f"no plan steps found: {hint}"


# --- steps from call lines ---------------------------------------------------------------------------


def _read_call_lines(lines: list[_Line]) -> tuple[list[Step], list[int], list[str]]:
    calls = [line for line in lines if line.kind == _CALL]
    _check_nothing_dropped(lines, calls)
    repairs: list[str] = []
    program: list[_Line] = []
    for line in lines:
        if line.kind == _CODE_LINE and _IMPORT.fullmatch(line.text):
            repairs.append(f"line {line.number}: ignored the import")
        elif line.kind == _CODE_LINE and not _LOOP.fullmatch(line.text):
            raise PlanParseError(f"{line.where()}: not a plan step; write skill calls, one a line")
        elif line.kind in (_CALL, _CODE_LINE):
            program.append(line)
    steps: list[Step] = []
    step_lines: list[int] = []
    for line in _unroll(program, repairs):
        for index, call in enumerate(line.calls):
            span = call.span or (line.span if index == 0 else None)
            steps.append(_read_call(call, line, span, repairs))
            step_lines.append(line.number)
    return steps, step_lines, repairs


def _check_nothing_dropped(lines: list[_Line], calls: list[_Line]) -> None:
    """Steps that cannot be read: a list item or a sentence with a call between steps, a repeat in words."""
    first, last = calls[0].number, calls[-1].number
    indent = min(line.indent for line in calls)
    numbers = [line.marker_number for line in calls if line.marker == "number" and line.marker_number]
    for line in lines:
        between = first < line.number < last
        if line.kind == _ITEM and line.indent <= indent:
            continues = bool(numbers) and line.marker == "number" and line.marker_number == max(numbers) + 1
            if between or (continues and line.number > last):
                raise PlanParseError(
                    f"{line.where()}: not a skill call; write the step as Skill(arm=..., ...)"
                )
        if line.kind == _PROSE and between and _mentions_call(line.text):
            raise PlanParseError(
                f"{line.where()}: a skill call inside a sentence; put each step on its own line"
            )
        repeat = _REPEAT_IN_REMARK.search(line.remark) if line.kind == _CALL else None
        if line.kind in (_PROSE, _ITEM) and line.number > first:
            repeat = _REPEAT_IN_PROSE.search(line.raw)
        if repeat:
            raise PlanParseError(
                f"{line.where()}: a repeat in words ({repeat.group(0).strip()!r}) is not read; "
                "write every repeat as its own step, or use 'for _ in range(N):'"
            )


def _mentions_call(text: str) -> bool:
    """Whether prose holds a skill call, or starts like a call (``Rotate(right, 90)``)."""
    if re.match(r"\w+\s*\(", text):
        return True
    for match in _WORDS_BEFORE_PAREN.finditer(text):
        words = re.split(r"[ \-]", match.group(1))
        if any(_resolve_skill(" ".join(words[first:])) for first in range(len(words))):
            return True
    return False


def _unroll(lines: list[_Line], repairs: list[str]) -> list[_Line]:
    """The call lines in the order they run, ``for _ in range(N):`` loops unrolled by indentation."""
    ordered: list[_Line] = []
    index = 0
    while index < len(lines):
        line = lines[index]
        index += 1
        if line.kind == _CALL:
            ordered.append(line)
            continue
        count_text = _LOOP.fullmatch(line.text).group(1)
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
        ordered.extend(_unroll(body, repairs) * count)
        repairs.append(f"line {line.number}: unrolled the loop ({count} times)")
    return ordered


def _read_call(call: _Call, line: _Line, span: tuple[float, float] | None, repairs: list[str]) -> Step:
    where = line.where()
    if call.args is None:
        raise PlanParseError(f"{where}: the call to {call.name} is not closed; write each step on one line")
    arguments: list[tuple[str | None, Any]] = []
    for text in _split_args(call.args):
        keyword = re.match(r"([A-Za-z_][\w ]*?)\s*[=:]\s*(?!=)", text)
        if keyword:
            arguments.append((keyword.group(1), _unquote(text[keyword.end() :])))
        else:
            arguments.append((None, _unquote(text)))
    if span is not None:
        arguments.append(("start", span[0]))
        arguments.append(("end", span[1]))
    return _build_step(call.name, arguments, where, f"line {line.number}", repairs)


def _split_args(text: str) -> list[str]:
    """Arguments at the top level of a call's text, split at commas outside quotes and brackets."""
    parts, depth, quote, current = [], 0, None, []
    for char in text:
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char in "([{":
            depth += 1
        elif char in ")]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append("".join(current).strip())
            current = []
            continue
        current.append(char)
    parts.append("".join(current).strip())
    return [part for part in parts if part] if any(parts) else []


def _unquote(text: str) -> str:
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1].strip()
    return text


# --- steps from JSON ---------------------------------------------------------------------------------


def _read_json_plan(document: _JsonPlan) -> tuple[list[Step], list[int], list[str]]:
    if document.problem is not None:
        raise PlanParseError(f"line {document.first}: {document.problem}")
    repairs = list(document.repairs)
    steps: list[Step] = []
    for index, (item, number) in enumerate(zip(document.steps, document.step_lines, strict=True), 1):
        shown = json.dumps(item, default=str)
        shown = shown if len(shown) <= _MAX_SHOWN else shown[: _MAX_SHOWN - 3] + "..."
        where = f"line {number} (JSON step {index} {shown})"
        if isinstance(item, str):
            line = _text_line(number, item)
            if line.kind != _CALL or len(line.calls) != 1:
                raise PlanParseError(f"{where}: {item!r} is not one skill call")
            steps.append(_read_call(line.calls[0], line, line.calls[0].span or line.span, repairs))
            continue
        if not isinstance(item, dict):
            raise PlanParseError(f"{where}: a step must be an object with 'skill', not {item!r}")
        steps.append(_json_step(item, where, f"line {number}", repairs))
    return steps, list(document.step_lines), repairs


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
    return _build_step(skill_name, arguments, where, at, repairs)


# --- arguments to a Step -----------------------------------------------------------------------------


class _BadValue(Exception):
    """A value that does not fit its parameter; the message says why."""


def _build_step(
    skill_name: str, arguments: list[tuple[str | None, Any]], where: str, at: str, repairs: list[str]
) -> Step:
    """A Step from a skill name and its (keyword or None, value) arguments.

    Args:
        skill_name: as written.
        arguments: keyword arguments (keyword as written) and positional ones (keyword None).
        where: the context that starts an error message (``line 3 'Grasp(...)'``).
        at: the context that starts a repair (``line 3``).
        repairs: collects what was repaired.
    """
    skill = _resolve_skill(skill_name)
    if skill is None:
        raise PlanParseError(f"{where}: {_unknown_skill(skill_name)}")
    if skill.name != skill_name:
        repairs.append(f"{at}: skill {skill_name!r} read as {skill.name!r}")
    given: dict[str, Any] = {}
    span: dict[str, Any] = {}
    positional: list[Any] = []
    for keyword, value in arguments:
        if keyword is None:
            positional.append(value)
            continue
        name = _parameter_name(keyword, skill, given, at, repairs)
        if name in _SPAN_KEYS or name in _START_KEYS or name in _END_KEYS:
            span[name] = value
            continue
        if skill.param(name) is None:
            raise PlanParseError(f"{where}: {skill.name} takes no {name!r} (its parameters: {_names(skill)})")
        if name in given:
            raise PlanParseError(f"{where}: {name!r} is given twice")
        given[name] = value
    try:
        values = _assign_positional(skill, positional, given, at, repairs)
        fields: dict[str, Any] = {"skill": skill.name}
        for param in skill.params:
            if param.name in values:
                value, repair = _convert(param, values[param.name])
                if repair:
                    repairs.append(f"{at}: {param.name} {repair}")
                if value is not None:
                    fields[param.name] = value
        fields.update(_read_span(span))
    except _BadValue as problem:
        raise PlanParseError(f"{where}: {problem}") from None
    for param in skill.params:
        if param.required and param.name not in fields:
            raise PlanParseError(f"{where}: {skill.name} needs {param.name!r} ({_KIND_HINTS[param.kind]})")
    try:
        return Step(**fields)
    except ValidationError as error:
        reasons = "; ".join(item["msg"].removeprefix("Value error, ") for item in error.errors())
        raise PlanParseError(f"{where}: {reasons}") from None


def _parameter_name(keyword: str, skill: Skill, given: dict[str, Any], at: str, repairs: list[str]) -> str:
    """The parameter a keyword names: spelling normalised, ``object``/``target`` swapped if needed."""
    name = re.sub(r"[\s\-]+", "_", keyword.strip().lower())
    name = _KEY_SYNONYMS.get(name, name)
    swaps = {"object": "target", "target": "object"}
    other = swaps.get(name)
    if other and skill.param(name) is None and skill.param(other) is not None and other not in given:
        repairs.append(f"{at}: {name!r} read as {other!r} ({skill.name} takes a {other})")
        return other
    return name


def _assign_positional(
    skill: Skill, positional: list[Any], given: dict[str, Any], at: str, repairs: list[str]
) -> dict[str, Any]:
    """Keyword values plus positional ones, each given to the next open parameter whose kind it fits.

    An optional name is skipped for a value that fits a later force or direction
    (``Grasp('right', 'firm')`` has no object). An absent value (``None``) holds the next
    parameter's place. A value that fits no later parameter goes to an earlier open one it fits
    (``Twist('right', 180, 'ccw')``), which is noted.
    """
    values = dict(given)
    order = [param.name for param in skill.params]
    placed: list[int] = []
    for number, value in enumerate(positional, 1):
        later = [
            p for p in skill.params if p.name not in values and order.index(p.name) > max(placed, default=-1)
        ]
        open_params = [param for param in skill.params if param.name not in values]
        if not open_params:
            raise _BadValue(
                f"{skill.name} takes {len(order)} arguments ({_names(skill)}); {value!r} is one more"
            )
        if _is_absent(value):
            param = (later or open_params)[0]
        else:
            fitting = [p for p in later if _fits(p, value)]
            specific = [p for p in fitting if p.kind != "name"]
            if fitting and fitting[0].kind == "name" and not fitting[0].required and specific:
                fitting = specific
            param = fitting[0] if fitting else next((p for p in open_params if _fits(p, value)), None)
        if param is None:
            hints = ", ".join(f"{p.name} ({_KIND_HINTS[p.kind]})" for p in open_params)
            raise _BadValue(
                f"argument {number} {value!r} fits none of {skill.name}'s open parameters: {hints}"
            )
        values[param.name] = value
        placed.append(order.index(param.name))
    if placed != sorted(placed):
        assigned = ", ".join(f"{order[index]}={values[order[index]]!r}" for index in placed)
        repairs.append(f"{at}: positional arguments read by their kind as {assigned}")
    return values


def _is_absent(value: Any) -> bool:
    return value is None or (isinstance(value, str) and value.strip().lower() in _ABSENT)


def _fits(param: Param, value: Any) -> bool:
    try:
        return _convert(param, value)[0] is not None
    except _BadValue:
        return False


def _convert(param: Param, value: Any) -> tuple[Any, str | None]:
    """A parameter value in its schema type, and what was repaired (``"'firm' read as 85"``) or None.

    Raises:
        _BadValue: the value does not fit the parameter.
    """
    if _is_absent(value):
        return None, None
    expected = f"{param.name} must be {_KIND_HINTS[param.kind]}, not {value!r}"
    if isinstance(value, int | float) and not isinstance(value, bool) and param.kind in ("force", "angle"):
        return float(value), None
    if not isinstance(value, str):
        raise _BadValue(expected)
    text = value.strip()
    find = _FIND.fullmatch(text)
    found = _unquote(find.group(1)) if find else text
    remark = None if find else _REMARK.fullmatch(found)
    if remark and remark.group(1):
        found = remark.group(1)
    converted = _READERS[param.kind](found)
    if converted is None:
        raise _BadValue(expected)
    if find:
        return converted, f"{_show(converted)} taken out of {text!r}"
    if remark and remark.group(1):
        said = _force_word_tier(remark.group(2))
        if param.kind == "force" and said and said != force_tier(converted):
            raise _BadValue(f"force {found} is {force_tier(converted)}, but {text!r} says {said}")
        return converted, f"{text!r} read as {_show(converted)}, without the remark"
    plain = isinstance(converted, float) and re.fullmatch(rf"-?{_NUMBER}", text)
    if not plain and converted != text:
        return converted, f"{text!r} read as {_show(converted)}"
    return converted, None


def _read_arm(text: str) -> str | None:
    words = [word for word in re.findall(r"[a-z]+", text.lower()) if word not in _ARM_FILLERS]
    return _ARM_WORDS.get(words[0]) if len(words) == 1 else None


def _read_name(text: str) -> str | None:
    name = normalise_name(text.strip(".,;: "))
    if not NAME_PATTERN.fullmatch(name) or re.fullmatch(r"[\d_]+", name):
        return None
    return name


def _read_force(text: str) -> float | None:
    """A 0-100 force from ``80``, ``80%`` or a force word (:data:`chain_of_modality.tiers.TIER_FORCE`)."""
    lowered = text.lower()
    number = _PERCENT.fullmatch(lowered)
    if number:
        return float(number.group(1))
    tier = _force_word_tier(lowered)
    return TIER_FORCE[tier] if tier else None


def _force_word_tier(text: str) -> str | None:
    """The tier that words such as ``firm grip`` name, or None (no word, an unknown or mixed one)."""
    words = [word for word in re.findall(r"[a-z]+", text.lower()) if word not in _FORCE_FILLERS]
    tiers = {_FORCE_WORDS.get(word) for word in words}
    return tiers.pop() if len(tiers) == 1 and None not in tiers else None


def _read_angle(text: str) -> float | None:
    """Degrees from ``180``, ``180 deg``, ``180°``, ``3.14 rad``, ``half turn`` or ``2 turns``."""
    lowered = re.sub(r"[\s\-]+", " ", text.lower()).strip()
    angle = _ANGLE.fullmatch(lowered)
    if angle:
        value, unit = float(angle.group(1)), angle.group(2) or ""
        return round(math.degrees(value), 1) if unit.startswith("rad") else value
    turns = _TURNS.fullmatch(lowered)
    if not turns or not (turns.group(1) or turns.group(2)):
        return None
    count = turns.group(1) or "one"
    count_value = float(count) if count[0].isdigit() else _TURN_COUNTS[count]
    return 360.0 * count_value * _TURN_COUNTS.get(turns.group(2) or "full", 1.0)


_READERS = {
    "arm": _read_arm,
    "name": _read_name,
    "force": _read_force,
    "angle": _read_angle,
    "twist": lambda text: _TWIST_WORDS.get(re.sub(r"[\s_\-]", "", text.lower())),
    "motion": lambda text: _MOTION_WORDS.get(re.sub(r"[\s_\-]", "", text.lower())),
}


def _read_span(span: dict[str, Any]) -> dict[str, float]:
    """``start``/``end`` [s] from ``start=1.2, end=3.4`` or ``span='1.2-3.4 s'`` / ``[1.2, 3.4]``."""
    times: dict[str, float] = {}
    for key, value in span.items():
        if key in _SPAN_KEYS:
            pair = _read_pair(value)
            if pair is None:
                raise _BadValue(f"time span {value!r} must look like 1.2-3.4 s")
            times["start"], times["end"] = pair
        else:
            time = _read_time(value)
            if time is None:
                raise _BadValue(f"time {value!r} must be seconds, e.g. 1.2")
            times["start" if key in _START_KEYS else "end"] = time
    return times


def _read_pair(value: Any) -> tuple[float, float] | None:
    if isinstance(value, list | tuple) and len(value) == 2:
        start, end = (_read_time(item) for item in value)
        return (start, end) if start is not None and end is not None else None
    if isinstance(value, str):
        match = _SPAN_ONLY.fullmatch(_unquote(value)) or _BRACKETED_SPAN.fullmatch(value.strip())
        if match:
            return float(match.group(1)), float(match.group(2))
    return None


def _read_time(value: Any) -> float | None:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    match = _TIME.fullmatch(str(value).strip()) if isinstance(value, str) else None
    return float(match.group(1)) if match else None


# --- messages ----------------------------------------------------------------------------------------


def _unknown_skill(name: str) -> str:
    close = difflib.get_close_matches(name, list(SKILLS_BY_NAME), n=1, cutoff=0.6)
    suggestion = f"; did you mean {close[0]}?" if close else ""
    return f"unknown skill {name!r}{suggestion} (skills: {', '.join(SKILLS_BY_NAME)})"


def _names(skill: Skill) -> str:
    return ", ".join(param.name for param in skill.params)


def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value)


def _unique(items: list[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(items))
