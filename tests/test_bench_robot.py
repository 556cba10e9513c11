"""``com bench robot``: Table II on one small demonstration, resumed without running a trial twice."""

from __future__ import annotations

import json
import shutil

import pytest

from chain_of_modality.bench.executor import InProcess, run_bench
from chain_of_modality.bench.robot import RobotBench
from chain_of_modality.bench.store import BenchError
from chain_of_modality.synth.generate import SynthOptions, demo_folder_name, generate_demo

TASK = "press_cube"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A finished run of 2 trials a program on ALOHA, its demo generated small beforehand."""
    root = tmp_path_factory.mktemp("robot-bench")
    demo = root / "demos" / demo_folder_name(TASK, 0)
    options = SynthOptions(size=(160, 120), duration_scale=0.6, overrides={"cubes": 2}, tracks="simulated")
    generate_demo(TASK, demo, seed=0, options=options)
    bench = RobotBench(tasks=(TASK,), robots=("aloha",), trials=2, tracks="simulated")
    with InProcess() as executor:
        rows = run_bench(bench, root, executor)
    return root, bench, rows


def test_rows_and_files_in_the_papers_layout(run):
    root, _, rows = run
    by_kind = {row.kind: row for row in rows}
    assert by_kind["oracle"].successes == 2 and by_kind["oracle"].trials == 2  # the oracle does the task
    assert 0 <= by_kind["ours"].successes <= 2
    table = (root / "table.md").read_text()
    assert "| program | press_cube (aloha) | overall |" in table
    assert "| Oracle | 2/2 | 2/2 |" in table
    document = json.loads((root / "results.json").read_text())
    assert len(document["trials"]) == 4
    assert document["programs"][TASK]["program"].startswith("# Robot program compiled")
    assert list((root / "plots").glob("*.png"))


def test_a_rerun_resumes_without_running_anything_again(run):
    root, bench, rows = run
    lines = (root / "results.jsonl").read_text().splitlines()
    with InProcess() as executor:
        again = run_bench(bench, root, executor)
    assert again == rows
    assert (root / "results.jsonl").read_text().splitlines() == lines


def test_a_rerun_with_other_fixed_options_is_refused(run):
    root, _, _ = run
    with pytest.raises(BenchError), InProcess() as executor:
        run_bench(
            RobotBench(tasks=(TASK,), robots=("aloha",), trials=2, seed=5, tracks="simulated"), root, executor
        )


def test_tasks_without_robot_trials_are_refused():
    with pytest.raises(Exception, match="has no robot trials"):
        RobotBench(tasks=("example_apple_can",))


def test_demo_folder_is_reused(run, tmp_path):
    root, _, _ = run
    shutil.copytree(root / "demos", tmp_path / "demos")
    stamp = (tmp_path / "demos" / demo_folder_name(TASK, 0) / "synth.json").stat().st_mtime
    bench = RobotBench(tasks=(TASK,), robots=("aloha",), trials=1, tracks="simulated")
    with InProcess() as executor:
        run_bench(bench, tmp_path, executor)
    assert (tmp_path / "demos" / demo_folder_name(TASK, 0) / "synth.json").stat().st_mtime == stamp
