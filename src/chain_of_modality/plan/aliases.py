"""Object names: one normal form, and each task's aliases (``bottle_cap`` = ``cap``).

Models name objects freely (``the bottle cap``, ``Bottle-Cap``, ``lid``); plans and metrics compare
names in one normal form: lowercase words joined by underscores, without a leading article.
A task's aliases map its canonical object names to the other names a model may use for them.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

NAME_PATTERN = re.compile(r"[a-z0-9]+(?:_[a-z0-9]+)*")
"""What a normalised name looks like: lowercase letters and digits, words joined by ``_``."""

_ARTICLES = frozenset({"the", "a", "an"})
_SEPARATORS = re.compile(r"[\s_\-]+")


def normalise_name(name: str) -> str:
    """The normal form of an object name: lowercase, words joined by ``_``, no leading article.

    Spaces, hyphens and underscores are equal (``Bottle-Cap`` = ``bottle cap`` = ``bottle_cap``);
    ``the``/``a``/``an`` in front are dropped unless they are the whole name. Other characters are
    kept, so that a caller can reject what does not match :data:`NAME_PATTERN`.
    """
    words = [word for word in _SEPARATORS.split(name.strip().lower()) if word]
    while len(words) > 1 and words[0] in _ARTICLES:
        words.pop(0)
    return "_".join(words)


class AliasTable:
    """Maps every normalised name or alias of a task's objects to its canonical name.

    Names that are neither a canonical name nor an alias stand for themselves (normalised), so
    an empty table compares normalised names exactly.
    """

    def __init__(self, aliases: Mapping[str, Sequence[str]] | None = None):
        """Build the table from ``canonical name -> alias names``.

        Raises:
            ValueError: an alias list is a bare string, or one name stands for two objects
                (the task's aliases are ambiguous).
        """
        self._canonical: dict[str, str] = {}
        for canonical, names in (aliases or {}).items():
            if isinstance(names, str):
                raise ValueError(
                    f"aliases of {canonical!r} must be a list of names, not the string {names!r}"
                )
            target = normalise_name(canonical)
            for name in (canonical, *names):
                key = normalise_name(name)
                known = self._canonical.setdefault(key, target)
                if known != target:
                    raise ValueError(f"alias {name!r} names both {known!r} and {target!r}")

    def canonical(self, name: str) -> str:
        """The canonical (normalised) name that ``name`` stands for."""
        key = normalise_name(name)
        return self._canonical.get(key, key)

    def knows(self, name: str) -> bool:
        """Whether ``name`` is one of the task's names or aliases (normalised)."""
        return normalise_name(name) in self._canonical

    def names(self) -> tuple[str, ...]:
        """Every normalised name and alias in the table."""
        return tuple(self._canonical)

    def __len__(self) -> int:
        return len(self._canonical)


def alias_table(aliases: Mapping[str, Sequence[str]] | AliasTable | None) -> AliasTable:
    """``aliases`` as an :class:`AliasTable` (built once by callers that compare many steps)."""
    return aliases if isinstance(aliases, AliasTable) else AliasTable(aliases)
