"""The tasks: one module each, registered by module name.

The registry is built from the modules imported here (dm_control's ``suite`` pattern): every
module with a ``TASK`` is a task. Benchmarks enumerate :data:`TASKS` or select by tag with
:func:`task_names`, never a hand-kept list.
"""

from __future__ import annotations

import inspect
from types import ModuleType

# Importing a task module registers it: each one below is a task.
from chain_of_modality.tasks import (  # noqa: F401
    example_apple_can,
    insert_plug,
    open_bottle,
    play_drum,
    press_cube,
    wipe_board,
)
from chain_of_modality.tasks.base import Override, Task, Variation, VariationError, lookup

_MODULES: tuple[ModuleType, ...] = tuple(
    module for module in dict(globals()).values() if inspect.ismodule(module) and hasattr(module, "TASK")
)

TASKS: dict[str, Task] = {module.TASK.name: module.TASK for module in _MODULES}
"""Every registered task by name."""


def get_task(name: str) -> Task:
    """The task called ``name``.

    Raises:
        UnknownTaskError: no such task; the message suggests the closest name.
    """
    return lookup(TASKS, name)


def task_names(tag: str | None = None) -> tuple[str, ...]:
    """Names of all tasks, or of those with ``tag``, sorted."""
    return tuple(sorted(name for name, task in TASKS.items() if tag is None or tag in task.tags))


__all__ = ["TASKS", "Override", "Task", "Variation", "VariationError", "get_task", "task_names"]
