"""Run a validated robot program in a separate, resource-limited process and report what it did.

The child is started with the ``spawn`` method: the parent may hold MuJoCo/EGL state that must not
be forked. The child puts itself in its own process group, sets its resource limits, builds the
skills with the factory, re-validates the program and runs it with only the safe builtins and the
imported skills in its globals. It reports each skill call as it happens and a final summary,
as JSON over a one-way pipe, so the parent never unpickles anything from the untrusted process and
keeps every call received even if it has to kill the child.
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
from collections.abc import Callable, Collection, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from chain_of_modality.codegen.errors import ProgramRejectedError, SandboxError
from chain_of_modality.codegen.validate import SAFE_BUILTINS, validate_program
from chain_of_modality.errors import ChainOfModalityError

_FILENAME = "<program>"
_FACTORY_PATH = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")
_RECURSION_LIMIT = 400  # programs cannot recurse (no def/lambda); this bounds skills gone astray
_OPEN_FILES = 256  # plenty for a MuJoCo scene, its meshes, EGL devices and a video writer
_EXIT_GRACE = 5.0  # [s] a child that reported its end gets to exit on its own before it is killed
_MESSAGE_BYTES = 16 * 2**20  # largest single message accepted from the child
_SNIPPET_CHARS = 60
_ITEMS_REPORTED = 1000  # longest string or sequence reported as is in a call record


@dataclass(frozen=True)
class Limits:
    """What a program may use.

    Attributes:
        wall_seconds: wall-clock time of the whole child [s], including building the skills
            (a robot scene can take seconds); past it the parent kills the child.
        skill_calls: calls to skills the program may make (safe builtins do not count).
        memory_bytes: the child's address space (``RLIMIT_AS``) [bytes]. 4 GiB leaves room for
            MuJoCo with an EGL (Mesa llvmpipe) renderer: rendering a frame in a child under this
            limit is checked by the tests, and needs well under 1 GiB of address space.
    """

    wall_seconds: float = 600.0
    skill_calls: int = 500
    memory_bytes: int = 4 * 2**30

    def __post_init__(self) -> None:
        if not self.wall_seconds > 0:
            raise SandboxError(f"Limits.wall_seconds must be > 0, got {self.wall_seconds}")
        if self.skill_calls < 0:
            raise SandboxError(f"Limits.skill_calls must be >= 0, got {self.skill_calls}")
        if self.memory_bytes <= 0:
            raise SandboxError(f"Limits.memory_bytes must be > 0, got {self.memory_bytes}")


@dataclass(frozen=True)
class ProgramResult:
    """What happened when a program ran.

    Attributes:
        completed: the program ran to its end.
        stopped: None, or why it stopped: ``budget``, ``timeout``, ``memory``, ``crash``,
            ``skill-error`` or ``runtime-error``.
        message: one line on what happened, or None when the program completed.
        calls: each skill call in order, as ``{"name", "args", "kwargs", "line"}`` with JSON-able
            values; a call that failed or crashed the child is the last entry.
        outcome: what the factory's ``finish`` returned, or None when the child was killed.
        seconds: wall-clock time of the whole run [s].
    """

    completed: bool
    stopped: str | None
    message: str | None
    calls: list[dict[str, Any]] = field(default_factory=list)
    outcome: dict[str, Any] | None = None
    seconds: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The result as a JSON-able dict."""
        return asdict(self)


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
            skills by name) and ``finish(error) -> dict`` (a JSON-able outcome). Its module must be
            importable from the parent's ``sys.path``, which ``spawn`` hands to the child.
        factory_kwargs: keyword arguments of the factory (picklable).
        skills: the skill names the program may import.
        limits: time, call and memory limits.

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
        args=(sender, source, factory, dict(factory_kwargs), sorted(skills), limits),
        name="chain-of-modality-sandbox",
    )
    start = time.monotonic()
    calls: list[dict[str, Any]] = []
    try:
        child.start()
        sender.close()  # the child holds the only writing end, so its death reads as end of file
        final = _receive(receiver, calls, start + limits.wall_seconds)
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
        return _died(child.exitcode, calls, time.monotonic() - start)
    finally:  # every path, KeyboardInterrupt included: the child is killed and reaped
        if child.pid is not None:
            if child.exitcode is None:
                _kill(child)
            child.join()
            child.close()
        sender.close()
        receiver.close()


def _receive(receiver: Any, calls: list[dict[str, Any]], deadline: float) -> dict[str, Any] | None:
    """Collect call reports until the final report (returned), end of file or the deadline (None)."""
    while True:
        remaining = deadline - time.monotonic()
        if remaining <= 0 or not receiver.poll(remaining):
            return None
        try:
            message = json.loads(receiver.recv_bytes(_MESSAGE_BYTES))
        except (EOFError, OSError, ValueError):
            return None
        if message["kind"] != "call":
            return message
        calls.append(message["call"])


def _drain(receiver: Any, calls: list[dict[str, Any]]) -> None:
    """Keep the calls a killed child had already sent."""
    try:
        while receiver.poll(0):
            message = json.loads(receiver.recv_bytes(_MESSAGE_BYTES))
            if message["kind"] == "call":
                calls.append(message["call"])
    except (EOFError, OSError, ValueError):
        pass


def _kill(child: Any) -> None:
    """SIGKILL the child's process group (anything a skill started), then the child itself."""
    with contextlib.suppress(ProcessLookupError, PermissionError):  # not yet its own group leader
        os.killpg(child.pid, signal.SIGKILL)
    child.kill()


def _result(
    final: dict[str, Any], calls: list[dict[str, Any]], factory: str, seconds: float
) -> ProgramResult:
    kind = final["kind"]
    if kind == "rejected":
        raise ProgramRejectedError(final["rule"], final["line"], final["detail"])
    if kind == "factory-error":
        raise SandboxError(f"skills factory {factory!r} failed in the sandbox: {final['message']}")
    stopped = final["stopped"]
    return ProgramResult(stopped is None, stopped, final["message"], calls, final["outcome"], seconds)


def _died(exitcode: int, calls: list[dict[str, Any]], seconds: float) -> ProgramResult:
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = str(-exitcode)
        if -exitcode == signal.SIGXCPU:
            return ProgramResult(
                False, "timeout", "stopped by the CPU-time limit (SIGXCPU)", calls, None, seconds
            )
        message = f"the sandbox process died from signal {name}"
    else:
        message = f"the sandbox process exited with code {exitcode} before reporting"
    return ProgramResult(False, "crash", message, calls, None, seconds)


# --- the child ---------------------------------------------------------------------------------


class _BudgetExceeded(ChainOfModalityError):
    """The program asked for one skill call more than its budget."""


class _SkillFailed(ChainOfModalityError):
    """A skill raised a ChainOfModalityError; the message names the call and its line."""


def _child_main(
    sender: Any,
    source: str,
    factory: str,
    factory_kwargs: dict[str, Any],
    skills: list[str],
    limits: Limits,
) -> None:
    """Entry point of the sandbox process."""
    os.setpgrp()
    _limit_resources(limits)

    def send(document: dict[str, Any]) -> None:
        sender.send_bytes(json.dumps(document).encode())

    try:
        tree = validate_program(source, skills)  # defence in depth: never run what was not checked here
    except ProgramRejectedError as error:
        send({"kind": "rejected", "rule": error.rule, "line": error.line, "detail": error.detail})
        return
    try:
        built = _import_factory(factory)(**factory_kwargs)
        namespace = built.namespace()
        program_globals = program_globals_for(tree, namespace, limits.skill_calls, send)
    except Exception as error:
        send({"kind": "factory-error", "message": _one_line(error)})
        return
    stopped, message = _execute(tree, program_globals)
    try:
        outcome = built.finish(message)
        send({"kind": "end", "stopped": stopped, "message": message, "outcome": outcome})
    except Exception as error:
        send({"kind": "factory-error", "message": f"finish() failed: {_one_line(error)}"})


def _limit_resources(limits: Limits) -> None:
    """Address space, CPU time (a backstop should the parent die) and open files.

    ``RLIMIT_CPU`` is the most CPU the child could burn within the wall-clock limit on every core
    (EGL rendering is multithreaded), plus a margin. ``RLIMIT_FSIZE`` is left alone: a skill
    factory may write a video of any length, and a file-size limit would kill the child mid-write
    with SIGXFSZ; programs themselves cannot reach a file (no ``open``, no attributes, no imports).
    """
    cpu = math.ceil(limits.wall_seconds * (os.cpu_count() or 1)) + 10
    for kind, soft in (
        (resource.RLIMIT_AS, limits.memory_bytes),
        (resource.RLIMIT_CPU, cpu),
        (resource.RLIMIT_NOFILE, _OPEN_FILES),
    ):
        current, hard = resource.getrlimit(kind)
        if current != resource.RLIM_INFINITY:
            soft = min(soft, current)
        resource.setrlimit(kind, (soft, hard))


def _import_factory(path: str) -> Callable[..., Any]:
    module, _, function = path.partition(":")
    return getattr(importlib.import_module(module), function)


def program_globals_for(
    tree: ast.Module, namespace: Mapping[str, Callable[..., Any]], budget: int, send: Callable[[dict], None]
) -> dict[str, Any]:
    """Safe builtins plus the imported skills, each wrapped to count and report its calls.

    The ``from skills import ...`` lines are bound here and stripped from the tree (see
    :func:`_execute`) rather than served by a fake ``skills`` module: the program then needs no
    ``__import__`` at all, so its builtins hold nothing that can load code.
    """
    imported = [alias.name for node in tree.body if isinstance(node, ast.ImportFrom) for alias in node.names]
    missing = sorted(set(imported) - set(namespace))
    if missing:
        raise SandboxError(f"the factory's namespace lacks the skills {', '.join(missing)}")
    count = [0]

    def wrap(name: str, skill: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            caller = sys._getframe(1)
            line = caller.f_lineno if caller.f_code.co_filename == _FILENAME else None
            text = f"{name}({_arguments_text(args, kwargs)})"
            count[0] += 1
            if count[0] > budget:
                raise _BudgetExceeded(
                    f"stopped at skill call {count[0]}, {text} on line {line}: the budget is {budget} calls"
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
                return skill(*args, **kwargs)
            except ChainOfModalityError as error:
                raise _SkillFailed(f"{text} failed on line {line}: {_one_line(error)}") from error

        return call

    program_globals: dict[str, Any] = {
        "__builtins__": {name: getattr(builtins, name) for name in SAFE_BUILTINS}
    }
    program_globals.update({name: wrap(name, namespace[name]) for name in imported})
    return program_globals


def _execute(tree: ast.Module, program_globals: dict[str, Any]) -> tuple[str | None, str | None]:
    """Run the program; returns (stopped rule, message), both None when it ran to its end."""
    body = [node for node in tree.body if not isinstance(node, ast.ImportFrom)]
    code = compile(ast.Module(body=body, type_ignores=[]), _FILENAME, "exec")
    sys.setrecursionlimit(_RECURSION_LIMIT)
    try:
        exec(code, program_globals)
    except _BudgetExceeded as error:
        return "budget", str(error)
    except _SkillFailed as error:
        return "skill-error", str(error)
    except MemoryError:
        program_globals.clear()  # what the program allocated, so that finish() has room to run
        limit = resource.getrlimit(resource.RLIMIT_AS)[0] / 2**20
        return "memory", f"stopped by the {limit:.0f} MiB memory limit (out of memory)"
    except Exception as error:
        line = None
        trace = error.__traceback__
        while trace is not None:
            if trace.tb_frame.f_code.co_filename == _FILENAME:
                line = trace.tb_lineno
            trace = trace.tb_next
        return "runtime-error", f"{type(error).__name__}: {_one_line(error)} (line {line})"
    return None, None


def _jsonable(value: Any) -> Any:
    """A JSON-able copy of a skill argument: numbers, short strings and lists as they are, else a repr.

    Long strings and sequences (a program may pass a huge list to a skill) become a shortened
    repr, so that one call report stays small.
    """
    if value is None or isinstance(value, bool | int | float):
        return value
    if isinstance(value, str) and len(value) <= _ITEMS_REPORTED:
        return value
    if isinstance(value, list | tuple) and len(value) <= _ITEMS_REPORTED:
        return [_jsonable(item) for item in value]
    if isinstance(value, dict) and len(value) <= _ITEMS_REPORTED:
        return {str(key): _jsonable(item) for key, item in value.items()}
    tolist = getattr(value, "tolist", None)  # numpy arrays and scalars
    if callable(tolist) and getattr(value, "size", 0) <= _ITEMS_REPORTED:
        return _jsonable(tolist())
    return reprlib.repr(value)


def _arguments_text(args: tuple[Any, ...], kwargs: dict[str, Any]) -> str:
    parts = [reprlib.repr(arg) for arg in args] + [
        f"{key}={reprlib.repr(value)}" for key, value in kwargs.items()
    ]
    text = ", ".join(parts)
    return text if len(text) <= _SNIPPET_CHARS else text[: _SNIPPET_CHARS - 3] + "..."


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__
