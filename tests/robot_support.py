"""Running trusted programs (the tasks' oracles and their variants) in-process, for robot tests.

Untrusted programs go through ``codegen.sandbox``; tests of a task's physics run its own oracle
here to skip the child process's start-up.
"""

from __future__ import annotations

import re

from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.robot.robots import ROBOTS
from chain_of_modality.robot.sim import Simulation
from chain_of_modality.sim.scene import table_spec
from chain_of_modality.tasks import Variation
from chain_of_modality.trials import make_trial

_IMPORT = re.compile(r"^from skills import .*$", re.MULTILINE)
_BUILTINS = {"range": range, "len": len, "min": min, "max": max, "abs": abs, "round": round}


def run_here(source: str, task: str, variation: Variation, robot: str = "aloha") -> dict:
    """The outcome (``Trial.finish``) of a trusted program run in this process."""
    trial = make_trial(task, variation.to_json(), robot)
    error = None
    try:
        exec(_IMPORT.sub("", source), {"__builtins__": _BUILTINS, **trial.namespace()})  # noqa: S102
    except ChainOfModalityError as failure:
        error = str(failure)
    return trial.finish(error)


def table_with(robot: str = "aloha") -> Simulation:
    """A simulation of the bare table with the robot on it (no task objects)."""
    spec = table_spec()
    ROBOTS[robot].attach(spec)
    return Simulation.from_spec(spec)
