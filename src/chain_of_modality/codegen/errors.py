"""Errors of program validation and sandboxed execution."""

from __future__ import annotations

from chain_of_modality.errors import ChainOfModalityError, ProgramValidationError


class ProgramRejectedError(ProgramValidationError):
    """A program breaks a rule of the allow-list, so it is refused before it runs.

    Attributes:
        rule: short stable id of the broken rule (``import``, ``attribute``, ``call``, ``name``,
            ``statement``, ``expression``, ``range``, ``syntax``, ``size``).
        line: 1-based line of the offending code, or None when the whole program is at fault.
        detail: what is wrong, with the offending snippet.
    """

    def __init__(self, rule: str, line: int | None, detail: str) -> None:
        self.rule = rule
        self.line = line
        self.detail = detail
        where = f"rule {rule!r}" if line is None else f"rule {rule!r}, line {line}"
        super().__init__(f"program refused ({where}): {detail}")


class SandboxError(ChainOfModalityError):
    """The sandbox could not run a program for a reason that is not the program's fault.

    A malformed factory path, a factory that cannot be imported or raises while building the
    skills, a namespace that lacks an imported skill, or a ``finish`` that fails or returns
    something that is not JSON.
    """
