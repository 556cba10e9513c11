"""Commands on the robot: print an ``oracle`` program, ``execute`` a program, ``run`` a demo end to end."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from chain_of_modality.cli.options import (
    BaseUrlOption,
    FindVlmOption,
    JsonLastOption,
    NoCacheOption,
    TimeoutOption,
    VlmOption,
    backend_for,
    default_cache,
    fail,
    note_builtin_model_options,
    note_no_effect,
    print_analysis,
    stderr,
    stdout,
)
from chain_of_modality.reasoning import BUILTIN
from chain_of_modality.robot.robots import DEFAULT_ROBOT

RobotOption = Annotated[str, typer.Option("--robot", help="Robot to run on.")]
TrialsOption = Annotated[int, typer.Option("--trials", min=1, help="Randomised scenes to run in.")]
SceneSeedOption = Annotated[int, typer.Option("--seed", help="Seed of the scenes' randomisation.")]
UnseenOption = Annotated[bool, typer.Option("--unseen", help="Objects never seen in a demonstration.")]
ComputeOption = Annotated[
    float,
    typer.Option(
        "--compute-seconds", min=0.1, help="CPU seconds of the program's own Python (skills excluded)."
    ),
]
WallOption = Annotated[
    float, typer.Option("--wall-seconds", min=1, help="Wall-clock limit of one trial's sandbox.")
]
SkillCallsOption = Annotated[
    int | None,
    typer.Option("--skill-calls", min=0, help="Skill calls a trial allows (default: from the task's plan)."),
]
SimSecondsOption = Annotated[
    float | None,
    typer.Option(
        "--sim-seconds", min=0, help="Simulated seconds a trial allows (default: from the task's plan)."
    ),
]


def oracle(task: Annotated[str, typer.Argument(help="Task whose hand-written program to print.")]) -> None:
    """Print a task's hand-written oracle program for its reference scene (a program for com execute)."""
    from chain_of_modality.tasks import get_task
    from chain_of_modality.trials import robot_task

    side = robot_task(get_task(task))
    print(side.oracle(side.reference()), end="")


def _find_model(spec: str | None, base_url: str | None):
    """``--find-vlm``'s model as the sandbox's child rebuilds it, with the shared reply cache."""
    from chain_of_modality.trials import FindModel

    return None if spec is None else FindModel(spec, base_url, str(default_cache()))


def _trial_progress(total: int):
    """A progress bar over trials and the callback that advances it, one line per finished trial."""
    from rich.progress import Progress

    progress = Progress(console=stderr, transient=True)
    bar = progress.add_task("trials", total=total)

    def advance(result) -> None:
        mark = "ok  " if result.success else "FAIL"
        progress.console.print(f"trial {result.index}: {mark} {result.detail}", markup=False, highlight=False)
        for (
            line
        ) in result.log.splitlines():  # escaped by the sandbox: no control character reaches the terminal
            progress.console.print(f"  program printed | {line}", markup=False, highlight=False)
        progress.advance(bar)

    return progress, advance


def execute(
    program: Annotated[Path, typer.Argument(help="The robot program (Python importing only from skills).")],
    task: Annotated[str, typer.Option("--task", help="Task whose scene the program runs in.")],
    robot: RobotOption = DEFAULT_ROBOT,
    trials: TrialsOption = 1,
    seed: SceneSeedOption = 0,
    unseen: UnseenOption = False,
    video: Annotated[Path | None, typer.Option("--video", help="Film the first trial to this .mp4.")] = None,
    find_vlm: FindVlmOption = None,
    base_url: Annotated[str | None, typer.Option("--base-url", help="Server of --find-vlm's model.")] = None,
    compute_seconds: ComputeOption = 3.0,
    wall_seconds: WallOption = 600.0,
    skill_calls: SkillCallsOption = None,
    sim_seconds: SimSecondsOption = None,
    as_json: JsonLastOption = False,
) -> None:
    """Run a program in randomised scenes of a task (in a sandbox) and print success per trial.

    Exits 1 when a limit or the sandbox cut the program short in some trial.
    """
    from chain_of_modality.codegen.sandbox import Limits
    from chain_of_modality.codegen.validate import MAX_SOURCE_CHARS, program_text
    from chain_of_modality.tasks import get_task
    from chain_of_modality.trials import execute as run

    note_no_effect({"--base-url": base_url is not None and find_vlm is None}, "without --find-vlm")
    try:
        with program.open("rb") as file:
            source = program_text(file.read(4 * MAX_SOURCE_CHARS + 1))
    except OSError as error:
        raise typer.BadParameter(f"cannot read {program}: {error.strerror}", param_hint="PROGRAM") from None
    limits = Limits(
        wall_seconds=wall_seconds,
        compute_seconds=compute_seconds,
        skill_calls=skill_calls,
        sim_seconds=sim_seconds,
    )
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
            limits=limits,
            progress=advance,
            find_model=_find_model(find_vlm, base_url),
        )
    if as_json:
        print(json.dumps(report.to_json()))
    else:
        stdout.print(f"{report.successes}/{trials} trials succeeded ({task} on {robot})", markup=False)
    _fail_unless_every_trial_succeeded(report.successes, trials)


def _fail_unless_every_trial_succeeded(successes: int, trials: int) -> None:
    """Exit 1 when a trial failed: a script running ``com execute`` or ``com run`` can trust exit 0."""
    if successes < trials:
        fail(f"{trials - successes} of {trials} trials failed")


def run(
    demo: Annotated[Path, typer.Argument(help="Demo folder to learn from.")],
    task: Annotated[
        str | None,
        typer.Option("--task", help="Scene to run in (default: the task in the demo's synth.json)."),
    ] = None,
    vlm: VlmOption = BUILTIN,
    base_url: BaseUrlOption = None,
    robot: RobotOption = DEFAULT_ROBOT,
    trials: TrialsOption = 1,
    seed: SceneSeedOption = 0,
    unseen: UnseenOption = False,
    out: Annotated[
        Path | None, typer.Option("--out", help="Result folder: plan, program, outcome, video.")
    ] = None,
    find_vlm: FindVlmOption = None,
    no_cache: NoCacheOption = False,
    timeout: TimeoutOption = 120.0,
    as_json: JsonLastOption = False,
) -> None:
    """Learn a program from one demonstration and run it on the robot: analyse, write code, execute."""
    from chain_of_modality.codegen.errors import ProgramRejectedError
    from chain_of_modality.pipeline import analyse_demo, program_for, run_demo

    note_builtin_model_options(  # --base-url also serves --find-vlm's model
        vlm, base_url=base_url is not None and find_vlm is None, no_cache=no_cache, timeout=timeout != 120.0
    )
    backend = backend_for(vlm, base_url, no_cache, timeout)

    def analyse(path: Path):
        with stderr.status(f"analysing {path} with {vlm}"):
            return analyse_demo(path, backend)

    progress, advance = _trial_progress(trials)
    with progress:
        try:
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
        except ProgramRejectedError as refused:  # run's own program, not the user's input: a failed run
            fail(f"the program written for the plan breaks a rule: {refused}")
    if as_json:
        print(json.dumps(result.to_json()))
    else:
        print_analysis(result.stages, result.plan.to_text())
        stdout.print("[bold]== program ==[/bold]")
        stdout.print(result.program, markup=False)
        stdout.print(f"{result.report.successes}/{trials} trials succeeded")
        if out is not None:
            stderr.print(f"wrote {out}/")
    _fail_unless_every_trial_succeeded(result.report.successes, trials)
