"""The robot commands as a user runs them: ``com oracle``, ``codegen``, ``execute`` and ``run``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from chain_of_modality.codegen.compiler import compile_plan
from chain_of_modality.codegen.validate import validate_program
from chain_of_modality.plan import load_plan
from chain_of_modality.robot.api import SKILL_NAMES
from chain_of_modality.tasks import TASKS
from test_cli import assert_user_error, com

ROBOT_TASKS = sorted(name for name, task in TASKS.items() if task.robot is not None)
BOTTLE_DEMO = Path(__file__).parent / "golden" / "prompts" / "demo"


@pytest.mark.parametrize("name", ROBOT_TASKS)
def test_oracle_prints_a_valid_program(name):
    result = com("oracle", name)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(("from skills import", "#"))
    validate_program(result.stdout, SKILL_NAMES)


def test_oracle_of_a_task_without_robot_trials_says_which_have_them():
    assert_user_error(com("oracle", "example_apple_can"), "has no robot trials", *ROBOT_TASKS[:1])


@pytest.mark.parametrize(
    ("program", "rule"),
    [
        ("import os\n", "rule 'import', line 1"),
        ("from skills import Grasp\n().__class__\n", "rule 'attribute', line 2"),
        ("from skills import Grasp\nwhile True:\n    pass\n", "rule 'statement', line 2"),
    ],
)
def test_execute_refuses_a_hostile_program_with_the_rule(tmp_path, program, rule):
    path = tmp_path / "program.py"
    path.write_text(program)
    assert_user_error(com("execute", path, "--task", ROBOT_TASKS[0]), "program refused", rule)


def test_execute_unknown_task_and_robot(tmp_path):
    path = tmp_path / "program.py"
    path.write_text("from skills import Lift\nLift('left')\n")
    assert_user_error(
        com("execute", path, "--task", "open_botle"), "unknown task 'open_botle'", "open_bottle"
    )
    assert_user_error(
        com("execute", path, "--task", ROBOT_TASKS[0], "--robot", "r2d2"), "unknown robot 'r2d2'"
    )


def test_execute_the_oracle_prints_the_json_contract(tmp_path):
    name = "press_cube" if "press_cube" in ROBOT_TASKS else ROBOT_TASKS[0]
    program = tmp_path / "oracle.py"
    program.write_text(com("oracle", name).stdout)
    result = com("execute", program, "--task", name, "--trials", "1", "--json", "--video", tmp_path / "r.mp4")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    assert {key: report[key] for key in ("task", "robot", "trials", "successes")} == {
        "task": name,
        "robot": "aloha",
        "trials": 1,
        "successes": 1,
    }
    assert report["per_trial"][0]["success"] is True
    assert (tmp_path / "r.mp4").stat().st_size > 10_000


def test_a_program_whose_skill_fails_is_a_failed_trial_not_a_crash(tmp_path):
    program = tmp_path / "program.py"
    program.write_text("from skills import Grasp\nGrasp('left', 'unicorn', force=50)\n")
    result = com("execute", program, "--task", ROBOT_TASKS[0], "--json")
    assert result.returncode == 1, result.stderr  # a failed trial: the command failed, without a traceback
    assert "Traceback" not in result.stderr
    trial = json.loads(result.stdout.strip().splitlines()[-1])["per_trial"][0]
    assert trial["success"] is False
    assert trial["stopped"] == "skill-error"
    assert "the scene has no object 'unicorn'" in trial["message"]


def test_run_writes_the_result_folder(tmp_path):
    out = tmp_path / "run"
    result = com("run", BOTTLE_DEMO, "--task", "open_bottle", "--out", out, "--json")
    document = json.loads(result.stdout.strip().splitlines()[-1])
    assert (document["task"], document["demo"], document["trials"]) == ("open_bottle", str(BOTTLE_DEMO), 1)
    (trial,) = document["per_trial"]
    assert document["successes"] == int(trial["success"])
    assert result.returncode == (0 if trial["success"] else 1), result.stderr
    validate_program(document["program"], SKILL_NAMES)
    plan = load_plan(out / "plan.json")
    assert plan.to_json()["steps"] == document["plan"]
    assert document["program"] == compile_plan(plan) == (out / "program.py").read_text()
    assert set(json.loads((out / "analysis.json").read_text())) >= {"force", "hand", "image"}
    assert json.loads((out / "outcome.json").read_text()) == document
    assert (out / "robot.mp4").stat().st_size > 10_000


def test_run_without_task_or_synth_json_says_what_to_do():
    assert_user_error(com("run", BOTTLE_DEMO), "has no synth.json", "--task")


def test_codegen_prints_a_program_for_a_plan(tmp_path):
    plan = tmp_path / "plan.json"
    plan.write_text(
        json.dumps(
            {
                "steps": [
                    {"skill": "Press", "arm": "right", "object": "red_cube", "force": 80},
                    {"skill": "Press", "arm": "right", "object": "red_cube", "force": 85},
                ]
            }
        )
    )
    result = com("codegen", plan)
    assert result.returncode == 0, result.stderr
    assert "for _ in range(2):\n    Press('right', 'red_cube', force=82)" in result.stdout
    assert_user_error(com("codegen", tmp_path / "missing.json"), "missing.json")


def test_execute_refuses_a_task_the_robot_has_not_the_arms_for(tmp_path):
    path = tmp_path / "oracle.py"
    path.write_text(com("oracle", "open_bottle").stdout, encoding="utf-8")
    assert_user_error(
        com("execute", path, "--task", "open_bottle", "--robot", "viperx"),
        "task 'open_bottle' needs the arms 'left', 'right'; robot 'viperx' has 'right'",
    )
