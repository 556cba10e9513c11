"""A right plan, compiled, does the task: the built-in compiler's program succeeds where the oracle does.

The compiler adds ``Find`` and ``Move_to`` before a grasp: the hand then hovers over the object when
the grasp looks for it, which must not spoil the grasp (the hand hides part of the object).
"""

from __future__ import annotations

import pytest

from chain_of_modality.codegen.compiler import compile_plan
from chain_of_modality.tasks import TASKS
from robot_support import run_here

ROBOT_TASKS = sorted(name for name, task in TASKS.items() if task.robot is not None)


@pytest.mark.parametrize("name", ROBOT_TASKS)
def test_the_compiled_ground_truth_succeeds_on_the_reference_scene(name):
    task = TASKS[name]
    reference = task.robot.reference()
    program = compile_plan(task.ground_truth_plan(reference))
    outcome = run_here(program, name, reference)
    assert outcome["success"], f"{outcome['detail']}\n{program}"
