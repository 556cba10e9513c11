"""``com bench analysis``: Table I of the paper, resumable: plan accuracy and similarity per task and method.

For each task, N synthetic demos (``RUN_DIR/demos/TASK-0000``, seed = seed + index) are generated,
or reused when a demo of the same task, seed, noise and hand tracker is there (MediaPipe tracks
the demos' hands unless ``tracks="simulated"``). Each demo is analysed R times
(repeats differ by the model's sampling seed, the repeat's index, where the API takes one) by
every method of the table: each strategy over all modalities (the strategy comparison) and
Chain-of-Modality over each modality set (the ablation); each plan is scored against the demo's
``plan.json`` with the task's aliases. A plan the model refused, cut off or never wrote readably
scores 0/0 and keeps the error; any other model failure stops the run, to be resumed.

The built-in reasoner is one deterministic procedure whatever the strategy, so for it the strategy
axis and the repeats collapse: its rows are the modality sets, each run once.
"""

from __future__ import annotations

import functools
import json
import os
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.bench.executor import Benchmark, Stage, Unit
from chain_of_modality.bench.store import BenchError, ResultStore
from chain_of_modality.bench.tables import Cell, Section, markdown, plot_sections
from chain_of_modality.reasoning import BUILTIN
from chain_of_modality.reasoning.config import MODALITY_SETS, STRATEGIES
from chain_of_modality.vlm.base import VLMBackend

NOISES = ("low", "medium", "high")
TRACKS = ("mediapipe", "simulated")
"""What tracks the demos' hands (``synth.generate.TRACKERS``, named here to keep ``synth`` unimported)."""
ALL = "all"
COM = "com"
AVERAGE = "average"
STRATEGY_LABELS = {
    "com": "CoM",
    "merged": "Merged",
    "merged-sep": "Merged-Sep",
    "sep-merged": "Sep-Merged",
    "sep-sep": "Sep-Sep",
    BUILTIN: "built-in",
}
MODALITY_LABELS = {
    "image": "Image-only",
    "no-image": "w.o. img",
    "no-force": "w.o. force",
    "no-hand": "w.o. hand",
    "all": "All",
}
"""The paper's names of the modality sets (Table I)."""

_DEMO_WORKER = "chain_of_modality.bench.analysis:demo_unit"
_ANALYSIS_WORKER = "chain_of_modality.bench.analysis:analysis_unit"


def default_tasks() -> tuple[str, ...]:
    """The tasks of the analysis experiment, and ``wipe_board`` (tagged robot only, analysed all the same)."""
    from chain_of_modality.tasks import task_names

    return tuple(dict.fromkeys((*task_names("analysis"), "wipe_board")))


@dataclass(frozen=True)
class AnalysisBench(Benchmark):
    """What to run; validated on creation.

    Attributes:
        tasks: the tasks (table columns).
        strategies: strategies compared over all modalities.
        modality_sets: modality sets of the Chain-of-Modality ablation (names of ``MODALITY_SETS``).
        n: demos a task.
        repeats: analyses a demo and method.
        vlm: ``builtin`` or a backend spec (``openai:gpt-4o``).
        base_url: the server of an OpenAI-compatible backend, or None.
        seed: seed of the first demo of each task.
        noise: sensor noise of the demos.
        cache_path: the model reply cache, or None for none.

    Raises:
        BenchError: an unknown task, strategy, modality set or noise, or a count below 1.
    """

    kind: ClassVar[str] = "analysis"

    strategies: tuple[str, ...] = STRATEGIES
    modality_sets: tuple[str, ...] = tuple(MODALITY_SETS)
    n: int = 10
    repeats: int = 3

    def __post_init__(self) -> None:
        from chain_of_modality.tasks import get_task

        for task in self.tasks:
            get_task(task)
        _require_known("strategy", self.strategies, STRATEGIES)
        _require_known("modality set", self.modality_sets, tuple(MODALITY_SETS))
        _require_known("noise", (self.noise,), NOISES)
        _require_known("tracks", (self.tracks,), TRACKS)
        for name, count in (("--n", self.n), ("--repeats", self.repeats)):
            if count < 1:
                raise BenchError(f"{name} must be at least 1, got {count}")
        if not self.tasks:
            raise BenchError("no task given: use --tasks all or names such as open_bottle,play_drum")
        if not self.methods():
            raise BenchError("nothing to compare: give at least one strategy or modality set")

    @property
    def builtin(self) -> bool:
        """True for the built-in reasoner, whose strategy axis and repeats collapse."""
        return self.vlm == BUILTIN

    @property
    def effective_strategies(self) -> tuple[str, ...]:
        """The strategies run: ``builtin`` alone for the built-in reasoner."""
        return (BUILTIN,) if self.builtin else self.strategies

    @property
    def effective_repeats(self) -> int:
        """The repeats run: 1 for the built-in reasoner."""
        return 1 if self.builtin else self.repeats

    def methods(self) -> tuple[tuple[str, str], ...]:
        """The (strategy, modality set) pairs the table shows, in its order.

        Each strategy over all modalities, then CoM (or the built-in reasoner) over each modality set.
        """
        ablated = BUILTIN if self.builtin else COM
        compared = () if self.builtin else tuple((strategy, ALL) for strategy in self.strategies)
        return tuple(dict.fromkeys((*compared, *((ablated, name) for name in self.modality_sets))))

    def growing_options(self) -> dict[str, Any]:
        """The options a resumed run may only extend (``run.json``)."""
        return {
            "tasks": list(self.tasks),
            "strategies": list(self.effective_strategies),
            "modalities": list(self.modality_sets),
            "n": self.n,
            "repeats": self.effective_repeats,
        }

    def stages(self, run_dir: Path) -> list[Stage]:
        """Generate (or reuse) the demos, then analyse each with each method and repeat."""
        return [
            Stage.of(_DEMO_WORKER, demo_units(self, run_dir)),
            Stage.of(_ANALYSIS_WORKER, analysis_units(self, run_dir)),
        ]

    def finish(self, store: ResultStore, run_dir: Path) -> list[Row]:
        """The rows of Table I (:func:`summarize`), written into ``run_dir`` with the table and plots."""
        rows = summarize(self, store)
        write_outputs(self, rows, run_dir)
        return rows


@dataclass(frozen=True)
class Row:
    """One cell of Table I: a method on a task (or ``average``), mean over demos and repeats.

    Attributes:
        strategy: the strategy (``builtin`` for the built-in reasoner).
        modalities: the modality set.
        task: the task, or ``average`` (the mean of the task means; ``n`` the analyses of all tasks).
        accuracy: mean exact accuracy.
        similarity: mean similarity.
        n: the analyses averaged.
    """

    strategy: str
    modalities: str
    task: str
    accuracy: float
    similarity: float
    n: int

    def to_json(self) -> dict[str, Any]:
        """The row as ``--json`` prints it (metrics rounded to 4 decimals)."""
        return {
            "strategy": self.strategy,
            "modalities": self.modalities,
            "task": self.task,
            "accuracy": round(self.accuracy, 4),
            "similarity": round(self.similarity, 4),
            "n": self.n,
        }


def demo_path(run_dir: str | Path, task: str, index: int) -> Path:
    """Where demo ``index`` of ``task`` lives in a run folder."""
    from chain_of_modality.synth.generate import demo_folder_name

    return Path(run_dir).resolve() / "demos" / demo_folder_name(task, index)


def demo_units(bench: AnalysisBench, run_dir: str | Path) -> list[Unit]:
    """One unit a demo to generate (or reuse)."""
    return [
        Unit(
            {"unit": "demo", "task": task, "index": index},
            {
                "task": task,
                "path": str(demo_path(run_dir, task, index)),
                "seed": bench.seed + index,
                "noise": bench.noise,
                "tracks": bench.tracks,
            },
        )
        for task in bench.tasks
        for index in range(bench.n)
    ]


def analysis_key(task: str, index: int, strategy: str, modalities: str, repeat: int) -> dict[str, Any]:
    """The store key of one analysis."""
    return {
        "unit": "analysis",
        "task": task,
        "index": index,
        "strategy": strategy,
        "modalities": modalities,
        "repeat": repeat,
    }


def analysis_units(bench: AnalysisBench, run_dir: str | Path) -> list[Unit]:
    """One unit an analysis: demo x method x repeat, a demo's units next to each other."""
    units = []
    for task in bench.tasks:
        for index in range(bench.n):
            for strategy, modalities in bench.methods():
                for repeat in range(bench.effective_repeats):
                    key = analysis_key(task, index, strategy, modalities, repeat)
                    payload = {
                        **key,
                        "demo": str(demo_path(run_dir, task, index)),
                        "vlm": bench.vlm,
                        "base_url": bench.base_url,
                        "cache": bench.cache_path,
                    }
                    units.append(Unit(key, payload))
    return units


def summarize(bench: AnalysisBench, store: ResultStore) -> list[Row]:
    """The mean accuracy and similarity of each method on each task, then on average over the tasks.

    Raises:
        BenchError: an analysis of ``bench`` is not in ``store`` yet.
    """
    rows = []
    for strategy, modalities in bench.methods():
        per_task = []
        for task in bench.tasks:
            results = []
            for index in range(bench.n):
                for repeat in range(bench.effective_repeats):
                    key = analysis_key(task, index, strategy, modalities, repeat)
                    if key not in store:
                        raise BenchError(f"the analysis {key} has not run yet: resume the run")
                    results.append(store.get(key))
            accuracy = sum(result["accuracy"] for result in results) / len(results)
            similarity = sum(result["similarity"] for result in results) / len(results)
            per_task.append(Row(strategy, modalities, task, accuracy, similarity, len(results)))
        rows += per_task
        rows.append(
            Row(
                strategy,
                modalities,
                AVERAGE,
                sum(row.accuracy for row in per_task) / len(per_task),
                sum(row.similarity for row in per_task) / len(per_task),
                sum(row.n for row in per_task),
            )
        )
    return rows


def table_sections(bench: AnalysisBench, rows: Sequence[Row]) -> list[Section]:
    """Table I in the paper's layout: strategies over all modalities, then the modality ablation."""
    columns = (*bench.tasks, AVERAGE)
    cells = {(row.strategy, row.modalities, row.task): row for row in rows}

    def line(label: str, strategy: str, modalities: str) -> tuple[str, tuple[Cell, ...]]:
        found = [cells[(strategy, modalities, column)] for column in columns]
        return label, tuple(
            Cell(
                f"{row.accuracy:.2f}/{row.similarity:.2f}",
                {"accuracy": row.accuracy, "similarity": row.similarity},
            )
            for row in found
        )

    sections = []
    if not bench.builtin:
        compared = tuple(line(STRATEGY_LABELS[s], s, ALL) for s in bench.strategies)
        sections.append(Section("Strategies (all modalities)", "strategy", columns, compared))
    ablated = BUILTIN if bench.builtin else COM
    who = "built-in reasoner" if bench.builtin else "strategy CoM"
    ablation = tuple(line(MODALITY_LABELS[m], ablated, m) for m in bench.modality_sets)
    sections.append(Section(f"Modalities ({who})", "modalities", columns, ablation))
    return sections


def caption(bench: AnalysisBench) -> str:
    """What the table shows: the model, the counts, the noise and what a cell means."""
    repeats = "" if bench.builtin else f", {_count(bench.repeats, 'repeat')} a demo"
    return (
        f"Plan accuracy / similarity ({bench.vlm}; {_count(bench.n, 'demo')} a task{repeats}; "
        f"{bench.noise} noise; {bench.tracks} hand tracks; mean over demos and repeats)"
    )


def write_outputs(bench: AnalysisBench, rows: Sequence[Row], run_dir: str | Path) -> list[Path]:
    """``results.json``, ``table.md`` and ``plots/*.png`` in the run folder; returns their paths."""
    run_dir = Path(run_dir)
    sections = table_sections(bench, rows)
    document = {
        "options": {**bench.fixed_options(), **bench.growing_options()},
        "rows": [row.to_json() for row in rows],
    }
    results = write_text_atomic(run_dir / "results.json", json.dumps(document, indent=2) + "\n")
    table = write_text_atomic(run_dir / "table.md", markdown(sections, caption(bench)))
    return [results, table, *plot_sections(sections, run_dir / "plots")]


def demo_unit(payload: dict[str, Any]) -> dict[str, Any]:
    """Worker: generate one demo, unless the folder already holds this task, seed, noise and tracker's demo.

    ``generate_demo`` writes into a staging folder and renames it when complete, so a killed
    generation leaves no demo behind and is redone.
    """
    from chain_of_modality.synth import GENERATOR_VERSION

    path = Path(payload["path"])
    wanted = {
        "task": payload["task"],
        "seed": payload["seed"],
        "noise": payload["noise"],
        "tracks": payload["tracks"],
        "generator_version": GENERATOR_VERSION,
    }
    if _provenance(path, wanted) == wanted and (path / "plan.json").is_file():
        return {"generated": False}
    from chain_of_modality.synth.generate import SynthOptions, generate_demo  # a few seconds of imports

    options = SynthOptions(noise=payload["noise"], tracks=payload["tracks"])
    generate_demo(payload["task"], path, seed=payload["seed"], options=options)
    return {"generated": True}


def analysis_unit(payload: dict[str, Any]) -> dict[str, Any]:
    """Worker: analyse one demo with one method and repeat, and score the plan against ``plan.json``."""
    from chain_of_modality.demo.folder import load_demo
    from chain_of_modality.plan import load_plan, score_plans
    from chain_of_modality.reasoning import AnalysisConfig, analyze
    from chain_of_modality.tasks import get_task
    from chain_of_modality.vlm.errors import ModelRefusal, ModelReplyTruncated, ModelReplyUnusable

    strategy = COM if payload["strategy"] == BUILTIN else payload["strategy"]
    config = AnalysisConfig(
        strategy=strategy, modalities=MODALITY_SETS[payload["modalities"]], seed=payload["repeat"]
    )
    if payload["vlm"] == BUILTIN:
        backend: Any = BUILTIN
    else:
        backend = process_backend(payload["vlm"], payload["base_url"], payload["cache"])
    path = Path(payload["demo"])
    truth = load_plan(path / "plan.json")
    started = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # synthetic EMG carries a few malformed lines on purpose
        demo = load_demo(path)
    with demo:
        try:
            result = analyze(demo, backend, config)
        except (ModelRefusal, ModelReplyTruncated, ModelReplyUnusable) as error:  # the model's answer: wrong
            usage = {name: None for name in ("calls", "cache_hits", "tokens_in", "tokens_out")}
            scored = {"accuracy": 0.0, "similarity": 0.0, "plan": None, "error": str(error)}
        else:
            score = score_plans(result.plan, truth, get_task(payload["task"]).aliases)
            total = result.usage.total
            usage = {
                "calls": total.calls,
                "cache_hits": total.cache_hits,
                "tokens_in": total.tokens_in,
                "tokens_out": total.tokens_out,
            }
            scored = {
                "accuracy": score.accuracy,
                "similarity": score.similarity,
                "plan": result.plan.to_text(),
                "error": None,
            }
    return {**scored, **usage, "seconds": round(time.perf_counter() - started, 3)}


@functools.cache
def process_backend(vlm: str, base_url: str | None, cache: str | None) -> VLMBackend:
    """One backend a process (workers analyse many units through it)."""
    from chain_of_modality.vlm import make_backend

    return make_backend(vlm, base_url=base_url, cache_path=cache, env=os.environ)


def _provenance(path: Path, wanted: dict[str, Any]) -> dict[str, Any] | None:
    """The ``wanted`` fields of a demo folder's ``synth.json``, or None when there is no readable one."""
    try:
        synth = json.loads((path / "synth.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return {name: synth.get(name) for name in wanted}


def _count(number: int, thing: str) -> str:
    return f"{number} {thing}{'s' * (number != 1)}"


def _require_known(what: str, values: Sequence[str], known: tuple[str, ...]) -> None:
    for value in values:
        if value not in known:
            raise BenchError(f"unknown {what} {value!r}; valid: {', '.join(known)}")
