"""Commands on plans: ``score`` a plan, ``analyze`` a demo into one, ``codegen`` a program from one."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from chain_of_modality.cli.options import (
    BaseUrlOption,
    JsonLastOption,
    NoCacheOption,
    TimeoutOption,
    VlmOption,
    backend_for,
    fail,
    note_builtin_model_options,
    print_analysis,
    stderr,
    stdout,
)
from chain_of_modality.reasoning import BUILTIN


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
    stdout.print(report.summary(), markup=False)
    for line in report.diff_lines():
        stdout.print(line, markup=False)


def analyze(
    demo: Annotated[Path, typer.Argument(help="Demo folder to analyse.")],
    vlm: VlmOption = BUILTIN,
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
    note_builtin_model_options(
        vlm,
        strategy=strategy != "com",
        chain=chain != "multi",
        hints=hints,
        frames=frames != 8,
        frame_selection=frame_selection != "even",
        base_url=base_url is not None,
        no_cache=no_cache,
        record=record is not None,
        timeout=timeout != 120.0,
        max_retries=max_retries != 4,
    )
    backend = backend_for(vlm, base_url, no_cache, timeout, record=record, retries=max_retries)
    with load_demo(demo) as loaded, stderr.status(f"analysing {demo} with {vlm}"):
        result = analyze(loaded, backend, config)
    if out is not None:
        save_plan(result.plan, out)
    if as_json:
        print(json.dumps(result.to_json()))
    else:
        print_analysis(result.stages, result.plan.to_text())
        total = result.usage.total
        stderr.print(
            f"{total.calls} model calls, {total.tokens_in} tokens in, {total.tokens_out} out, "
            f"{total.cache_hits} cache hits; prompt {result.prompt_tokens} tokens"
        )
    if not result.plan.steps:
        fail(f"the analysis of {demo} found no step: the plan is empty")


def codegen(
    plan: Annotated[Path, typer.Argument(help="plan.json to write a robot program for.")],
    vlm: Annotated[
        str,
        typer.Option(
            "--vlm", help="builtin (the compiler), openai:MODEL, gemini:MODEL, anthropic:MODEL, replay:F."
        ),
    ] = BUILTIN,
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
    from chain_of_modality.codegen.errors import ProgramRejectedError
    from chain_of_modality.codegen.validate import validate_program
    from chain_of_modality.pipeline import program_for
    from chain_of_modality.plan import load_plan
    from chain_of_modality.robot.api import SKILL_NAMES

    note_builtin_model_options(
        vlm,
        analysis=analysis is not None,
        base_url=base_url is not None,
        no_cache=no_cache,
        timeout=timeout != 120.0,
    )
    loaded = load_plan(plan)
    stages = json.loads(analysis.read_text(encoding="utf-8")) if analysis is not None else {}
    backend = backend_for(vlm, base_url, no_cache, timeout)
    program = program_for(loaded, stages, backend)
    try:
        validate_program(program, SKILL_NAMES)
    except ProgramRejectedError as refused:  # the program is the job's product, not the user's input
        fail(f"the program written for {plan} breaks a rule: {refused}")
    if out is None:
        print(program, end="")
    else:
        write_text_atomic(out, program)
        stderr.print(f"wrote {out}")
