"""Skill calls on a line: ``Grasp(arm='right', object='cap', force=80)``, keyword or positional."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse.spans import BRACKETED_SPAN
from chain_of_modality.plan.parse.steps import build_step, resolve_skill
from chain_of_modality.plan.parse.text import closing_paren, split_args, unquote
from chain_of_modality.plan.schema import Step

CALL_HEAD = re.compile(r"([A-Za-z][A-Za-z0-9_]*(?:[ \-][A-Za-z][A-Za-z0-9_]*){0,2})\s*\(")
"""How a call starts: a name of up to three words (``Move to``) and an opening parenthesis."""
_CALL_SEPARATOR = re.compile(r"(?:;|,|->|→|=>)\s*(?:(?:and\s+)?then\s+)?|(?:and\s+)?then\s+|and\s+", re.I)
_TAIL_COMMENT = re.compile(r"[^\w\s]")


@dataclass
class Call:
    """One skill call found on a line: its name, its argument text, and a time span [s] if given."""

    name: str
    args: str | None  # None: the parenthesis is not closed
    span: tuple[float, float] | None = None
    remark: str = ""  # text after the call, a comment


def scan_calls(body: str) -> list[Call] | None:
    """The skill calls a line consists of, or None when the line is not a call line."""
    calls: list[Call] = []
    rest = body
    while True:
        head = CALL_HEAD.match(rest)
        if not head:
            return None
        name = head.group(1)
        skill = resolve_skill(name)
        close = closing_paren(rest, head.end() - 1)
        if close is None:
            return [*calls, Call(name, None)] if skill else None
        args = rest[head.end() : close]
        if not _looks_like_arguments(args) or (skill is None and not re.fullmatch(r"\w+", name)):
            return None
        call = Call(name, args)
        calls.append(call)
        tail = rest[close + 1 :].strip()
        span = BRACKETED_SPAN.match(tail)
        if span:
            call.span, tail = (float(span.group(1)), float(span.group(2))), tail[span.end() :].strip()
        separator = _CALL_SEPARATOR.match(tail)
        if separator and CALL_HEAD.match(tail[separator.end() :]):
            rest = tail[separator.end() :]
            continue
        if skill is None and tail.strip(".;,") and not _TAIL_COMMENT.match(tail):
            return None
        call.remark = tail
        return calls


def _looks_like_arguments(args: str) -> bool:
    """Call arguments rather than a remark in parentheses: ``=``, quotes, commas, one word or nothing."""
    return bool(re.search(r"[=,'\"]", args)) or re.fullmatch(r"\s*\w*\s*", args) is not None


def read_call(call: Call, span: tuple[float, float] | None, where: str, at: str, repairs: list[str]) -> Step:
    """The step a call stands for, its arguments keyword (``arm=right``, ``arm: right``) or positional.

    Args:
        call: the call.
        span: its time span [s], or None.
        where: the context that starts an error message (``line 3 'Grasp(...)'``).
        at: the context that starts a repair (``line 3``).
        repairs: collects what was repaired.
    """
    if call.args is None:
        raise PlanParseError(f"{where}: the call to {call.name} is not closed; write each step on one line")
    arguments: list[tuple[str | None, Any]] = []
    for text in split_args(call.args):
        keyword = re.match(r"([A-Za-z_][\w ]*?)\s*[=:]\s*(?!=)", text)
        if keyword:
            arguments.append((keyword.group(1), unquote(text[keyword.end() :])))
        else:
            arguments.append((None, unquote(text)))
    if span is not None:
        arguments.append(("start", span[0]))
        arguments.append(("end", span[1]))
    return build_step(call.name, arguments, where, at, repairs)
