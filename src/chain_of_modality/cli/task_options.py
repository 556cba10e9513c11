"""Options from the task registry: one CLI option per ``Override`` a task declares (``--twists``).

A new variation value a user may set is one ``Override(...)`` in its task module; the command
that takes task options lists it in ``--help`` and passes it on without a line here. The options
are read from the registry each time the CLI is built (``typer`` reads a command's signature then).
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from typing import Annotated, Any

import typer

from chain_of_modality.tasks import TASKS, Override

_KEYWORD = inspect.Parameter.KEYWORD_ONLY


def flag(name: str) -> str:
    """The CLI option of an override name: ``holding_arm`` -> ``--holding-arm``."""
    return "--" + name.replace("_", "-")


def declared_overrides() -> dict[str, list[tuple[str, Override]]]:
    """Every override name of the registry with its tasks: single-task ones as declared, then shared ones."""
    found: dict[str, list[tuple[str, Override]]] = {}
    for task in TASKS.values():
        for override in task.overrides:
            found.setdefault(override.name, []).append((task.name, override))
    return dict(sorted(found.items(), key=lambda item: len(item[1]) > 1))


def _option_help(declarers: list[tuple[str, Override]]) -> str:
    """``TASK: help.``, tasks that say the same joined (``insert_plug, press_cube: ...``)."""
    by_help: dict[str, list[str]] = {}
    for task, override in declarers:
        by_help.setdefault(override.help, []).append(task)
    return "; ".join(f"{', '.join(tasks)}: {text}" for text, tasks in by_help.items()) + "."


def _parameter(name: str, declarers: list[tuple[str, Override]]) -> inspect.Parameter:
    """The keyword parameter of one override: a flag for ``bool``, else an optional value."""
    kind = declarers[0][1].kind
    option = typer.Option(flag(name), help=_option_help(declarers))
    if kind is bool:
        return inspect.Parameter(name, _KEYWORD, default=False, annotation=Annotated[bool, option])
    return inspect.Parameter(name, _KEYWORD, default=None, annotation=Annotated[kind | None, option])


class WithTaskOptions:
    """A command with one option per registered override, in place of its ``overrides`` parameter.

    The command receives ``overrides``: the override values given (a flag given counts, one not
    given does not), by override name.
    """

    def __init__(self, command: Callable[..., Any]) -> None:
        functools.update_wrapper(
            self, command, assigned=("__module__", "__name__", "__qualname__", "__doc__")
        )
        self._command = command

    @property
    def __signature__(self) -> inspect.Signature:
        """The command's own parameters with the registry's options where ``overrides`` stands."""
        own = list(inspect.signature(self._command, eval_str=True).parameters.values())
        at = [parameter.name for parameter in own].index("overrides")
        added = [_parameter(name, declarers) for name, declarers in declared_overrides().items()]
        after = [parameter.replace(kind=_KEYWORD) for parameter in own[at + 1 :]]
        return inspect.Signature([*own[:at], *added, *after])

    @property
    def __annotations__(self) -> dict[str, Any]:
        """The annotations of :attr:`__signature__` (``typer`` reads them with ``typing.get_type_hints``)."""
        return {parameter.name: parameter.annotation for parameter in self.__signature__.parameters.values()}

    def __call__(self, **options: Any) -> Any:
        """Run the command with the task options gathered into ``overrides``."""
        given = {name: options.pop(name) for name in declared_overrides()}
        overrides = {name: value for name, value in given.items() if value is not None and value is not False}
        return self._command(**options, overrides=overrides)
