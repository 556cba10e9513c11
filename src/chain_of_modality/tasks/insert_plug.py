"""Inserting a plug: grasp it lightly, turn it upright against a box, grasp firmly, push it in.

Description:
    A power plug lies on its side on the table, beside a power strip and a cardboard box. The
    person picks the plug up with a light grip, pushes it against the box so that it turns
    upright in the fingers, grips it firmly and inserts it into a socket of the strip.

Objects:
    ``plug`` (free joint ``plug_free``; prongs along its local -z), ``power_strip`` with four
    sockets (sites ``power_strip_socket_<k>``), ``box``.

Success:
    The plug's prongs are in the variation's socket, seated to the insertion depth.

Demonstration:
    The light grasp and the push against the box are one light contraction; the hand relaxes,
    then the firm grasp and the insertion are one firm contraction. The push is heard as a soft
    knock on cardboard, the insertion as a click.

Control parameters:
    the light grip and push force (in-hand reorientation needs a light grip), the firm grip and
    insertion force (the socket needs a firm push).

Version history:
    v1: first version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import ARMS
from chain_of_modality.synth.choreography import Pose, Script, force_in_tier
from chain_of_modality.synth.demonstrator import mirror
from chain_of_modality.synth.kinematics import axis_angle, euler_matrix
from chain_of_modality.synth.performance import Performance
from chain_of_modality.tasks import scene
from chain_of_modality.tasks.base import Override, Task, Variation, VariationError, task_name
from chain_of_modality.tasks.scene import Distractor

PLUG_HALF = (0.016, 0.012, 0.021)
"""Half extents of the plug's body [m] (x, y, z; the prongs leave its -z face)."""

PRONG_LENGTH = 0.016
"""[m]."""

INSERTION_DEPTH = 0.012
"""How far the prongs go into a socket when seated [m]."""

STRIP_HALF = (0.15, 0.03, 0.018)
"""Half extents of the power strip [m]."""

BOX_HALF = (0.06, 0.05, 0.05)
"""Half extents of the cardboard box [m]."""

SOCKETS = 4
"""Sockets along the strip."""

_PLUG_RGBA = ((0.95, 0.95, 0.93, 1), (0.1, 0.1, 0.1, 1))
_BRASS = [0.8, 0.65, 0.3, 1.0]
_CARDBOARD = [0.7, 0.52, 0.33, 1.0]
_PRONG_HALF = (0.0012, 0.004, PRONG_LENGTH / 2)
_PRONG_SPACING = 0.0095  # [m] half the distance between the two prongs


@dataclass(frozen=True, kw_only=True)
class InsertPlugVariation(Variation):
    """One plug-insertion scene.

    Attributes:
        arm: the arm that does it all.
        grasp_force: the light first grasp [0-100].
        push_force: the push against the box [0-100] (light, like the grasp).
        firm_force: the firm regrasp [0-100].
        insert_force: the insertion [0-100] (firm).
        socket: which socket, 0 at the strip's left end.
        plug_xy: plug position [m].
        plug_yaw: plug heading on the table [rad] (0: prongs pointing away from the person).
        plug_rgba: plug colour.
        strip_xy: strip position [m].
        box_xy: box position [m].
        distractors: task-irrelevant objects.
    """

    arm: Literal["left", "right"]
    grasp_force: float
    push_force: float
    firm_force: float
    insert_force: float
    socket: int
    plug_xy: tuple[float, float]
    plug_yaw: float
    plug_rgba: tuple[float, float, float, float]
    strip_xy: tuple[float, float]
    box_xy: tuple[float, float]
    distractors: tuple[Distractor, ...] = ()


def sample_variation(rng: np.random.Generator, *, arm: str | None = None) -> InsertPlugVariation:
    """A random placement of plug, strip and box, and the forces.

    Args:
        rng: random source.
        arm: ``"left"`` or ``"right"``; None draws right four times in five.

    Raises:
        VariationError: unknown arm.
    """
    if arm is None:
        arm = "right" if rng.random() < 0.8 else "left"
    elif arm not in ARMS:
        raise VariationError(f"arm must be left or right, got {arm!r}")
    s = mirror(arm)
    # The strip lies across the back, the plug on the acting hand's side, the box on the other.
    (strip,) = scene.sample_positions(rng, [0.035], ((-0.05, 0.05), (0.66, 0.7)))
    taken = [(strip[0] + dx, strip[1], 0.035) for dx in (-0.12, -0.06, 0.0, 0.06, 0.12)]  # long and narrow
    (plug,) = scene.sample_positions(rng, [0.04], _side_region(s), taken)
    taken.append((plug[0], plug[1], 0.04))
    (box,) = scene.sample_positions(rng, [0.075], _side_region(-s, near=False), taken)
    taken.append((box[0], box[1], 0.075))
    grasp = force_in_tier(rng, "light")
    firm = force_in_tier(rng, "firm")
    return InsertPlugVariation(
        arm=arm,  # type: ignore[arg-type]
        grasp_force=grasp,
        push_force=float(np.clip(grasp + rng.integers(-3, 4), 18, 30)),
        firm_force=firm,
        insert_force=float(min(100.0, firm + rng.integers(3, 10))),
        socket=int(rng.integers(SOCKETS)),
        plug_xy=(round(plug[0], 4), round(plug[1], 4)),
        plug_yaw=round(float(rng.uniform(-0.3, 0.3)), 4),
        plug_rgba=_PLUG_RGBA[int(rng.integers(len(_PLUG_RGBA)))],
        strip_xy=(round(strip[0], 4), round(strip[1], 4)),
        box_xy=(round(box[0], 4), round(box[1], 4)),
        distractors=scene.sample_distractors(rng, taken),
    )


def socket_position(variation: InsertPlugVariation) -> np.ndarray:
    """(3,) centre of the target socket's mouth on the strip's top [m]."""
    x, y = variation.strip_xy
    return np.array([x + _socket_offset(variation.socket), y, 2 * STRIP_HALF[2]])


def add_objects(spec: mujoco.MjSpec, variation: InsertPlugVariation) -> None:
    """Add the power strip, the box and the plug lying on its side (and the distractors)."""
    box_geom = mujoco.mjtGeom.mjGEOM_BOX
    sx, sy = variation.strip_xy
    strip = spec.worldbody.add_body(name="power_strip", pos=[sx, sy, scene.TABLE_TOP_Z])
    strip.add_geom(
        name="power_strip_body",
        type=box_geom,
        size=list(STRIP_HALF),
        pos=[0, 0, STRIP_HALF[2]],
        rgba=[0.93, 0.93, 0.9, 1],
        mass=0.4,
    )
    strip.add_geom(
        name="power_strip_switch",
        type=box_geom,
        size=[0.008, 0.012, 0.003],
        pos=[STRIP_HALF[0] - 0.016, 0, 2 * STRIP_HALF[2] + 0.002],
        rgba=[0.85, 0.1, 0.1, 1],
    )
    for k in range(SOCKETS):
        x = _socket_offset(k)
        strip.add_geom(
            name=f"power_strip_socket_{k}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[0.017, 0.0006, 0],
            pos=[x, 0, 2 * STRIP_HALF[2]],
            rgba=[0.8, 0.8, 0.78, 1],
            contype=0,
            conaffinity=0,
        )
        for side in (-1, 1):
            strip.add_geom(
                name=f"power_strip_slot_{k}_{'ab'[side > 0]}",
                type=box_geom,
                size=[0.0016, 0.0045, 0.0008],
                pos=[x + side * _PRONG_SPACING, 0, 2 * STRIP_HALF[2]],
                rgba=[0.05, 0.05, 0.05, 1],
                contype=0,
                conaffinity=0,
            )
        strip.add_site(name=f"power_strip_socket_{k}", pos=[x, 0, 2 * STRIP_HALF[2]], size=[0.004, 0, 0])
    strip.add_geom(
        name="power_strip_cable",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[-STRIP_HALF[0], 0, 0.006, -STRIP_HALF[0] - 0.12, 0.05, 0.006],
        size=[0.004, 0, 0],
        rgba=[0.9, 0.9, 0.88, 1],
        contype=0,
        conaffinity=0,
    )

    bx, by = variation.box_xy
    box = spec.worldbody.add_body(name="box", pos=[bx, by, scene.TABLE_TOP_Z])
    box.add_geom(
        name="box_body",
        type=box_geom,
        size=list(BOX_HALF),
        pos=[0, 0, BOX_HALF[2]],
        rgba=_CARDBOARD,
        mass=0.3,
    )
    box.add_geom(
        name="box_tape",
        type=box_geom,
        size=[BOX_HALF[0] + 0.0005, 0.012, BOX_HALF[2] + 0.0005],
        pos=[0, 0, BOX_HALF[2]],
        rgba=[0.85, 0.78, 0.6, 1],
    )

    px, py = variation.plug_xy
    plug = spec.worldbody.add_body(
        name="plug", pos=[px, py, PLUG_HALF[1]], quat=_lying_quat(variation.plug_yaw)
    )
    plug.add_freejoint(name="plug_free")
    plug.add_geom(
        name="plug_body", type=box_geom, size=list(PLUG_HALF), rgba=list(variation.plug_rgba), mass=0.05
    )
    for side in (-1, 1):
        plug.add_geom(
            name=f"plug_prong_{'ab'[side > 0]}",
            type=box_geom,
            size=list(_PRONG_HALF),
            pos=[side * _PRONG_SPACING, 0, -PLUG_HALF[2] - _PRONG_HALF[2]],
            rgba=_BRASS,
            mass=0.002,
        )
    plug.add_geom(
        name="plug_cable",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, PLUG_HALF[2], 0, 0, PLUG_HALF[2] + 0.03],
        size=[0.0045, 0, 0],
        rgba=list(variation.plug_rgba),
        mass=0.005,
    )
    scene.add_distractors(spec, variation.distractors)


def ground_truth_plan(variation: InsertPlugVariation) -> TaskPlan:
    """Grasp lightly, push against the box, grasp firmly, insert (the paper's plug plan)."""
    arm = variation.arm
    return TaskPlan(
        steps=(
            Step(skill="Grasp", arm=arm, object="plug", force=variation.grasp_force),
            Step(skill="Move_to", arm=arm, target="box", force=variation.push_force),
            Step(skill="Grasp", arm=arm, object="plug", force=variation.firm_force),
            Step(skill="Insert", arm=arm, target="power_strip", force=variation.insert_force),
        )
    )


def perform(variation: InsertPlugVariation, rng: np.random.Generator) -> Performance:
    """A person inserting the plug: pick up lightly, turn it on the box, grip firmly, push it in."""
    plan = ground_truth_plan(variation)
    steps = plan.steps
    arm = variation.arm
    script = Script(rng)
    px, py = variation.plug_xy
    length = 2 * PLUG_HALF[2]
    # One hand orientation from the pick to the end, so the plug turns only when pushed.
    euler = (math.pi / 2 + mirror(arm) * 0.2, 0.55, 0.0)
    # Thumb at the cable end, middle finger at the prong end, across the plug's length.
    pick = Pose(point=(px, py, PLUG_HALF[1]), euler=euler, gap=length)
    bx, by = variation.box_xy
    reach_out = PLUG_HALF[2] + PRONG_LENGTH  # plug centre to prong tips [m]
    touch = Pose(point=(bx, by - BOX_HALF[1] - reach_out, 0.05), euler=euler, gap=length)
    socket = socket_position(variation)
    seated = Pose(
        point=(socket[0], socket[1], socket[2] + reach_out - INSERTION_DEPTH), euler=euler, gap=length
    )

    # 1. a light grasp of the lying plug
    script.reach(arm, pick.with_gap(length + 0.03).moved(dz=0.03), lift=0.05)
    script.move(arm, pick.with_gap(length + 0.03), 0.25)
    script.ready_to_contract(arm)
    start, grasped = script.move(arm, pick, 0.25)
    script.contraction(arm, start + 0.05, math.inf, steps[0].force)
    script.span(0, start, grasped)
    # 2. lift, carry to the box, push the prongs against its wall: the plug turns upright in hand
    start, _ = script.move(arm, pick.moved(dz=0.06), 0.3)
    script.move(arm, touch.moved(dy=-0.012))
    contact = script.t + 0.1 * script.tempo
    _, pushed = script.move(arm, touch.moved(dy=0.006), 0.6)
    script.sound(contact, "impact", steps[1].force, 0.0, "cardboard")
    script.sound(contact + 0.05, "friction", steps[1].force, pushed - contact - 0.05, "cardboard")
    script.span(1, start, pushed)
    _, backed = script.move(arm, touch.moved(dy=-0.01), 0.25)
    script.extend_contraction(arm, backed)
    script.attach(
        "plug_free", arm, grasped, math.inf, turn=(*_upright_turn(variation, euler), contact, pushed)
    )
    # 3. the grip relaxes a moment, then closes firmly
    script.move(arm, touch.moved(dy=-0.02, dz=0.03).with_gap(length + 0.002), 0.35)
    script.ready_to_contract(arm)
    start, end = script.move(arm, touch.moved(dy=-0.02, dz=0.03).with_gap(length - 0.002), 0.3)
    script.contraction(arm, start + 0.05, math.inf, steps[2].force)
    script.span(2, start, end)
    # 4. over the socket, then the prongs pushed in, the last millimetres with the insertion force
    start, _ = script.move(arm, seated.moved(dz=0.04).with_gap(length - 0.002))
    script.move(arm, seated.moved(dz=INSERTION_DEPTH).with_gap(length - 0.002), 0.35)
    script.change_effort(arm, script.t, steps[3].force)
    _, home = script.move(arm, seated.with_gap(length - 0.002), 0.45)
    script.sound(home, "impact", steps[3].force, 0.0, "plastic")
    script.span(3, start, home)
    script.wait(0.3)
    script.extend_contraction(arm, script.t + 0.15)
    script.wait(0.4)
    return script.finish(plan, stay=(arm,))


def _upright_turn(
    variation: InsertPlugVariation, euler: tuple[float, float, float]
) -> tuple[tuple[float, ...], float]:
    """The in-hand turn (axis in the grip frame, angle [rad]) that stands the lying plug on its prongs.

    The hand keeps ``euler`` throughout, so the turn is R^T X_upright X_lying^T R for the grip
    rotation R: the plug ends upright, prongs down, with the heading it lay at.
    """
    grip = euler_matrix(np.array(euler))
    lying = np.empty(9)
    mujoco.mju_quat2Mat(lying, np.array(_lying_quat(variation.plug_yaw)))
    upright = euler_matrix(np.array([variation.plug_yaw, 0.0, 0.0]))
    axis, angle = axis_angle(grip.T @ upright @ lying.reshape(3, 3).T @ grip)
    return tuple(float(a) for a in axis), angle


def _socket_offset(k: int) -> float:
    """The x of socket k along the strip [m], socket 0 at the left, the switch end on the right."""
    return -STRIP_HALF[0] + 0.04 + k * 0.058


def _side_region(sign: float, near: bool = True) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where the plug (near) or the box (far) goes on one side of the table [m]."""
    x = (0.06, 0.22) if sign > 0 else (-0.22, -0.06)
    return x, ((0.4, 0.48) if near else (0.5, 0.56))


def _lying_quat(yaw: float) -> list[float]:
    """The plug on its side: turned 90 degrees about x (prongs towards +y), then by ``yaw`` about z."""
    quat = np.empty(4)
    on_side = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])
    mujoco.mju_mulQuat(quat, np.array(scene.yaw_quat(yaw)), on_side)
    return quat.tolist()


TASK = Task(
    name=task_name(__name__),
    summary="grasp a plug lightly, turn it upright against a box, grasp it firmly and insert it",
    tags=frozenset({"analysis", "robot"}),
    force_modality="emg",
    objects=("plug", "power_strip", "box"),
    aliases={
        "plug": ("power_plug", "charger", "adapter"),
        "power_strip": ("socket", "outlet", "power_socket", "strip", "power_bar", "extension"),
        "box": ("wall", "block", "cardboard_box", "carton"),
    },
    overrides=(Override("arm", str, "the arm that does it: left or right"),),
    variation_type=InsertPlugVariation,
    sample_variation=sample_variation,
    add_objects=add_objects,
    ground_truth_plan=ground_truth_plan,
    perform=perform,
)
