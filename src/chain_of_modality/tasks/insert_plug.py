"""Inserting a plug: grasp it lightly, square it in the hand on a box, grasp firmly, push it in.

Description:
    A chunky plug (a charger with its prongs on one end) lies flat on the table beside a cardboard
    box, in front of a power strip whose sockets open in its front face. The person picks the plug
    up with a light grip, presses it down on the box so that it slides up between the fingers and
    sits square in the hand, grips it firmly and pushes its prongs into a socket.

Objects:
    ``plug`` (free joint ``plug_free``; its prongs point along its local +y, its tip is the site
    ``plug_tip``), ``power_strip`` with four sockets in its front face (sites
    ``power_strip_socket_<k>``, z out of the socket; each with a sprung latch, slide
    ``power_strip_latch_<k>``), ``box``.

Physics (why every parameter matters):
    A hand closes on the plug where it sees the plug's middle, with the fingertips some way above
    the table: how high the plug sits in the hand is not known. Pressed down on the box top, a
    light grip (7-10 N a finger) lets the plug slide up between the fingers until the fingertips
    touch the box too (it slides at 12-25 N, in stick-slip; a light push stops at 27-45 N): its
    bottom is then flush with the fingertips, where ``Insert`` takes it to be. A firm first grip
    (21-30 N a finger, friction 0.8: 33-48 N) holds it: the push stops at its force, the plug stays
    ~19 mm low in the hand, and its prongs meet the strip's face 11 mm below the socket. Each
    socket's latch is preloaded to ``LATCH_PRELOAD`` (an Insert force of 67): a light or medium
    Insert stops with the prongs on the latch, 6-7 mm in. A light regrasp (at most 18 N) lets the
    plug slip back in the fingers against the latch; a firm one carries it past, to 15 mm. Done
    before the regrasp, the insertion slips the light grip the same way.
    The plug's body is three stacked slabs, so that each pad presses on it at several heights:
    a single box squeezed firmly between the fingers' mesh pads keeps one or two contacts a pad, at
    opposite ends, and the friction that holds the couple they make leaves the grip almost no
    capacity (the plug slipped at 4-8 N under a 27 N grip).

Success:
    The plug's tip is in a socket's opening, at least ``INSERTION_DEPTH`` past the strip's face.

Demonstration:
    The light grasp and the press on the box are one light contraction; the hand relaxes, then the
    firm grasp and the insertion are one firm contraction. The press is heard as a soft knock on
    cardboard, the insertion as a click.

Control parameters:
    the light grip and push force (the plug must slide in the grip), the firm grip and insertion
    force (the latch needs a firm push, and the grip must carry it).

Version history:
    v1: first version (plug lying on its side, stood up on the box, inserted from above).
    v2: plug flat with its prongs level, squared in the hand by pressing it on the box, inserted
        sideways into a latched socket; robot trials.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import ARMS, Arm
from chain_of_modality.robot.insert import INSERT_NEWTONS_PER_UNIT
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.sim import scene
from chain_of_modality.sim.choreography import Pose, Script, force_in_tier
from chain_of_modality.sim.demonstrator import mirror
from chain_of_modality.sim.kinematics import axis_angle, euler_matrix
from chain_of_modality.sim.performance import Performance
from chain_of_modality.sim.scene import Distractor
from chain_of_modality.tasks.base import Outcome, Override, Variation, VariationError, module_task

PLUG_HALF = (0.012, 0.045, 0.025)
"""Half extents of the plug's body [m] (x across, y along: the prongs leave its +y face, z up)."""

PRONG_LENGTH = 0.016
"""[m]."""

INSERTION_DEPTH = 0.012
"""How far past the strip's face the prong tips reach when seated [m] (the latch gives way at 8 mm)."""

STRIP_HALF = (0.15, 0.03, 0.03)
"""Half extents of the power strip [m] (its front face, with the sockets, faces -y)."""

SOCKET_HEIGHT = 0.036
"""Height of the sockets' centres above the table [m]."""

BOX_HALF = (0.045, 0.045, 0.05)
"""Half extents of the cardboard box [m]."""

SOCKETS = 4
"""Sockets along the strip."""

LATCH_PRELOAD = 67 * INSERT_NEWTONS_PER_UNIT
"""[N] a socket's latch gives way above this push: a firm Insert (67 and up), not a medium one."""

_PLUG_RGBA = ((0.95, 0.95, 0.93, 1), (0.1, 0.1, 0.1, 1))
_BRASS = [0.8, 0.65, 0.3, 1.0]
_CARDBOARD = [0.7, 0.52, 0.33, 1.0]
_WHITE = [0.93, 0.93, 0.9, 1]
_PLUG_FRICTION = 0.8  # rubbery: a light grip slides on a light push, a firm one (>= 33 N) does not
_PLUG_MASS = 0.15  # [kg]
_PLUG_TORSION = 0.01  # [m] torsional friction of a pad on the plug: a held plug does not creep round
_PLUG_SLABS = 3  # the body's slabs, stacked: the pads touch each (see the module docstring)
_IMPRATIO = 10.0
_CARDBOARD_SOLREF = (0.03, 1.0)  # soft: a plug sliding in the fingers on it slides smoothly
# Direct contact stiffness and damping (negative solref): with the default time constant a light
# plug's contacts are soft in proportion to its mass, and a firm grip crushes through it.
_PLUG_SOLREF = (-1e5, -630.0)
_PLUG_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
_PRONG_HALF = (0.0012, PRONG_LENGTH / 2, 0.003)
_PRONG_SPACING = 0.0095  # [m] half the distance between the two prongs
_CABLE_STUB = 0.008  # [m] the cable's strain relief behind the plug (the cable itself is not simulated)
_OPENING_HALF = (0.014, 0.0065)  # [m] a socket's opening (x, z): 3.3 mm and 3.5 mm around the prongs
_PLATE = 0.006  # [m] the front plate's thickness
_GAP = 0.002  # [m] between the plate and a latch at rest
_LATCH_HALF = (0.016, 0.005, 0.01)  # [m] thick, so that prongs pushed at it cannot pass through
_LATCH_TRAVEL = 0.015  # [m]
_LATCH_STIFFNESS = 100.0  # [N/m] a long preloaded spring: nearly the preload over the whole travel
_LATCH_ARMATURE = 2.0  # [kg] the latch mechanism; with a stiff limit it holds the preload at its stop
_LATCH_LIMIT_SOLREF = (0.004, 1.0)
_SHELL = 0.004  # [m] the strip's base, lid and back wall behind the latches
_REFERENCE_SEED = 3
_LAYOUT_TRIES = 50
# Placement regions for the right arm [m] (x, y); the left arm's are mirrored in x. The open fingers
# reach 6.5 cm to each side of the plug, so the box keeps clear of them; the strip lies inwards and
# the box outwards, so that the gripper in front of the strip's outermost socket is clear of it.
_PLUG_REGION = ((0.0, 0.055), (0.38, 0.45))
_BOX_REGION = ((0.24, 0.26), (0.42, 0.47))
_STRIP_REGION = ((-0.06, -0.03), (0.64, 0.66))


@dataclass(frozen=True, kw_only=True)
class InsertPlugVariation(Variation):
    """One plug-insertion scene.

    Attributes:
        arm: the arm that does it all.
        grasp_force: the light first grasp [0-100].
        push_force: the press on the box [0-100] (light, like the grasp).
        firm_force: the firm regrasp [0-100].
        insert_force: the insertion [0-100] (firm).
        socket: which socket the person uses, 0 at the strip's left end.
        plug_xy: plug position [m].
        plug_yaw: plug heading on the table [rad] (0: prongs pointing away from the person).
        plug_rgba: plug colour.
        strip_xy: strip position [m].
        box_xy: box position [m].
        distractors: task-irrelevant objects.
    """

    arm: Arm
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
    """A random placement of plug, strip and box on the acting arm's side, and the forces.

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
    plug, yaw, strip, box = _layout(rng, arm)
    grasp = force_in_tier(rng, "light")
    firm = force_in_tier(rng, "firm")
    socket = _nearest_socket(strip, box)
    return InsertPlugVariation(
        arm=arm,  # type: ignore[arg-type]
        grasp_force=grasp,
        push_force=float(np.clip(grasp + rng.integers(-3, 4), 18, 30)),
        firm_force=firm,
        insert_force=float(min(100.0, firm + rng.integers(3, 10))),
        socket=socket,
        plug_xy=plug,
        plug_yaw=yaw,
        plug_rgba=_PLUG_RGBA[int(rng.integers(len(_PLUG_RGBA)))],
        strip_xy=strip,
        box_xy=box,
        distractors=scene.sample_distractors(rng, _taken(plug, strip, box)),
    )


def _layout(rng: np.random.Generator, arm: str):
    """Plug (x, y), yaw, strip (x, y) and box (x, y) on the arm's side of the table."""
    s = mirror(arm)
    for _ in range(_LAYOUT_TRIES):
        (strip,) = scene.sample_positions(rng, [0.0], _side(_STRIP_REGION, s))
        (box,) = scene.sample_positions(rng, [0.0], _side(_BOX_REGION, s))
        (plug,) = scene.sample_positions(rng, [0.0], _side(_PLUG_REGION, s))
        if abs(box[0] - plug[0]) > 0.115:
            break
    else:
        raise VariationError("cannot place the plug clear of the box")  # pragma: no cover (regions apart)
    rounded = tuple((round(p[0], 4), round(p[1], 4)) for p in (plug, strip, box))
    return rounded[0], round(float(rng.uniform(-0.25, 0.25)), 4), rounded[1], rounded[2]


def _side(region, s: float):
    (x0, x1), y = region
    return (tuple(sorted((s * x0, s * x1))), y)


def _taken(plug, strip, box) -> list[tuple[float, float, float]]:
    taken = [(strip[0] + dx, strip[1], 0.04) for dx in (-0.12, -0.06, 0.0, 0.06, 0.12)]  # long and narrow
    return [*taken, (plug[0], plug[1], 0.06), (box[0], box[1], 0.075)]


def _nearest_socket(strip: tuple[float, float], box: tuple[float, float]) -> int:
    """The socket nearest the box, where a hand coming from the box inserts."""
    return min(range(SOCKETS), key=lambda k: abs(strip[0] + _socket_offset(k) - box[0]))


def socket_position(variation: InsertPlugVariation) -> np.ndarray:
    """(3,) centre of the target socket's mouth on the strip's front face [m]."""
    x, y = variation.strip_xy
    return np.array([x + _socket_offset(variation.socket), y - STRIP_HALF[1], SOCKET_HEIGHT])


def add_objects(spec: mujoco.MjSpec, variation: InsertPlugVariation) -> None:
    """Add the power strip with its latched sockets, the box and the plug lying flat."""
    # Elliptic friction cones with stiff friction rows (MuJoCo's remedy for grasp slip): with the
    # default soft friction a held plug creeps in the fingers, however firm the grip.
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = _IMPRATIO
    box_geom = mujoco.mjtGeom.mjGEOM_BOX
    sx, sy = variation.strip_xy
    strip = spec.worldbody.add_body(name="power_strip", pos=[sx, sy, scene.TABLE_TOP_Z])
    _add_strip_shell(strip)
    strip.add_geom(
        name="power_strip_switch",
        type=box_geom,
        size=[0.008, 0.012, 0.003],
        pos=[STRIP_HALF[0] - 0.016, 0, 2 * STRIP_HALF[2] + 0.002],
        rgba=[0.85, 0.1, 0.1, 1],
    )
    for k in range(SOCKETS):
        x = _socket_offset(k)
        strip.add_site(
            name=f"power_strip_socket_{k}",
            pos=[x, -STRIP_HALF[1], SOCKET_HEIGHT],
            quat=[math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0],  # z out of the front face
            size=[0.004, 0, 0],
        )
        _add_latch(strip, k, x)
    cable = [-STRIP_HALF[0], 0, 0.006, -STRIP_HALF[0] - 0.12, 0.05, 0.006]
    scene.add_capsule(strip, "power_strip_cable", cable, 0.004, _WHITE, contype=0, conaffinity=0)

    options = {"rgba": _CARDBOARD, "mass": 0.3, "solref": list(_CARDBOARD_SOLREF), "priority": 2}
    box = scene.add_block(spec, "box", variation.box_xy, "box_body", BOX_HALF, **options)
    box.add_geom(
        name="box_tape",
        type=box_geom,
        size=[BOX_HALF[0] + 0.0005, 0.012, BOX_HALF[2] + 0.0005],
        pos=[0, 0, BOX_HALF[2]],
        rgba=[0.85, 0.78, 0.6, 1],
        contype=0,
        conaffinity=0,
    )

    px, py = variation.plug_xy
    plug = spec.worldbody.add_body(
        name="plug", pos=[px, py, PLUG_HALF[2]], quat=scene.yaw_quat(variation.plug_yaw)
    )
    plug.add_freejoint(name="plug_free")
    slab = PLUG_HALF[2] / _PLUG_SLABS
    for i in range(_PLUG_SLABS):
        plug.add_geom(
            name=f"plug_body_{i}",
            type=box_geom,
            size=[PLUG_HALF[0], PLUG_HALF[1], slab],
            pos=[0, 0, -PLUG_HALF[2] + (2 * i + 1) * slab],
            rgba=list(variation.plug_rgba),
            mass=_PLUG_MASS / _PLUG_SLABS,
            friction=[_PLUG_FRICTION, _PLUG_TORSION, 0.0001],
            condim=4,
            solref=list(_PLUG_SOLREF),
            solimp=list(_PLUG_SOLIMP),
            priority=1,
        )
    for side in (-1, 1):
        plug.add_geom(
            name=f"plug_prong_{'ab'[side > 0]}",
            type=box_geom,
            size=list(_PRONG_HALF),
            pos=[side * _PRONG_SPACING, PLUG_HALF[1] + _PRONG_HALF[1], 0],
            rgba=_BRASS,
            mass=0.002,
            solref=list(_PLUG_SOLREF),
            solimp=list(_PLUG_SOLIMP),
            priority=1,
        )
    plug.add_site(name="plug_tip", pos=[0, PLUG_HALF[1] + PRONG_LENGTH, 0], size=[0.003, 0, 0], group=4)
    cable = [0, -PLUG_HALF[1], 0, 0, -PLUG_HALF[1] - _CABLE_STUB, 0]
    scene.add_capsule(plug, "plug_cable", cable, 0.0045, variation.plug_rgba, mass=0.002)
    scene.add_distractors(spec, variation.distractors)


def _add_strip_shell(strip: mujoco.MjsBody) -> None:
    """The strip as a hollow bar: base, lid, back, and a front plate with one opening per socket.

    Behind the plate, each socket's latch slides in the hollow.
    """
    hx, hy, hz = STRIP_HALF
    front = -hy + _PLATE
    back = front + _GAP + 2 * _LATCH_HALF[1] + _LATCH_TRAVEL
    ox, oz = _OPENING_HALF
    parts = [
        ("base", (hx, hy, _SHELL / 2), (0, 0, _SHELL / 2)),
        ("lid", (hx, hy, _SHELL / 2), (0, 0, 2 * hz - _SHELL / 2)),
        ("back", (hx, (hy - back) / 2, hz), (0, (hy + back) / 2, hz)),
        (
            "plate_low",
            (hx, _PLATE / 2, (SOCKET_HEIGHT - oz) / 2),
            (0, -hy + _PLATE / 2, (SOCKET_HEIGHT - oz) / 2),
        ),
        (
            "plate_high",
            (hx, _PLATE / 2, (2 * hz - SOCKET_HEIGHT - oz) / 2),
            (0, -hy + _PLATE / 2, (2 * hz + SOCKET_HEIGHT + oz) / 2),
        ),
    ]
    edges = [-hx, *[e for k in range(SOCKETS) for e in (_socket_offset(k) - ox, _socket_offset(k) + ox)], hx]
    for i, (x0, x1) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        parts.append(
            (f"plate_{i}", ((x1 - x0) / 2, _PLATE / 2, oz), ((x0 + x1) / 2, -hy + _PLATE / 2, SOCKET_HEIGHT))
        )
    for name, size, pos in parts:
        strip.add_geom(
            name=f"power_strip_{name}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(size),
            pos=list(pos),
            rgba=_WHITE,
            mass=0.05,
        )


def _add_latch(strip: mujoco.MjsBody, k: int, x: float) -> None:
    """Socket k's latch behind its opening: a slide pressed against its stop by ``LATCH_PRELOAD``."""
    rest = -STRIP_HALF[1] + _PLATE + _GAP + _LATCH_HALF[1]
    latch = strip.add_body(name=f"power_strip_latch_{k}", pos=[x, rest, SOCKET_HEIGHT])
    latch.add_joint(
        name=f"power_strip_latch_{k}",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0, 1, 0],
        limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        range=[0, _LATCH_TRAVEL],
        stiffness=_LATCH_STIFFNESS,
        springref=-LATCH_PRELOAD / _LATCH_STIFFNESS,
        damping=3.0,
        armature=_LATCH_ARMATURE,
        solref_limit=list(_LATCH_LIMIT_SOLREF),
    )
    latch.add_geom(
        name=f"power_strip_latch_{k}",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(_LATCH_HALF),
        rgba=[0.3, 0.3, 0.3, 1],
        mass=0.01,
    )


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
    """A person inserting the plug: pick up lightly, press it on the box, grip firmly, push it in."""
    plan = ground_truth_plan(variation)
    steps = plan.steps
    arm = variation.arm
    script = Script(rng)
    px, py = variation.plug_xy
    length = 2 * PLUG_HALF[1]
    # One hand orientation from the pick to the end; the plug squares up in the hand on the box.
    euler = (math.pi / 2 + mirror(arm) * 0.2, 0.55, 0.0)
    # Thumb at the cable end, middle finger at the prong end, along the plug's length.
    pick = Pose(point=(px, py, PLUG_HALF[2]), euler=euler, gap=length)
    bx, by = variation.box_xy
    touch = Pose(point=(bx, by, 2 * BOX_HALF[2] + PLUG_HALF[2]), euler=euler, gap=length)
    socket = socket_position(variation)
    reach_out = PLUG_HALF[1] + PRONG_LENGTH  # plug centre to prong tips [m]
    seated = Pose(
        point=(socket[0], socket[1] - reach_out + INSERTION_DEPTH, socket[2]), euler=euler, gap=length
    )

    # 1. a light grasp of the lying plug
    script.reach(arm, pick.with_gap(length + 0.03).moved(dz=0.03), lift=0.05)
    script.move(arm, pick.with_gap(length + 0.03), 0.25)
    script.ready_to_contract(arm)
    start, grasped = script.move(arm, pick, 0.25)
    script.contraction(arm, start + 0.05, math.inf, steps[0].force)
    script.span(0, start, grasped)
    # 2. lift, carry over the box, press the plug down on it: it squares up in the hand
    start, _ = script.move(arm, pick.moved(dz=0.06), 0.3)
    script.move(arm, touch.moved(dz=0.012))
    contact = script.t + 0.1 * script.tempo
    _, pushed = script.move(arm, touch.moved(dz=-0.004), 0.6)
    script.sound(contact, "impact", steps[1].force, 0.0, "cardboard")
    script.sound(contact + 0.05, "friction", steps[1].force, pushed - contact - 0.05, "cardboard")
    script.span(1, start, pushed)
    _, backed = script.move(arm, touch.moved(dz=0.01), 0.25)
    script.extend_contraction(arm, backed)
    script.attach(
        "plug_free", arm, grasped, math.inf, turn=(*_square_turn(variation, euler), contact, pushed)
    )
    # 3. the grip relaxes a moment, then closes firmly
    script.move(arm, touch.moved(dz=0.03).with_gap(length + 0.002), 0.35)
    script.ready_to_contract(arm)
    start, end = script.move(arm, touch.moved(dz=0.03).with_gap(length - 0.002), 0.3)
    script.contraction(arm, start + 0.05, math.inf, steps[2].force)
    script.span(2, start, end)
    # 4. in front of the socket, then the prongs pushed in, the last millimetres with the insertion force
    start, _ = script.move(arm, seated.moved(dy=-0.04, dz=0.03).with_gap(length - 0.002))
    script.move(arm, seated.moved(dy=-INSERTION_DEPTH).with_gap(length - 0.002), 0.35)
    script.change_effort(arm, script.t, steps[3].force)
    _, home = script.move(arm, seated.with_gap(length - 0.002), 0.45)
    script.sound(home, "impact", steps[3].force, 0.0, "plastic")
    script.span(3, start, home)
    script.wait(0.3)
    script.extend_contraction(arm, script.t + 0.15)
    script.wait(0.4)
    return script.finish(plan, stay=(arm,))


def _square_turn(
    variation: InsertPlugVariation, euler: tuple[float, float, float]
) -> tuple[tuple[float, ...], float]:
    """The in-hand turn (axis in the grip frame, angle [rad]) that squares the plug to the strip.

    The hand keeps ``euler`` throughout, so the turn is R^T X_square X_lying^T R for the grip
    rotation R: the plug ends with its prongs straight at the strip (heading 0).
    """
    grip = euler_matrix(np.array(euler))
    lying = euler_matrix(np.array([variation.plug_yaw, 0.0, 0.0]))
    axis, angle = axis_angle(grip.T @ lying.T @ grip)
    return tuple(float(a) for a in axis), angle


def _socket_offset(k: int) -> float:
    """The x of socket k along the strip [m], socket 0 at the left, the switch end on the right."""
    return -0.11 + k * 0.22 / (SOCKETS - 1)


# -- robot trials -----------------------------------------------------------------------------


def reference() -> InsertPlugVariation:
    """A typical scene for the right arm, without distractors."""
    rng = np.random.default_rng(_REFERENCE_SEED)
    return trial_variation(sample_variation(rng, arm="right"), rng, False)


def trial_variation(
    variation: InsertPlugVariation, rng: np.random.Generator, unseen: bool, robot: str = DEFAULT_ROBOT
) -> InsertPlugVariation:
    """The same arm and forces; plug, box and strip placed anew on that arm's side, no distractors.

    Raises:
        MissingArmError: ``robot`` lacks the arm.
    """
    del unseen  # the plug has no unseen kinds
    get_robot(robot).require_arms((variation.arm,), TASK.name)
    plug, yaw, strip, box = _layout(rng, variation.arm)
    return replace(
        variation,
        plug_xy=plug,
        plug_yaw=yaw,
        strip_xy=strip,
        box_xy=box,
        socket=_nearest_socket(strip, box),
        distractors=(),
    )


class PlugJudge:
    """Reads, at the end, where the plug's tip is against each socket's mouth and how far each latch gave."""

    def __init__(self, variation: InsertPlugVariation, sim) -> None:
        self._sim = sim
        self._tip = sim.model.site("plug_tip").id
        self._sockets = [sim.model.site(f"power_strip_socket_{k}").id for k in range(SOCKETS)]
        self._latches = [f"power_strip_latch_{k}" for k in range(SOCKETS)]

    def outcome(self) -> Outcome:
        """Success: the tip within a socket's opening and ``INSERTION_DEPTH`` past the face."""
        data = self._sim.data
        tip = data.site_xpos[self._tip]
        readings = []
        for k, site in enumerate(self._sockets):
            frame = data.site_xmat[site].reshape(3, 3)
            local = frame.T @ (tip - data.site_xpos[site])  # x along the strip, y up, z out of the face
            readings.append((abs(local[0]) + abs(local[1]), k, local))
        _, k, local = min(readings, key=lambda r: r[0])
        depth = -float(local[2])
        inside = bool(abs(local[0]) < _OPENING_HALF[0] and abs(local[1]) < _OPENING_HALF[1])
        latch = float(self._sim.joint_pos([self._latches[k]])[0])
        seated = inside and depth >= INSERTION_DEPTH
        measures = {
            "socket": k,
            "depth_mm": round(depth * 1000, 1),
            "height_error_mm": round(float(local[1]) * 1000, 1),
            "lateral_error_mm": round(float(local[0]) * 1000, 1),
            "latch_mm": round(latch * 1000, 1),
            "seated": seated,
        }
        where = "in" if inside else "beside"
        detail = (
            f"plug tip {where} socket {k} ({measures['height_error_mm']:+.1f} mm high), "
            f"{measures['depth_mm']:.1f} mm deep; needed {INSERTION_DEPTH * 1000:.0f} mm in the opening"
        )
        return Outcome(seated, detail, measures)


def oracle(variation: InsertPlugVariation) -> str:
    """The paper's plug program: light grasp, press on the box, firm regrasp, insert."""
    arm = variation.arm
    return (
        "from skills import Grasp, Move_to, Insert\n"
        f"Grasp({arm!r}, 'plug', {variation.grasp_force:g})\n"
        f"Move_to({arm!r}, 'box', force={variation.push_force:g})\n"
        f"Grasp({arm!r}, 'plug', {variation.firm_force:g})\n"
        f"Insert({arm!r}, 'power_strip', {variation.insert_force:g})\n"
    )


TASK = module_task(
    __name__,
    summary="grasp a plug lightly, square it in the hand on a box, grasp it firmly and insert it",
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
    judge=PlugJudge,
)
