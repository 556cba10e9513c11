"""``com bench analysis`` and ``com bench robot``: the paper's Tables I and II as resumable runs."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType
from typing import Annotated, Any

import typer
from rich.console import Console

from chain_of_modality.cli.options import (
    BaseUrlOption,
    ExecutorOption,
    JsonLastOption,
    Noise,
    Tracks,
    TracksOption,
    VlmOption,
    WorkersOption,
    fail,
    note_builtin_model_options,
    reply_cache,
    stderr,
    stdout,
    unit_progress,
)
from chain_of_modality.reasoning import BUILTIN
from chain_of_modality.robot.robots import ROBOTS, TABLE_II_ROBOTS

_FILE_WIDTH = 200  # [characters] of tables printed to a file or a pipe

bench = typer.Typer(
    help="The paper's experiments: resumable benchmark runs that print its tables.", no_args_is_help=True
)


def _out_option(kind: str) -> Any:
    """``--out``: the run folder of a benchmark of ``kind``."""
    return typer.Option(
        "--out", help=f"Run folder; rerun with it to resume (default: bench-runs/{kind}-VLM)."
    )


@bench.command("analysis")
def bench_analysis(
    tasks: Annotated[
        str, typer.Option("--tasks", help="all, or task names such as open_bottle,play_drum.")
    ] = "all",
    strategies: Annotated[
        str, typer.Option("--strategies", help="Strategies compared over all modalities (comma-separated).")
    ] = "com,merged,merged-sep,sep-merged,sep-sep",
    modalities: Annotated[
        str, typer.Option("--modalities", help="Modality sets of the CoM ablation (comma-separated).")
    ] = "all,image,no-image,no-force,no-hand",
    n: Annotated[int, typer.Option("--n", min=1, help="Demos a task.")] = 10,
    repeats: Annotated[int, typer.Option("--repeats", min=1, help="Analyses a demo and method.")] = 3,
    vlm: VlmOption = BUILTIN,
    base_url: BaseUrlOption = None,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed of each task's first demo; demo i uses seed + i.")
    ] = 0,
    noise: Annotated[Noise, typer.Option("--noise", help="Sensor noise of the demos.")] = Noise.medium,
    tracks: TracksOption = Tracks.mediapipe,
    workers: WorkersOption = 1,
    executor: ExecutorOption = "local",
    out: Annotated[Path | None, _out_option("analysis")] = None,
    as_json: JsonLastOption = False,
) -> None:
    """Table I: plan accuracy/similarity of each strategy and modality set on N synthetic demos a task."""
    from chain_of_modality.bench import analysis

    spec = analysis.AnalysisBench(
        tasks=analysis.default_tasks() if tasks.strip() == "all" else _names(tasks),
        strategies=_names(strategies),
        modality_sets=_names(modalities),
        n=n,
        repeats=repeats,
        vlm=vlm,
        base_url=base_url,
        seed=seed,
        noise=noise.value,
        cache_path=reply_cache(vlm),
        tracks=tracks.value,
    )
    note_builtin_model_options(vlm, base_url=base_url is not None)
    if spec.builtin:
        stderr.print(
            "builtin: one deterministic reasoner whatever the strategy, so the strategy axis and the "
            "repeats collapse: running the modality rows once each"
        )
    _run_and_print(analysis, spec, out, executor, workers, as_json)


@bench.command("robot")
def bench_robot(
    tasks: Annotated[
        str, typer.Option("--tasks", help="all (every task with robot trials), or names.")
    ] = "all",
    robots: Annotated[
        str, typer.Option("--robots", help=f"Robots (comma-separated): {', '.join(ROBOTS)}.")
    ] = ",".join(TABLE_II_ROBOTS),
    trials: Annotated[
        int, typer.Option("--trials", min=1, help="Trial scenes a task, robot and program.")
    ] = 20,
    vlm: VlmOption = BUILTIN,
    base_url: BaseUrlOption = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the demonstrations and the trial scenes.")] = 0,
    noise: Annotated[
        Noise, typer.Option("--noise", help="Sensor noise of the demonstrations.")
    ] = Noise.medium,
    tracks: TracksOption = Tracks.mediapipe,
    workers: WorkersOption = 1,
    executor: ExecutorOption = "local",
    out: Annotated[Path | None, _out_option("robot")] = None,
    as_json: JsonLastOption = False,
) -> None:
    """Table II: robot success of the learned programs beside the hand-written oracles, per task and robot."""
    from chain_of_modality.bench import robot

    note_builtin_model_options(vlm, base_url=base_url is not None)
    spec = robot.RobotBench(
        tasks=robot.default_tasks() if tasks.strip() == "all" else _names(tasks),
        robots=_names(robots),
        trials=trials,
        vlm=vlm,
        base_url=base_url,
        seed=seed,
        noise=noise.value,
        cache_path=reply_cache(vlm),
        tracks=tracks.value,
    )
    _run_and_print(robot, spec, out, executor, workers, as_json)


def _names(text: str) -> tuple[str, ...]:
    """Comma-separated names, stripped, each once, in order."""
    return tuple(dict.fromkeys(name.strip() for name in text.split(",") if name.strip()))


def _run_and_print(
    table: ModuleType, spec, out: Path | None, executor: str, workers: int, as_json: bool
) -> None:
    """Run the benchmark ``spec`` and print its table (``caption`` and ``table_sections`` of ``table``).

    The default run folder is ``bench-runs/KIND-VLM``.
    """
    from chain_of_modality.bench.executor import run_bench

    run_dir = out or Path("bench-runs") / f"{spec.kind}-{spec.vlm.replace(':', '-').replace('/', '-')}"
    rows = _run_bench(
        lambda pool, progress: run_bench(spec, run_dir, pool, progress=progress), run_dir, executor, workers
    )
    _print_bench(table.caption(spec), table.table_sections(spec, rows), run_dir, rows, as_json)
    _fail_on_errored_units(run_dir)


def _fail_on_errored_units(run_dir: Path) -> None:
    """Exit 1 when a unit kept an error (a model's refused or unusable reply, scored 0)."""
    from chain_of_modality.bench.store import RESULTS_FILE, ResultStore

    errors = [
        result["error"]
        for _, result in ResultStore(run_dir / RESULTS_FILE).items()
        if isinstance(result, dict) and result.get("error")
    ]
    if errors:
        fail(f"{len(errors)} units errored and score 0 (the first: {errors[0]})")


def _run_bench(run, run_dir: Path, executor: str, workers: int):
    """Run a benchmark with a progress bar over its units; Ctrl-C keeps what is done, says how to resume."""
    from chain_of_modality.bench.executor import make_executor

    try:
        with make_executor(executor, workers) as pool, unit_progress() as bar:
            units = bar.add_task(f"units of {run_dir}", total=None)
            return run(pool, lambda done, total: bar.update(units, completed=done, total=total))
    except KeyboardInterrupt:
        stderr.print(
            f"interrupted: finished units are kept in {run_dir}/results.jsonl; "
            "rerun the same command to resume"
        )
        # Not typer.Exit: main() runs click non-standalone, which returns an Exit's code instead of exiting.
        raise SystemExit(130) from None


def _print_bench(caption: str, sections, run_dir: Path, rows, as_json: bool) -> None:
    """The table on the console (stderr with --json), where the files went, and the JSON rows."""
    from chain_of_modality.bench.tables import terminal_tables

    console = stderr if as_json else stdout
    console.print(caption, markup=False)
    if not console.is_terminal:  # a file or a pipe gets the whole table, unfolded
        console = Console(file=console.file, width=_FILE_WIDTH, highlight=False)
    for table in terminal_tables(sections):
        console.print(table)
    stderr.print(f"wrote {run_dir}/results.json, table.md and plots/")
    if as_json:
        print(json.dumps({"rows": [row.to_json() for row in rows]}))
