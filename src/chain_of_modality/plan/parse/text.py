"""Quotes, brackets and comments in reply text: the character scanning every reply form shares."""

from __future__ import annotations

from collections.abc import Iterator

MAX_SHOWN = 80
"""Most characters of a reply line (or a JSON step) quoted in a message."""

_STRAIGHT_QUOTES = str.maketrans({"“": '"', "”": '"', "‘": "'", "’": "'", "′": "'"})


def straighten(text: str) -> str:
    """``text`` with typographic quotes made straight, as code reads them."""
    return text.translate(_STRAIGHT_QUOTES)


def clip(text: str) -> str:
    """``text`` cut to :data:`MAX_SHOWN` characters for a message, ``...`` marking the cut."""
    return text if len(text) <= MAX_SHOWN else text[: MAX_SHOWN - 3] + "..."


def unquote(text: str) -> str:
    """``text`` stripped, without one pair of matching quotes around it."""
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1].strip()
    return text


def outside_quotes(text: str, start: int = 0, *, escapes: bool = False) -> Iterator[tuple[int, str, int]]:
    """Each character of ``text[start:]`` outside quoted text, its index, and the bracket depth after it.

    An opening quote is yielded (it stands outside); what it quotes and its closing quote are not.

    Args:
        text: the text.
        start: where to begin.
        escapes: whether a backslash inside quotes escapes the next character (JSON, Python literals).
    """
    depth, quote, escaped = 0, None, False
    for index in range(start, len(text)):
        char = text[index]
        if quote:
            quote = None if char == quote and not escaped else quote
            escaped = escapes and char == "\\" and not escaped
            continue
        if char in "'\"":
            quote = char
        elif char in "([{":
            depth += 1
        elif char in ")]}":
            depth -= 1
        yield index, char, depth


def closing_paren(text: str, opening: int) -> int | None:
    """Index of the bracket closing ``text[opening]``, skipping quoted text; None if unclosed."""
    for index, char, depth in outside_quotes(text, opening, escapes=True):
        if char in ")]}" and depth == 0:
            return index
    return None


def split_args(text: str) -> list[str]:
    """Arguments at the top level of a call's text, split at commas outside quotes and brackets."""
    parts, begin = [], 0
    for index, char, depth in outside_quotes(text):
        if char == "," and depth == 0:
            parts.append(text[begin:index].strip())
            begin = index + 1
    parts.append(text[begin:].strip())
    return [part for part in parts if part]


def split_comment(text: str) -> tuple[str, str]:
    """``text`` before a ``#`` or ``//`` comment outside quotes, and the comment."""
    for index, char, _ in outside_quotes(text):
        if char == "#" or text.startswith("//", index):
            return text[:index].rstrip(), text[index:]
    return text.rstrip(), ""
