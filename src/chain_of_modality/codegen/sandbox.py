"""Run a validated robot program in a separate, resource-limited process and report what it did.

The child is started with the ``spawn`` method: the parent may hold MuJoCo/EGL state that must not
be forked. The child carries its own limits, so none depends on the parent staying alive: it dies
with its parent (``PR_SET_PDEATHSIG``), has a wall-clock alarm and a hard CPU cap, and puts itself
in its own process group (see ``walls``). It builds the skills with the factory, re-validates the
program, raises the walls below Python (seccomp, an empty environment) and runs the program with
only the safe builtins, the imported skills and its budgets in its globals:

- skill calls and simulated seconds, counted in the skills' wrappers wherever a call comes from;
- the compute budget: CPU time of the program's own Python (skills excluded), an interval timer
  whose handler stops the program, with ``RLIMIT_CPU`` a second behind it for a single C operation
  the handler cannot interrupt; and a budget of loop iterations;
- ``range``, ``round``, ``**`` and ``%`` bounded at run time, where the validator could not see
  the values.

What the program prints goes to a bounded, escaped log, never to a terminal. The child reports each
skill call as it happens and a final summary as JSON over a one-way pipe, so the parent never
unpickles anything from the untrusted process and keeps every call received even if it has to
kill the child; a report that breaks the protocol is "the sandbox failed", not a traceback.
"""

from __future__ import annotations

import ast
import builtins
import contextlib
import importlib
import json
import math
import multiprocessing
import os
import re
import reprlib
import resource
import signal
import sys
import time
import warnings
from collections.abc import Callable, Collection, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from chain_of_modality.codegen import walls
from chain_of_modality.codegen.errors import ProgramRejectedError, SandboxError
from chain_of_modality.codegen.validate import MAX_RANGE, MAX_ROUND_DIGITS, SAFE_BUILTINS, validate_program
from chain_of_modality.errors import ChainOfModalityError

_FILENAME = "<program>"
_FACTORY_PATH = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")
_RECURSION_LIMIT = (
    400  # programs cannot recurse (the validator refuses cycles); this bounds skills gone astray
)
_EXIT_GRACE = 5.0  # [s] a child that reported its end gets to exit on its own before it is killed
_ALARM_GRACE = 3  # [s] the child's own wall-clock alarm rings this long after the parent's deadline
_CPU_GRACE = 1.0  # [s] RLIMIT_CPU kills a program stuck in one C operation this long past its budget
_MESSAGE_BYTES = 4 * 2**20  # largest single report accepted from the child
_SNIPPET_CHARS = 60
_MESSAGE_CHARS = 300  # a stop message, a skill's error: quoted at most this long
_REPR_CHARS = 80  # one argument quoted in a call report or an error
_ITEMS_REPORTED = 200  # numbers and strings of one call's arguments reported as they are
_POWER_BITS = 100_000  # largest integer ``**`` may produce at run time
_DEFAULT_SKILL_CALLS = 500
_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = _REPR.maxlong = _REPR_CHARS
STOP_REASONS = ("budget", "compute", "timeout", "memory", "syscall", "crash", "skill-error", "runtime-error")
"""Why a program stopped: a budget (skill calls, simulated seconds), the compute budget, the
wall clock, memory, the kernel's system-call filter, the sandbox itself, a skill's error, a
Python error in the program."""


@dataclass(frozen=True)
class Limits:
    """What a program may use.

    Attributes:
        wall_seconds: wall-clock time of the whole child [s], including building the skills
            (a robot scene can take seconds); past it the parent kills the child, and the child's
            own alarm rings a few seconds later should the parent be gone.
        skill_calls: calls to skills the program may make (safe builtins do not count); None:
            the caller's default (500 here, the task's plan length with headroom in ``trials``).
        memory_bytes: the child's address space (``RLIMIT_AS``) [bytes]. 4 GiB leaves room for
            MuJoCo with an EGL (Mesa llvmpipe) renderer: rendering a frame in a child under this
            limit is checked by the tests, and needs well under 1 GiB of address space.
        compute_seconds: CPU time of the program's own Python, skills excluded [s].
        loop_steps: iterations of all the program's loops together.
        sim_seconds: simulated time the skills may use [s] (checked before each call; None: no
            limit, or the factory has no clock).
        log_chars: characters of printed output kept in the log (escaped); the rest is counted.
        network: sockets stay allowed in the child (a model answers ``Find``).
        writes: opening files for writing stays allowed in the child (a video is written).
    """

    wall_seconds: float = 600.0
    skill_calls: int | None = None
    memory_bytes: int = 4 * 2**30
    compute_seconds: float = 3.0
    loop_steps: int = 100_000
    sim_seconds: float | None = None
    log_chars: int = 10_000
    network: bool = False
    writes: bool = False

    def __post_init__(self) -> None:
        for name in ("wall_seconds", "memory_bytes", "compute_seconds"):
            if not getattr(self, name) > 0:
                raise SandboxError(f"Limits.{name} must be > 0, got {getattr(self, name)}")
        for name in ("skill_calls", "loop_steps", "sim_seconds", "log_chars"):
            value = getattr(self, name)
            if value is not None and value < 0:
                raise SandboxError(f"Limits.{name} must be >= 0, got {value}")

    @property
    def calls(self) -> int:
        """The skill-call budget in force."""
        return _DEFAULT_SKILL_CALLS if self.skill_calls is None else self.skill_calls


@dataclass(frozen=True)
class ProgramResult:
    """What happened when a program ran.

    Attributes:
        completed: the program ran to its end.
        stopped: None, or why it stopped: one of ``STOP_REASONS``.
        message: one line on what happened, or None when the program completed.
        calls: each skill call in order, as ``{"name", "args", "kwargs", "line"}`` with JSON-able
            values; a call that failed or crashed the child is the last entry.
        outcome: what the factory's ``finish`` returned, or None when the child was killed.
        seconds: wall-clock time of the whole run [s].
        log: what the program printed, control characters escaped, cut at ``Limits.log_chars``
            with a note.
        walls: the walls below Python that were up while it ran.
    """

    completed: bool
    stopped: str | None
    message: str | None
    calls: list[dict[str, Any]] = field(default_factory=list)
    outcome: dict[str, Any] | None = None
    seconds: float = 0.0
    log: str = ""
    walls: list[str] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """The result as a JSON-able dict."""
        return asdict(self)


class _BrokenReport(Exception):
    """The child's report broke the protocol; the message says how."""


def run_program(
    source: str,
    factory: str,
    factory_kwargs: Mapping[str, Any],
    skills: Collection[str],
    limits: Limits = Limits(),  # noqa: B008 - frozen, so one shared default is safe
) -> ProgramResult:
    """Validate ``source``, then run it in a child process against the skills ``factory`` builds.

    Args:
        source: the program's Python text.
        factory: ``"package.module:function"``; the child imports it and calls
            ``function(**factory_kwargs)``, which returns an object with ``namespace()`` (the
            skills by name), ``finish(error) -> dict`` (a JSON-able outcome) and optionally
            ``clock()`` (simulated seconds so far). Its module must be importable from the
            parent's ``sys.path``, which ``spawn`` hands to the child.
        factory_kwargs: keyword arguments of the factory (picklable).
        skills: the skill names the program may import.
        limits: time, call, compute and memory limits.

    Returns:
        What the program did; a program stopped by a limit or an error is a result, not an exception.

    Raises:
        ProgramRejectedError: the program breaks the allow-list; no process is started.
        SandboxError: the factory path is malformed, or the factory or its ``finish`` failed.
    """
    validate_program(source, skills)
    if not _FACTORY_PATH.match(factory):
        raise SandboxError(f"factory must look like 'package.module:function', got {factory!r}")
    context = multiprocessing.get_context("spawn")
    receiver, sender = context.Pipe(duplex=False)
    child = context.Process(
        target=_child_main,
        args=(sender, os.getpid(), source, factory, dict(factory_kwargs), sorted(skills), limits),
        name="chain-of-modality-sandbox",
    )
    start = time.monotonic()
    calls: list[dict[str, Any]] = []
    try:
        child.start()
        sender.close()  # the child holds the only writing end, so its death reads as end of file
        try:
            final = _receive(receiver, calls, start + limits.wall_seconds)
        except _BrokenReport as error:
            _kill(child)
            message = f"the sandbox failed: {error}"
            return ProgramResult(False, "crash", message, calls, None, time.monotonic() - start)
        if final is not None:
            child.join(_EXIT_GRACE)
            return _result(final, calls, factory, time.monotonic() - start)
        if child.exitcode is None:
            child.join(min(_EXIT_GRACE, max(0.0, start + limits.wall_seconds - time.monotonic())))
        if child.exitcode is None:  # still running at the deadline
            _kill(child)
            _drain(receiver, calls)
            message = f"stopped after {limits.wall_seconds:g} s wall-clock limit"
            return ProgramResult(False, "timeout", message, calls, None, time.monotonic() - start)
        return _died(child.exitcode, calls, time.monotonic() - start, limits)
    finally:  # every path, KeyboardInterrupt included: the child is killed and reaped
        if child.pid is not None:
            if child.exitcode is None:
                _kill(child)
            child.join()
            child.close()
        sender.close()
        receiver.close()


def _read(receiver: Any) -> dict[str, Any] | None:
    """One report, None at end of file; a report that breaks the protocol raises ``_BrokenReport``."""
    try:
        data = receiver.recv_bytes(_MESSAGE_BYTES)
    except EOFError:
        return None
    except OSError as error:  # a report longer than _MESSAGE_BYTES, or a broken pipe
        raise _BrokenReport(f"its report could not be read ({_bounded(str(error))})") from None
    try:
        message = json.loads(data)
    except ValueError:
        raise _BrokenReport("its report is not JSON") from None
    if not isinstance(message, dict) or not isinstance(message.get("kind"), str):
        raise _BrokenReport("its report has no kind")
    if message["kind"] == "call" and not isinstance(message.get("call"), dict):
        raise _BrokenReport("a call report has no call")
    return message


def _receive(receiver: Any, calls: list[dict[str, Any]], deadline: float) -> dict[str, Any] | None:
    """Collect call reports until the final report (returned), end of file or the deadline (None)."""
    while True:
        remaining = deadline - time.monotonic()
        if remaining <= 0 or not receiver.poll(remaining):
            return None
        message = _read(receiver)
        if message is None or message["kind"] != "call":
            return message
        calls.append(message["call"])


def _drain(receiver: Any, calls: list[dict[str, Any]]) -> None:
    """Keep the calls a killed child had already sent."""
    with contextlib.suppress(_BrokenReport, OSError):
        while receiver.poll(0):
            message = _read(receiver)
            if message is None:
                return
            if message["kind"] == "call":
                calls.append(message["call"])


def _kill(child: Any) -> None:
    """SIGKILL the child's process group (anything a skill started), then the child itself."""
    with contextlib.suppress(ProcessLookupError, PermissionError):  # not yet its own group leader
        os.killpg(child.pid, signal.SIGKILL)
    child.kill()


def _result(
    final: dict[str, Any], calls: list[dict[str, Any]], factory: str, seconds: float
) -> ProgramResult:
    kind = final["kind"]
    try:
        if kind == "rejected":
            raise ProgramRejectedError(str(final["rule"]), final["line"], str(final["detail"]))
        if kind == "factory-error":
            raise SandboxError(f"skills factory {factory!r} failed in the sandbox: {final['message']}")
        if kind == "failed":
            return ProgramResult(
                False, "crash", f"the sandbox failed: {final['message']}", calls, None, seconds
            )
        if kind != "end" or final["stopped"] not in (None, *STOP_REASONS):
            raise KeyError(kind)
        stopped = final["stopped"]
        return ProgramResult(
            stopped is None,
            stopped,
            final["message"],
            calls,
            final["outcome"],
            seconds,
            str(final["log"]),
            list(final["walls"]),
        )
    except (KeyError, TypeError):
        return ProgramResult(
            False, "crash", "the sandbox failed: its final report is malformed", calls, None, seconds
        )


def _died(exitcode: int, calls: list[dict[str, Any]], seconds: float, limits: Limits) -> ProgramResult:
    if exitcode >= 0:
        message = f"the sandbox process exited with code {exitcode} before reporting"
        return ProgramResult(False, "crash", message, calls, None, seconds)
    number = -exitcode
    if number == signal.SIGXCPU:
        spent = f"{limits.compute_seconds:g} s of CPU"
        message = f"stopped by the compute budget: one operation ran past {spent} (SIGXCPU)"
        return ProgramResult(False, "compute", message, calls, None, seconds)
    if number == signal.SIGALRM:
        message = f"stopped after {limits.wall_seconds:g} s wall-clock limit (the sandbox's own alarm)"
        return ProgramResult(False, "timeout", message, calls, None, seconds)
    if number == signal.SIGSYS:
        message = "stopped by the kernel: the program tried a system call the sandbox forbids (SIGSYS)"
        return ProgramResult(False, "syscall", message, calls, None, seconds)
    try:
        name = signal.Signals(number).name
    except ValueError:
        name = str(number)
    return ProgramResult(False, "crash", f"the sandbox process died from signal {name}", calls, None, seconds)


# --- the child ---------------------------------------------------------------------------------


class _BudgetExceeded(ChainOfModalityError):
    """The program asked for one skill call (or simulated second) more than its budget."""


class _ComputeExceeded(ChainOfModalityError):
    """The program's own Python used up its CPU time or its loop iterations."""


class _SkillFailed(ChainOfModalityError):
    """A skill raised a ChainOfModalityError; the message names the call and its line."""


def _child_main(
    sender: Any,
    parent: int,
    source: str,
    factory: str,
    factory_kwargs: dict[str, Any],
    skills: list[str],
    limits: Limits,
) -> None:
    """Entry point of the sandbox process: its limits first, then the skills, the walls, the program."""
    walls.die_with_parent(parent)
    os.setpgrp()
    walls.quiet_stdout()
    signal.alarm(math.ceil(limits.wall_seconds) + _ALARM_GRACE)  # default action: the child dies
    walls.limit_resources(limits.memory_bytes, limits.wall_seconds)

    def send(document: dict[str, Any]) -> None:
        try:
            sender.send_bytes(json.dumps(document).encode())
        except (OSError, ValueError):  # the parent is gone, or the report cannot be sent
            os._exit(1)

    try:
        _run_in_child(send, source, factory, factory_kwargs, skills, limits)
    except BaseException as error:  # noqa: BLE001 - whatever happens, a report and no traceback
        send({"kind": "failed", "message": _one_line(error)})


def _run_in_child(
    send: Callable[[dict[str, Any]], None],
    source: str,
    factory: str,
    factory_kwargs: dict[str, Any],
    skills: list[str],
    limits: Limits,
) -> None:
    try:
        tree = validate_program(source, skills)  # defence in depth: never run what was not checked here
    except ProgramRejectedError as error:
        send({"kind": "rejected", "rule": error.rule, "line": error.line, "detail": error.detail})
        return
    budget = _Budget(limits)
    log = _Log(limits.log_chars)
    try:
        built = _import_factory(factory)(**factory_kwargs)
        clock = getattr(built, "clock", None)
        program_globals = program_globals_for(tree, built.namespace(), limits, send, budget, log, clock)
    except Exception as error:
        send({"kind": "factory-error", "message": _one_line(error)})
        return
    walls.clear_environment()
    up = ["rlimits", "pdeathsig", walls.install_syscall_filter(limits.network, limits.writes)]
    stopped, message = _execute(tree, program_globals, budget)
    try:
        outcome = built.finish(message)
        json.dumps(outcome)
    except Exception as error:
        send({"kind": "factory-error", "message": f"finish() failed: {_one_line(error)}"})
        return
    send(
        {
            "kind": "end",
            "stopped": stopped,
            "message": message,
            "outcome": outcome,
            "log": log.text(),
            "walls": up,
        }
    )


def _import_factory(path: str) -> Callable[..., Any]:
    module, _, function = path.partition(":")
    return getattr(importlib.import_module(module), function)


class _Budget:
    """The compute budget: CPU time of the program's own Python and its loop iterations.

    ``ITIMER_PROF`` counts the process's CPU time while the program's Python runs and is paused
    inside skills; its handler raises between two bytecodes. A single C operation (a huge
    multiplication) never reaches a bytecode boundary, so ``RLIMIT_CPU`` follows the timer
    ``_CPU_GRACE`` behind and kills the child with SIGXCPU.
    """

    def __init__(self, limits: Limits) -> None:
        self.seconds = limits.compute_seconds
        self.remaining = limits.compute_seconds
        self.steps = limits.loop_steps
        self.steps_left = limits.loop_steps
        self.cap = walls.cpu_cap(limits.wall_seconds)
        self.running = False
        self.expired = False
        self.armed = False  # only once the program starts: in the parent's tests it never is

    def _ring(self, signum: int, frame: Any) -> None:
        if not self.running:  # inside a skill's wrapper: stop when the program resumes
            self.expired = True
            return
        self.running = False
        raise _ComputeExceeded(
            f"stopped by the compute budget: {self.seconds:g} s of CPU in the program's own Python"
        )

    def start(self) -> None:
        """Arm the budget as the program starts."""
        signal.signal(signal.SIGPROF, self._ring)
        self.armed = True
        self.resume()

    def pause(self) -> None:
        """Stop counting (a skill runs, or the program ended)."""
        if not self.armed:
            return
        self.running = False
        self.remaining = signal.setitimer(signal.ITIMER_PROF, 0)[0]
        walls.set_cpu_alarm(self.cap)

    def resume(self) -> None:
        """Count again; raise if the budget ran out meanwhile."""
        if not self.armed:
            return
        if self.expired or self.remaining <= 0:
            raise _ComputeExceeded(
                f"stopped by the compute budget: {self.seconds:g} s of CPU in the program's own Python"
            )
        walls.set_cpu_alarm(self.remaining + _CPU_GRACE)
        self.running = True
        signal.setitimer(signal.ITIMER_PROF, self.remaining)

    def step(self) -> None:
        """One loop iteration (the instrumented program calls this first in every loop body)."""
        self.steps_left -= 1
        if self.steps_left < 0:
            self.running = False
            raise _ComputeExceeded(f"stopped by the compute budget: {self.steps} loop iterations")


class _Log:
    """What the program prints: escaped, kept up to ``limit`` characters, the rest only counted."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.parts: list[str] = []
        self.size = 0
        self.dropped = 0

    def print(
        self,
        *values: object,
        sep: str | None = " ",
        end: str | None = "\n",
        file: object = None,
        flush: bool = False,
    ) -> None:
        """``print`` as programs call it, into the log."""
        if file is not None:
            raise TypeError(
                "print() cannot write to a file here: what a program prints goes to the run's log"
            )
        for text, what in ((sep, "sep"), (end, "end")):
            if text is not None and not isinstance(text, str):
                raise TypeError(f"print()'s {what} must be None or a string, not {type(text).__name__}")
        text = (" " if sep is None else sep).join(map(str, values)) + ("\n" if end is None else end)
        room = max(self.limit - self.size, 0)
        kept = _escape(text[:room])[:room]
        self.parts.append(kept)
        self.size += len(kept)
        self.dropped += len(text) - min(len(text), room)

    def text(self) -> str:
        """The log, with a note of what was cut."""
        note = (
            f"\n[{self.dropped} more characters printed; the log keeps {self.limit}]\n"
            if self.dropped
            else ""
        )
        return "".join(self.parts) + note


def _escape(text: str) -> str:
    """Control characters (terminal escapes, carriage returns, bidi overrides) escaped as ``repr`` does."""
    return "".join(c if c.isprintable() or c in "\n\t" else ascii(c)[1:-1] for c in text)


def _bounded_range(limit: int) -> Callable[..., range]:
    def bounded(*args: Any) -> range:
        numbers = range(*args)
        try:
            length = len(numbers)
        except OverflowError:
            length = math.inf
        if length > limit:
            raise _ComputeExceeded(
                f"stopped by the compute budget: range() of {length} numbers; at most {limit}"
            )
        return numbers

    return bounded


def _round(number: Any, ndigits: Any = None) -> Any:
    if ndigits is None:
        return round(number)
    if isinstance(ndigits, int) and abs(ndigits) > MAX_ROUND_DIGITS:
        raise _ComputeExceeded(
            f"stopped by the compute budget: round() to {_short(ndigits)} digits; "
            f"at most {MAX_ROUND_DIGITS} either way"
        )
    return round(number, ndigits)


def _power(base: Any, exponent: Any) -> Any:
    if (
        isinstance(base, int)
        and isinstance(exponent, int)
        and exponent > 0
        and exponent * abs(base).bit_length() > _POWER_BITS
    ):
        bits = exponent * abs(base).bit_length()
        raise _ComputeExceeded(f"stopped by the compute budget: ** would give a number of about {bits} bits")
    return base**exponent


def _modulo(left: Any, right: Any) -> Any:
    if isinstance(left, str):
        raise _ComputeExceeded(
            "stopped by the compute budget: string formatting with % is not allowed (use an f-string)"
        )
    return left % right


class _Instrument(ast.NodeTransformer):
    """Adds the run-time bounds: a step in every loop body, ``**`` and ``%`` through their guards."""

    def visit_loop(self, node: ast.For | ast.While) -> ast.AST:
        self.generic_visit(node)
        step = ast.Expr(ast.Call(ast.Name("_com_step", ast.Load()), [], []))
        node.body.insert(0, ast.copy_location(step, node))
        return node

    visit_For = visit_While = visit_loop

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        guard = {ast.Pow: "_com_power", ast.Mod: "_com_modulo"}.get(type(node.op))
        if guard is None:
            return node
        return ast.copy_location(ast.Call(ast.Name(guard, ast.Load()), [node.left, node.right], []), node)

    def visit_AugAssign(self, node: ast.AugAssign) -> ast.AST:
        self.generic_visit(node)
        if not isinstance(node.op, ast.Pow | ast.Mod):
            return node
        value = self.visit_BinOp(
            ast.copy_location(ast.BinOp(ast.Name(node.target.id, ast.Load()), node.op, node.value), node)
        )
        return ast.copy_location(ast.Assign([node.target], value), node)


def program_globals_for(
    tree: ast.Module,
    namespace: Mapping[str, Callable[..., Any]],
    limits: Limits,
    send: Callable[[dict], None],
    budget: _Budget | None = None,
    log: _Log | None = None,
    clock: Callable[[], float] | None = None,
) -> dict[str, Any]:
    """Safe builtins, the run-time guards and the imported skills, wrapped to count their calls.

    ``print`` writes into the log, ``range`` and ``round`` are bounded; each skill's wrapper counts
    and reports its calls, checks the simulated time, and pauses the compute budget while it runs.

    The ``from skills import ...`` lines are bound here and stripped from the tree (see
    :func:`_execute`) rather than served by a fake ``skills`` module: the program then needs no
    ``__import__`` at all, so its builtins hold nothing that can load code.
    """
    imported = [alias.name for node in tree.body if isinstance(node, ast.ImportFrom) for alias in node.names]
    missing = sorted(set(imported) - set(namespace))
    if missing:
        raise SandboxError(f"the factory's namespace lacks the skills {', '.join(missing)}")
    budget = budget or _Budget(limits)
    log = log or _Log(limits.log_chars)
    count = [0]

    def wrap(name: str, skill: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            budget.pause()
            caller = sys._getframe(1)
            line = caller.f_lineno if caller.f_code.co_filename == _FILENAME else None
            text = f"{name}({_arguments_text(args, kwargs)})"
            count[0] += 1
            if count[0] > limits.calls:
                raise _BudgetExceeded(
                    f"stopped at skill call {count[0]}, {text} on line {line}: "
                    f"the budget is {limits.calls} calls"
                )
            used = clock() if clock is not None else 0.0
            if limits.sim_seconds is not None and used > limits.sim_seconds:
                raise _BudgetExceeded(
                    f"stopped at skill call {count[0]}, {text} on line {line}: the budget is "
                    f"{limits.sim_seconds:g} simulated seconds, {used:.1f} s used"
                )
            send(
                {
                    "kind": "call",
                    "call": {
                        "name": name,
                        "args": _jsonable(args),
                        "kwargs": _jsonable(kwargs),
                        "line": line,
                    },
                }
            )
            try:
                value = skill(*args, **kwargs)
            except ChainOfModalityError as error:
                raise _SkillFailed(f"{text} failed on line {line}: {_one_line(error)}") from error
            budget.resume()
            return value

        return call

    safe = {name: getattr(builtins, name) for name in SAFE_BUILTINS}
    safe.update(print=log.print, range=_bounded_range(MAX_RANGE), round=_round)
    program_globals: dict[str, Any] = {
        "__builtins__": safe,
        "_com_step": budget.step,
        "_com_power": _power,
        "_com_modulo": _modulo,
    }
    program_globals.update({name: wrap(name, namespace[name]) for name in imported})
    return program_globals


def _execute(
    tree: ast.Module, program_globals: dict[str, Any], budget: _Budget
) -> tuple[str | None, str | None]:
    """Run the program; returns (stopped rule, message), both None when it ran to its end."""
    body = [node for node in tree.body if not isinstance(node, ast.ImportFrom)]
    module = ast.fix_missing_locations(_Instrument().visit(ast.Module(body=body, type_ignores=[])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SyntaxWarning)
        code = compile(module, _FILENAME, "exec")
    sys.setrecursionlimit(_RECURSION_LIMIT)
    try:
        budget.start()
        exec(code, program_globals)
        budget.running = False  # a timer ringing now is past the program's end
    except _BudgetExceeded as error:
        return "budget", str(error)
    except _ComputeExceeded as error:
        return "compute", f"{error} (line {_program_line(error)})"
    except _SkillFailed as error:
        return "skill-error", str(error)
    except MemoryError:
        program_globals.clear()  # what the program allocated, so that finish() has room to run
        limit = resource.getrlimit(resource.RLIMIT_AS)[0] / 2**20
        return "memory", f"stopped by the {limit:.0f} MiB memory limit (out of memory)"
    except Exception as error:
        return "runtime-error", f"{type(error).__name__}: {_one_line(error)} (line {_program_line(error)})"
    finally:
        budget.pause()
    return None, None


def _program_line(error: BaseException) -> int | None:
    """The last line of the program in the error's traceback."""
    line = None
    trace = error.__traceback__
    while trace is not None:
        if trace.tb_frame.f_code.co_filename == _FILENAME:
            line = trace.tb_lineno
        trace = trace.tb_next
    return line


def _short(value: Any) -> str:
    """A bounded repr of anything a program can hold (a huge int's digits are not even computed)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        return f"<int of {value.bit_length()} bits>"
    try:
        return _REPR.repr(value)
    except Exception:  # noqa: BLE001 - a repr that fails still names the type
        return f"<{type(value).__name__}>"


def _jsonable(value: Any, budget: list[int] | None = None, depth: int = 0) -> Any:
    """A JSON-able copy of a skill argument: numbers, short strings and small lists as they are, else a repr.

    ``budget`` counts the items reported for one call, so a huge or deeply nested argument
    becomes a bounded repr and one call report stays small.
    """
    budget = [_ITEMS_REPORTED] if budget is None else budget
    budget[0] -= 1
    if value is None or isinstance(value, bool | float) or (isinstance(value, int) and abs(value) < 2**63):
        return value
    if isinstance(value, str) and len(value) <= _REPR_CHARS:
        return value
    tolist = getattr(value, "tolist", None)  # numpy arrays and scalars
    if callable(tolist) and getattr(value, "size", math.inf) <= budget[0]:
        value = tolist()
    if isinstance(value, list | tuple) and depth < 3 and len(value) <= budget[0]:
        return [_jsonable(item, budget, depth + 1) for item in value]
    if isinstance(value, dict) and depth < 3 and len(value) <= budget[0]:
        return {str(key): _jsonable(item, budget, depth + 1) for key, item in value.items()}
    return _short(value)


def _arguments_text(args: tuple[Any, ...], kwargs: dict[str, Any]) -> str:
    parts = [_short(arg) for arg in args[:8]] + [
        f"{key}={_short(value)}" for key, value in list(kwargs.items())[:8]
    ]
    text = ", ".join(parts)
    return text if len(text) <= _SNIPPET_CHARS else text[: _SNIPPET_CHARS - 3] + "..."


def _bounded(text: str) -> str:
    text = " ".join(text.split())
    return text if len(text) <= _MESSAGE_CHARS else text[: _MESSAGE_CHARS - 3] + "..."


def _one_line(error: BaseException) -> str:
    try:
        text = str(error)
    except Exception:  # noqa: BLE001 - an error whose message cannot be built still has a type
        text = ""
    return _bounded(text) or type(error).__name__
