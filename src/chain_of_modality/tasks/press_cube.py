"""Pressing cubes: press two to four coloured cubes in a given order, each with its own force.

Description:
    Soft cubes of different colours stand on the table. The person presses the top of each, in
    order, with the fingertips, as hard as that cube asks for: lightly, moderately or firmly.

Objects:
    ``red_cube``, ``green_cube``, ``blue_cube``, ``yellow_cube`` (the variation's subset), each on
    a sprung slide joint ``<name>_press`` that gives under the press.

Success:
    Every cube is pressed, in order, with the force of its tier.

Demonstration:
    The pressing hand moves above a cube, pushes its fingertips down into it, holds, lets go and
    moves on. One hand presses every cube, the one wearing the armband: the armband measures only
    its own arm, so the force of a press by the other hand would be in no recording (the override
    ``arm=nearest`` gives such demos: each cube pressed by the hand on its side).

Control parameters:
    the order of the cubes, the force of each press, the hand of each press.

Version history:
    v1: first version.
    v2: one hand presses every cube by default (v1: the hand on the cube's side in 70 % of demos).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import Arm
from chain_of_modality.robot.contact import PRESS_NEWTONS
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.sim import scene
from chain_of_modality.sim.choreography import Pose, Script, force_in_tier
from chain_of_modality.sim.demonstrator import mirror
from chain_of_modality.sim.performance import EFFORT_TIERS, Performance
from chain_of_modality.sim.scene import Distractor
from chain_of_modality.tasks.base import (
    Outcome,
    Override,
    Variation,
    VariationError,
    choose_int,
    choose_str,
    module_task,
    skill_program,
)
from chain_of_modality.tiers import force_tier

CUBE_COLOURS = {
    "red": (0.85, 0.15, 0.12, 1.0),
    "green": (0.2, 0.65, 0.25, 1.0),
    "blue": (0.15, 0.3, 0.85, 1.0),
    "yellow": (0.95, 0.82, 0.15, 1.0),
}
"""Cube colour name -> RGBA; a cube is named ``<colour>_cube``."""

ARM_MODES = ("right", "left", "nearest")
"""Which hand presses: always one, or the one on the cube's side."""

CUBE_SIZE = 0.05
"""Edge of a cube [m]."""

_PRESS_TRAVEL = 0.012  # [m] a cube's give
_MAX_DEPTH = 0.008  # [m] the dip under a full-force press
_STIFFNESS = 1500.0  # [N/m]: a 14 N press, the firmest, sinks a cube by 9 mm of its 12 mm give
# Contacts are soft in proportion to the moving mass: on a bare 30 g cube the fingertips sink into
# it by millimetres, as far as the spring gives. The slide's reflected inertia makes the contact firm.
_ARMATURE = 0.5  # [kg]
_FOOTPRINT = 0.05  # [m] placement radius of a cube
_HOVER = 0.05  # [m] fingertips above the cube between presses


@dataclass(frozen=True, kw_only=True)
class PressCubeVariation(Variation):
    """One cube-pressing scene.

    Attributes:
        cubes: colour names in the order they are pressed.
        forces: the press force of each [0-100].
        arms: the arm pressing each.
        positions: (x, y) of each cube [m].
        distractors: task-irrelevant objects.
    """

    cubes: tuple[str, ...]
    forces: tuple[float, ...]
    arms: tuple[Arm, ...]
    positions: tuple[tuple[float, float], ...]
    distractors: tuple[Distractor, ...] = ()


def sample_variation(
    rng: np.random.Generator, *, cubes: int | None = None, arm: str | None = None
) -> PressCubeVariation:
    """A random set of cubes, order, forces and hands.

    Args:
        rng: random source.
        cubes: how many cubes, 2-4.
        arm: ``"right"``, ``"left"`` or ``"nearest"``.

    Raises:
        VariationError: an override is out of range.
    """
    n = choose_int("cubes", cubes, 2, len(CUBE_COLOURS), rng)
    mode = (
        choose_str("arm", arm, ARM_MODES, rng) if arm is not None else ("right", "left")[int(rng.integers(2))]
    )
    names = list(CUBE_COLOURS)
    colours = tuple(names[i] for i in rng.choice(len(names), size=n, replace=False))
    # Tiers as different as they can be: each tier once before any repeats.
    tiers = [list(EFFORT_TIERS)[i % 3] for i in rng.permutation(max(n, 3))][:n]
    positions = scene.sample_positions(rng, [_FOOTPRINT] * n, ((-0.2, 0.2), (0.42, 0.66)), gap=0.04)
    arms = tuple(mode if mode != "nearest" else ("left" if x < 0 else "right") for x, _ in positions)
    return PressCubeVariation(
        cubes=colours,
        forces=tuple(force_in_tier(rng, tier) for tier in tiers),
        arms=arms,  # type: ignore[arg-type]
        positions=tuple((round(x, 4), round(y, 4)) for x, y in positions),
        distractors=scene.sample_distractors(rng, [(x, y, _FOOTPRINT + 0.04) for x, y in positions]),
    )


def add_objects(spec: mujoco.MjSpec, variation: PressCubeVariation) -> None:
    """Add the cubes, each on its sprung slide (and the distractors)."""
    half = CUBE_SIZE / 2
    for colour, (x, y) in zip(variation.cubes, variation.positions, strict=True):
        name = f"{colour}_cube"
        base = spec.worldbody.add_body(name=f"{name}_base", pos=[x, y, scene.TABLE_TOP_Z])
        base.add_geom(
            name=f"{name}_base",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half + 0.006, half + 0.006, 0.004],
            pos=[0, 0, 0.004],
            rgba=[0.25, 0.25, 0.27, 1],
            mass=0.1,
        )
        cube = base.add_body(name=name, pos=[0, 0, 0.008 + half])
        cube.add_joint(
            name=f"{name}_press",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, 0, 1],
            range=[-_PRESS_TRAVEL, 0],
            stiffness=_STIFFNESS,
            damping=8.0,
            armature=_ARMATURE,
        )
        cube.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half, half, half],
            rgba=list(CUBE_COLOURS[colour]),
            mass=0.03,
        )
        cube.add_site(name=f"{name}_top", pos=[0, 0, half], size=[0.005, 0, 0])
        # The cube rests on its base's top: only the spring may hold it up, or it could not sink.
        spec.add_exclude(bodyname1=f"{name}_base", bodyname2=name)
    scene.add_distractors(spec, variation.distractors)


def ground_truth_plan(variation: PressCubeVariation) -> TaskPlan:
    """One Press per cube, in order, by its arm, with its force."""
    return TaskPlan(
        steps=tuple(
            Step(skill="Press", arm=arm, object=f"{colour}_cube", force=force)
            for colour, force, arm in zip(variation.cubes, variation.forces, variation.arms, strict=True)
        )
    )


def perform(variation: PressCubeVariation, rng: np.random.Generator) -> Performance:
    """A person pressing the cubes in order."""
    plan = ground_truth_plan(variation)
    script = Script(rng)
    top = 0.008 + CUBE_SIZE
    for index, (step, (x, y)) in enumerate(zip(plan.steps, variation.positions, strict=True)):
        side = step.arm
        s = mirror(side)
        depth = _MAX_DEPTH * step.force / 100.0
        touch = Pose(
            point=(x, y - 0.005, top),
            euler=(math.pi / 2 + s * 0.3, 0.95, 0.0),
            gap=0.035,
            anchor="middle_tip",
        )
        script.reach(side, touch.moved(dz=_HOVER), lift=0.03)
        script.ready_to_contract(side, audible=True)
        start, contact = script.move(side, touch, 0.3)
        hold = script.duration(0.45 + 0.3 * step.force / 100.0)
        _, pressed = script.move(side, touch.moved(dz=-depth), 0.15)
        script.wait(hold)
        release, _ = script.move(side, touch, 0.15)
        _, lifted = script.move(side, touch.moved(dz=_HOVER), 0.25)
        joint = f"{step.object}_press"
        for time, value in ((contact, 0.0), (pressed, -depth), (release, -depth), (release + 0.15, 0.0)):
            script.joint(joint, time, value)
        script.contraction(side, contact - 0.05, release + 0.15, step.force)
        script.sound(contact, "impact", step.force, 0.0, "foam")
        script.span(index, start, release + 0.15)
        script.pause()
    return script.finish(plan)


_REFERENCE_SEED = 11
_REACH_X = {"left": (-0.17, 0.02), "right": (-0.02, 0.17)}  # [m] cube centres an arm presses pointing down
_TRIAL_Y = (0.42, 0.64)  # [m]
_LAYOUT_TRIES = 1000  # four cubes in one arm's reach fit in ~1.5 % of random draws
_PRESSED = 0.001  # [m] a cube this far down is being pressed
_RELEASED = 0.0005  # [m] ...and the press is over when it is back within this
_PRESSED_BY = 0.3  # [N] a cube sunk past _PRESSED counts as pressed only while something pushes it


def reference() -> PressCubeVariation:
    """Three cubes, light, medium and firm, each pressed by the hand on its side."""
    rng = np.random.default_rng(_REFERENCE_SEED)
    return trial_variation(sample_variation(rng, cubes=3, arm="nearest"), rng, False)


def trial_variation(
    variation: PressCubeVariation, rng: np.random.Generator, unseen: bool, robot: str = DEFAULT_ROBOT
) -> PressCubeVariation:
    """The same cubes, order, forces and hands; each cube placed anew where its arm of ``robot`` reaches.

    Raises:
        MissingArmError: the robot lacks an arm that presses.
    """
    del unseen  # the cubes have no unseen kinds
    model = get_robot(robot)
    model.require_arms(variation.arms, TASK.name)
    for _ in range(_LAYOUT_TRIES):
        positions = _place_by_arm(rng, variation.arms, model.base_discs)
        if positions is not None:
            break
    else:
        raise VariationError(f"cannot place cubes for the arms {variation.arms} apart within their reach")
    return PressCubeVariation(
        cubes=variation.cubes, forces=variation.forces, arms=variation.arms, positions=tuple(positions)
    )


def _place_by_arm(rng: np.random.Generator, arms, bases) -> list[tuple[float, float]] | None:
    """One cube after the other, each where its arm reaches, clear of ``bases``; None if one finds no room."""
    taken = list(bases)
    positions = []
    for arm in arms:
        try:
            ((x, y),) = scene.sample_positions(rng, [_FOOTPRINT], (_REACH_X[arm], _TRIAL_Y), taken, gap=0.04)
        except VariationError:
            return None
        taken.append((x, y, _FOOTPRINT))
        positions.append((round(x, 4), round(y, 4)))
    return positions


class PressJudge:
    """Records each press of a cube from its slide every physics step: which cube, peak force, time."""

    def __init__(self, variation: PressCubeVariation, sim) -> None:
        self._variation = variation
        self._sim = sim
        names = [f"{colour}_cube" for colour in variation.cubes]
        self._joints = [sim.model.joint(f"{name}_press").qposadr[0] for name in names]
        every = frozenset(range(sim.model.nbody))
        self._cubes = [(name, sim.subtree([name]), every - sim.subtree([name])) for name in names]
        self._open: dict[int, dict] = {}
        self.presses: list[dict] = []
        sim.observers.append(self)

    def __call__(self, sim) -> None:
        """Watch every cube's slide after one physics step."""
        for index, adr in enumerate(self._joints):
            depth = -float(sim.data.qpos[adr])
            press = self._open.get(index)
            if press is None and depth > _PRESSED:
                name, cube, rest = self._cubes[index]
                if sim.contact_force(cube, rest) < _PRESSED_BY:
                    continue  # the cube settling on its spring, touched by nothing: not a press
                press = self._open[index] = {
                    "cube": name,
                    "time": round(sim.time, 3),
                    "newtons": 0.0,
                    "depth_mm": 0.0,
                }
                self.presses.append(press)
            if press is None:
                continue
            name, cube, rest = self._cubes[index]
            press["newtons"] = max(press["newtons"], round(sim.contact_force(cube, rest), 2))
            press["depth_mm"] = max(press["depth_mm"], round(depth * 1000, 2))
            if depth < _RELEASED:
                del self._open[index]

    def outcome(self) -> Outcome:
        """Success: the variation's cubes pressed in order, each in its force's tier, nothing else."""
        low, high = PRESS_NEWTONS
        pressed = [(p["cube"], force_tier(100 * (p["newtons"] - low) / (high - low))) for p in self.presses]
        wanted = [
            (f"{c}_cube", force_tier(f))
            for c, f in zip(self._variation.cubes, self._variation.forces, strict=True)
        ]
        shown = ", ".join(f"{cube} {tier}" for cube, tier in pressed) or "nothing"
        needed = ", ".join(f"{cube} {tier}" for cube, tier in wanted)
        return Outcome(
            pressed == wanted,
            f"pressed {shown}; needed {needed}",
            {"presses": self.presses, "pressed": [c for c, _ in pressed], "tiers": [t for _, t in pressed]},
        )


def oracle(variation: PressCubeVariation) -> str:
    """One Press per cube, in order, by its hand, with its force."""
    presses = zip(variation.cubes, variation.forces, variation.arms, strict=True)
    return skill_program(
        "Press", (f"Press({arm!r}, '{colour}_cube', {force:g})" for colour, force, arm in presses)
    )


TASK = module_task(
    __name__,
    summary="press 2-4 coloured cubes in order, each with its own force (light, medium or firm)",
    tags=frozenset({"analysis", "robot"}),
    force_modality="emg",
    objects=tuple(f"{colour}_cube" for colour in CUBE_COLOURS),
    aliases={f"{c}_cube": (f"{c}_block", f"{c}_box", f"cube_{c}", f"{c}") for c in CUBE_COLOURS},
    overrides=(
        Override("cubes", int, "number of cubes 2-4"),
        Override("arm", str, "which hand presses: right, left or nearest (the one on the cube's side)"),
    ),
    variation_type=PressCubeVariation,
    judge=PressJudge,
)
