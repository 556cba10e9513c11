"""Prompt templates: the Markdown files under ``reasoning/prompts/``, filled by ``string.Template``.

A template names its blanks ``${name}``. :func:`fill` fills them with text; :func:`fill_parts`
also takes message parts (frames) for a blank, splitting the template's text around them, so a
template lays out a whole message, images included. Every blank must be filled and every value
must have a blank: a template and its caller cannot drift apart unnoticed.
"""

from __future__ import annotations

import string
from collections.abc import Sequence
from functools import cache
from importlib import resources

from chain_of_modality.vlm.messages import Part, TextPart

_FOLDER = "prompts"
_SUFFIX = ".md"
_SPLIT = "\x00"  # never in a template: marks where a blank's parts go


@cache
def template(name: str) -> string.Template:
    """The template ``prompts/<name>.md``, without its final newline.

    Raises:
        FileNotFoundError: no such template (a packaging error: the prompts are package data).
    """
    path = resources.files(__package__).joinpath(_FOLDER, name + _SUFFIX)
    return string.Template(path.read_text(encoding="utf-8").rstrip("\n"))


def template_names() -> tuple[str, ...]:
    """Names of every bundled template, sorted."""
    folder = resources.files(__package__).joinpath(_FOLDER)
    return tuple(
        sorted(item.name.removesuffix(_SUFFIX) for item in folder.iterdir() if item.name.endswith(_SUFFIX))
    )


def fill(name: str, **values: str) -> str:
    """The template ``name`` with every blank filled by text.

    Raises:
        ValueError: a blank without a value, or a value without a blank.
    """
    chosen = template(name)
    _check_blanks(name, chosen, values)
    return chosen.substitute(values)


def fill_parts(name: str, **values: str | Sequence[Part]) -> tuple[Part, ...]:
    """The template ``name`` as message parts: text blanks filled, part blanks replaced by their parts.

    Text next to text (the template's and the parts' own) is joined into one :class:`TextPart`,
    paragraphs apart, so images sit exactly where the template puts them and every provider reads
    the text between them as the template lays it out.

    Raises:
        ValueError: a blank without a value, or a value without a blank.
    """
    chosen = template(name)
    _check_blanks(name, chosen, values)
    texts = {key: value for key, value in values.items() if isinstance(value, str)}
    parts = {key: tuple(value) for key, value in values.items() if not isinstance(value, str)}
    marked = chosen.substitute(texts, **{key: f"{_SPLIT}{key}{_SPLIT}" for key in parts})
    pieces: list[Part] = []
    for index, piece in enumerate(marked.split(_SPLIT)):
        pieces.extend(parts[piece] if index % 2 else [TextPart(piece)])
    result: list[Part] = []
    for part in pieces:
        if isinstance(part, TextPart):
            text = part.text.strip("\n")
            if not text.strip():
                continue
            if result and isinstance(result[-1], TextPart):
                text = f"{result[-1].text}\n\n{text}"
                result.pop()
            part = TextPart(text)
        result.append(part)
    return tuple(result)


def _check_blanks(name: str, chosen: string.Template, values: dict[str, object]) -> None:
    blanks = set(chosen.get_identifiers())
    missing, extra = sorted(blanks - set(values)), sorted(set(values) - blanks)
    if missing or extra:
        raise ValueError(
            f"prompt template {name!r}: blanks without a value {missing}, values without a blank {extra}"
        )
