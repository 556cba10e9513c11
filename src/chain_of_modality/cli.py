"""The ``com`` command: parses options, calls library functions, prints results.

Every user error (a `ChainOfModalityError`) becomes one line on stderr and exit code 2.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from chain_of_modality import __version__
from chain_of_modality.errors import ChainOfModalityError

app = typer.Typer(
    name="com",
    help="Chain-of-Modality: learn robot manipulation programs from ONE multimodal human demonstration.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
_out = Console(highlight=False, soft_wrap=True)
_err = Console(stderr=True, highlight=False, soft_wrap=True)

# Options several commands share, declared once.
VlmOption = Annotated[
    str, typer.Option("--vlm", help="builtin, openai:MODEL, gemini:MODEL, anthropic:MODEL or replay:FILE.")
]
BaseUrlOption = Annotated[
    str | None, typer.Option("--base-url", help="OpenAI-compatible server, e.g. http://127.0.0.1:8000/v1.")
]
NoCacheOption = Annotated[bool, typer.Option("--no-cache", help="Do not read or write the reply cache.")]
TimeoutOption = Annotated[
    float, typer.Option("--timeout", min=1.0, help="Time limit of one model call, in seconds.")
]
JsonLastOption = Annotated[bool, typer.Option("--json", help="Print one JSON object as the last line.")]
WorkersOption = Annotated[int, typer.Option("--workers", min=1, help="Processes running units.")]
ExecutorOption = Annotated[str, typer.Option("--executor", help="local (processes) or ray.")]
FindVlmOption = Annotated[
    str | None,
    typer.Option(
        "--find-vlm", help="A model gives Find its boxes (openai:M, ...); default: the segmentation."
    ),
]

_FILE_WIDTH = 200  # [characters] of tables printed to a file or a pipe
_AUDIO_SUFFIXES = {".wav", ".flac", ".mp3", ".ogg", ".m4a", ".aac", ".mp4", ".mov", ".mkv", ".webm", ".avi"}


class ForceKind(StrEnum):
    """Which sensor a raw force recording comes from."""

    auto = "auto"
    emg = "emg"
    audio = "audio"


def _version(value: bool) -> None:
    if value:
        _out.print(f"chain-of-modality {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Chain-of-Modality: learn robot manipulation programs from ONE multimodal human demonstration."""


@app.command()
def inspect(
    demo: Annotated[Path, typer.Argument(help="Demo folder (demo.json, video.mp4, emg.csv|audio.wav, ...).")],
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write a timeline picture (frames, force, fingertips).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object instead of text.")] = False,
) -> None:
    """Show what a demo holds: duration, fps, modalities, sample rates, gaps, and validation problems."""
    from chain_of_modality.demo.summary import summarize_demo

    summary = summarize_demo(demo)
    if as_json:
        print(json.dumps(summary.to_json()))
    else:
        for line in summary.lines():
            _out.print(line, markup=False)
    if summary.problems:
        more = f" (and {len(summary.problems) - 1} more problems)" if len(summary.problems) > 1 else ""
        raise ChainOfModalityError(f"{summary.problems[0]}{more}")
    if plot is not None:
        from chain_of_modality.demo.folder import load_demo
        from chain_of_modality.viz.timeline import plot_demo_timeline

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the report above has said them
            loaded = load_demo(demo)
        with loaded:
            plot_demo_timeline(loaded, plot)
        _err.print(f"wrote {plot}")


@app.command()
def force(
    files: Annotated[
        list[Path], typer.Argument(help="Raw recordings: EMG CSV/TXT or audio (wav, flac, video).")
    ],
    kind: Annotated[
        ForceKind, typer.Option("--kind", help="Sensor kind; auto decides by file extension.")
    ] = ForceKind.auto,
    channels: Annotated[
        int | None, typer.Option("--channels", min=1, help="EMG: number of leading channel columns.")
    ] = None,
    rate: Annotated[
        float | None,
        typer.Option("--rate", min=1.0, help="EMG: sample rate [Hz] when there is no time column."),
    ] = None,
    fps: Annotated[float, typer.Option("--fps", min=1.0, help="Frame rate of the force signal [Hz].")] = 30.0,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object a line per file.")] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Draw the force signals and events (PNG).")
    ] = None,
) -> None:
    """Compute the force signal and its force events for one or more raw recordings."""
    from chain_of_modality.signals.events import detect_force_events

    results = []
    for path in files:
        file_kind = kind.value
        if file_kind == "auto":
            file_kind = "audio" if path.suffix.lower() in _AUDIO_SUFFIXES else "emg"
        signal = _force_of_file(path, file_kind, fps=fps, channels=channels, rate=rate)
        events = detect_force_events(signal)
        results.append((path, signal, events))
        if as_json:
            print(
                json.dumps(
                    {
                        "file": str(path),
                        "fps": signal.fps,
                        "n_frames": len(signal.values),
                        "events": [
                            {
                                "start": round(e.start, 3),
                                "end": round(e.end, 3),
                                "peak": round(e.peak, 3),
                                "tier": e.tier,
                            }
                            for e in events
                        ],
                    }
                )
            )
        else:
            duration = len(signal.values) / signal.fps
            _out.print(f"[bold]{path}[/bold]: {file_kind}, {duration:.1f} s, {len(events)} force events")
            for i, e in enumerate(events, 1):
                _out.print(
                    f"  {i:2d}. {e.start:7.2f}-{e.end:7.2f} s  peak {e.peak:.2f}  held {e.held:.2f}  {e.tier}"
                )
    if plot is not None:
        from chain_of_modality.viz.timeline import plot_force_signals

        plot_force_signals([(str(p), s, ev) for p, s, ev in results], plot)
        _err.print(f"wrote {plot}")


@app.command()
def hands(
    path: Annotated[Path, typer.Argument(help="A demo folder, a video file or a single image.")],
    as_json: Annotated[
        bool, typer.Option("--json", help="Print hands.json to stdout instead of writing it.")
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option("-o", "--out", help="Write hands.json here (default: into the demo folder)."),
    ] = None,
    mirrored: Annotated[
        bool, typer.Option("--mirrored", help="The camera image is mirrored (selfie view).")
    ] = False,
    stride: Annotated[
        int,
        typer.Option(
            "--stride",
            min=1,
            max=8,
            help="Track every N-th frame and interpolate between (faster on 60 fps video).",
        ),
    ] = 1,
) -> None:
    """Track the thumb tip and middle fingertip of each hand with MediaPipe Hands."""
    from chain_of_modality.demo.tracking import track_any
    from chain_of_modality.hands.tracks import save_hands_json

    if not (as_json or out or path.is_dir()):
        raise ChainOfModalityError(
            f"{path}: a video or image has no demo folder to write into; give --out or --json"
        )
    tracks, demo_hands = track_any(path, mirrored=mirrored, stride=stride, progress_console=_err)
    if as_json:
        print(json.dumps(tracks.to_json()))
        return
    target = out or demo_hands
    save_hands_json(tracks, target)
    seen = tracks.seen.sum(axis=0)
    _out.print(f"wrote {target}: {tracks.n_frames} frames, left hand in {seen[0]}, right hand in {seen[1]}")


@app.command()
def score(
    plan: Annotated[
        Path, typer.Argument(help="The plan to score: plan.json, or a file with a model's reply.")
    ],
    truth: Annotated[Path, typer.Argument(help="The ground-truth plan.json.")],
    task: Annotated[
        str | None,
        typer.Option(
            "--task", help="Task whose object aliases apply (default: from synth.json beside TRUTH)."
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Score a plan against the ground truth: exact accuracy, similarity and a step-by-step diff."""
    from chain_of_modality.plan.metrics import score_files
    from chain_of_modality.tasks import get_task

    if task is None and (truth.parent / "synth.json").is_file():
        task = json.loads((truth.parent / "synth.json").read_text()).get("task")
    aliases = get_task(task).aliases if task else None
    report = score_files(plan, truth, aliases)
    if as_json:
        print(json.dumps(report.to_json()))
        return
    _out.print(report.summary(), markup=False)
    for line in report.diff_lines():
        _out.print(line, markup=False)


def _default_cache() -> Path:
    """Where model replies are cached: ``$XDG_CACHE_HOME/chain-of-modality/vlm.sqlite``."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "chain-of-modality" / "vlm.sqlite"


@app.command()
def analyze(
    demo: Annotated[Path, typer.Argument(help="Demo folder to analyse.")],
    vlm: VlmOption = "builtin",
    base_url: BaseUrlOption = None,
    strategy: Annotated[
        str, typer.Option("--strategy", help="com, merged, merged-sep, sep-merged or sep-sep.")
    ] = "com",
    modalities: Annotated[
        str, typer.Option("--modalities", help="all, image, no-image, no-force, no-hand, or e.g. force,hand.")
    ] = "all",
    chain: Annotated[
        str, typer.Option("--chain", help="CoM as a conversation (multi) or one request.")
    ] = "multi",
    hints: Annotated[
        bool, typer.Option("--hints", help="Also give the model the detected force events and hand motions.")
    ] = False,
    frames: Annotated[int, typer.Option("--frames", min=1, help="Frames shown to the model.")] = 8,
    frame_selection: Annotated[
        str, typer.Option("--frame-selection", help="even, or at force-event boundaries (events).")
    ] = "even",
    out: Annotated[Path | None, typer.Option("-o", "--out", help="Write the plan as plan.json here.")] = None,
    no_cache: NoCacheOption = False,
    record: Annotated[
        Path | None,
        typer.Option("--record", help="Append every request and reply to this JSONL (for replay:)."),
    ] = None,
    timeout: TimeoutOption = 120.0,
    max_retries: Annotated[int, typer.Option("--max-retries", min=0, help="Retries of a failed call.")] = 4,
    as_json: JsonLastOption = False,
) -> None:
    """Analyse a demonstration by Chain-of-Modality (or a baseline) and print the stages and the plan."""
    from chain_of_modality.demo.folder import load_demo
    from chain_of_modality.plan import save_plan
    from chain_of_modality.reasoning import AnalysisConfig, analyze, parse_modalities

    config = AnalysisConfig(
        strategy=strategy,
        modalities=parse_modalities(modalities),
        chain=chain,
        hints=hints,
        frames=frames,
        frame_selection=frame_selection,
    )
    backend = (
        "builtin"
        if vlm == "builtin"
        else _make_backend(vlm, base_url, no_cache, record, timeout, max_retries)
    )
    with load_demo(demo) as loaded, _err.status(f"analysing {demo} with {vlm}"):
        result = analyze(loaded, backend, config)
    if out is not None:
        save_plan(result.plan, out)
    if as_json:
        print(json.dumps(result.to_json()))
        return
    for stage, text in result.stages.items():
        _out.print(f"[bold]== {stage} ==[/bold]")
        _out.print(text, markup=False)
    _out.print("[bold]== plan ==[/bold]")
    _out.print(result.plan.to_text(), markup=False)
    total = result.usage.total
    _err.print(
        f"{total.calls} model calls, {total.tokens_in} tokens in, {total.tokens_out} out, "
        f"{total.cache_hits} cache hits; prompt {result.prompt_tokens} tokens"
    )


class Noise(StrEnum):
    """Sensor noise level of synthetic demos."""

    low = "low"
    medium = "medium"
    high = "high"


class ForceModality(StrEnum):
    """The force sensor of a synthetic demo."""

    emg = "emg"
    audio = "audio"


@app.command()
def synth(
    task: Annotated[str | None, typer.Argument(help="Task to demonstrate (see --list).")] = None,
    out_dir: Annotated[
        Path | None, typer.Argument(help="Folder for the demos TASK-0000, TASK-0001, ...")
    ] = None,
    n: Annotated[int, typer.Option("--n", min=1, help="Number of demos.")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the first demo; demo i uses seed + i.")] = 0,
    fps: Annotated[int, typer.Option("--fps", help="Video frame rate: 30 or 60.")] = 30,
    duration_scale: Annotated[
        float, typer.Option("--duration-scale", help="Slow the person down (> 1) or speed them up (< 1).")
    ] = 1.0,
    noise: Annotated[Noise, typer.Option("--noise", help="Noise of every sensor.")] = Noise.medium,
    force_modality: Annotated[
        ForceModality | None,
        typer.Option(
            "--force-modality", help="Force sensor: emg or audio (default: the task's, as in the paper)."
        ),
    ] = None,
    twists: Annotated[int | None, typer.Option("--twists", help="open_bottle: number of twists 1-5.")] = None,
    bottle: Annotated[
        int | None, typer.Option("--bottle", help="open_bottle: bottle type 0-6 (1-6 unseen).")
    ] = None,
    unseen: Annotated[
        bool, typer.Option("--unseen", help="open_bottle: draw an unseen bottle type.")
    ] = False,
    holding_arm: Annotated[
        str | None, typer.Option("--holding-arm", help="open_bottle: arm holding the bottle.")
    ] = None,
    beat: Annotated[
        str | None, typer.Option("--beat", help="play_drum: L (loud) and S (soft) hits, e.g. LSSL.")
    ] = None,
    hands: Annotated[str | None, typer.Option("--hands", help="play_drum: right, left or both.")] = None,
    cubes: Annotated[int | None, typer.Option("--cubes", help="press_cube: number of cubes 2-4.")] = None,
    marker: Annotated[
        str | None, typer.Option("--marker", help="wipe_board: ink colour, red or blue.")
    ] = None,
    shape: Annotated[str | None, typer.Option("--shape", help="wipe_board: shape of the drawing.")] = None,
    arm: Annotated[
        str | None, typer.Option("--arm", help="insert_plug, press_cube, wipe_board: acting arm.")
    ] = None,
    list_tasks: Annotated[
        bool, typer.Option("--list", help="List the tasks and their variation options.")
    ] = False,
) -> None:
    """Generate synthetic multimodal human demonstrations of a task (video, EMG or sound, hands, masks)."""
    from chain_of_modality.synth.generate import SynthOptions, demo_folder_name, generate_demo
    from chain_of_modality.tasks import TASKS, get_task

    if list_tasks:
        for registered in TASKS.values():
            tags = ", ".join(sorted(registered.tags))
            _out.print(f"[bold]{registered.name}[/bold] ({tags}; force from {registered.force_modality})")
            _out.print(f"  {registered.summary}", markup=False)
            for override in registered.overrides:
                flag = "--" + override.name.replace("_", "-")
                _out.print(f"  {flag:<16}{override.help}", markup=False)
        _out.print("every task: --n, --seed, --fps 30|60, --duration-scale, --noise low|medium|high,")
        _out.print("            --force-modality emg|audio")
        return
    if task is None or out_dir is None:
        raise ChainOfModalityError("give a TASK and an OUT_DIR (com synth --list shows the tasks)")
    chosen = get_task(task)
    given = {
        "twists": twists,
        "bottle": bottle,
        "unseen": unseen or None,
        "holding_arm": holding_arm,
        "beat": beat,
        "hands": hands,
        "cubes": cubes,
        "marker": marker,
        "shape": shape,
        "arm": arm,
    }
    overrides = {name: value for name, value in given.items() if value is not None}
    valid = {override.name for override in chosen.overrides}
    for name in overrides:
        if name not in valid:
            options = ", ".join("--" + v.replace("_", "-") for v in sorted(valid)) or "none"
            raise ChainOfModalityError(
                f"--{name.replace('_', '-')} does not apply to {task}; its options: {options}"
            )
    options = SynthOptions(
        fps=float(fps),
        noise=noise.value,
        force_modality=force_modality.value if force_modality else None,
        duration_scale=duration_scale,
        overrides=overrides,
    )
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=_err, transient=True) as bar:
        demos = bar.add_task(f"{task}: demos", total=n)
        frames = bar.add_task("frames", total=None)
        for index in range(n):
            path = out_dir / demo_folder_name(task, index)
            bar.update(frames, completed=0, description=f"rendering {path.name}")
            generate_demo(
                task,
                path,
                seed=seed + index,
                options=options,
                progress=lambda done, total: bar.update(frames, completed=done, total=total),
            )
            bar.advance(demos)
            _out.print(f"wrote {path}")


def _make_backend(
    vlm: str, base_url: str | None, no_cache: bool, record: Path | None, timeout: float, retries: int
):
    """The model backend named by ``--vlm`` (never ``builtin``), with the shared reply cache."""
    from chain_of_modality.vlm import make_backend

    return make_backend(
        vlm,
        base_url=base_url,
        cache_path=None if no_cache else _default_cache(),
        record=record,
        timeout_s=timeout,
        max_retries=retries,
        env=os.environ,
    )


@app.command()
def codegen(
    plan: Annotated[Path, typer.Argument(help="plan.json to write a robot program for.")],
    vlm: Annotated[
        str,
        typer.Option(
            "--vlm", help="builtin (the compiler), openai:MODEL, gemini:MODEL, anthropic:MODEL, replay:F."
        ),
    ] = "builtin",
    base_url: BaseUrlOption = None,
    analysis: Annotated[
        Path | None,
        typer.Option("--analysis", help="analysis.json of com run: stage analyses for the model."),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("-o", "--out", help="Write the program here (default: print it).")
    ] = None,
    no_cache: NoCacheOption = False,
    timeout: TimeoutOption = 120.0,
) -> None:
    """Write a robot program for a plan: folded loops, Find and Move_to where a skill needs them."""
    from chain_of_modality._atomic import write_text_atomic
    from chain_of_modality.codegen.validate import validate_program
    from chain_of_modality.pipeline import program_for
    from chain_of_modality.plan import load_plan
    from chain_of_modality.robot.api import SKILL_NAMES

    loaded = load_plan(plan)
    stages = json.loads(analysis.read_text(encoding="utf-8")) if analysis is not None else {}
    backend = "builtin" if vlm == "builtin" else _make_backend(vlm, base_url, no_cache, None, timeout, 4)
    program = program_for(loaded, stages, backend)
    validate_program(program, SKILL_NAMES)
    if out is None:
        print(program, end="")
    else:
        write_text_atomic(out, program)
        _err.print(f"wrote {out}")


@app.command()
def oracle(task: Annotated[str, typer.Argument(help="Task whose hand-written program to print.")]) -> None:
    """Print a task's hand-written oracle program for its reference scene (a program for com execute)."""
    from chain_of_modality.tasks import get_task
    from chain_of_modality.trials import robot_task

    side = robot_task(get_task(task))
    print(side.oracle(side.reference()), end="")


def _find_model(spec: str | None, base_url: str | None):
    """``--find-vlm``'s model as the sandbox's child rebuilds it, with the shared reply cache."""
    from chain_of_modality.trials import FindModel

    return None if spec is None else FindModel(spec, base_url, str(_default_cache()))


def _trial_progress(total: int):
    """A progress bar over trials and the callback that advances it, one line per finished trial."""
    from rich.progress import Progress

    progress = Progress(console=_err, transient=True)
    bar = progress.add_task("trials", total=total)

    def advance(result) -> None:
        mark = "ok  " if result.success else "FAIL"
        progress.console.print(f"trial {result.index}: {mark} {result.detail}", markup=False)
        progress.advance(bar)

    return progress, advance


@app.command()
def execute(
    program: Annotated[Path, typer.Argument(help="The robot program (Python importing only from skills).")],
    task: Annotated[str, typer.Option("--task", help="Task whose scene the program runs in.")],
    robot: Annotated[str, typer.Option("--robot", help="Robot to run on.")] = "aloha",
    trials: Annotated[int, typer.Option("--trials", min=1, help="Randomised scenes to run in.")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the scenes' randomisation.")] = 0,
    unseen: Annotated[bool, typer.Option("--unseen", help="Objects never seen in a demonstration.")] = False,
    video: Annotated[Path | None, typer.Option("--video", help="Film the first trial to this .mp4.")] = None,
    find_vlm: FindVlmOption = None,
    base_url: Annotated[str | None, typer.Option("--base-url", help="Server of --find-vlm's model.")] = None,
    as_json: JsonLastOption = False,
) -> None:
    """Run a program in randomised scenes of a task (in a sandbox) and print success per trial."""
    from chain_of_modality.tasks import get_task
    from chain_of_modality.trials import execute as run

    source = program.read_text(encoding="utf-8")
    progress, advance = _trial_progress(trials)
    with progress:
        report = run(
            source,
            get_task(task),
            trials,
            seed,
            robot,
            unseen,
            video=video,
            progress=advance,
            find_model=_find_model(find_vlm, base_url),
        )
    if as_json:
        print(json.dumps(report.to_json()))
        return
    _out.print(f"{report.successes}/{trials} trials succeeded ({task} on {robot})")


@app.command()
def run(
    demo: Annotated[Path, typer.Argument(help="Demo folder to learn from.")],
    task: Annotated[
        str | None,
        typer.Option("--task", help="Scene to run in (default: the task in the demo's synth.json)."),
    ] = None,
    vlm: VlmOption = "builtin",
    base_url: BaseUrlOption = None,
    robot: Annotated[str, typer.Option("--robot", help="Robot to run on.")] = "aloha",
    trials: Annotated[int, typer.Option("--trials", min=1, help="Randomised scenes to run in.")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the scenes' randomisation.")] = 0,
    unseen: Annotated[bool, typer.Option("--unseen", help="Objects never seen in a demonstration.")] = False,
    out: Annotated[
        Path | None, typer.Option("--out", help="Result folder: plan, program, outcome, video.")
    ] = None,
    find_vlm: FindVlmOption = None,
    no_cache: NoCacheOption = False,
    timeout: TimeoutOption = 120.0,
    as_json: JsonLastOption = False,
) -> None:
    """Learn a program from one demonstration and run it on the robot: analyse, write code, execute."""
    from chain_of_modality.pipeline import analyse_demo, program_for, run_demo

    backend = "builtin" if vlm == "builtin" else _make_backend(vlm, base_url, no_cache, None, timeout, 4)

    def analyse(path: Path):
        with _err.status(f"analysing {path} with {vlm}"):
            return analyse_demo(path, backend)

    progress, advance = _trial_progress(trials)
    with progress:
        result = run_demo(
            demo,
            task=task,
            analyse=analyse,
            write_program=lambda plan, stages: program_for(plan, stages, backend),
            trials=trials,
            seed=seed,
            robot=robot,
            unseen=unseen,
            out=out,
            progress=advance,
            find_model=_find_model(find_vlm, base_url),
        )
    if as_json:
        print(json.dumps(result.to_json()))
        return
    for stage, text in result.stages.items():
        _out.print(f"[bold]== {stage} ==[/bold]")
        _out.print(text, markup=False)
    _out.print("[bold]== plan ==[/bold]")
    _out.print(result.plan.to_text(), markup=False)
    _out.print("[bold]== program ==[/bold]")
    _out.print(result.program, markup=False)
    _out.print(f"{result.report.successes}/{trials} trials succeeded")
    if out is not None:
        _err.print(f"wrote {out}/")


@app.command()
def report(
    run_dir: Annotated[Path, typer.Argument(help="A com run --out folder, or a com bench run folder.")],
    out: Annotated[
        Path | None, typer.Option("-o", "--out", help="Where to write (default: RUN_DIR/report.html).")
    ] = None,
) -> None:
    """Write one self-contained HTML page of a run (demo, analyses, plan, program, robot) or a benchmark."""
    from chain_of_modality.report import write_bench_report, write_run_report

    write = write_bench_report if (run_dir / "run.json").is_file() else write_run_report
    with _err.status(f"writing the report of {run_dir}"):
        path = write(run_dir, out)
    _out.print(f"wrote {path}")


bench = typer.Typer(
    help="The paper's experiments: resumable benchmark runs that print its tables.", no_args_is_help=True
)
app.add_typer(bench, name="bench")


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
    vlm: VlmOption = "builtin",
    base_url: BaseUrlOption = None,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed of each task's first demo; demo i uses seed + i.")
    ] = 0,
    noise: Annotated[Noise, typer.Option("--noise", help="Sensor noise of the demos.")] = Noise.medium,
    workers: WorkersOption = 1,
    executor: ExecutorOption = "local",
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Run folder; rerun with it to resume (default: bench-runs/analysis-VLM)."),
    ] = None,
    as_json: JsonLastOption = False,
) -> None:
    """Table I: plan accuracy/similarity of each strategy and modality set on N synthetic demos a task."""
    from chain_of_modality.bench.analysis import (
        AnalysisBench,
        caption,
        default_tasks,
        run_analysis_bench,
        table_sections,
    )

    spec = AnalysisBench(
        tasks=default_tasks() if tasks.strip() == "all" else _names(tasks),
        strategies=_names(strategies),
        modality_sets=_names(modalities),
        n=n,
        repeats=repeats,
        vlm=vlm,
        base_url=base_url,
        seed=seed,
        noise=noise.value,
        cache_path=None if vlm == "builtin" else str(_default_cache()),
    )
    if spec.builtin:
        _err.print(
            "builtin: one deterministic reasoner whatever the strategy, so the strategy axis and the "
            "repeats collapse: running the modality rows once each"
        )
    run_dir = out or _bench_dir("analysis", vlm)
    rows = _run_bench(
        lambda pool, progress: run_analysis_bench(spec, run_dir, pool, progress=progress),
        run_dir,
        executor,
        workers,
    )
    _print_bench(caption(spec), table_sections(spec, rows), run_dir, rows, as_json)


@bench.command("robot")
def bench_robot(
    tasks: Annotated[
        str, typer.Option("--tasks", help="all (every task with robot trials), or names.")
    ] = "all",
    robots: Annotated[
        str, typer.Option("--robots", help="Robots (comma-separated): aloha, kuka.")
    ] = "aloha,kuka",
    trials: Annotated[
        int, typer.Option("--trials", min=1, help="Trial scenes a task, robot and program.")
    ] = 20,
    vlm: VlmOption = "builtin",
    base_url: BaseUrlOption = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the demonstrations and the trial scenes.")] = 0,
    noise: Annotated[
        Noise, typer.Option("--noise", help="Sensor noise of the demonstrations.")
    ] = Noise.medium,
    workers: WorkersOption = 1,
    executor: ExecutorOption = "local",
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Run folder; rerun with it to resume (default: bench-runs/robot-VLM)."),
    ] = None,
    as_json: JsonLastOption = False,
) -> None:
    """Table II: robot success of the learned programs beside the hand-written oracles, per task and robot."""
    from chain_of_modality.bench.robot import (
        RobotBench,
        caption,
        default_tasks,
        run_robot_bench,
        table_sections,
    )

    spec = RobotBench(
        tasks=default_tasks() if tasks.strip() == "all" else _names(tasks),
        robots=_names(robots),
        trials=trials,
        vlm=vlm,
        base_url=base_url,
        seed=seed,
        noise=noise.value,
        cache_path=None if vlm == "builtin" else str(_default_cache()),
    )
    run_dir = out or _bench_dir("robot", vlm)
    rows = _run_bench(
        lambda pool, progress: run_robot_bench(spec, run_dir, pool, progress=progress),
        run_dir,
        executor,
        workers,
    )
    _print_bench(caption(spec), table_sections(spec, rows), run_dir, rows, as_json)


def _names(text: str) -> tuple[str, ...]:
    """Comma-separated names, stripped, each once, in order."""
    return tuple(dict.fromkeys(name.strip() for name in text.split(",") if name.strip()))


def _bench_dir(kind: str, vlm: str) -> Path:
    """The default run folder of a benchmark: ``bench-runs/KIND-VLM``."""
    return Path("bench-runs") / f"{kind}-{vlm.replace(':', '-').replace('/', '-')}"


def _run_bench(run, run_dir: Path, executor: str, workers: int):
    """Run a benchmark with a progress bar over its units; Ctrl-C keeps what is done, says how to resume."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from chain_of_modality.bench.executor import make_executor

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    try:
        with (
            make_executor(executor, workers) as pool,
            Progress(*columns, console=_err, transient=True) as bar,
        ):
            units = bar.add_task(f"units of {run_dir}", total=None)
            return run(pool, lambda done, total: bar.update(units, completed=done, total=total))
    except KeyboardInterrupt:
        _err.print(
            f"interrupted: finished units are kept in {run_dir}/results.jsonl; "
            "rerun the same command to resume"
        )
        # Not typer.Exit: main() runs click non-standalone, which returns an Exit's code instead of exiting.
        raise SystemExit(130) from None


def _print_bench(caption: str, sections, run_dir: Path, rows, as_json: bool) -> None:
    """The table on the console (stderr with --json), where the files went, and the JSON rows."""
    from chain_of_modality.bench.tables import terminal_tables

    console = _err if as_json else _out
    console.print(caption, markup=False)
    if not console.is_terminal:  # a file or a pipe gets the whole table, unfolded
        console = Console(file=console.file, width=_FILE_WIDTH, highlight=False)
    for table in terminal_tables(sections):
        console.print(table)
    _err.print(f"wrote {run_dir}/results.json, table.md and plots/")
    if as_json:
        print(json.dumps({"rows": [row.to_json() for row in rows]}))


def _force_of_file(path: Path, kind: str, *, fps: float, channels: int | None, rate: float | None):
    """Read one raw recording and compute its force signal on a clock of ``fps`` frames a second."""
    if kind == "emg":
        from chain_of_modality.demo.emg import read_emg_csv
        from chain_of_modality.signals.force import emg_force

        emg = read_emg_csv(path, channels=channels, rate=rate)
        return emg_force(emg.samples, emg.rate, fps)
    from chain_of_modality.media.audio import read_audio
    from chain_of_modality.signals.force import audio_force

    audio = read_audio(path)
    return audio_force(audio.samples, audio.rate, fps)


def main() -> None:
    """Entry point of the ``com`` script: user errors become one line and exit code 2."""
    # MuJoCo picks its OpenGL backend when first imported: headless EGL (Mesa) unless the user chose one.
    os.environ.setdefault("MUJOCO_GL", "egl")
    warnings.simplefilter("default")
    warnings.showwarning = _show_warning
    try:
        code = app(standalone_mode=False)  # a typer.Exit(code) inside a command comes back as its code
    except ChainOfModalityError as error:
        _err.print(f"error: {error}", markup=False)
        sys.exit(2)
    except typer.Exit as done:
        sys.exit(done.exit_code)
    except typer.Abort:
        _err.print("aborted")
        sys.exit(130)
    except typer.TyperException as error:  # usage errors: bad options, missing arguments
        error.show()
        sys.exit(getattr(error, "exit_code", 2))
    sys.exit(code if isinstance(code, int) else 0)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings are one line on stderr, without the source location noise."""
    _err.print(f"warning: {message}", markup=False)


if __name__ == "__main__":
    main()
