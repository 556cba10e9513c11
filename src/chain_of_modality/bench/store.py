"""The resumable result store of a benchmark run: ``RUN_DIR/run.json`` and ``RUN_DIR/results.jsonl``.

A run is a set of units (one demo generated, one analysis, one robot trial), each named by a JSON
key. Every finished unit is appended to ``results.jsonl`` as one line ``{"key": ..., "result": ...}``
and flushed to disk (fsync) before the next, so a run killed at any moment loses at most the unit
in flight: a unit already there is skipped on the next run, and a half-written last line (the
process died mid-write) is cut off and its unit redone.

``run.json`` holds the options the run was started with. Options are of two kinds: ``fixed`` ones
(the model, the seed, the noise) must be the same on every resume, and ``grows`` ones (the task
list, the demo count) may only add units: a list may gain items, a count may rise. Anything else is
refused, since it would mix results of different experiments in one table. One run folder is
used by one process at a time (a lock file), so two runs never interleave their lines.
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.jsonfile import STRICT, load_json, parse_json

RESULTS_FILE = "results.jsonl"
OPTIONS_FILE = "run.json"
_LOCK_FILE = ".lock"


class BenchError(ChainOfModalityError):
    """A benchmark run cannot go on: its folder, its options or one of its units."""


class _ResultLine(BaseModel):
    """One line of ``results.jsonl``: a finished unit's key and result."""

    model_config = STRICT

    key: dict[str, Any]
    result: Any


class _RunOptions(BaseModel):
    """``run.json``: the options a run was started with (see :func:`check_options`)."""

    model_config = STRICT

    command: str
    fixed: dict[str, Any]
    grows: dict[str, Any]


def unit_id(key: Mapping[str, Any]) -> str:
    """The canonical text of a unit key: equal keys give equal ids whatever their order."""
    return json.dumps(key, sort_keys=True, separators=(",", ":"))


class ResultStore:
    """The finished units of a run, read from and appended to ``results.jsonl``.

    Opening cuts off a torn last line (one without its newline), so appends start on a line of
    their own. A broken line that is not the last cannot come from a killed run: it is an error.

    Args:
        path: the JSONL file; missing means no unit is done yet.

    Raises:
        BenchError: a line other than the last is not a result record.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._results: dict[str, tuple[dict[str, Any], Any]] = {}
        self.torn = False
        """True when opening cut off a half-written last line."""
        if self.path.exists():
            self._load()

    def _load(self) -> None:
        data = self.path.read_bytes()
        *lines, tail = data.split(b"\n")
        for number, raw in enumerate(lines, 1):
            record = parse_json(
                raw,
                _ResultLine,
                BenchError,
                label=f"{self.path}:{number} is not a result line",
                fix="delete that line (its unit is redone) or start a new run folder",
            )
            self._results.setdefault(unit_id(record.key), (record.key, record.result))
        if tail:
            with open(self.path, "r+b") as handle:
                handle.truncate(len(data) - len(tail))
            self.torn = True

    def __contains__(self, key: Mapping[str, Any]) -> bool:
        return unit_id(key) in self._results

    def __len__(self) -> int:
        return len(self._results)

    def get(self, key: Mapping[str, Any]) -> Any:
        """The result of a finished unit.

        Raises:
            KeyError: the unit is not done.
        """
        return self._results[unit_id(key)][1]

    def items(self) -> Iterator[tuple[dict[str, Any], Any]]:
        """Every (key, result), in the order the units finished."""
        yield from self._results.values()

    def append(self, key: Mapping[str, Any], result: Any) -> None:
        """Record a finished unit: one line, on disk (flushed and fsynced) when this returns."""
        line = json.dumps({"key": key, "result": result}, sort_keys=True) + "\n"
        with open(self.path, "a", encoding="utf-8") as handle:
            handle.write(line)
            handle.flush()
            os.fsync(handle.fileno())
        self._results.setdefault(unit_id(key), (json.loads(json.dumps(key)), result))


class BenchRun:
    """A run folder, locked for this process, with its options checked and its store opened.

    Use as a context manager: ``with BenchRun(dir, "analysis", fixed, grows) as run: run.store``.

    Args:
        run_dir: the run folder (created when missing).
        command: which benchmark the folder belongs to (``analysis``, ``robot``).
        fixed: options that must not change between runs of the folder (JSON types).
        grows: options that may only add units: lists (may gain items) and integers (may rise).

    Raises:
        BenchError: another process is using the folder, it belongs to another benchmark, or the
            options differ from the stored ones other than by adding units.
    """

    def __init__(
        self,
        run_dir: str | os.PathLike[str],
        command: str,
        fixed: Mapping[str, Any],
        grows: Mapping[str, list[Any] | int],
    ) -> None:
        self.run_dir = Path(run_dir)
        self.options = {"command": command, "fixed": dict(fixed), "grows": dict(grows)}
        self._lock: Any = None
        self.store: ResultStore

    def __enter__(self) -> BenchRun:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.run_dir / _LOCK_FILE, "a")  # noqa: SIM115 - held until __exit__
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise BenchError(
                f"another run is using {self.run_dir}: wait for it to finish or choose another --out"
            ) from None
        try:
            self._check_options()
            self.store = ResultStore(self.run_dir / RESULTS_FILE)
        except BaseException:
            self._lock.close()
            raise
        return self

    def __exit__(self, *exc_info: object) -> None:
        self._lock.close()  # closing the file releases the lock

    def _check_options(self) -> None:
        path = self.run_dir / OPTIONS_FILE
        if path.exists():
            stored = load_json(path, _RunOptions, BenchError, fix="delete it only if the run folder is yours")
            check_options(stored.model_dump(), self.options, where=self.run_dir)
        write_text_atomic(path, json.dumps(self.options, indent=2, sort_keys=True) + "\n")


def check_options(stored: Mapping[str, Any], given: Mapping[str, Any], *, where: object) -> None:
    """Refuse ``given`` options unless they equal ``stored`` up to added units.

    Raises:
        BenchError: naming the first option that differs, its two values, and what would work.
    """
    fix = f"use the run's options (see {where}/{OPTIONS_FILE}), only add units, or choose another --out"
    if stored.get("command") != given["command"]:
        raise BenchError(f"{where} holds a {stored.get('command')!r} run, not {given['command']!r}: {fix}")
    old_fixed, new_fixed = stored.get("fixed", {}), given["fixed"]
    for name in sorted(set(old_fixed) | set(new_fixed)):
        if old_fixed.get(name) != new_fixed.get(name):
            raise BenchError(
                f"{where} was run with {name} {old_fixed.get(name)!r}, not {new_fixed.get(name)!r}: {fix}"
            )
    old_grows, new_grows = stored.get("grows", {}), given["grows"]
    for name in sorted(set(old_grows) | set(new_grows)):
        old, new = old_grows.get(name), new_grows.get(name)
        if isinstance(old, list) and isinstance(new, list):
            missing = [value for value in old if value not in new]
            if missing:
                raise BenchError(
                    f"{where} was run with {name} {', '.join(map(str, old))}; "
                    f"this run leaves out {', '.join(map(str, missing))}: {fix}"
                )
        elif isinstance(old, int) and isinstance(new, int):
            if new < old:
                raise BenchError(f"{where} was run with {name} {old}, not {new}: {fix}")
        elif old != new:
            raise BenchError(f"{where} was run with {name} {old!r}, not {new!r}: {fix}")
