"""Steps written without a call's parentheses: markdown table rows and ``Skill: key=value`` lines.

Each is rewritten into the call it stands for (``Grasp(arm='left', object='bottle', force=85)``),
which the call reader then reads like any other; the line keeps its own text for messages.
"""

from __future__ import annotations

import re

from chain_of_modality.plan.parse.steps import resolve_skill

_CELL_SEPARATOR = re.compile(r"\s*\|\s*")
_RULE_CELL = re.compile(r":?-{3,}:?")
_SKILL_COLUMNS = frozenset({"skill", "action", "primitive", "skill_name", "function", "call"})
_COMMENT_COLUMNS = frozenset(
    {"#", "no", "no.", "step", "nr", "notes", "note", "reason", "description", "purpose", "comment", "why"}
)
_KEY_VALUES = re.compile(r"([A-Za-z][A-Za-z_ \-]*?)\s*[:\-–—]\s*([A-Za-z_]\w*\s*[=:]\s*.+)")


def table_calls(texts: list[str]) -> dict[int, str]:
    """The call each markdown table row stands for, by index in ``texts``, for tables with a skill column.

    A row's empty cells and comment columns (``#``, ``Notes``, ...) are left out; the other columns
    become keyword arguments named by their headers. The header and rule rows map to ``""``.
    """
    calls: dict[int, str] = {}
    header: list[str] | None = None
    for index, text in enumerate(texts):
        cells = _cells(text)
        if cells is None:
            header = None
            continue
        if header is None:
            names = [re.sub(r"[\s\-]+", "_", cell.lower()) for cell in cells]
            if any(name in _SKILL_COLUMNS for name in names):
                header, calls[index] = names, ""
            continue
        if all(_RULE_CELL.fullmatch(cell) for cell in cells if cell):
            calls[index] = ""
            continue
        row = dict(zip(header, cells, strict=False))
        skill = next((row[name] for name in header if name in _SKILL_COLUMNS), "")
        arguments = [
            f"{name}={value!r}"
            for name, value in row.items()
            if value and name not in _SKILL_COLUMNS and name not in _COMMENT_COLUMNS
        ]
        calls[index] = f"{skill.strip('`*')}({', '.join(arguments)})"
    return calls


def key_value_call(text: str) -> str | None:
    """The call a ``Grasp: arm=left, object=bottle, force=85`` line stands for, or None."""
    match = _KEY_VALUES.fullmatch(text.strip())
    if not match or resolve_skill(match.group(1)) is None:
        return None
    return f"{match.group(1)}({match.group(2)})"


def _cells(text: str) -> list[str] | None:
    """The cells of a markdown table row (``| a | b |``), or None when ``text`` is not one."""
    stripped = text.strip()
    if not (stripped.startswith("|") and stripped.endswith("|") and len(stripped) > 1):
        return None
    return [cell.strip() for cell in _CELL_SEPARATOR.split(stripped[1:-1].strip())]
