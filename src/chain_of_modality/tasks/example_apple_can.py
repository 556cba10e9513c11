"""The prompt example: pressing and rotating an apple and a can, objects of no test task.

Description:
    The task-irrelevant demonstration that every prompt shows as its one example: the person
    presses an apple, grasps a can from above and turns it on the table, lets go, and presses
    the can. It shows the primitive skills' signatures (a press, a grasp held through a twist,
    a release) with objects no test task uses.

Objects:
    ``apple`` (free joint ``apple_free``), ``can`` (free joint ``can_free``).

Success:
    Not a benchmark task: the demonstration is the point.

Demonstration:
    The pressing hand presses with the fingertips; the other hand grasps the can over its top,
    turns it and lets go; then the pressing hand presses the can's top.

Control parameters:
    the two press forces, the grip, the turn's direction and angle.

Version history:
    v1: first version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import TWIST_DIRECTIONS, Arm, TwistDirection
from chain_of_modality.sim import scene
from chain_of_modality.sim.choreography import Pose, Script, force_in_tier
from chain_of_modality.sim.demonstrator import mirror
from chain_of_modality.sim.performance import Performance
from chain_of_modality.sim.scene import Distractor
from chain_of_modality.tasks.base import Variation, module_task

APPLE_RADIUS = 0.038
"""[m]."""

CAN_RADIUS = 0.033
"""[m]."""

CAN_HEIGHT = 0.12
"""[m]."""

_APPLE_COLOURS = ((0.78, 0.1, 0.1, 1), (0.45, 0.7, 0.2, 1), (0.7, 0.2, 0.12, 1))
_LABEL_COLOURS = ((0.85, 0.1, 0.12, 1), (0.1, 0.3, 0.7, 1), (0.95, 0.75, 0.1, 1), (0.1, 0.55, 0.3, 1))
_METAL = [0.78, 0.78, 0.8, 1.0]


@dataclass(frozen=True, kw_only=True)
class AppleCanVariation(Variation):
    """One example scene.

    Attributes:
        apple_xy: [m].
        can_xy: [m].
        apple_rgba: apple colour.
        label_rgba: can label colour.
        press_arm: the arm pressing the apple and the can; the other turns the can.
        apple_force: press on the apple [0-100].
        grip_force: grip on the can [0-100].
        can_force: press on the can [0-100].
        direction: the can's turn, seen from above.
        angle: the turn [deg].
        distractors: task-irrelevant objects.
    """

    apple_xy: tuple[float, float]
    can_xy: tuple[float, float]
    apple_rgba: tuple[float, float, float, float]
    label_rgba: tuple[float, float, float, float]
    press_arm: Arm
    apple_force: float
    grip_force: float
    can_force: float
    direction: TwistDirection
    angle: float
    distractors: tuple[Distractor, ...] = ()

    @property
    def turn_arm(self) -> str:
        """The arm that turns the can."""
        return "left" if self.press_arm == "right" else "right"


def sample_variation(rng: np.random.Generator) -> AppleCanVariation:
    """A random example scene: the apple on the pressing hand's side, the can on the other."""
    press_arm = "right" if rng.random() < 0.7 else "left"
    s = mirror(press_arm)
    right_side, left_side = (0.04, 0.16), (-0.16, -0.04)
    (apple,) = scene.sample_positions(rng, [0.06], (right_side if s > 0 else left_side, (0.44, 0.58)))
    (can,) = scene.sample_positions(rng, [0.06], (left_side if s > 0 else right_side, (0.44, 0.58)))
    return AppleCanVariation(
        apple_xy=(round(apple[0], 4), round(apple[1], 4)),
        can_xy=(round(can[0], 4), round(can[1], 4)),
        apple_rgba=_APPLE_COLOURS[int(rng.integers(len(_APPLE_COLOURS)))],
        label_rgba=_LABEL_COLOURS[int(rng.integers(len(_LABEL_COLOURS)))],
        press_arm=press_arm,  # type: ignore[arg-type]
        apple_force=force_in_tier(rng, "light" if rng.random() < 0.5 else "medium"),
        grip_force=force_in_tier(rng, "firm"),
        can_force=force_in_tier(rng, "firm" if rng.random() < 0.5 else "medium"),
        direction=TWIST_DIRECTIONS[int(rng.integers(2))],
        angle=float(rng.choice([60, 90, 120])),
        distractors=scene.sample_distractors(rng, [(apple[0], apple[1], 0.1), (can[0], can[1], 0.1)]),
    )


def add_objects(spec: mujoco.MjSpec, variation: AppleCanVariation) -> None:
    """Add the apple and the can (and the distractors)."""
    ax, ay = variation.apple_xy
    apple = spec.worldbody.add_body(name="apple", pos=[ax, ay, APPLE_RADIUS * 0.92])
    apple.add_freejoint(name="apple_free")
    apple.add_geom(
        name="apple_flesh",
        type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        size=[APPLE_RADIUS, APPLE_RADIUS, APPLE_RADIUS * 0.92],
        rgba=list(variation.apple_rgba),
        mass=0.18,
    )
    stem = [0, 0, APPLE_RADIUS * 0.8, 0.004, 0, APPLE_RADIUS * 1.15]
    scene.add_capsule(apple, "apple_stem", stem, 0.0025, [0.35, 0.22, 0.1, 1], mass=0.001)
    apple.add_geom(
        name="apple_leaf",
        type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        size=[0.012, 0.005, 0.0012],
        pos=[0.011, 0, APPLE_RADIUS * 1.08],
        rgba=[0.25, 0.55, 0.15, 1],
        mass=0.0005,
    )

    cx, cy = variation.can_xy
    can = spec.worldbody.add_body(name="can", pos=[cx, cy, CAN_HEIGHT / 2])
    can.add_freejoint(name="can_free")
    cylinder = mujoco.mjtGeom.mjGEOM_CYLINDER
    can.add_geom(name="can_body", type=cylinder, size=[CAN_RADIUS, CAN_HEIGHT / 2, 0], rgba=_METAL, mass=0.35)
    can.add_geom(
        name="can_label",
        type=cylinder,
        size=[CAN_RADIUS + 0.0007, CAN_HEIGHT * 0.36, 0],
        rgba=list(variation.label_rgba),
        mass=0.001,
    )
    can.add_geom(
        name="can_stripe",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.004, 0.0012, CAN_HEIGHT * 0.3],
        pos=[CAN_RADIUS + 0.0006, 0, 0],
        rgba=[0.97, 0.97, 0.95, 1],
        mass=0.0001,
    )
    can.add_geom(
        name="can_tab",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.008, 0.004, 0.0008],
        pos=[CAN_RADIUS * 0.45, 0, CAN_HEIGHT / 2],
        rgba=[0.6, 0.6, 0.62, 1],
        mass=0.0001,
    )
    scene.add_distractors(spec, variation.distractors)


def ground_truth_plan(variation: AppleCanVariation) -> TaskPlan:
    """Press the apple, grasp and turn the can, let go, press the can."""
    press, turn = variation.press_arm, variation.turn_arm
    return TaskPlan(
        steps=(
            Step(skill="Press", arm=press, object="apple", force=variation.apple_force),
            Step(skill="Grasp", arm=turn, object="can", force=variation.grip_force),
            Step(skill="Twist", arm=turn, direction=variation.direction, angle=variation.angle),
            Step(skill="Release", arm=turn, object="can"),
            Step(skill="Press", arm=press, object="can", force=variation.can_force),
        )
    )


def perform(variation: AppleCanVariation, rng: np.random.Generator) -> Performance:
    """A person pressing the apple, turning the can and pressing it."""
    plan = ground_truth_plan(variation)
    press, turn = variation.press_arm, variation.turn_arm
    script = Script(rng)
    ax, ay = variation.apple_xy
    cx, cy = variation.can_xy
    sp, st = mirror(press), mirror(turn)
    press_euler = (math.pi / 2 + sp * 0.3, 0.95, 0.0)
    apple_top = Pose(
        point=(ax, ay - 0.01, 2 * APPLE_RADIUS * 0.92), euler=press_euler, gap=0.035, anchor="middle_tip"
    )
    can_top = Pose(point=(cx, cy - 0.008, CAN_HEIGHT), euler=press_euler, gap=0.035, anchor="middle_tip")
    sign = 1.0 if variation.direction == "counterclockwise" else -1.0
    angle = math.radians(variation.angle)
    grip = Pose(
        point=(cx, cy, CAN_HEIGHT - 0.012),
        euler=(math.pi / 2 + st * 0.35 - sign * angle / 2, 0.75, 0.0),
        gap=2 * CAN_RADIUS,
    )

    def press_step(index: int, top: Pose, material: str) -> None:
        step = plan.steps[index]
        script.reach(press, top.moved(dz=0.05), lift=0.04)
        script.ready_to_contract(press, audible=True)
        start, contact = script.move(press, top, 0.3)
        script.move(press, top.moved(dz=-0.003), 0.15)
        script.wait(0.45 + 0.3 * step.force / 100)
        release, _ = script.move(press, top, 0.15)
        script.move(press, top.moved(dz=0.05), 0.25)
        script.contraction(press, contact - 0.05, release + 0.15, step.force)
        script.sound(contact, "impact", step.force, 0.0, material)
        script.span(index, start, release + 0.15)

    press_step(0, apple_top, "fruit")
    script.go_rest(press, advance=False)
    script.pause()
    # The other hand grasps the can over its top, turns it on the table and lets go.
    script.reach(turn, grip.with_gap(2 * CAN_RADIUS + 0.025).moved(dz=0.02), lift=0.05)
    script.move(turn, grip.with_gap(2 * CAN_RADIUS + 0.025), 0.25)
    script.ready_to_contract(turn)
    start, grasped = script.move(turn, grip, 0.25)
    script.contraction(turn, start + 0.05, math.inf, variation.grip_force)
    script.span(1, start, grasped)
    t0, t1 = script.move(turn, grip.turned(dyaw=sign * angle), 0.35 + 0.3 * angle)
    script.sound(t0, "friction", variation.grip_force, t1 - t0, "metal")
    script.span(2, t0, t1)
    released, opened = script.move(turn, grip.turned(dyaw=sign * angle).with_gap(2 * CAN_RADIUS + 0.025), 0.2)
    script.extend_contraction(turn, released + 0.18)
    script.span(3, released, opened)
    script.attach("can_free", turn, grasped, released)
    script.move(turn, grip.turned(dyaw=sign * angle).with_gap(2 * CAN_RADIUS + 0.025).moved(dz=0.05), 0.3)
    script.go_rest(turn, advance=False)
    script.pause()
    press_step(4, can_top, "metal")
    return script.finish(plan)


TASK = module_task(
    __name__,
    summary="the prompts' example: press an apple, turn a can, press the can (no test task's objects)",
    tags=frozenset({"prompt_example"}),
    force_modality="emg",
    objects=("apple", "can"),
    aliases={"apple": ("fruit",), "can": ("tin_can", "soda_can", "drink_can", "cylinder")},
    overrides=(),
    variation_type=AppleCanVariation,
)
