"""Built-in reasoner on synthetic demos: accuracy/similarity per task and modality set, and wall time.

Usage: ``python benchmarks/analysis_builtin.py [--n 10] [--seeds 0-9] [--out DIR] [--noise medium]
[--tracks simulated|mediapipe|both] [--modalities all] [--diff]``. Demos are generated into ``--out``
(default: a temporary folder) as ``TASK-SEED`` (seed as the four-digit index), and reused when already
there, so a second run only analyses.

``--tracks`` picks the hand tracks the reasoner reads: ``simulated`` is the demo's own ``hands.json``
(the renderer's tips plus simulated tracker errors), ``mediapipe`` is MediaPipe Hands run on the demo's
rendered video exactly as ``com hands`` does (cached as ``hands_mediapipe.json`` in the demo folder, since
tracking takes ~20 s a demo), ``both`` prints the two tables one after the other. ``--diff`` also prints,
for each demo the all-modalities analysis gets wrong, the step-by-step diff against the ground truth.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from chain_of_modality.demo.folder import MultimodalDemo, load_demo  # noqa: E402
from chain_of_modality.demo.manifest import VIDEO_FILE  # noqa: E402
from chain_of_modality.hands import load_hands_json, save_hands_json, track_path  # noqa: E402
from chain_of_modality.plan import load_plan  # noqa: E402
from chain_of_modality.plan.metrics import score_plans  # noqa: E402
from chain_of_modality.reasoning.builtin import BuiltinReasoner  # noqa: E402
from chain_of_modality.reasoning.config import MODALITY_SETS, AnalysisConfig  # noqa: E402
from chain_of_modality.synth.generate import SynthOptions, demo_folder_name, generate_demo  # noqa: E402
from chain_of_modality.tasks import get_task, task_names  # noqa: E402

MEDIAPIPE_FILE = "hands_mediapipe.json"
"""MediaPipe's tracks of a demo's own video, cached beside its simulated ``hands.json``."""


def main() -> None:
    """Generate or reuse the demos (and their MediaPipe tracks), analyse each, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10, help="demos per task, seeds 0..n-1 (unless --seeds)")
    parser.add_argument("--seeds", default=None, help="seeds as a range or list, e.g. 100-104 or 3,7,9")
    parser.add_argument("--out", type=Path, default=None, help="demo folder (reused between runs)")
    parser.add_argument("--noise", default="medium", help="sensor noise: low, medium, high")
    parser.add_argument(
        "--tracks", choices=("simulated", "mediapipe", "both"), default="simulated", help="hand tracks read"
    )
    parser.add_argument(
        "--modalities",
        default=None,
        help=f"one of {', '.join(MODALITY_SETS)} (default: all sets)",
    )
    parser.add_argument("--diff", action="store_true", help="print the diffs of the wrong all-modality plans")
    args = parser.parse_args()
    seeds = _seeds(args.seeds) if args.seeds else list(range(args.n))
    sets = {args.modalities: MODALITY_SETS[args.modalities]} if args.modalities else dict(MODALITY_SETS)
    out = args.out or Path(tempfile.mkdtemp(prefix="com-builtin-bench-"))
    tasks = [*task_names("analysis"), "wipe_board"]
    demos = {task: [_demo(task, out, seed, args.noise) for seed in seeds] for task in tasks}
    kinds = ("simulated", "mediapipe") if args.tracks == "both" else (args.tracks,)
    for kind in kinds:
        _table(kind, tasks, demos, sets, args.diff)
        print(f"  seeds {_seed_text(seeds)}, {args.noise} noise, demos in {out}")


def _table(kind: str, tasks: list[str], demos: dict[str, list[Path]], sets: dict, diff: bool) -> None:
    """Analyse every demo with every modality set on one kind of tracks and print the table."""
    reasoner = BuiltinReasoner()
    scores: dict[tuple[str, str], list[tuple[float, float]]] = {}
    seconds: list[float] = []
    for task in tasks:
        aliases = get_task(task).aliases
        for path in demos[task]:
            truth = load_plan(path / "plan.json")
            with _load(path, kind) as demo:
                for name, modalities in sets.items():
                    started = time.perf_counter()
                    plan = reasoner.analyze(demo, AnalysisConfig(modalities=modalities)).plan
                    seconds.append(time.perf_counter() - started)
                    score = score_plans(plan, truth, aliases)
                    scores.setdefault((name, task), []).append((score.accuracy, score.similarity))
                    if diff and name == "all" and score.accuracy < 1:
                        print(f"{path.name} ({kind}): {score.summary()}", *score.diff_lines(), sep="\n  ")
    print(f"built-in reasoner on {kind} hand tracks; cells: exact accuracy / similarity (mean over demos)")
    print(f"{'modalities':<10}" + "".join(f"{task:>14}" for task in tasks) + f"{'mean':>14}")
    for name in sets:
        cells = []
        for task in tasks:
            values = scores[(name, task)]
            cells.append((sum(a for a, _ in values) / len(values), sum(s for _, s in values) / len(values)))
        mean = (sum(a for a, _ in cells) / len(cells), sum(s for _, s in cells) / len(cells))
        print(f"{name:<10}" + "".join(f"{a:>9.2f}/{s:.2f}" for a, s in [*cells, mean]))
    print(f"  analysis wall time: {sum(seconds) / len(seconds):.2f} s a demo and modality set")


def _load(path: Path, kind: str) -> MultimodalDemo:
    """The demo, with MediaPipe's tracks of its video in place of ``hands.json`` for ``mediapipe``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # synthetic EMG carries a few malformed lines on purpose
        demo = load_demo(path)
    if kind == "simulated":
        return demo
    cache = path / MEDIAPIPE_FILE
    if not cache.is_file():
        started = time.perf_counter()
        save_hands_json(track_path(path / VIDEO_FILE), cache)
        print(f"tracked {path.name} with MediaPipe in {time.perf_counter() - started:.0f} s", flush=True)
    return dataclasses.replace(demo, hands=load_hands_json(cache))


def _demo(task: str, out: Path, seed: int, noise: str) -> Path:
    path = out / demo_folder_name(task, seed)
    if not (path / "demo.json").is_file():
        # hands.json holds the simulated tracks; MediaPipe's tracks of the video are cached beside them.
        generate_demo(task, path, seed=seed, options=SynthOptions(noise=noise, tracks="simulated"))
    return path


def _seeds(text: str) -> list[int]:
    """``100-104`` or ``3,7,9`` (or a mix) as a list of seeds."""
    seeds: list[int] = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        seeds.extend(range(int(low), int(high or low) + 1))
    return seeds


def _seed_text(seeds: list[int]) -> str:
    contiguous = seeds == list(range(seeds[0], seeds[-1] + 1))
    return f"{seeds[0]}-{seeds[-1]}" if contiguous and len(seeds) > 1 else ",".join(map(str, seeds))


if __name__ == "__main__":
    main()
