"""``com run``: one demonstration to a robot's trials: analyse, write the program, execute, save.

The scene the robot works in is the task's; which task comes from ``--task`` or, for a synthetic
demo, from its ``synth.json``, whose variation also gives the trials their control parameters (the
scene the person worked in). ``synth.json`` is read here, after the reasoning stage is done with the
demo, and never by it.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.demo.manifest import SYNTH_FILE
from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.plan import TaskPlan, save_plan
from chain_of_modality.reasoning import BUILTIN
from chain_of_modality.robot.robots import DEFAULT_ROBOT
from chain_of_modality.tasks import Task, Variation, get_task
from chain_of_modality.trials import ExecutionReport, FindModel, TrialResult, execute


class NoTaskError(ChainOfModalityError):
    """``com run`` does not know which task's scene to run in; the message says how to name one."""


@dataclass(frozen=True)
class RunResult:
    """What ``com run`` produced.

    Attributes:
        plan: the plan the analysis found.
        stages: the analysis of each stage (``force``, ``hand``, ``image``...), as ``analysis.json`` keeps it.
        program: the robot program written for the plan.
        report: the program's trials.
        demo: the demo folder, absolute.
        task: the task whose scene the trials ran in.
    """

    plan: TaskPlan
    stages: dict[str, str]
    program: str
    report: ExecutionReport

    demo: str = ""
    task: str = ""

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` document of ``com run``."""
        return {
            "demo": self.demo,
            "task": self.task,
            "plan": self.plan.to_json()["steps"],
            "program": self.program,
            "trials": len(self.report.trials),
            "successes": self.report.successes,
            "per_trial": [trial.to_json() for trial in self.report.trials],
        }


def analyse_demo(path: Path, backend: Any = BUILTIN) -> tuple[TaskPlan, dict[str, str]]:
    """A demo folder's plan and stage analyses by Chain-of-Modality (the default configuration).

    ``backend`` is ``BUILTIN`` or a ``VLMBackend``.
    """
    from chain_of_modality.demo.folder import load_demo
    from chain_of_modality.reasoning import AnalysisConfig, analyze

    with load_demo(path) as demo:
        result = analyze(demo, backend, AnalysisConfig())
    return result.plan, dict(result.stages)


def program_for(plan: TaskPlan, stages: dict[str, str], backend: Any = BUILTIN) -> str:
    """The program for a plan: the built-in compiler, or a model given the plan, the analyses and the API."""
    if backend == BUILTIN:
        from chain_of_modality.codegen.compiler import compile_plan

        return compile_plan(plan)
    from chain_of_modality.codegen.model import generate_program

    return generate_program(plan, stages, backend).source


def demo_task(demo: Path, task: str | None) -> tuple[Task, Variation | None]:
    """The task to run in and, for a synthetic demo of that task, the demonstrated variation.

    Raises:
        NoTaskError: no ``--task`` and no ``synth.json``.
        DemoFormatError: the ``synth.json`` is not a synth record.
    """
    synth = demo / SYNTH_FILE
    from chain_of_modality.synth.generate import load_synth  # here: the synth stack costs ~0.5 s of imports

    provenance = load_synth(synth) if synth.is_file() else None
    if task is None:
        if provenance is None:
            raise NoTaskError(f"{demo} has no {SYNTH_FILE}: name the scene to run in with --task")
        task = provenance.task
    chosen = get_task(task)
    if provenance is not None and provenance.task == chosen.name:
        return chosen, chosen.variation_from_json(provenance.variation)
    return chosen, None


def run_demo(
    demo: Path,
    *,
    task: str | None = None,
    analyse: Callable[[Path], tuple[TaskPlan, dict[str, str]]],
    write_program: Callable[[TaskPlan, dict[str, str]], str],
    trials: int = 1,
    seed: int = 0,
    robot: str = DEFAULT_ROBOT,
    unseen: bool = False,
    out: Path | None = None,
    progress: Callable[[TrialResult], None] | None = None,
    find_model: FindModel | None = None,
) -> RunResult:
    """Analyse ``demo``, write its program, run it in ``trials`` scenes, save everything in ``out``.

    ``out`` receives ``plan.json``, ``analysis.json`` (the stages), ``program.py``, ``outcome.json``
    and ``robot.mp4`` (the first trial), each written as soon as it exists, so that a failure later
    loses nothing done before it.
    """
    chosen, demonstrated = demo_task(demo, task)
    plan, stages = analyse(demo)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        save_plan(plan, out / "plan.json")
        write_text_atomic(out / "analysis.json", json.dumps(stages, indent=2) + "\n")
    program = write_program(plan, stages)
    if out is not None:
        write_text_atomic(out / "program.py", program)
    report = execute(
        program,
        chosen,
        trials,
        seed,
        robot,
        unseen,
        demonstrated,
        None if out is None else out / "robot.mp4",
        progress=progress,
        find_model=find_model,
    )
    result = RunResult(plan, dict(stages), program, report, str(demo.resolve()), chosen.name)
    if out is not None:
        write_text_atomic(out / "outcome.json", json.dumps(result.to_json(), indent=2) + "\n")
    return result
