"""``com bench analysis``: Table I on a small synthetic demo, killed and resumed, with and without a model."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

from chain_of_modality.bench.analysis import AnalysisBench
from chain_of_modality.bench.executor import InProcess, run_bench
from chain_of_modality.bench.store import BenchError
from chain_of_modality.demo.folder import load_demo
from chain_of_modality.plan import TaskPlan, load_plan, score_plans
from chain_of_modality.reasoning import MODALITY_SETS, AnalysisConfig, analyze
from chain_of_modality.synth.generate import SynthOptions, demo_folder_name, generate_demo
from chain_of_modality.tasks import get_task
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.openai_server import FakeOpenAI
from fakes.server import Answer

TASK = "open_bottle"
ARGS = ("bench", "analysis", "--vlm", "builtin", "--n", "1", "--tasks", TASK, "--tracks", "simulated")
UNITS = 1 + len(MODALITY_SETS)  # the demo, then one analysis a modality set
PLAN_TEXT = (
    "Grasp(arm='left', object='bottle', force=85)\n"
    "Grasp(arm='right', object='cap', force=50)\n"
    "Twist(arm='right', direction='counterclockwise', angle=120)\n"
    "Release(arm='right', object='cap')"
)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """A small demo of TASK with the bench's seed (0), noise (medium), simulated tracks, for run folders."""
    path = tmp_path_factory.mktemp("bench-demo") / demo_folder_name(TASK, 0)
    options = SynthOptions(size=(160, 120), duration_scale=0.5, overrides={"twists": 1}, tracks="simulated")
    return generate_demo(TASK, path, seed=0, options=options)


def run_folder(root: Path, demo: Path) -> Path:
    """A run folder that already holds the demo the run would generate (so it is reused)."""
    shutil.copytree(demo, root / "demos" / demo.name)
    return root


def com(*args, **options) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "chain_of_modality.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        **options,
    )


def result_lines(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "results.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory, demo):
    """An uninterrupted builtin run: (its folder, the subprocess result)."""
    run = run_folder(tmp_path_factory.mktemp("whole"), demo)
    return run, com(*ARGS, "--out", run, "--json")


def test_builtin_run_prints_and_writes_the_modality_rows(whole_run, demo):
    run, result = whole_run
    assert result.returncode == 0, result.stderr
    assert "the strategy axis and the repeats collapse" in result.stderr
    rows = json.loads(result.stdout.splitlines()[-1])["rows"]
    assert [(row["strategy"], row["modalities"], row["task"]) for row in rows] == [
        ("builtin", name, task) for name in MODALITY_SETS for task in (TASK, "average")
    ]
    truth, aliases = load_plan(demo / "plan.json"), get_task(TASK).aliases
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loaded = load_demo(demo)
    with loaded:
        for row in rows:
            plan = analyze(
                loaded, "builtin", AnalysisConfig(modalities=MODALITY_SETS[row["modalities"]])
            ).plan
            score = score_plans(plan, truth, aliases)
            assert (row["accuracy"], row["similarity"], row["n"]) == (
                round(score.accuracy, 4),
                round(score.similarity, 4),
                1,
            )
    assert json.loads((run / "results.json").read_text())["rows"] == rows
    table = (run / "table.md").read_text()
    assert "| modalities | open_bottle | average |" in table and "| w.o. hand |" in table
    all_row = next(row for row in rows if row["modalities"] == "all")
    assert f"| All | {all_row['accuracy']:.2f}/{all_row['similarity']:.2f} |" in table
    assert sorted(path.name for path in (run / "plots").iterdir()) == [
        "modalities-built-in-reasoner-accuracy.png",
        "modalities-built-in-reasoner-similarity.png",
    ]
    lines = result_lines(run)
    assert len(lines) == UNITS and lines[0] == {
        "key": {"unit": "demo", "task": TASK, "index": 0},
        "result": {"generated": False},  # the demo in the folder had this task, seed and noise: reused
    }


def test_the_methods_are_the_strategy_comparison_then_the_ablation():
    bench = AnalysisBench(
        tasks=(TASK,), strategies=("sep-sep", "com"), modality_sets=("image", "all"), vlm="x:y"
    )
    assert bench.methods() == (("sep-sep", "all"), ("com", "all"), ("com", "image"))
    builtin = AnalysisBench(tasks=(TASK,), strategies=("sep-sep", "com"), modality_sets=("image", "all"))
    assert builtin.methods() == (("builtin", "image"), ("builtin", "all")) and builtin.effective_repeats == 1
    with pytest.raises(BenchError, match="unknown strategy 'chain'; valid: com, merged"):
        AnalysisBench(tasks=(TASK,), strategies=("chain",))
    with pytest.raises(BenchError, match="nothing to compare"):
        AnalysisBench(tasks=(TASK,), modality_sets=())


def test_other_options_on_the_same_folder_are_refused(whole_run):
    run, _ = whole_run
    result = com(*ARGS, "--out", run, "--noise", "low")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.splitlines()[-1] == (
        f"error: {run} was run with noise 'medium', not 'low': use the run's options "
        f"(see {run}/run.json), only add units, or choose another --out"
    )


def interrupt_after_the_first_unit(run: Path, sig: signal.Signals) -> tuple[int, str]:
    """Start a run, send ``sig`` to its process group once a unit is stored; (exit code, stderr)."""
    command = [sys.executable, "-m", "chain_of_modality.cli", *ARGS, "--out", str(run), "--workers", "1"]
    process = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    results = run / "results.jsonl"
    deadline = time.monotonic() + 120
    while not (results.exists() and results.read_bytes().count(b"\n") >= 1) and time.monotonic() < deadline:
        time.sleep(0.005)
    os.killpg(process.pid, sig)
    _, stderr = process.communicate(timeout=120)
    assert 1 <= len(result_lines(run)) < UNITS, "the run ended before it was interrupted"
    return process.returncode, stderr


def test_ctrl_c_stops_cleanly_and_says_how_to_resume(tmp_path, demo):
    run = run_folder(tmp_path, demo)
    code, stderr = interrupt_after_the_first_unit(run, signal.SIGINT)
    assert code == 130 and "Traceback" not in stderr
    assert f"interrupted: finished units are kept in {run}/results.jsonl; rerun the same command" in stderr
    assert (run / "results.jsonl").read_bytes().endswith(b"\n")  # no unit left half-written


def test_a_run_killed_mid_way_resumes_to_the_same_results(tmp_path, demo, whole_run):
    run = run_folder(tmp_path, demo)
    folder = run / "demos" / demo.name
    before = folder.stat().st_mtime_ns, (folder / "video.mp4").stat().st_mtime_ns
    code, _ = interrupt_after_the_first_unit(run, signal.SIGKILL)
    assert code == -signal.SIGKILL
    killed = result_lines(run)
    results = run / "results.jsonl"
    with open(results, "a") as handle:  # as if killed in the middle of writing the next line
        handle.write('{"key": {"unit": "analysis", "task": "open_bot')

    resumed = com(*ARGS, "--out", run, "--json")
    assert resumed.returncode == 0, resumed.stderr
    assert json.loads(resumed.stdout.splitlines()[-1]) == json.loads(whole_run[1].stdout.splitlines()[-1])
    lines = result_lines(run)
    keys = [json.dumps(line["key"], sort_keys=True) for line in lines]
    assert len(lines) == UNITS and len(set(keys)) == UNITS  # every unit once
    assert lines[: len(killed)] == killed  # the units done before the kill were not redone
    assert (folder.stat().st_mtime_ns, (folder / "video.mp4").stat().st_mtime_ns) == before


def test_a_model_run_resumed_asks_the_model_nothing_again(tmp_path, demo):
    run = run_folder(tmp_path, demo)
    with FakeOpenAI() as fake:
        bench = AnalysisBench(
            tasks=(TASK,),
            strategies=("com", "merged"),
            modality_sets=("all",),
            n=1,
            repeats=1,
            vlm="openai:gpt-4o",
            base_url=fake.base_url,
            tracks="simulated",
            cache_path=str(tmp_path / "cache.sqlite"),
        )
        fake.script(
            *[Answer(f"Final plan:\n{PLAN_TEXT}")] * 5
        )  # com: 3 stages and the plan; merged: the plan
        rows = run_bench(bench, run, InProcess())
        assert len(fake.requests) == 5
        assert {request.body.get("seed") for request in fake.requests} == {0}  # repeat 0's sampling seed
        score = score_plans(
            TaskPlan.from_text(PLAN_TEXT), load_plan(demo / "plan.json"), get_task(TASK).aliases
        )
        assert [(row.strategy, row.modalities, row.task) for row in rows] == [
            (strategy, "all", task) for strategy in ("com", "merged") for task in (TASK, "average")
        ]
        assert {(row.accuracy, row.similarity, row.n) for row in rows} == {
            (score.accuracy, score.similarity, 1)
        }
        first = result_lines(run)
        assert [line["result"].get("calls") for line in first[1:]] == [4, 1]

        assert run_bench(bench, run, InProcess()) == rows  # nothing left to run
        demo_line = (run / "results.jsonl").read_text().splitlines()[0]
        (run / "results.jsonl").write_text(demo_line + '\n{"key": {"unit": "analysis"')  # results lost
        assert run_bench(bench, run, InProcess()) == rows
        assert len(fake.requests) == 5  # the redone analyses were answered by the cache
        redone = result_lines(run)[1:]
        assert [(line["result"]["calls"], line["result"]["cache_hits"]) for line in redone] == [
            (0, 4),  # no call paid, every reply a cache hit
            (0, 1),
        ]


def test_a_plan_the_model_never_writes_scores_zero_and_keeps_the_error(tmp_path, demo):
    run = run_folder(tmp_path, demo)
    with FakeOpenAI() as fake:
        bench = AnalysisBench(
            tasks=(TASK,),
            strategies=("merged",),
            modality_sets=(),
            n=1,
            repeats=1,
            vlm="openai:gpt-4o",
            base_url=fake.base_url,
            tracks="simulated",
        )
        fake.script(*[Answer("The person opens a bottle.")] * 3)  # the request and two re-asks: no plan
        (row, average) = run_bench(bench, run, InProcess())
    assert (
        (row.accuracy, row.similarity, row.n)
        == (average.accuracy, average.similarity, average.n)
        == (0, 0, 1)
    )
    (line,) = result_lines(run)[1:]
    assert line["result"]["plan"] is None and "no usable reply after 3 attempts" in line["result"]["error"]
