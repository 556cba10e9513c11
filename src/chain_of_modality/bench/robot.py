"""``com bench robot``: Table II of the paper, resumable: robot success of learned and oracle programs.

For each task, one synthetic demonstration (``RUN_DIR/demos/TASK-0000``, seed ``seed``) is
analysed (built-in reasoner or a model) and its plan turned into a program (built-in compiler or
the same model): "Ours". The task's hand-written program for the demonstrated scene is the
"Oracle". Both run in the same T randomised trial scenes on every robot: the demonstrated control
parameters with fresh placements, and every other trial with the unseen objects of the paper's
generalisation settings (unseen bottles) where a task has them. Each trial runs in the sandbox
exactly as ``com execute`` runs it; success is the task's physics check.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.bench.analysis import NOISES, TRACKS, demo_path, process_backend
from chain_of_modality.bench.executor import Benchmark, Stage, Unit
from chain_of_modality.bench.store import BenchError, ResultStore
from chain_of_modality.bench.tables import Cell, Section, markdown, plot_sections
from chain_of_modality.reasoning import BUILTIN
from chain_of_modality.robot.robots import TABLE_II_ROBOTS

KINDS = ("ours", "oracle")
KIND_LABELS = {"ours": "Ours", "oracle": "Oracle"}

_DEMO_WORKER = "chain_of_modality.bench.analysis:demo_unit"
_PROGRAM_WORKER = "chain_of_modality.bench.robot:program_unit"
_TRIAL_WORKER = "chain_of_modality.bench.robot:trial_unit"


def default_tasks() -> tuple[str, ...]:
    """Every task with robot trials."""
    from chain_of_modality.tasks import TASKS

    return tuple(sorted(name for name, task in TASKS.items() if task.robot is not None))


@dataclass(frozen=True)
class RobotBench(Benchmark):
    """What to run; validated on creation.

    Attributes:
        tasks: the tasks (with robot trials).
        robots: the robots (default: the two of the paper, ``TABLE_II_ROBOTS``).
        trials: trial scenes a task, robot and program.
        vlm: ``builtin`` or a backend spec, for the analysis and the program.
        base_url: the server of an OpenAI-compatible backend, or None.
        seed: seed of the demonstrations and of the trial scenes.
        noise: sensor noise of the demonstrations.
        cache_path: the model reply cache, or None for none.

    Raises:
        BenchError: an unknown task or robot, a task without robot trials, or a count below 1.
    """

    kind: ClassVar[str] = "robot"

    robots: tuple[str, ...] = TABLE_II_ROBOTS
    trials: int = 20

    def __post_init__(self) -> None:
        from chain_of_modality.robot.robots import get_robot
        from chain_of_modality.tasks import get_task
        from chain_of_modality.trials import robot_task

        if not self.tasks:
            raise BenchError("no task given: use --tasks all or names such as press_cube,wipe_board")
        for task in self.tasks:
            robot_task(get_task(task))
        if not self.robots:
            raise BenchError(f"no robot given: use --robots {','.join(TABLE_II_ROBOTS)}")
        for robot in self.robots:
            get_robot(robot)
        if self.trials < 1:
            raise BenchError(f"--trials must be at least 1, got {self.trials}")
        if self.noise not in NOISES:
            raise BenchError(f"unknown noise {self.noise!r}; noises are {', '.join(NOISES)}")
        if self.tracks not in TRACKS:
            raise BenchError(f"unknown tracks {self.tracks!r}; valid: {', '.join(TRACKS)}")

    def growing_options(self) -> dict[str, Any]:
        """The options a resumed run may only extend."""
        return {"tasks": list(self.tasks), "robots": list(self.robots), "trials": self.trials}

    def stages(self, run_dir: Path) -> list[Stage]:
        """The demonstrations, their programs, then the trials of both programs (which need the programs)."""
        demos = [
            Unit(
                {"unit": "demo", "task": task, "index": 0},
                {
                    "task": task,
                    "path": str(demo_path(run_dir, task, 0)),
                    "seed": self.seed,
                    "noise": self.noise,
                    "tracks": self.tracks,
                },
            )
            for task in self.tasks
        ]
        programs = [
            Unit(
                {"unit": "program", "task": task},
                {
                    "task": task,
                    "demo": str(demo_path(run_dir, task, 0)),
                    "vlm": self.vlm,
                    "base_url": self.base_url,
                    "cache": self.cache_path,
                },
            )
            for task in self.tasks
        ]
        trials = [{"unit": "trial", **key} for key in _trial_keys(self)]
        return [
            Stage.of(_DEMO_WORKER, demos),
            Stage.of(_PROGRAM_WORKER, programs),
            Stage(_TRIAL_WORKER, trials, lambda store: _trial_units(self, store)),
        ]

    def finish(self, store: ResultStore, run_dir: Path) -> list[Row]:
        """The rows of Table II (:func:`summarize`), written into ``run_dir`` with the trials and programs."""
        rows = summarize(self, store)
        write_outputs(self, rows, store, run_dir)
        return rows


@dataclass(frozen=True)
class Row:
    """One cell of Table II: a program kind on a task and robot."""

    kind: str
    task: str
    robot: str
    trials: int
    successes: int

    def to_json(self) -> dict[str, Any]:
        """The row as ``--json`` prints it."""
        return dataclasses.asdict(self)


def _trial_keys(bench: RobotBench) -> list[dict[str, Any]]:
    return [
        {"kind": kind, "task": task, "robot": robot, "trial": trial}
        for task in bench.tasks
        for robot in bench.robots
        for kind in KINDS
        for trial in range(bench.trials)
    ]


def _trial_units(bench: RobotBench, store: ResultStore) -> list[Unit]:
    """One unit a trial; the scenes are the same for both programs and every robot."""
    from chain_of_modality.tasks import get_task
    from chain_of_modality.trials import trial_variations

    scenes: dict[str, list[dict[str, Any]]] = {}
    sources: dict[tuple[str, str], str] = {}
    for name in bench.tasks:
        task = get_task(name)
        made = store.get({"unit": "program", "task": name})
        demonstrated = task.variation_from_json(made["demonstrated"])
        seen = trial_variations(task, bench.trials, bench.seed, False, demonstrated)
        unseen = trial_variations(task, bench.trials, bench.seed, True, demonstrated)
        scenes[name] = [(unseen if i % 2 else seen)[i].to_json() for i in range(bench.trials)]
        sources[(name, "ours")] = made["program"]
        sources[(name, "oracle")] = task.robot.oracle(demonstrated)
    return [
        Unit(
            {"unit": "trial", **key},
            {
                **key,
                "program": sources[(key["task"], key["kind"])],
                "variation": scenes[key["task"]][key["trial"]],
            },
        )
        for key in _trial_keys(bench)
    ]


def summarize(bench: RobotBench, store: ResultStore) -> list[Row]:
    """Successes of each program kind on each task and robot."""
    rows = []
    for kind in KINDS:
        for task in bench.tasks:
            for robot in bench.robots:
                results = [
                    store.get({"unit": "trial", "kind": kind, "task": task, "robot": robot, "trial": trial})
                    for trial in range(bench.trials)
                ]
                rows.append(Row(kind, task, robot, len(results), sum(bool(r["success"]) for r in results)))
    return rows


def table_sections(bench: RobotBench, rows: Sequence[Row]) -> list[Section]:
    """Table II in the paper's layout: rows Ours and Oracle, columns task x robot, cells k/T."""
    columns = tuple(f"{task} ({robot})" for task in bench.tasks for robot in bench.robots)
    cells = {(row.kind, row.task, row.robot): row for row in rows}
    lines = []
    for kind in KINDS:
        found = [cells[(kind, task, robot)] for task in bench.tasks for robot in bench.robots]
        total = sum(row.successes for row in found), sum(row.trials for row in found)
        lines.append(
            (
                KIND_LABELS[kind],
                (
                    *(
                        Cell(f"{row.successes}/{row.trials}", {"success": row.successes / row.trials})
                        for row in found
                    ),
                    Cell(f"{total[0]}/{total[1]}", {"success": total[0] / total[1]}),
                ),
            )
        )
    return [Section("Robot success", "program", (*columns, "overall"), tuple(lines))]


def caption(bench: RobotBench) -> str:
    """What the table shows."""
    return (
        f"Robot success, trials succeeded / trials ({bench.vlm} analysis and program from one synthetic "
        f"demonstration a task, hands tracked by {bench.tracks}, {bench.trials} randomised scenes a task "
        "and robot, every other one with unseen objects where the task has them)"
    )


def write_outputs(
    bench: RobotBench, rows: Sequence[Row], store: ResultStore, run_dir: str | Path
) -> list[Path]:
    """``results.json`` (with every trial's outcome and the programs), ``table.md`` and plots."""
    run_dir = Path(run_dir)
    sections = table_sections(bench, rows)
    document = {
        "options": {**bench.fixed_options(), **bench.growing_options()},
        "rows": [row.to_json() for row in rows],
        "programs": {task: store.get({"unit": "program", "task": task}) for task in bench.tasks},
        "trials": [{**key, **store.get({"unit": "trial", **key})} for key in _trial_keys(bench)],
    }
    results = write_text_atomic(run_dir / "results.json", json.dumps(document, indent=2) + "\n")
    table = write_text_atomic(run_dir / "table.md", markdown(sections, caption(bench)))
    return [results, table, *plot_sections(sections, run_dir / "plots")]


def program_unit(payload: dict[str, Any]) -> dict[str, Any]:
    """Worker: analyse the demonstration and write its program; keep the demonstrated scene."""
    from chain_of_modality.pipeline import analyse_demo, demo_task, program_for

    path = Path(payload["demo"])
    backend: Any = (
        BUILTIN
        if payload["vlm"] == BUILTIN
        else process_backend(payload["vlm"], payload["base_url"], payload["cache"])
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # synthetic EMG carries a few malformed lines on purpose
        plan, stages = analyse_demo(path, backend)
    program = program_for(plan, stages, backend)
    _, demonstrated = demo_task(path, payload["task"])
    return {"plan": plan.to_text(), "program": program, "demonstrated": demonstrated.to_json()}


def trial_unit(payload: dict[str, Any]) -> dict[str, Any]:
    """Worker: one trial of one program in one scene on one robot, in the sandbox."""
    from chain_of_modality.codegen.errors import ProgramRejectedError
    from chain_of_modality.tasks import get_task
    from chain_of_modality.trials import run_trial

    task = get_task(payload["task"])
    variation = task.variation_from_json(payload["variation"])
    try:
        result = run_trial(payload["program"], task, variation, payload["trial"], payload["robot"])
    except ProgramRejectedError as refused:  # a model's program that breaks a rule: a failed trial
        return {"success": False, "detail": str(refused), "stopped": refused.rule}
    return {
        "success": result.success,
        "detail": result.detail,
        "stopped": result.stopped,
        "measures": result.measures,
        "real_time_factor": result.real_time_factor,
    }
