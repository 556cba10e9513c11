import ast

import numpy as np
import pytest

from chain_of_modality.codegen.compiler import compile_plan
from chain_of_modality.codegen.validate import validate_program
from chain_of_modality.plan import TaskPlan
from chain_of_modality.robot.api import SKILL_NAMES
from chain_of_modality.tasks import TASKS


def _calls(source: str) -> list[str]:
    """Skill calls in execution order with loops unrolled, as canonical-ish text."""
    tree = ast.parse(source)

    def walk(body, out):
        for node in body:
            if isinstance(node, ast.For):
                for _ in range(node.iter.args[0].value):
                    walk(node.body, out)
            elif isinstance(node, ast.Expr | ast.Assign) and isinstance(node.value, ast.Call):
                out.append(ast.unparse(node.value))
        return out

    return walk(tree.body, [])


def test_repeated_cycles_fold_into_one_loop_like_the_paper():
    plan = TaskPlan.from_text(
        """
        Grasp(arm='right', object='bottle', force=85)
        Grasp(arm='left', object='cap', force=80)
        Twist(arm='left', direction='counterclockwise', angle=120)
        Release(arm='left', object='cap')
        Twist(arm='left', direction='clockwise', angle=120)
        Grasp(arm='left', object='cap', force=82)
        Twist(arm='left', direction='counterclockwise', angle=110)
        Release(arm='left', object='cap')
        Twist(arm='left', direction='clockwise', angle=120)
        """
    )
    program = compile_plan(plan)
    validate_program(program, SKILL_NAMES)
    assert "for _ in range(2):" in program
    assert program.count("Twist(") == 2  # the cycle is written once
    assert "Grasp('left', 'cap', force=81)" in program  # forces averaged over the repeats
    assert "Twist('left', direction='counterclockwise', angle=115)" in program
    assert program.splitlines()[1] == "from skills import Find, Move_to, Grasp, Release, Twist"


def test_find_and_move_to_go_before_a_grasp_only_when_the_hand_is_elsewhere():
    plan = TaskPlan.from_text(
        """
        Grasp(arm='right', object='plug', force=20)
        Move_to(arm='right', target='box', force=18)
        Grasp(arm='right', object='plug', force=85)
        Insert(arm='right', target='power_strip', force=94)
        """
    )
    calls = _calls(compile_plan(plan))
    assert calls == [
        "Find('plug')",
        "Move_to('right', plug)",
        "Grasp('right', 'plug', force=20)",
        "Move_to('right', 'box', force=18)",
        "Grasp('right', 'plug', force=85)",  # still in hand: no new approach
        "Insert('right', 'power_strip', force=94)",
    ]


def test_steps_of_different_tiers_do_not_fold():
    plan = TaskPlan.from_text(
        """
        Hit(arm='right', object='drum', force=20)
        Hit(arm='right', object='drum', force=90)
        Hit(arm='right', object='drum', force=20)
        """
    )
    program = compile_plan(plan)
    assert "for _ in" not in program
    assert _calls(program) == [
        "Hit('right', 'drum', force=20)",
        "Hit('right', 'drum', force=90)",
        "Hit('right', 'drum', force=20)",
    ]


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_ground_truth_plan_compiles_to_a_valid_program_with_the_same_steps(name):
    task = TASKS[name]
    for seed in range(5):
        plan = task.ground_truth_plan(task.variation(np.random.default_rng(seed)))
        program = compile_plan(plan)
        validate_program(program, SKILL_NAMES)
        skills = [call.split("(")[0] for call in _calls(program)]
        skills = [skill for skill in skills if skill not in ("Find", "Move_to")]
        expected = [step.skill for step in plan.steps if step.skill != "Move_to"]
        assert skills == expected
