"""Robot programs on the simulated ALOHA: oracle success, the pipeline's success, physics speed.

Usage: ``python benchmarks/robot.py [--trials 20] [--demos 10] [--demo-trials 2] [--out DIR] [--tasks ...]``

- oracle: each task's hand-written program in ``--trials`` randomised scenes (seed 0), seen and
  (for the bottle) unseen objects; every trial runs in the sandbox exactly as ``com execute`` runs it;
- pipeline: ``com run`` with the built-in reasoner and compiler on ``--demos`` synthetic demos a task
  (generated into ``--out`` as ``TASK-0000`` ..., seed = index, reused when there), ``--demo-trials``
  scenes each; ``--demos 0`` skips it;
- physics: simulated seconds per wall second while skills run (rendering for ``Find`` excluded).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from chain_of_modality.pipeline import analyse_demo, program_for, run_demo  # noqa: E402
from chain_of_modality.synth.generate import demo_folder_name, generate_demo  # noqa: E402
from chain_of_modality.tasks import TASKS, get_task  # noqa: E402
from chain_of_modality.trials import execute  # noqa: E402


def main() -> None:
    """Run the oracle and pipeline trials and print one table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20, help="oracle trials a task (0: none)")
    parser.add_argument("--demos", type=int, default=10, help="synthetic demos a task for the pipeline")
    parser.add_argument("--demo-trials", type=int, default=2, help="trials per demo")
    parser.add_argument("--out", type=Path, default=None, help="demo folder (reused between runs)")
    parser.add_argument("--tasks", nargs="*", default=None, help="tasks (default: every robot task)")
    args = parser.parse_args()
    tasks = args.tasks or sorted(name for name, task in TASKS.items() if task.robot is not None)
    out = args.out or Path(tempfile.mkdtemp(prefix="com-robot-bench-"))
    rows = []
    for name in tasks:
        task = get_task(name)
        oracle = task.robot.oracle(task.robot.reference())
        row = {"task": name}
        for unseen in (False, True) if args.trials else ():
            started = time.perf_counter()
            report = execute(oracle, task, args.trials, 0, unseen=unseen)
            seconds = (time.perf_counter() - started) / args.trials
            row["unseen" if unseen else "seen"] = f"{report.successes}/{args.trials}"
            row["s/trial"] = f"{seconds:.1f}"
            row["rt factor"] = _median([t.real_time_factor for t in report.trials if t.real_time_factor])
            for trial in report.trials:
                if not trial.success:
                    kind = "unseen" if unseen else "seen"
                    print(f"  {name} oracle trial {trial.index} ({kind}): {trial.detail}")
        if args.demos:
            successes = total = 0
            for index in range(args.demos):
                demo = _demo(name, out, index)
                result = run_demo(
                    demo,
                    analyse=_analyse,
                    write_program=program_for,
                    trials=args.demo_trials,
                    seed=index,
                )
                successes += result.report.successes
                total += args.demo_trials
            row["pipeline"] = f"{successes}/{total}"
        rows.append(row)
        print(row, flush=True)
    columns = ["task", "seen", "unseen", "pipeline", "s/trial", "rt factor"]
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(str(row.get(c, "-")) for c in columns) + " |")


def _analyse(path: Path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # synthetic EMG carries a few malformed lines on purpose
        return analyse_demo(path)


def _demo(task: str, out: Path, index: int) -> Path:
    path = out / demo_folder_name(task, index)
    if not (path / "synth.json").is_file():
        generate_demo(task, path, seed=index)
    return path


def _median(values: list[float]) -> str:
    if not values:
        return "-"
    ordered = sorted(values)
    return f"{ordered[len(ordered) // 2]:.0f}x"


if __name__ == "__main__":
    main()
