"""The lines of a reply, classified: fence, heading or label, call line, code, list item, prose."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from chain_of_modality.plan.parse.calls import Call, scan_calls
from chain_of_modality.plan.parse.markers import strip_prefixes
from chain_of_modality.plan.parse.rows import key_value_call, table_calls
from chain_of_modality.plan.parse.text import clip, split_comment, straighten

BLANK, FENCE, MARK, CALL, CODE_LINE, ITEM, COMMENT, PROSE, JSON = (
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
"""The kinds of line: a mark is a heading or label (``**Final plan:**``), JSON a line of a JSON plan."""

LOOP = re.compile(r"for\s+\w+\s+in\s+range\s*\(\s*(\w+)\s*\)\s*:")
"""A ``for _ in range(N):`` loop line; group 1 is the count."""
IMPORT = re.compile(r"(?:import\s+[\w.]+|from\s+[\w.]+\s+import\s+.+)$")
"""A Python import line."""
_FINAL_WORDS = re.compile(r"\b(?:final|plan|answer)\b", re.I)
_CODE = re.compile(  # a Python statement, inside a fence
    r"(?:(?:for|while|if|elif|with)\b.*:|else\s*:|def\s+\w+\s*\(.*\)\s*:|return\b.*"
    r"|[A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*\s*=(?!=).+|print\s*\(.*)$"
)
_ASSIGNED_CALL = re.compile(r"[A-Za-z_]\w*\s*=\s*[A-Za-z_]\w*\s*\(.*")  # a Python statement in prose
_HEADING = re.compile(r"#{1,6}\s+(.*)")
_BOLD_LEAD = re.compile(r"(?:\*\*|__)(.+?)(?:\*\*|__)\s*:?\s*(.*)")


@dataclass
class Line:
    """One line of the reply and what it is."""

    number: int
    raw: str
    kind: str = PROSE
    in_fence: bool = False
    indent: int = 0
    text: str = ""  # cleaned text (quotes straightened, backticks and bold marks removed)
    calls: list[Call] = field(default_factory=list)
    label: str = ""  # a mark's text, or the label before a call ("Final plan: Grasp(...)")
    final: bool = False  # a mark (or labelled call) announcing the final plan
    marker: str | None = None  # list marker kind: "bullet", "number", "step"
    marker_number: int | None = None
    span: tuple[float, float] | None = None  # a time span [s] written before the first call
    remark: str = ""  # a call line's comments and text after its calls

    def shown(self) -> str:
        """The line as quoted in a message, cut if long."""
        return repr(clip(self.raw.strip()))

    def where(self) -> str:
        """Where a message points: ``line 3 'Grasp(...)'``."""
        return f"line {self.number} {self.shown()}"


def read_lines(reply: str) -> list[Line]:
    """Every line of the reply, classified (call, mark, code, list item, prose, ...)."""
    lines: list[Line] = []
    in_fence = False
    texts = reply.splitlines()
    rows = table_calls(texts)
    for number, raw in enumerate(texts, 1):
        raw = raw.expandtabs(4)
        stripped = rows.get(number - 1, raw.strip())
        line = Line(number, raw, in_fence=in_fence, indent=len(raw) - len(raw.lstrip()))
        if stripped.startswith(("```", "~~~")):
            line.kind, in_fence = FENCE, not in_fence
        elif not stripped:
            line.kind = BLANK
        else:
            _classify(line, stripped)
        lines.append(line)
    _settle_marks(lines)
    return lines


def text_line(number: int, text: str) -> Line:
    """One piece of text (a JSON string) classified as a line of its own."""
    line = Line(number, text)
    if text.strip():
        _classify(line, text.strip())
    return line


def _classify(line: Line, stripped: str) -> None:
    text = straighten(stripped)
    line.text = text.replace("`", "")
    heading = None if line.in_fence else _HEADING.fullmatch(text)
    if heading or (line.in_fence and text.startswith("#")) or text.startswith("//"):
        line.kind, line.label = MARK if heading else COMMENT, text.lstrip("#/ ")
        line.final = bool(heading and _FINAL_WORDS.search(line.label))
        return
    code, comment = split_comment(line.text.replace("**", ""))
    body, line.label, line.marker, line.marker_number, line.span = strip_prefixes(code)
    calls = scan_calls(key_value_call(body) or body)
    if calls is not None:
        line.kind, line.calls = CALL, calls
        line.remark = " ".join([*(call.remark for call in calls), comment]).strip()
        line.final = bool(_FINAL_WORDS.search(line.label))
        return
    code = split_comment(line.text)[0]
    statement = _CODE if line.in_fence else _ASSIGNED_CALL
    if LOOP.fullmatch(code) or IMPORT.fullmatch(code) or statement.fullmatch(code):
        line.kind, line.text = CODE_LINE, code
        return
    bold = None if line.in_fence else _BOLD_LEAD.fullmatch(line.text)
    line.kind, line.text = PROSE, body
    if line.marker is not None:
        is_title = line.marker == "step" and len(body.split()) <= 4
        line.kind = MARK if not line.in_fence and (body.endswith(":") or is_title) else ITEM
        line.label = body
    elif bold:
        line.kind, line.label = MARK, bold.group(1).rstrip(":")
    elif not line.in_fence and body.endswith(":") and len(body.split()) <= 12:
        line.kind, line.label = MARK, body[:-1]
    line.final = line.kind == MARK and bool(_FINAL_WORDS.search(line.label))


def _settle_marks(lines: list[Line]) -> None:
    """Between two call lines, a ``# text`` line is a comment and a ``Step N: ...`` title a list item.

    Such lines do not end the block of steps around them: a Python comment outside a fence (one
    ``#``; ``##`` and more are markdown headings), and a step written in words in a ``Step N:``
    list (which is then reported, not dropped).
    """
    present = [line for line in lines if line.kind != BLANK]
    for before, line, after in zip(present, present[1:], present[2:], strict=False):
        if line.kind != MARK or line.final or before.kind != CALL or after.kind != CALL:
            continue
        if re.match(r"#\s", line.raw.lstrip()):
            line.kind = COMMENT
        elif line.marker is not None:
            line.kind = ITEM
