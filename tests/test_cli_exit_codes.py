"""Exit codes a script can trust, the same for every command: 0 done, 1 ran but failed, 2 bad input or usage.

Each command is driven once to a failing outcome here (or in test_cli*.py where noted); usage errors
are the one-line ``error: ...`` of every other error, and options that do nothing say so.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from test_cli import COMMANDS, assert_user_error, com

GOLDEN_DEMO = Path(__file__).parent / "golden" / "prompts" / "demo"


def assert_failed(result, *fragments: str) -> None:
    """Exit 1 with one ``failed: ...`` line on stderr (besides warnings and notes), no traceback."""
    assert result.returncode == 1, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("failed:")]
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


@pytest.mark.parametrize(
    "args",
    [
        ["inspect", "--bogus", "x"],
        ["force", "x.csv", "--kind", "strain-gauge"],
        ["hands", "x.mp4", "--stride", "0"],
        ["synth", "open_bottle", "out", "--noise", "loud"],
        ["inspect", "--json", "true", "x"],  # a flag takes no value
        ["execute", "p.py"],  # --task is required
        ["bench", "robot", "--trials", "0"],
    ],
)
def test_a_usage_error_is_one_line_and_exit_2(args):
    result = com(*args)
    assert_user_error(result, "--help")
    assert "Usage:" not in result.stderr and "╭" not in result.stderr


def test_help_shows_flags_as_flags():
    shown = com("analyze", "--help")
    assert shown.returncode == 0
    assert "<bool>" not in shown.stdout and "--hints" in shown.stdout and "--no-cache" in shown.stdout
    import typer

    from chain_of_modality.cli.app import app, show_flags_as_flags

    command = typer.main.get_command(app)
    show_flags_as_flags(command)
    pending, flags = [command], 0
    while pending:
        current = pending.pop()
        pending.extend(getattr(current, "commands", {}).values())
        for param in [*current.params, current.get_help_option(typer.Context(current))]:
            if getattr(param, "is_flag", False):
                assert param.metavar == "", (current.name, param.opts)
                flags += 1
    assert flags > 20


def test_every_command_has_its_failing_outcome_tested():
    """The commands whose failing exit code this file or the others check (kept in step with COMMANDS)."""
    tested_here = {"hands", "analyze", "execute", "run", "score", "synth", "oracle", "codegen", "report"}
    tested_elsewhere = {"inspect", "force"}  # test_cli.py: broken demos and bad recordings exit 2
    assert set(COMMANDS) <= tested_here | tested_elsewhere


def test_hands_finding_no_hand_fails_and_writes_beside_the_image(tmp_path):
    import cv2

    image = tmp_path / "wall.png"
    cv2.imwrite(str(image), np.full((120, 160, 3), 128, dtype=np.uint8))
    result = com("hands", image, "--stride", "2")
    assert_failed(result, "no hand found")
    assert "note: --stride has no effect on a single image" in result.stderr
    written = json.loads((tmp_path / "wall.hands.json").read_text())
    assert written["frames"][0]["hands"] == {"left": None, "right": None}


def test_analyze_says_which_options_do_nothing_with_the_builtin_reasoner():
    result = com("analyze", GOLDEN_DEMO, "--strategy", "merged", "--hints", "--frames", "4", "--json")
    assert result.returncode == 0, result.stderr
    notes = [line for line in result.stderr.splitlines() if line.startswith("note:")]
    assert notes == [
        "note: --strategy, --hints, --frames have no effect with --vlm builtin (no model is called)"
    ]
    default = com("analyze", GOLDEN_DEMO, "--json")
    assert "note:" not in default.stderr
    assert json.loads(result.stdout.splitlines()[-1]) == json.loads(default.stdout.splitlines()[-1])


def test_analyze_with_a_model_that_refuses_fails_with_exit_1(tmp_path, monkeypatch):
    from fakes.openai_server import FakeOpenAI
    from fakes.server import Refuse

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    with FakeOpenAI() as server:
        server.script(Refuse())
        result = com(
            "analyze", GOLDEN_DEMO, "--vlm", "openai:m", "--base-url", server.base_url, "--max-retries", "0"
        )
    assert_failed(result, "refus")


def test_a_demo_without_hands_says_how_to_track_them_in_every_command(tmp_path):
    demo = tmp_path / "my_demo"
    shutil.copytree(GOLDEN_DEMO, demo)
    (demo / "hands.json").unlink()
    expected = f"my_demo/hands.json: missing, so no hand modality; `com hands {demo}` tracks the fingertips"
    inspected = com("inspect", demo)
    assert inspected.returncode == 0, inspected.stderr
    assert f"note: {expected}" in inspected.stdout
    result = com("analyze", demo)  # com run loads the demo and analyses it the same way
    assert_user_error(result, "com hands")  # the analysis asks for the hand stage: bad input
    assert result.stderr.count(f"warning: {expected}") == 1
    without_hands = com("analyze", demo, "--modalities", "no-hand")
    assert without_hands.returncode == 0, without_hands.stderr
    assert without_hands.stderr.count(expected) == 1


def test_run_whose_trial_fails_exits_1_and_keeps_its_json():
    result = com("run", GOLDEN_DEMO, "--task", "press_cube", "--json")  # a bottle plan among cubes
    assert_failed(result, "1 of 1 trials failed")
    document = json.loads(result.stdout.strip().splitlines()[-1])  # --json is the same on failure
    assert (document["trials"], document["successes"]) == (1, 0)


def test_execute_with_a_failed_trial_exits_1_and_keeps_its_json(tmp_path):
    program = tmp_path / "program.py"
    program.write_text("from skills import Grasp\nGrasp('left', 'unicorn', force=50)\n")
    result = com("execute", program, "--task", "press_cube", "--base-url", "http://127.0.0.1:9", "--json")
    assert_failed(result, "1 of 1 trials failed")
    assert "note: --base-url has no effect without --find-vlm" in result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1])["per_trial"][0]["success"] is False


def test_codegen_with_a_model_that_never_writes_a_valid_program_fails_with_exit_1(tmp_path, monkeypatch):
    from fakes.openai_server import FakeOpenAI
    from fakes.server import Answer

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    plan = tmp_path / "plan.json"
    plan.write_text(
        json.dumps({"steps": [{"skill": "Press", "arm": "right", "object": "red_cube", "force": 80}]})
    )
    with FakeOpenAI() as server:
        server.script(*[Answer("```python\nimport os\nos.system('true')\n```")] * 8)
        result = com("codegen", plan, "--vlm", "openai:m", "--base-url", server.base_url)
    assert_failed(result, "no valid program")


@pytest.mark.parametrize(
    "args",
    [
        ["score", "missing.json", "missing-truth.json"],
        ["synth", "open_bottle", "out", "--twists", "9"],
        ["oracle", "no_such_task"],
        ["report", "no-such-run"],
    ],
)
def test_bad_input_exits_2(args, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert_user_error(com(*args))


def test_a_bench_unit_that_kept_an_error_fails_the_command(tmp_path):
    import typer

    from chain_of_modality.bench.store import RESULTS_FILE, ResultStore
    from chain_of_modality.cli.bench_cmds import _fail_on_errored_units

    store = ResultStore(tmp_path / RESULTS_FILE)
    store.append({"task": "open_bottle", "demo": 0}, {"accuracy": 1.0, "error": None})
    _fail_on_errored_units(tmp_path)  # no error kept: the table is whole
    store.append({"task": "open_bottle", "demo": 1}, {"accuracy": 0.0, "error": "gpt: refused"})
    with pytest.raises(typer.Exit) as stopped:
        _fail_on_errored_units(tmp_path)
    assert stopped.value.exit_code == 1
