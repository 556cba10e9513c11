"""Built-in reasoner on synthetic demos: accuracy/similarity per task and modality set, and wall time.

Usage: ``python benchmarks/analysis_builtin.py [--n 10] [--out DIR] [--noise medium] [--diff]``. Demos are
generated into ``--out`` (default: a temporary folder) as ``TASK-0000`` ... with seed = index, and
reused when already there, so a second run only analyses. ``--diff`` also prints, for each demo the
all-modalities analysis gets wrong, the step-by-step diff against the ground truth.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from chain_of_modality.demo.folder import load_demo  # noqa: E402
from chain_of_modality.plan import load_plan  # noqa: E402
from chain_of_modality.plan.metrics import score_plans  # noqa: E402
from chain_of_modality.reasoning.builtin import BuiltinReasoner  # noqa: E402
from chain_of_modality.reasoning.config import MODALITY_SETS, AnalysisConfig  # noqa: E402
from chain_of_modality.synth.generate import SynthOptions, demo_folder_name, generate_demo  # noqa: E402
from chain_of_modality.tasks import get_task, task_names  # noqa: E402


def main() -> None:
    """Generate or reuse the demos, analyse each with every modality set, print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10, help="demos per task")
    parser.add_argument("--out", type=Path, default=None, help="demo folder (reused between runs)")
    parser.add_argument("--noise", default="medium", help="sensor noise: low, medium, high")
    parser.add_argument("--diff", action="store_true", help="print the diffs of the wrong all-modality plans")
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="com-builtin-bench-"))
    tasks = [*task_names("analysis"), "wipe_board"]
    demos = {task: [_demo(task, out, i, args.noise) for i in range(args.n)] for task in tasks}
    reasoner = BuiltinReasoner()
    scores: dict[tuple[str, str], list[tuple[float, float]]] = {}
    seconds: list[float] = []
    for task in tasks:
        aliases = get_task(task).aliases
        for path in demos[task]:
            truth = load_plan(path / "plan.json")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # synthetic EMG carries a few malformed lines on purpose
                demo = load_demo(path)
            with demo:
                for name, modalities in MODALITY_SETS.items():
                    started = time.perf_counter()
                    plan = reasoner.analyze(demo, AnalysisConfig(modalities=modalities)).plan
                    seconds.append(time.perf_counter() - started)
                    score = score_plans(plan, truth, aliases)
                    scores.setdefault((name, task), []).append((score.accuracy, score.similarity))
                    if args.diff and name == "all" and score.accuracy < 1:
                        print(f"{path.name}: {score.summary()}", *score.diff_lines(), sep="\n  ")
    print(f"built-in reasoner, {args.n} demos a task, {args.noise} noise, demos in {out}")
    print("cells: exact accuracy / similarity (mean over demos)")
    print(f"{'modalities':<10}" + "".join(f"{task:>14}" for task in tasks))
    for name in MODALITY_SETS:
        cells = []
        for task in tasks:
            values = scores[(name, task)]
            accuracy = sum(a for a, _ in values) / len(values)
            similarity = sum(s for _, s in values) / len(values)
            cells.append(f"{accuracy:.2f}/{similarity:.2f}")
        print(f"{name:<10}" + "".join(f"{cell:>14}" for cell in cells))
    mean = sum(seconds) / len(seconds)
    print(f"analysis wall time: {mean:.2f} s a demo and modality set (max {max(seconds):.2f} s)")


def _demo(task: str, out: Path, index: int, noise: str) -> Path:
    path = out / demo_folder_name(task, index)
    if not (path / "demo.json").is_file():
        generate_demo(task, path, seed=index, options=SynthOptions(noise=noise))
    return path


if __name__ == "__main__":
    main()
