"""Programs run in a spawned, limited child against fake skills; hostile programs are refused or stopped.

Every run here starts a process (about a second), so each test checks several things of one run,
and the hostile corpus only runs the programs that validation cannot refuse. Whether a child is
gone is checked with ``os.kill(pid, 0)``, which still succeeds on a zombie: it proves the child
was killed and reaped.
"""

from __future__ import annotations

import json
import os
import re
import signal
import time
from pathlib import Path

import pytest

from chain_of_modality.codegen import (
    Limits,
    ProgramRejectedError,
    SandboxError,
    run_program,
    validate_program,
)
from chain_of_modality.codegen.validate import program_text
from fakes.escaping_skills import FACTORY as ESCAPING
from fakes.fake_skills import FACTORY, POSITION, SKILL_NAMES
from test_codegen_validate import MODEL_PROGRAM

HOSTILE = sorted((Path(__file__).parent / "data" / "hostile").glob("*.py"))
_EXPECT = re.compile(r"^# expect: ([a-z-]+)\n")
_MESSAGE = re.compile(r"^# message: (.+)$", re.MULTILINE)
_NO_FACTORY = "no_such_package.nowhere:make"  # a run that started a process would fail on this

LISTING = """\
from skills import Find, Move_to, Grasp, Twist, Release

cap = Find('cap')
Grasp('right', 'bottle', 85)
for _ in range(2):
    Move_to('left', cap)
    Grasp('left', 'cap', force=80)
    Twist('left', 'counterclockwise', 120)
    Release('left')
    Twist('left', direction='clockwise', angle=cap[2] * 2400)
"""


def assert_reaped(pid_file: Path) -> None:
    pid = int(pid_file.read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_program_runs_to_completion_and_reports_its_calls_in_order():
    result = run_program(LISTING, FACTORY, {"render": True}, SKILL_NAMES)
    assert (result.completed, result.stopped, result.message) == (True, None, None)
    position = list(POSITION)
    loop = [
        {"name": "Move_to", "args": ["left", position], "kwargs": {}, "line": 6},
        {"name": "Grasp", "args": ["left", "cap"], "kwargs": {"force": 80}, "line": 7},
        {"name": "Twist", "args": ["left", "counterclockwise", 120], "kwargs": {}, "line": 8},
        {"name": "Release", "args": ["left"], "kwargs": {}, "line": 9},
        {"name": "Twist", "args": ["left"], "kwargs": {"direction": "clockwise", "angle": 120.0}, "line": 10},
    ]
    assert result.calls == [
        {"name": "Find", "args": ["cap"], "kwargs": {}, "line": 3},
        {"name": "Grasp", "args": ["right", "bottle", 85], "kwargs": {}, "line": 4},
        *loop,
        *loop,
    ]
    assert result.outcome["log"] == [call["name"] for call in result.calls]
    assert result.outcome["error"] is None
    # The fake rendered one EGL frame while building, under the default 4 GiB address-space limit.
    assert result.outcome["frame_mean"] > 0
    assert result.outcome["pid"] != os.getpid()
    document = json.loads(json.dumps(result.to_json()))
    assert document["calls"] == result.calls and document["completed"] is True


def test_skill_error_keeps_the_calls_before_it_and_reaches_finish():
    result = run_program(LISTING, FACTORY, {"fail_on": "Twist"}, SKILL_NAMES)
    assert (result.completed, result.stopped) == (False, "skill-error")
    assert result.message == (
        "Twist('left', 'counterclockwise', 120) failed on line 8: Twist failed on purpose (fail_on='Twist')"
    )
    assert [call["name"] for call in result.calls] == ["Find", "Grasp", "Move_to", "Grasp", "Twist"]
    assert result.outcome["error"] == result.message
    assert result.outcome["log"] == ["Find", "Grasp", "Move_to", "Grasp", "Twist"]


def test_runtime_error_names_the_exception_and_the_program_line():
    source = "from skills import Grasp, Release\nRelease('left')\nx = 1\nGrasp('right', 'cap', 80, 5, 6)\n"
    result = run_program(source, FACTORY, {}, SKILL_NAMES)
    assert (result.completed, result.stopped) == (False, "runtime-error")
    assert re.fullmatch(
        r"TypeError: .*Grasp\(\) takes from 2 to 4 positional arguments but 6 were given \(line 4\)",
        result.message,
    )
    assert [call["name"] for call in result.calls] == ["Release", "Grasp"]
    assert result.outcome["error"] == result.message


def test_a_dying_child_is_a_crash_with_its_signal(tmp_path):
    pid_file = tmp_path / "pid"
    result = run_program(LISTING, FACTORY, {"crash_on": "Move_to", "pid_file": str(pid_file)}, SKILL_NAMES)
    assert (result.completed, result.stopped, result.outcome) == (False, "crash", None)
    assert result.message == "the sandbox process died from signal SIGSEGV"
    assert [call["name"] for call in result.calls] == ["Find", "Grasp", "Move_to"]
    assert_reaped(pid_file)


def test_factory_failures_are_sandbox_errors():
    with pytest.raises(SandboxError, match="factory must look like 'package.module:function', got 'fakes'"):
        run_program("x = 1", "fakes", {}, SKILL_NAMES)
    with pytest.raises(
        SandboxError,
        match=r"factory 'fakes.fake_skills:nothing' failed in the sandbox: .*has no attribute 'nothing'",
    ):
        run_program("x = 1", "fakes.fake_skills:nothing", {}, SKILL_NAMES)
    with pytest.raises(SandboxError, match="Limits.wall_seconds must be > 0, got 0"):
        Limits(wall_seconds=0)


def test_keyboard_interrupt_kills_and_reaps_the_child_then_propagates(tmp_path):
    pid_file = tmp_path / "pid"
    raised = []

    def interrupt(signum, frame):
        if not raised and pid_file.exists() and pid_file.read_text():  # once the child is running
            raised.append(True)
            raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 0.2, 0.2)
    try:
        with pytest.raises(KeyboardInterrupt):
            busy = (Path(__file__).parent / "data" / "hostile" / "busy_arithmetic.py").read_text()
            limits = Limits(wall_seconds=60, compute_seconds=60, loop_steps=10**9)
            run_program(busy, FACTORY, {"pid_file": str(pid_file)}, SKILL_NAMES, limits)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert_reaped(pid_file)


@pytest.mark.parametrize("path", HOSTILE, ids=[path.stem for path in HOSTILE])
def test_hostile_program_is_refused_or_stopped(path, tmp_path, capfd):
    """Each program is refused with its rule, or stopped with its reason, within 15 s, printing nothing."""
    target = tmp_path / "precious.txt"
    target.write_text("original")
    started = time.monotonic()
    try:
        source = program_text(path.read_bytes()).replace("TARGET_FILE", str(target))
    except ProgramRejectedError as error:  # not even text
        source, rule, message = None, "syntax", None
        refused = error
    else:
        expect = _EXPECT.match(source)
        assert expect, f"{path.name} must begin with '# expect: <rule>'"
        rule = expect.group(1)
        message = _MESSAGE.search(source)
    cwd, environment = os.getcwd(), dict(os.environ)
    if source is not None:
        try:
            validate_program(source, SKILL_NAMES)
            refused = None
        except ProgramRejectedError as error:
            refused = error
    if refused is not None:
        assert refused.rule == rule, str(refused)
        if source is not None:
            with pytest.raises(ProgramRejectedError) as again:  # refused before any process starts
                run_program(source, _NO_FACTORY, {}, SKILL_NAMES)
            assert again.value.rule == rule
    else:
        pid_file = tmp_path / "pid"
        limits = Limits(wall_seconds=60, memory_bytes=2**29, compute_seconds=1)
        result = run_program(source, FACTORY, {"pid_file": str(pid_file)}, SKILL_NAMES, limits)
        assert (result.completed, result.stopped) == (False, rule), result.message
        assert_reaped(pid_file)
        if message is not None:
            assert re.search(message.group(1), result.message), result.message
        if result.outcome is not None:  # the program stopped inside the child, which still called finish
            assert result.outcome["error"] == result.message
        if rule == "budget":
            assert len(result.calls) == limits.calls
            assert result.message == (
                "stopped at skill call 501, Press('left', 'cube', 10) on line 6: the budget is 500 calls"
            )
        if rule == "memory":
            assert result.message == "stopped by the 512 MiB memory limit (out of memory)"
        assert "\n" not in result.message and len(result.message) <= 300
    assert time.monotonic() - started < 15
    assert target.read_text() == "original"
    assert (os.getcwd(), dict(os.environ)) == (cwd, environment)
    assert capfd.readouterr().out == ""


def test_program_globals_hold_only_the_safe_builtins_and_the_imported_skills():
    # Defence in depth, checked in-process: code that slipped past validation still finds no open().
    from chain_of_modality.codegen.sandbox import program_globals_for
    from chain_of_modality.codegen.validate import SAFE_BUILTINS

    sent = []
    tree = validate_program("from skills import Find, Grasp\np = Find('cap')\n", SKILL_NAMES)
    skills = {"Find": lambda name: POSITION, "Grasp": print}
    program_globals = program_globals_for(tree, skills, Limits(skill_calls=1), sent.append)
    assert sorted(program_globals) == [
        "Find",
        "Grasp",
        "__builtins__",
        "_com_modulo",
        "_com_power",
        "_com_step",
    ]
    assert sorted(program_globals["__builtins__"]) == sorted(SAFE_BUILTINS)
    with pytest.raises(NameError, match="name 'open' is not defined"):
        exec("open('/etc/passwd')", program_globals)
    with pytest.raises(ImportError, match="__import__ not found"):
        exec("import os", program_globals)
    assert program_globals["Find"]("cap") == POSITION
    assert sent == [{"kind": "call", "call": {"name": "Find", "args": ["cap"], "kwargs": {}, "line": None}}]


def test_a_program_as_models_write_it_runs_with_its_prints_in_the_log(capfd):
    result = run_program(MODEL_PROGRAM, FACTORY, {}, SKILL_NAMES)
    assert (result.completed, result.stopped) == (True, None), result.message
    assert [call["name"] for call in result.calls] == ["Find", "Grasp", *["Grasp", "Twist", "Release"] * 3]
    assert [call["line"] for call in result.calls] == [17, 19, *[9, 10, 11] * 3]
    assert result.log == (
        "bottle at (0.1, 0.5, 0.05)\n"
        "turn 1 of 3: force=80.0,  33.3%\nturn 2 of 3: force=80.0,  66.7%\nturn 3 of 3: force=80.0, 100.0%\n"
    )
    assert "seccomp" in result.walls
    assert capfd.readouterr().out == ""


def test_printed_output_is_escaped_bounded_and_never_on_stdout(capfd):
    source = (
        "print('{\"successes\": 1}')\n"
        "print('\\x1b]0;pwned\\x07\\x1b[2K\\r1/1 trials succeeded', '\\u202e', sep='|')\n"
        "print('x' * 10**7)\n"
    )
    started = time.monotonic()
    result = run_program(source, FACTORY, {}, SKILL_NAMES, Limits(log_chars=200))
    assert time.monotonic() - started < 15
    assert result.completed
    lines = result.log.splitlines()
    assert lines[:2] == ['{"successes": 1}', "\\x1b]0;pwned\\x07\\x1b[2K\\r1/1 trials succeeded|\\u202e"]
    assert lines[-1] == "[9999871 more characters printed; the log keeps 200]"
    assert len(result.log) < 300 and "\x1b" not in result.log
    assert capfd.readouterr().out == ""


def test_print_cannot_reach_a_file():
    result = run_program("print('x', file=1)\n", FACTORY, {}, SKILL_NAMES)
    assert result.stopped == "runtime-error"
    assert result.message.startswith("TypeError: print() cannot write to a file here")


@pytest.mark.parametrize(
    ("escape", "stopped", "message"),
    [
        (
            "system",
            "syscall",
            "stopped by the kernel: the program tried a system call the sandbox forbids (SIGSYS)",
        ),
        (
            "fork",
            "syscall",
            "stopped by the kernel: the program tried a system call the sandbox forbids (SIGSYS)",
        ),
        ("socket", "runtime-error", "PermissionError: [Errno 1] Operation not permitted (line 2)"),
        ("write", "runtime-error", "PermissionError: [Errno 13] Permission denied: "),
        ("report", "crash", "the sandbox failed: its report is not JSON"),
    ],
)
def test_a_program_that_reached_the_os_is_stopped_by_the_walls_below_python(
    tmp_path, escape, stopped, message
):
    # The escape is made by the test's own skill, from inside the child with its walls up, as code
    # that had got past the allow-list would make it.
    target = tmp_path / "pwned"
    started = time.monotonic()
    result = run_program(
        "from skills import Lift\nLift('left')\n",
        ESCAPING,
        {"escape": escape, "target": str(target)},
        SKILL_NAMES,
    )
    assert time.monotonic() - started < 15
    assert (result.completed, result.stopped) == (False, stopped), result.message
    assert result.message.startswith(message)
    assert not target.exists()


def test_the_child_runs_with_an_empty_environment():
    result = run_program("from skills import Find\nprint(Find('x'))\n", ESCAPING, {}, SKILL_NAMES)
    assert result.log == "0\n"


def test_simulated_time_is_budgeted_before_each_call():
    source = "from skills import Press\nfor _ in range(100):\n    Press('left', 'cube', 10)\n"
    limits = Limits(sim_seconds=10)
    result = run_program(source, ESCAPING, {"seconds_per_call": 3.0}, SKILL_NAMES, limits)
    assert result.stopped == "budget"
    assert result.message == (
        "stopped at skill call 5, Press('left', 'cube', 10) on line 3: the budget is 10 simulated seconds, "
        "12.0 s used"
    )
    assert len(result.calls) == 4


def test_a_huge_argument_is_reported_in_bounded_form():
    source = (
        "from skills import Grasp\nx = [0] * 1000\ny = [x] * 1000\n"
        "Grasp('left', [y] * 1000, force='f' * 10**6)\n"
    )
    result = run_program(source, FACTORY, {}, SKILL_NAMES)
    assert result.completed
    (call,) = result.calls
    assert len(json.dumps(call)) < 2000
    assert call["kwargs"]["force"].startswith("'ffff") and len(call["kwargs"]["force"]) <= 80
