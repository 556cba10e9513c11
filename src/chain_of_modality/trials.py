"""Robot trials: a program run on a robot in a task's scene, judged by the task's physics.

``make_trial`` is what the sandbox's child process calls to get the skills a program may use
(``codegen.sandbox.run_program``'s factory); ``run_trials`` runs one program in N randomised
scenes. Nothing here knows a task or a robot by name: both come from their registries.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.robot.api import SKILL_NAMES, SkillAPI
from chain_of_modality.robot.perception import BoxSource
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.robot.sim import Simulation
from chain_of_modality.robot.video import TrialVideo
from chain_of_modality.robot.world import Robot
from chain_of_modality.sim.scene import table_spec
from chain_of_modality.tasks import Task, Variation, get_task

_ZNEAR = 0.005  # near clipping plane, a share of the scene's extent (~7 m): 3 cm, so cameras see the table

_SHADOW_SIZE = 1024  # [px] gym-aloha's 4096 shadow map makes a video frame 3x slower to render

FACTORY = f"{__name__}:make_trial"
"""Import path of the sandbox factory of robot trials."""

CALLS_PER_STEP = 4
"""Skill calls a trial allows for each step of the task's plan (a model's program may ``Find`` and
``Move_to`` before each step), plus ``CALLS_MARGIN``."""
CALLS_MARGIN = 20
SIM_SECONDS_PER_STEP = 20.0
"""[s] simulated time a trial allows for each step of the task's plan (the oracles use 1-2 s a
step), plus ``SIM_SECONDS_MARGIN``."""
SIM_SECONDS_MARGIN = 60.0
CUT_SHORT = ("budget", "compute", "timeout", "memory", "syscall", "crash")
"""Stop reasons of a program that a limit or the sandbox cut short (``com execute`` exits 1)."""


class NotARobotTaskError(ChainOfModalityError):
    """The task has no robot side (no success check, no oracle); the message lists those that do."""


def robot_task(task: Task):
    """The task's robot side.

    Raises:
        NotARobotTaskError: the task has none.
    """
    if task.robot is None:
        from chain_of_modality.tasks import TASKS

        valid = ", ".join(sorted(name for name, t in TASKS.items() if t.robot is not None))
        raise NotARobotTaskError(f"task {task.name!r} has no robot trials; tasks with them: {valid}")
    return task.robot


def build_robot(
    task: Task, variation: Variation, robot: str = DEFAULT_ROBOT, box_source: BoxSource | None = None
) -> Robot:
    """The task's scene for ``variation`` with the robot in it, arms at home.

    ``box_source`` gives ``Find`` its boxes (None: the simulator's segmentation).
    """
    model = get_robot(robot)
    spec = table_spec()
    task.add_objects(spec, variation)
    bodies = model.attach(spec)
    spec.visual.map.znear = _ZNEAR
    spec.visual.quality.shadowsize = _SHADOW_SIZE
    sim = Simulation.from_spec(spec)
    sim.reset_home(model.arms.values())
    objects = {name: task.aliases.get(name, ()) for name in task.objects}
    return Robot(sim, model.arms, objects, bodies, box_source)


@dataclass
class Trial:
    """One trial in the sandbox's child: the skills for the program, the judge watching them.

    Attributes:
        robot: the robot in the scene.
        judge: the task's success check.
        video: the recorder, when a video was asked for.
        video_path: where the video goes.
    """

    robot: Robot
    judge: Any
    video: TrialVideo | None = None
    video_path: str | None = None

    def namespace(self) -> dict[str, Callable[..., object]]:
        """The skills a program may import."""
        return SkillAPI(self.robot).namespace()

    def clock(self) -> float:
        """Simulated seconds so far, for the sandbox's budget of simulated time."""
        return self.robot.sim.time

    def finish(self, error: str | None) -> dict[str, Any]:
        """The outcome (even after an error: what the physics did until then), video written."""
        outcome = self.judge.outcome().to_json()
        if error is not None:
            outcome["success"] = False
            outcome["detail"] = f"{outcome['detail']}; the program stopped: {error}"
        if self.video is not None and self.video_path is not None:
            outcome["video_frames"] = self.video.save(self.video_path)
        outcome["sim_seconds"] = round(self.robot.sim.time, 3)
        outcome["real_time_factor"] = round(self.robot.sim.real_time_factor, 1)
        self.robot.close()
        return outcome


@dataclass(frozen=True)
class FindModel:
    """A model that gives ``Find`` its boxes (``--find-vlm``), as the child process rebuilds it."""

    spec: str
    base_url: str | None = None
    cache_path: str | None = None

    def box_source(self) -> BoxSource:
        """The backend, keys from the environment, wrapped as a ``BoxSource``."""
        from chain_of_modality.robot.find_vlm import ModelBoxes
        from chain_of_modality.vlm import make_backend

        backend = make_backend(self.spec, base_url=self.base_url, cache_path=self.cache_path, env=os.environ)
        return ModelBoxes(backend)


def make_trial(
    task: str,
    variation: Mapping[str, Any],
    robot: str = DEFAULT_ROBOT,
    video: str | None = None,
    find_model: Mapping[str, Any] | None = None,
) -> Trial:
    """Build one trial (the sandbox factory): scene, robot, judge, optional video recorder."""
    chosen = get_task(task)
    side = robot_task(chosen)
    scene = chosen.variation_from_json(variation)
    boxes = FindModel(**find_model).box_source() if find_model else None
    built = build_robot(chosen, scene, robot, boxes)
    judge = side.judge(scene, built.sim)
    recorder = TrialVideo(built.sim) if video else None
    return Trial(built, judge, recorder, video)


@dataclass(frozen=True)
class TrialResult:
    """One trial of a program: its scene, whether it succeeded, what stopped it."""

    index: int
    variation: dict[str, Any]
    success: bool
    detail: str
    stopped: str | None = None
    message: str | None = None
    calls: int = 0
    measures: dict[str, Any] = field(default_factory=dict)
    sim_seconds: float | None = None
    real_time_factor: float | None = None
    log: str = ""
    seconds: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types; ``log`` is what the program printed (escaped, bounded)."""
        return {
            "trial": self.index,
            "success": self.success,
            "detail": self.detail,
            "stopped": self.stopped,
            "message": self.message,
            "calls": self.calls,
            "measures": self.measures,
            "sim_seconds": self.sim_seconds,
            "real_time_factor": self.real_time_factor,
            "seconds": round(self.seconds, 2),
            "log": self.log,
            "variation": self.variation,
        }


def trial_variations(
    task: Task,
    trials: int,
    seed: int,
    unseen: bool,
    base: Variation | None = None,
    robot: str = DEFAULT_ROBOT,
) -> list[Variation]:
    """The scenes of ``trials`` randomised trials, drawn from ``seed``, laid out for ``robot``.

    Each keeps ``base``'s control parameters (default: the task's reference demonstration) with a
    fresh draw of everything the paper randomises.

    Raises:
        MissingArmError: the robot lacks an arm the task needs.
    """
    side = robot_task(task)
    base = side.reference() if base is None else base
    rngs = np.random.default_rng(seed).spawn(trials)
    return [side.trial_variation(base, rng, unseen, robot=robot) for rng in rngs]


def trial_limits(
    task: Task, variation: Variation, limits: Any = None, video: bool = False, find_model: bool = False
) -> Any:
    """The sandbox's limits for one trial: ``limits`` (default ``Limits()``) with the open budgets filled.

    Skill calls and simulated seconds left None come from the length of the task's plan; writes
    and the network stay allowed where the child needs them (a video; ``--find-vlm``'s model and
    reply cache).
    """
    from chain_of_modality.codegen.sandbox import Limits

    limits = limits or Limits()
    steps = len(task.ground_truth_plan(variation).steps)
    return dataclasses.replace(
        limits,
        skill_calls=CALLS_PER_STEP * steps + CALLS_MARGIN
        if limits.skill_calls is None
        else limits.skill_calls,
        sim_seconds=SIM_SECONDS_PER_STEP * steps + SIM_SECONDS_MARGIN
        if limits.sim_seconds is None
        else limits.sim_seconds,
        writes=limits.writes or video or find_model,
        network=limits.network or find_model,
    )


def run_trial(
    source: str,
    task: Task,
    variation: Variation,
    index: int = 0,
    robot: str = DEFAULT_ROBOT,
    video: str | Path | None = None,
    limits: Any = None,
    find_model: FindModel | None = None,
) -> TrialResult:
    """Run a program in one scene, in the sandbox, under :func:`trial_limits`.

    Raises:
        ProgramRejectedError: the program breaks a rule (nothing is run).
    """
    from chain_of_modality.codegen.sandbox import run_program

    result = run_program(
        source,
        FACTORY,
        {
            "task": task.name,
            "variation": variation.to_json(),
            "robot": robot,
            "video": str(video) if video else None,
            "find_model": None if find_model is None else dataclasses.asdict(find_model),
        },
        SKILL_NAMES,
        trial_limits(task, variation, limits, video is not None, find_model is not None),
    )
    outcome = result.outcome or {}
    success = bool(outcome.get("success")) and result.completed
    detail = outcome.get("detail") or (result.message or "the trial did not finish")
    return TrialResult(
        index,
        variation.to_json(),
        success,
        detail,
        result.stopped,
        result.message,
        len(result.calls),
        dict(outcome.get("measures", {})),
        outcome.get("sim_seconds"),
        outcome.get("real_time_factor"),
        result.log,
        result.seconds,
    )


@dataclass(frozen=True)
class ExecutionReport:
    """A program's trials on one robot in one task."""

    task: str
    robot: str
    trials: tuple[TrialResult, ...]

    @property
    def successes(self) -> int:
        """Trials that succeeded."""
        return sum(trial.success for trial in self.trials)

    @property
    def cut_short(self) -> bool:
        """Whether a limit or the sandbox stopped the program in some trial (see ``CUT_SHORT``)."""
        return any(trial.stopped in CUT_SHORT for trial in self.trials)

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` document of ``com execute``."""
        return {
            "task": self.task,
            "robot": self.robot,
            "trials": len(self.trials),
            "successes": self.successes,
            "per_trial": [trial.to_json() for trial in self.trials],
        }


def execute(
    source: str,
    task: Task,
    trials: int = 1,
    seed: int = 0,
    robot: str = DEFAULT_ROBOT,
    unseen: bool = False,
    base: Variation | None = None,
    video: str | Path | None = None,
    limits: Any = None,
    progress: Callable[[TrialResult], None] | None = None,
    find_model: FindModel | None = None,
) -> ExecutionReport:
    """Run ``source`` in ``trials`` randomised scenes of ``task`` (see :func:`trial_variations`).

    ``video`` films the first trial. The program is validated once before any scene is built.

    Raises:
        ProgramRejectedError: the program breaks a rule (nothing is run).
        NotARobotTaskError: the task has no robot trials.
    """
    from chain_of_modality.codegen.validate import validate_program

    validate_program(source, SKILL_NAMES)
    get_robot(robot)
    results = []
    for index, variation in enumerate(trial_variations(task, trials, seed, unseen, base, robot)):
        film = video if index == 0 else None
        result = run_trial(source, task, variation, index, robot, film, limits, find_model)
        results.append(result)
        if progress is not None:
            progress(result)
    return ExecutionReport(task.name, robot, tuple(results))
