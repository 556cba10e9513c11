"""The sandbox's bounds as a user meets them through ``com execute`` on the real robot.

Each run asserts its stop reason, that it stopped within 15 s, and that the CLI's stdout under
``--json`` is exactly one JSON line whatever the program printed.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from test_cli import assert_user_error, com

TASK = "press_cube"  # 3 plan steps: a budget of 4 * 3 + 20 = 32 skill calls


def execute(program: Path, *options: str) -> tuple[subprocess.CompletedProcess, float]:
    started = time.monotonic()
    result = com("execute", program, "--task", TASK, "--json", *options)
    return result, time.monotonic() - started


def the_json_line(result: subprocess.CompletedProcess) -> dict:
    """stdout is one line, a JSON document: nothing the program printed reaches it."""
    lines = result.stdout.splitlines()
    assert len(lines) == 1, result.stdout[:500]
    return json.loads(lines[0])


def test_prints_go_to_the_log_and_a_far_target_is_refused_before_ik(tmp_path):
    program = tmp_path / "forge.py"
    program.write_text(
        "from skills import Press, Push_towards\n"
        'print(\'{"task": "press_cube", "trials": 1, "successes": 1, "per_trial": []}\')\n'
        "print('\\x1b]0;pwned\\x07\\x1b[2K\\r1/1 trials succeeded')\n"
        "print('x' * 10**7)\n"
        "Press('left', 'red_cube', 20)\n"
        "Push_towards('right', (1e300, 0.0, 0.1), 50)\n"
    )
    result, seconds = execute(program)
    assert seconds < 15 and result.returncode == 1, result.stderr  # the program ran, the trial failed
    report = the_json_line(result)
    assert report["successes"] == 0
    (trial,) = report["per_trial"]
    assert trial["stopped"] == "skill-error"
    assert "outside the robot's workspace (it reaches about 0.54 m)" in trial["message"]
    assert trial["log"].startswith(
        '{"task": "press_cube", "trials": 1, "successes": 1, "per_trial": []}\n'
        "\\x1b]0;pwned\\x07\\x1b[2K\\r1/1 trials succeeded\nxxx"
    )
    assert trial["log"].endswith("more characters printed; the log keeps 10000]\n")
    assert "\x1b" not in result.stderr and "  program printed | \\x1b]0;pwned" in result.stderr
    assert "overflow" not in result.stderr


@pytest.mark.parametrize(
    ("source", "options", "stopped", "calls", "message"),
    [
        (
            "n = 2\nfor _ in range(40):\n    n = n * n\nprint(n)\n",
            ("--compute-seconds", "1"),
            "compute",
            0,
            "stopped by the compute budget: 1 s of CPU in the program's own Python (line 3)",
        ),
        (
            "from skills import Release\nfor _ in range(500):\n    Release('left')\n",
            (),
            "budget",
            32,
            "stopped at skill call 33, Release('left') on line 3: the budget is 32 calls",
        ),
        (
            "from skills import Press\nPress('left', 'cube' * 10**6, 50)\n",
            (),
            "skill-error",
            1,
            "Press('left', 'cubecubecubecubecubecubecubecubecubec...becubecu...) failed on line 2: "
            "object names have at most 100 characters, got 'cubecubecub",
        ),
    ],
    ids=["compute-bomb", "500-legal-calls", "6-MB-argument"],
)
def test_a_bound_stops_the_program_in_seconds(tmp_path, source, options, stopped, calls, message):
    program = tmp_path / "program.py"
    program.write_text(source)
    result, seconds = execute(program, *options)
    assert seconds < 15 and result.returncode == 1, result.stderr  # the program ran and its trial failed
    (trial,) = the_json_line(result)["per_trial"]
    assert (trial["stopped"], trial["calls"], trial["log"]) == (stopped, calls, "")
    assert trial["message"].startswith(message) and len(trial["message"]) <= 300
    assert len(result.stderr) < 5000


def test_a_program_that_is_not_utf8_is_refused_in_one_line(tmp_path):
    program = tmp_path / "bytes.py"
    program.write_bytes(b"x = 1\ny = '\xff'\n")
    refused = com("execute", program, "--task", TASK)
    assert_user_error(refused, "program refused (rule 'syntax', line 2)", "UTF-8")


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie is dead, whether or not init has reaped it yet


def test_no_sandbox_survives_a_killed_com(tmp_path):
    program = tmp_path / "slow.py"
    program.write_text("x = [0] * 10**7\nfor _ in range(1000):\n    y = max(x)\n")  # ~60 s of CPU
    command = [sys.executable, "-m", "chain_of_modality.cli", "execute", str(program), "--task", TASK]
    parent = subprocess.Popen(
        [*command, "--compute-seconds", "300"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 60
        children: list[int] = []
        while not children and time.monotonic() < deadline and parent.poll() is None:
            time.sleep(0.2)
            children = _children(parent.pid)
        assert children, "com never started its sandbox"
        time.sleep(3)  # the child is running the program now
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        gone = time.monotonic() + 5
        while any(_alive(child) for child in children) and time.monotonic() < gone:
            time.sleep(0.1)
        assert not any(_alive(child) for child in children)
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
