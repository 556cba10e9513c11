"""The benchmark result store and executors: append, skip, torn lines, options, locks, workers."""

from __future__ import annotations

import json
import multiprocessing
import os

import pytest

from chain_of_modality.bench.executor import (
    RAY_INSTALL,
    InProcess,
    ProcessPool,
    RayExecutor,
    Unit,
    make_executor,
    run_units,
)
from chain_of_modality.bench.store import BenchError, BenchRun, ResultStore, check_options
from chain_of_modality.errors import ChainOfModalityError, DependencyNotInstalled

HERE = __name__  # the spawned pool imports the workers below from this module


def double(payload):
    """Worker: twice ``x``, and the process it ran in."""
    return {"value": 2 * payload["x"], "pid": os.getpid()}


def refuse_three(payload):
    """Worker: a user error on ``x == 3``."""
    if payload["x"] == 3:
        raise ChainOfModalityError("three is not allowed")
    return {"value": payload["x"]}


def crash(payload):
    """Worker: a bug."""
    raise ValueError("boom in the worker")


def child_pid(payload):
    """Start a process of its own, as a robot trial's sandbox does, and return its pid."""
    context = multiprocessing.get_context("spawn")
    child = context.Process(target=os.getpid)
    child.start()
    child.join()
    return {"child": child.pid, "exitcode": child.exitcode}


def units(*values):
    return [Unit({"unit": "n", "x": x}, {"x": x}) for x in values]


def test_finished_units_are_kept_and_skipped(tmp_path):
    store = ResultStore(tmp_path / "results.jsonl")
    assert run_units(units(1, 2, 3), f"{HERE}:double", store, InProcess()) == 3

    reopened = ResultStore(tmp_path / "results.jsonl")
    assert len(reopened) == 3 and reopened.get({"x": 2, "unit": "n"})["value"] == 4  # key order is irrelevant
    assert run_units(units(1, 2, 3), f"{HERE}:double", reopened, InProcess()) == 0
    assert run_units(units(1, 2, 3, 4, 4), f"{HERE}:double", reopened, InProcess()) == 1  # only the new one
    lines = (tmp_path / "results.jsonl").read_text().splitlines()
    assert [json.loads(line)["key"]["x"] for line in lines] == [1, 2, 3, 4]


def test_a_torn_last_line_is_cut_off_and_its_unit_redone(tmp_path):
    path = tmp_path / "results.jsonl"
    store = ResultStore(path)
    run_units(units(1, 2), f"{HERE}:double", store, InProcess())
    whole = path.read_bytes()
    path.write_bytes(whole + b'{"key": {"unit": "n", "x": 3}, "resu')  # killed mid-write

    reopened = ResultStore(path)
    assert reopened.torn and len(reopened) == 2 and {"unit": "n", "x": 3} not in reopened
    assert path.read_bytes() == whole  # the next append starts on a line of its own
    assert run_units(units(1, 2, 3), f"{HERE}:double", reopened, InProcess()) == 1
    assert len(ResultStore(path)) == 3 and not ResultStore(path).torn


def test_a_broken_line_inside_the_file_is_an_error_naming_it(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_text('{"key": {"x": 1}, "result": 1}\nnot json\n{"key": {"x": 2}, "result": 2}\n')
    with pytest.raises(BenchError, match=r"results\.jsonl:2 is not a result line"):
        ResultStore(path)


def test_a_user_error_stops_the_run_and_keeps_what_finished(tmp_path):
    store = ResultStore(tmp_path / "results.jsonl")
    with pytest.raises(BenchError, match=r"unit unit=n, x=3: three is not allowed"):
        run_units(units(1, 2, 3, 4), f"{HERE}:refuse_three", store, InProcess())
    assert len(store) == 2 and len(ResultStore(tmp_path / "results.jsonl")) == 2


def test_a_bug_in_a_worker_shows_its_traceback(tmp_path):
    store = ResultStore(tmp_path / "results.jsonl")
    with pytest.raises(RuntimeError, match=r"(?s)unit unit=n, x=1 failed:.*ValueError: boom in the worker"):
        run_units(units(1), f"{HERE}:crash", store, InProcess())
    assert len(store) == 0


def test_a_process_pool_runs_units_in_other_processes_and_is_reused(tmp_path):
    store = ResultStore(tmp_path / "results.jsonl")
    with ProcessPool(2) as pool:
        assert run_units(units(1, 2, 3), f"{HERE}:double", store, pool) == 3
        assert run_units(units(4), f"{HERE}:double", store, pool) == 1
        with pytest.raises(BenchError, match="three is not allowed"):
            run_units(units(3, 30), f"{HERE}:refuse_three", ResultStore(tmp_path / "other.jsonl"), pool)
    values = {key["x"]: result for key, result in store.items()}
    assert {x: result["value"] for x, result in values.items()} == {1: 2, 2: 4, 3: 6, 4: 8}
    assert os.getpid() not in {result["pid"] for result in values.values()}


def test_a_pool_worker_may_start_processes_of_its_own(tmp_path):
    store = ResultStore(tmp_path / "results.jsonl")
    with ProcessPool(1) as pool:
        assert run_units(units(1), f"{HERE}:child_pid", store, pool) == 1
    ((_, result),) = store.items()
    assert result["exitcode"] == 0 and result["child"] != os.getpid()


def test_ray_runs_units_as_tasks(tmp_path, monkeypatch):
    try:
        import ray  # noqa: F401
    except ModuleNotFoundError:
        with pytest.raises(DependencyNotInstalled, match=r"pip install 'chain-of-modality\[ray\]'"):
            make_executor("ray", 1)
        pytest.skip(f"ray is not installed: {RAY_INSTALL}")
    monkeypatch.setenv("PYTHONPATH", os.path.dirname(__file__))  # Ray's workers import this module
    store = ResultStore(tmp_path / "results.jsonl")
    with RayExecutor() as executor:
        assert run_units(units(1, 2, 3), f"{HERE}:double", store, executor) == 3
    assert sorted(result["value"] for _, result in store.items()) == [2, 4, 6]


def test_executor_choices_are_checked():
    with pytest.raises(BenchError, match="unknown executor 'dask': use local or ray"):
        make_executor("dask", 1)
    with pytest.raises(BenchError, match="at least 1"):
        make_executor("local", 0)
    assert isinstance(make_executor("local", 1), InProcess) and isinstance(
        make_executor("local", 3), ProcessPool
    )


FIXED = {"vlm": "builtin", "seed": 0}
GROWS = {"tasks": ["open_bottle"], "n": 2}


def test_a_run_folder_refuses_other_options_unless_they_only_add_units(tmp_path):
    with BenchRun(tmp_path, "analysis", FIXED, GROWS) as run:
        run.store.append({"unit": "n", "x": 1}, 1)
    with BenchRun(tmp_path, "analysis", FIXED, {"tasks": ["open_bottle", "play_drum"], "n": 3}) as run:
        assert len(run.store) == 1
    stored = json.loads((tmp_path / "run.json").read_text())
    assert stored["grows"] == {"tasks": ["open_bottle", "play_drum"], "n": 3}  # the grown run is the run now

    refusals = [
        ({**FIXED, "seed": 1}, stored["grows"], r"was run with seed 0, not 1"),
        (FIXED, {"tasks": ["play_drum"], "n": 3}, r"this run leaves out open_bottle"),
        (FIXED, {"tasks": ["open_bottle", "play_drum"], "n": 2}, r"was run with n 3, not 2"),
    ]
    for fixed, grows, message in refusals:
        with pytest.raises(BenchError, match=message + r".*only add units, or choose another --out"):
            BenchRun(tmp_path, "analysis", fixed, grows).__enter__()
    with pytest.raises(BenchError, match="holds a 'analysis' run, not 'robot'"):
        BenchRun(tmp_path, "robot", FIXED, GROWS).__enter__()


def test_one_process_at_a_time_uses_a_run_folder(tmp_path):
    with (
        BenchRun(tmp_path, "analysis", FIXED, GROWS),
        pytest.raises(BenchError, match="another run is using"),
    ):
        BenchRun(tmp_path, "analysis", FIXED, GROWS).__enter__()
    with BenchRun(tmp_path, "analysis", FIXED, GROWS):  # released on leaving
        pass


def test_options_check_names_both_values():
    stored = {"command": "analysis", "fixed": {"noise": "medium"}, "grows": {}}
    given = {"command": "analysis", "fixed": {"noise": "low"}, "grows": {}}
    with pytest.raises(BenchError, match=r"^D was run with noise 'medium', not 'low'"):
        check_options(stored, given, where="D")
