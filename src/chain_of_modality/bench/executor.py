"""Where benchmark units run: this process, a pool of spawned processes, or Ray tasks.

A unit is a JSON key (its name in the :class:`~chain_of_modality.bench.store.ResultStore`) and a
JSON payload; a worker is a function named by import path (``"package.module:function"``) that
takes the payload and returns the unit's JSON result. Workers run anywhere (another process,
another machine), so they get only the payload and import what they need; only the process that
drives the run writes the store, in the order results arrive.

A worker's :class:`~chain_of_modality.errors.ChainOfModalityError` stops the run with its one-line
message (the units done so far stay done); any other exception is a bug and stops it with the
worker's traceback.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import importlib
import multiprocessing
import signal
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable, Generator, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from chain_of_modality.bench.store import BenchError, BenchRun, ResultStore, unit_id
from chain_of_modality.errors import ChainOfModalityError, DependencyNotInstalled
from chain_of_modality.reasoning import BUILTIN

EXECUTORS = ("local", "ray")
RAY_INSTALL = "pip install 'chain-of-modality[ray]'"

Outcome = tuple[str, Any]
"""What a worker call sends back: ``("ok", result)``, ``("error", message)`` or ``("crash", traceback)``."""


@dataclass(frozen=True)
class Unit:
    """One piece of work: its key in the store and what its worker gets."""

    key: dict[str, Any]
    payload: dict[str, Any]


def call_worker(worker: str, payload: dict[str, Any]) -> Outcome:
    """Run ``worker(payload)``, its failure turned into data (exceptions may not survive pickling)."""
    try:
        module, _, name = worker.partition(":")
        function = getattr(importlib.import_module(module), name)
        return "ok", function(payload)
    except ChainOfModalityError as error:
        return "error", str(error)
    except Exception:  # a bug: the traceback, as text, for the driver to show
        return "crash", traceback.format_exc()


class Executor(ABC):
    """Runs units through a worker and yields each unit with its outcome as it finishes.

    Use as a context manager: leaving it frees the processes or the Ray connection.
    """

    @abstractmethod
    def run(self, worker: str, units: Sequence[Unit]) -> Generator[tuple[Unit, Outcome], None, None]:
        """The outcomes of ``units``, in the order they finish; closing the generator stops the rest."""

    @abstractmethod
    def close(self) -> None:
        """Free what the executor holds."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


class InProcess(Executor):
    """Units one after the other in this process (``--workers 1``)."""

    def run(self, worker: str, units: Sequence[Unit]) -> Generator[tuple[Unit, Outcome], None, None]:
        """Each unit in turn."""
        for unit in units:
            yield unit, call_worker(worker, unit.payload)

    def close(self) -> None:
        """Nothing to free: the units ran here."""


class ProcessPool(Executor):
    """Units in ``workers`` spawned processes (spawn: no forked copy of a renderer or a model client).

    The processes start with the first :meth:`run` and serve every later one (their imports and
    model clients are paid once). They are not daemons, so a unit may start processes of its own
    (a robot trial runs its program in the sandbox's child). They ignore Ctrl-C: the driver gets
    it and stops them, as it does when a run stops early for any reason.
    """

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None

    def run(self, worker: str, units: Sequence[Unit]) -> Generator[tuple[Unit, Outcome], None, None]:
        """The units spread over the pool, as they finish."""
        if not units:
            return
        if self._pool is None:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                self.workers, mp_context=multiprocessing.get_context("spawn"), initializer=_ignore_ctrl_c
            )
        futures = {self._pool.submit(call_worker, worker, unit.payload): unit for unit in units}
        finished = 0
        try:
            for future in concurrent.futures.as_completed(futures):
                finished += 1
                yield futures[future], future.result()
        finally:
            if finished < len(units):  # stopped early: units still running are abandoned
                self._stop(terminate=True)

    def close(self) -> None:
        """Let the processes exit."""
        self._stop(terminate=False)

    def _stop(self, *, terminate: bool) -> None:
        if self._pool is None:
            return
        if terminate:
            # The executor has no public way to stop a running task: end its worker processes.
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=terminate)
        self._pool = None


class RayExecutor(Executor):
    """Units as Ray tasks on ``ray.init()``: a local instance, or the cluster ``RAY_ADDRESS`` names.

    On a cluster, every path in the payloads (the run folder, the reply cache) must be on a file
    system the nodes share, and the nodes need the API keys in their environment.

    Raises:
        DependencyNotInstalled: Ray is not installed.
    """

    def __init__(self) -> None:
        try:
            import ray
        except ModuleNotFoundError:
            raise DependencyNotInstalled(f"--executor ray needs Ray: {RAY_INSTALL}") from None
        self._ray = ray
        if not ray.is_initialized():
            ray.init()
        self._remote = ray.remote(call_worker)

    def run(self, worker: str, units: Sequence[Unit]) -> Generator[tuple[Unit, Outcome], None, None]:
        """Every unit submitted at once, yielded as it finishes; the rest cancelled on the way out."""
        ray = self._ray
        pending = {self._remote.remote(worker, unit.payload): unit for unit in units}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for reference in done:
                    yield pending.pop(reference), ray.get(reference)
        finally:
            for reference in pending:
                ray.cancel(reference, force=True)

    def close(self) -> None:
        """Disconnect from Ray (a local instance this process started shuts down)."""
        self._ray.shutdown()


def make_executor(name: str, workers: int) -> Executor:
    """The executor ``--executor NAME --workers W`` asks for.

    Raises:
        BenchError: an unknown executor or a worker count below 1.
        DependencyNotInstalled: ``ray`` without Ray installed.
    """
    if workers < 1:
        raise BenchError(f"--workers must be at least 1, got {workers}")
    if name == "ray":
        return RayExecutor()
    if name != "local":
        raise BenchError(f"unknown executor {name!r}: use {' or '.join(EXECUTORS)}")
    return InProcess() if workers == 1 else ProcessPool(workers)


def run_units(
    units: Iterable[Unit],
    worker: str,
    store: ResultStore,
    executor: Executor,
    *,
    progress: Callable[[Unit, Any], None] | None = None,
) -> int:
    """Run the units ``store`` does not have, appending each result the moment it arrives.

    Args:
        units: the units of the run (those done, and repeats of a key, are skipped).
        worker: import path of the worker function.
        store: where results go.
        executor: where units run.
        progress: called as ``progress(unit, result)`` after each result is stored.

    Returns:
        How many units ran.

    Raises:
        BenchError: a unit failed with a user error (its message, and the unit).
        RuntimeError: a unit failed with a bug (the worker's traceback).
    """
    pending = {unit_id(unit.key): unit for unit in units if unit.key not in store}
    ran = 0
    with contextlib.closing(executor.run(worker, list(pending.values()))) as outcomes:
        for unit, (status, value) in outcomes:
            if status == "error":
                raise BenchError(f"{_describe(unit.key)}: {value}")
            if status == "crash":
                raise RuntimeError(f"{_describe(unit.key)} failed:\n{value}")
            store.append(unit.key, value)
            ran += 1
            if progress is not None:
                progress(unit, value)
    return ran


class UnitCounter:
    """Counts finished units for a ``progress(done, total)`` callback, over several ``run_units`` calls.

    Args:
        total: the units the run will finish.
        progress: the callback, or None; it is called with ``(0, total)`` at once.
    """

    def __init__(self, total: int, progress: Callable[[int, int], None] | None) -> None:
        self.done, self.total, self._progress = 0, total, progress
        if progress is not None:
            progress(0, total)

    def __call__(self, unit: Unit, result: Any) -> None:
        """One more unit done (``run_units``' progress signature)."""
        self.done += 1
        if self._progress is not None:
            self._progress(self.done, self.total)


@dataclass(frozen=True)
class Stage:
    """The units of one worker in a benchmark run, run when the stages before it are done.

    Attributes:
        worker: import path of the worker function.
        keys: the units' store keys, known before the stages before it have run (for the progress total).
        units: ``store -> units``, called when the stages before it are done (it may read their results).
    """

    worker: str
    keys: Sequence[dict[str, Any]]
    units: Callable[[ResultStore], Iterable[Unit]]

    @classmethod
    def of(cls, worker: str, units: Sequence[Unit]) -> Stage:
        """A stage whose units are known up front."""
        return cls(worker, [unit.key for unit in units], lambda store: units)


@dataclass(frozen=True, kw_only=True)
class Benchmark:
    """What every benchmark (``AnalysisBench``, ``RobotBench``) specifies; what :func:`run_bench` runs.

    Attributes:
        tasks: the tasks.
        vlm: ``builtin`` or a backend spec (``openai:gpt-4o``).
        base_url: the server of an OpenAI-compatible backend, or None.
        seed: seed of the demos (and whatever else the benchmark randomises).
        noise: sensor noise of the demos.
        cache_path: the model reply cache, or None for none.
        tracks: what tracks the demos' hands, ``mediapipe`` (as a user's recording is tracked) or
            ``simulated`` (the renderer's tips with tracker-like noise; fast).
    """

    kind: ClassVar[str]
    """The kind of run (``run.json``), which a run folder keeps."""

    tasks: tuple[str, ...]
    vlm: str = BUILTIN
    base_url: str | None = None
    seed: int = 0
    noise: str = "medium"
    cache_path: str | None = None
    tracks: str = "mediapipe"

    def fixed_options(self) -> dict[str, Any]:
        """The options a resumed run must repeat exactly (``run.json``)."""
        return {
            "vlm": self.vlm,
            "base_url": self.base_url,
            "seed": self.seed,
            "noise": self.noise,
            "tracks": self.tracks,
        }

    def growing_options(self) -> dict[str, Any]:
        """The options a resumed run may only extend (``run.json``)."""
        raise NotImplementedError

    def stages(self, run_dir: Path) -> Sequence[Stage]:
        """The units of the run, stage by stage."""
        raise NotImplementedError

    def finish(self, store: ResultStore, run_dir: Path) -> list[Any]:
        """The table's rows from the results; writes the results, table and plots into ``run_dir``."""
        raise NotImplementedError


def run_bench(
    bench: Benchmark,
    run_dir: str | Path,
    executor: Executor,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> list[Any]:
    """Run (or resume) a benchmark in ``run_dir`` and write its results, table and plots.

    Args:
        bench: what to run.
        run_dir: the run folder; units already in its ``results.jsonl`` are not run again.
        executor: where units run.
        progress: called as ``progress(done, total)`` over the units this call runs.

    Returns:
        The rows of the table, as ``bench.finish`` returns them.

    Raises:
        BenchError: the folder holds a run with other options, or a unit failed.
    """
    run_dir = Path(run_dir)
    with BenchRun(run_dir, bench.kind, bench.fixed_options(), bench.growing_options()) as run:
        stages = bench.stages(run_dir)
        total = sum(key not in run.store for stage in stages for key in stage.keys)
        advance = UnitCounter(total, progress)
        for stage in stages:
            run_units(stage.units(run.store), stage.worker, run.store, executor, progress=advance)
        return bench.finish(run.store, run_dir)


def _describe(key: dict[str, Any]) -> str:
    return "unit " + ", ".join(f"{name}={value}" for name, value in key.items())


def _ignore_ctrl_c() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
