"""JSON files read against pydantic models, with one one-line error that names the file and the field.

``hands.json``, ``demo.json``, ``plan.json``, ``synth.json`` and the bench records are read through
:func:`load_json`, :func:`parse_json` or :func:`validate_document`; each reader keeps its own error
class and adds its own fix. A problem reads ``label: field.path[3]: what is wrong (got value)``.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path
from typing import Any, TypeVar

from pydantic import AfterValidator, ConfigDict, TypeAdapter, ValidationError

from chain_of_modality.errors import ChainOfModalityError

T = TypeVar("T")

STRICT = ConfigDict(frozen=True, extra="forbid", strict=True)
"""Frozen, no unknown keys, no silent type coercion ("30" is not a number)."""


def known_version(expected: int) -> AfterValidator:
    """A check of a file's format version: this chain-of-modality reads ``expected`` only.

    Use as ``version: Annotated[int, known_version(1)] = 1``.
    """

    def check(version: int) -> int:
        if version > expected:
            raise ValueError(f"{version} is newer than this chain-of-modality reads ({expected}); upgrade it")
        if version != expected:
            raise ValueError(f"{version} is no known version (this chain-of-modality reads {expected})")
        return version

    return AfterValidator(check)


def load_json(
    path: str | Path,
    kind: type[T],
    error: type[ChainOfModalityError],
    *,
    label: str | None = None,
    fix: str = "",
) -> T:
    """Read a JSON file and validate it as ``kind`` (a pydantic model or a dataclass).

    Args:
        path: the file.
        kind: what the document must be.
        error: the reader's error class.
        label: how messages name the file (default: the path).
        fix: what the user should do, appended to every message.

    Raises:
        error: the file is missing, unreadable, not JSON, or does not fit ``kind``.
    """
    path = Path(path)
    label = str(path) if label is None else label
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{label}: no such file{_suffix(fix)}") from None
    except OSError as problem:
        raise error(f"{label}: cannot read it ({problem.strerror or problem}){_suffix(fix)}") from None
    return parse_json(text, kind, error, label=label, fix=fix)


def parse_json(
    text: str | bytes, kind: type[T], error: type[ChainOfModalityError], *, label: str, fix: str = ""
) -> T:
    """Validate JSON text as ``kind``; JSON arrays may stand for tuples, nothing else is coerced.

    Raises:
        error: the text is not JSON or does not fit ``kind``; one line naming ``label`` and the field.
    """
    try:
        return _adapter(kind).validate_json(text)
    except ValidationError as problem:
        if any(item["type"] == "json_invalid" for item in problem.errors(include_url=False)):
            _raise_unless_json(text, error, label, fix)
        raise error(f"{label}: {_describe(problem)}{_suffix(fix)}") from None


def _raise_unless_json(text: str | bytes, error: type[ChainOfModalityError], label: str, fix: str) -> None:
    """The standard library's wording of why ``text`` is not JSON (line and column), if it is not.

    Only called once pydantic has refused the text, so a valid file is parsed once.
    """
    try:
        json.loads(text)
    except json.JSONDecodeError as problem:
        raise error(
            f"{label}: not valid JSON ({problem.msg} at line {problem.lineno}, column {problem.colno})"
            f"{_suffix(fix)}"
        ) from None
    except UnicodeDecodeError as problem:
        raise error(f"{label}: not UTF-8 text ({problem.reason}){_suffix(fix)}") from None


def validate_document(
    document: Any, kind: type[T], error: type[ChainOfModalityError], *, label: str, fix: str = ""
) -> T:
    """Validate an already parsed JSON document as ``kind``, with the rules of :func:`parse_json`.

    Raises:
        error: the document does not fit ``kind``; one line naming ``label`` and the field.
    """
    try:
        text = json.dumps(document)
    except (TypeError, ValueError) as problem:
        raise error(f"{label}: not a JSON document ({problem}){_suffix(fix)}") from None
    return parse_json(text, kind, error, label=label, fix=fix)


def field_path(loc: tuple[int | str, ...]) -> str:
    """A pydantic error location as a path: ``frames[3].hands.right.thumb_tip[0]``."""
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        elif not part.startswith("function-"):
            path += f".{part}" if path else part
    return path


def _describe(error: ValidationError) -> str:
    """Pydantic's errors as one line: ``fps: Input should be greater than 0 (got -3)``.

    A missing or unknown key is reported at the object that lacks or has it
    (``frames[1].hands.right: lacks the key 'confidence'``).
    """
    parts = []
    for item in error.errors(include_url=False):
        loc, kind = item["loc"], item["type"]
        if kind in _MISSING + _UNKNOWN and loc:
            where, last = field_path(loc[:-1]), loc[-1]
            if kind in _UNKNOWN:
                message = f"unknown key {last!r}"
            else:
                message = f"lacks the item [{last}]" if isinstance(last, int) else f"lacks the key {last!r}"
        else:
            where = field_path(loc)
            message = item["msg"].removeprefix("Value error, ")
            value = item.get("input")
            # Our own validators' messages already quote the value.
            if kind != "value_error" and not isinstance(value, dict):
                message += f" (got {_short_json(value)})"
        parts.append(f"{where}: {message}" if where else message)
    return "; ".join(parts)


def _short_json(value: Any) -> str:
    """Short JSON rendering of a bad value for an error message."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    if isinstance(value, float) and not math.isfinite(value):
        text = str(value)
    return text if len(text) <= 40 else text[:37] + "..."


_MISSING = (
    "missing",
    "missing_argument",
    "missing_keyword_only_argument",
    "missing_positional_only_argument",
)
_UNKNOWN = ("extra_forbidden", "unexpected_keyword_argument")


@functools.cache
def _adapter(kind: type[T]) -> TypeAdapter[T]:
    return TypeAdapter(kind)


def _suffix(fix: str) -> str:
    return f"; {fix}" if fix else ""
