"""Time spans of a step: ``[1.2-3.4 s]`` or ``(t=1.2-3.4s)`` by a call, ``span=...``, ``start=/end=``."""

from __future__ import annotations

import re
from typing import Any

from chain_of_modality.plan.parse.text import unquote
from chain_of_modality.plan.parse.values import NUMBER, BadValue

_SECONDS = r"(?:s|sec|secs|seconds)"
_SPAN = rf"(?:t\s*=\s*|from\s+)?({NUMBER})\s*{_SECONDS}?\s*(?:-|–|—|to|\.\.)\s*({NUMBER})\s*{_SECONDS}?"
BRACKETED_SPAN = re.compile(rf"[\[(]\s*{_SPAN}\s*[\])]")
"""A span in brackets, ``[1.2-3.4 s]``; groups 1 and 2 are its start and end [s]."""
LEADING_SPANS = (
    re.compile(rf"[\[(]\s*{_SPAN}\s*[\])]\s*[:\-–—]?\s*"),
    re.compile(rf"t\s*=\s*{_SPAN}\s*[:\-–—]?\s*"),
    re.compile(rf"({NUMBER})\s*{_SECONDS}?\s*(?:-|–|—|to)\s*({NUMBER})\s*{_SECONDS}\s*[:\-–—]\s*"),
)
"""The ways a span is written before a call; groups 1 and 2 are its start and end [s]."""
_SPAN_ONLY = re.compile(rf"\s*{_SPAN}\s*")
_TIME = re.compile(rf"({NUMBER})\s*{_SECONDS}?")

_SPAN_KEYS = frozenset({"span", "time", "t", "time_span", "timespan", "interval"})
_START_KEYS = frozenset({"start", "start_time", "t_start", "begin"})
_END_KEYS = frozenset({"end", "end_time", "t_end", "stop"})
TIME_KEYS = _SPAN_KEYS | _START_KEYS | _END_KEYS
"""The argument names that give a step's time span rather than a skill parameter."""


def read_span(span: dict[str, Any]) -> dict[str, float]:
    """``start``/``end`` [s] from ``start=1.2, end=3.4`` or ``span='1.2-3.4 s'`` / ``[1.2, 3.4]``.

    Raises:
        BadValue: a value is not a time or a span.
    """
    times: dict[str, float] = {}
    for key, value in span.items():
        if key in _SPAN_KEYS:
            pair = _read_pair(value)
            if pair is None:
                raise BadValue(f"time span {value!r} must look like 1.2-3.4 s")
            times["start"], times["end"] = pair
        else:
            time = _read_time(value)
            if time is None:
                raise BadValue(f"time {value!r} must be seconds, e.g. 1.2")
            times["start" if key in _START_KEYS else "end"] = time
    return times


def _read_pair(value: Any) -> tuple[float, float] | None:
    if isinstance(value, list | tuple) and len(value) == 2:
        start, end = (_read_time(item) for item in value)
        return (start, end) if start is not None and end is not None else None
    if isinstance(value, str):
        match = _SPAN_ONLY.fullmatch(unquote(value)) or BRACKETED_SPAN.fullmatch(value.strip())
        if match:
            return float(match.group(1)), float(match.group(2))
    return None


def _read_time(value: Any) -> float | None:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    match = _TIME.fullmatch(str(value).strip()) if isinstance(value, str) else None
    return float(match.group(1)) if match else None
