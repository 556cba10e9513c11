"""Opening a bottle: one hand holds the bottle, the other twists the cap off in several turns.

Description:
    A screw-cap bottle stands on the table. The holding hand grips the bottle firmly; the
    twisting hand unscrews the cap in repeated cycles: grasp the cap, twist it counterclockwise
    (seen from above), release it, turn the open hand back clockwise.

Objects:
    ``bottle`` (free joint ``bottle_free``) of one of seven ``BOTTLE_TYPES`` (type 0 is the one of
    the demonstrations, types 1-6 are kept apart as unseen bottles for the robot's generalisation
    test); ``cap``, a child of the bottle on a hinge ``cap_hinge`` (about the bottle's axis) and a
    slide ``cap_slide`` coupled to it by the thread (``THREAD_PITCH`` per turn, an equality
    constraint), so the cap rises as it turns. A mark on the cap's top shows its rotation.

Success:
    The cap has turned off its thread: by the variation's ``open_angle`` (twists x twist angle)
    but the last ``LOOSE_SHARE`` of a twist, which turns a cap already free (a person's hand
    overturns it, a robot's fingers give a little on each twist); the bottle still upright.

Demonstration:
    Both hands rest on the table; the holding hand reaches and grips the bottle's body, the
    twisting hand reaches over the cap; each cycle takes about two seconds; the holding hand
    keeps its grip to the end. The armband is on the twisting arm.

Control parameters:
    the number of twists (1-5), the twist angle, the grip forces, which hand twists.

Physics (the robot's trials):
    The thread (hinge ``cap_hinge`` coupled to ``cap_slide``) turns only counterclockwise: its
    range starts where the cap sits, so a clockwise twist runs into the closed end. Force budget:
    a grip of ``F = 2 + 28 * force / 100`` N per finger (``robot.skills.gripper_force``) is 7-10.4
    N for the demonstrations' light efforts (18-30), 13.2-18.8 N for medium (40-60), 23-28.6 N
    for firm (75-95); two fingers carry a torque ``mu * 2 * F * r`` on a cap or bottle of radius
    ``r``. The thread's friction torque is what ``THREAD_SLIP_GRIP`` (12 N, between light and
    medium) carries on the cap (``mu`` 1.5; the water cap: 0.59 N m), so a light grip slips round
    the cap and a medium or firm one turns it; measured on one 120 deg twist (firm hold), efforts
    15, 25, 30 turn the cap by 2, 6, 30 deg, efforts 45, 60, 85 by 114, 118, 118 deg. The bottle's
    friction coefficient is chosen so that ``HOLD_SLIP_GRIP`` (18 N, between light and firm; the
    demonstrations always hold firmly) carries the same torque at the bottle's radius: a hold of
    effort 25 lets the bottle turn with the cap (103 deg of the 120, the cap 15), the firm one
    keeps it within a few degrees. The cap's ridges are drawn, not felt.

Version history:
    v1: first version.
    v2: the robot's trials: thread friction against the grip, elliptic friction cones.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import ARMS, Arm
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.sim import scene
from chain_of_modality.sim.choreography import Pose, Script, force_in_tier
from chain_of_modality.sim.demonstrator import mirror
from chain_of_modality.sim.performance import Performance
from chain_of_modality.sim.scene import Distractor
from chain_of_modality.tasks.base import Outcome, Override, Variation, VariationError, choose_int, module_task

THREAD_PITCH = 0.004
"""Rise of the cap per turn of the thread [m]."""

TWIST_ANGLES = (90, 120, 150, 180)
"""Wrist turns [deg] a person makes per twist."""

SEEN_BOTTLE = 0
"""The bottle type of the demonstrations; the others are unseen by the robot."""


@dataclass(frozen=True)
class BottleType:
    """One kind of bottle: shape, size, colours, cap.

    Attributes:
        name: e.g. ``"water"``.
        shape: ``"round"``, ``"square"``, ``"waisted"`` or ``"jar"``.
        radius: half width of the body [m].
        body_height: height of the straight body [m].
        shoulder_height: height of the dome from the body to the neck [m] (0 for a jar).
        neck_radius: [m].
        neck_height: [m] above the dome.
        cap_radius: [m].
        cap_height: [m].
        body_rgba: body colour.
        label_rgba: label colour.
        cap_rgba: cap colour.
        mass: filled bottle [kg].
    """

    name: str
    shape: Literal["round", "square", "waisted", "jar"]
    radius: float
    body_height: float
    shoulder_height: float
    neck_radius: float
    neck_height: float
    cap_radius: float
    cap_height: float
    body_rgba: tuple[float, float, float, float]
    label_rgba: tuple[float, float, float, float]
    cap_rgba: tuple[float, float, float, float]
    mass: float

    @property
    def neck_top(self) -> float:
        """Height of the cap's seat above the table [m]."""
        return self.body_height + self.shoulder_height + self.neck_height


BOTTLE_TYPES: tuple[BottleType, ...] = (
    BottleType("water", "round", 0.029, 0.15, 0.035, 0.014, 0.018, 0.0165, 0.014,
               (0.62, 0.8, 0.92, 1), (0.1, 0.35, 0.75, 1), (0.1, 0.3, 0.85, 1), 0.55),
    BottleType("soda", "round", 0.03, 0.17, 0.05, 0.0135, 0.02, 0.016, 0.013,
               (0.25, 0.6, 0.3, 1), (0.85, 0.1, 0.1, 1), (0.85, 0.12, 0.1, 1), 0.6),
    BottleType("juice", "square", 0.026, 0.16, 0.03, 0.018, 0.012, 0.02, 0.016,
               (1.0, 0.6, 0.15, 1), (0.95, 0.95, 0.9, 1), (0.96, 0.96, 0.96, 1), 0.8),
    BottleType("sports", "waisted", 0.031, 0.16, 0.04, 0.016, 0.015, 0.019, 0.022,
               (0.95, 0.85, 0.2, 1), (0.1, 0.1, 0.1, 1), (0.12, 0.12, 0.12, 1), 0.65),
    BottleType("milk", "round", 0.031, 0.14, 0.045, 0.02, 0.015, 0.023, 0.016,
               (0.95, 0.95, 0.93, 1), (0.2, 0.5, 0.9, 1), (0.2, 0.7, 0.3, 1), 0.9),
    BottleType("jar", "jar", 0.03, 0.1, 0.0, 0.027, 0.02, 0.029, 0.018,
               (0.6, 0.38, 0.2, 1), (0.95, 0.9, 0.7, 1), (0.85, 0.75, 0.3, 1), 0.5),
    BottleType("wine", "round", 0.031, 0.14, 0.04, 0.012, 0.035, 0.0135, 0.02,
               (0.1, 0.3, 0.15, 1), (0.95, 0.92, 0.85, 1), (0.8, 0.65, 0.2, 1), 0.9),
)  # fmt: skip
"""The seven bottles: type 0 is seen in the demonstrations, 1-6 are unseen.

Every body and cap is at most 62 mm across, so that the ViperX gripper (70 mm open) can hold the
bottle from the side and the cap from above; none is taller than 25 cm, so that a hand pointing
down reaches over the cap; the neck holds each cap clear of the body's full width, so that the
fingertips of a hand gripping the cap do not catch the body (a jar's wide lid on a 2 cm neck).
"""

_CAP_RIDGES = 12
_CAP_FRICTION = 1.5  # the cap's knurled side against the finger pads
THREAD_SLIP_GRIP = 12.0
"""[N] per finger: a grip on the cap below this slips on it, the thread's friction is stronger."""
HOLD_SLIP_GRIP = 18.0
"""[N] per finger: a holding grip on the bottle below this lets the bottle turn with the cap."""
# The cap's rotational inertia with the thread's reflected resistance, as armature: the thread's
# coupling to the slide needs it to lift the cap, and MuJoCo's dry friction creeps under a torque
# below it in proportion to 1/inertia; with it and a hard friction impedance the creep is ~2 deg/s.
_BOTTLE_TORSION = 0.01  # [m] torsional friction coefficient of a pad on the bottle
_CAP_ARMATURE = 1e-3  # [kg m^2]
_THREAD_FRICTION_SOLIMP = [0.99, 0.99, 0.001, 0.5, 2.0]
_THREAD_TIME_CONSTANT = 0.004  # [s] (twice the default time step)
_IMPRATIO = 10.0  # MuJoCo's remedy for grasp slip: elliptic friction cones, stiff friction rows
LOOSE_SHARE = 0.5
"""Share of one twist a cap may fall short of the thread's length and still come off: the last turns
of a thread hold the cap loosely (half a twist is also what a person's twist angles may sum short by:
a reading of 170 deg for 180 over five twists; one twist too few still leaves the cap on)."""
_UPRIGHT = math.cos(math.radians(20))  # a bottle tilted less than this stands
_REFERENCE_SEED = 7
# [m] where the twisting hand, pointing down, reaches over the cap (by the twisting arm), and y
_TRIAL_X = {"right": (-0.03, 0.04), "left": (-0.04, 0.03)}
_TRIAL_Y = (0.44, 0.56)
_BOTTLE_FOOTPRINT = 0.06  # [m] placement radius (bottle plus the holding fingers)
_HOLD_HEIGHT = 0.45  # share of the body height where the holding hand grips
_OPEN_GAP = 0.025  # [m] extra finger gap of a hand about to grasp / just released
_HOLD_YAW, _HOLD_PITCH, _HOLD_ROLL = 0.3, 0.1, 1.0  # [rad] the holding hand, palm half turned in
_CAP_YAW = 0.35  # [rad] the twisting hand's fingers point forward and this much inwards, mid-twist
_CAP_PITCH = 0.75  # [rad] and downwards, curling over the cap


@dataclass(frozen=True, kw_only=True)
class OpenBottleVariation(Variation):
    """One bottle-opening scene and demonstration.

    Attributes:
        bottle: index into ``BOTTLE_TYPES``.
        twists: grasp-twist-release-return cycles (1-5).
        twist_angle: wrist turn per twist [deg].
        hold_force: grip of the holding hand on the bottle [0-100].
        cap_force: grip of the twisting hand on the cap [0-100].
        holding_arm: the arm that holds the bottle; the other twists.
        x: bottle position [m].
        y: bottle position [m].
        distractors: task-irrelevant objects.
    """

    bottle: int
    twists: int
    twist_angle: float
    hold_force: float
    cap_force: float
    holding_arm: Arm
    x: float
    y: float
    distractors: tuple[Distractor, ...] = ()

    @property
    def unseen(self) -> bool:
        """Whether the bottle is one the robot never saw in a demonstration."""
        return self.bottle != SEEN_BOTTLE

    @property
    def twisting_arm(self) -> str:
        """The arm that turns the cap."""
        return next(arm for arm in ARMS if arm != self.holding_arm)

    @property
    def open_angle(self) -> float:
        """Total cap rotation that undoes the thread [deg]."""
        return self.twists * self.twist_angle


def sample_variation(
    rng: np.random.Generator,
    *,
    bottle: int | None = None,
    unseen: bool | None = None,
    twists: int | None = None,
    holding_arm: str | None = None,
) -> OpenBottleVariation:
    """A random bottle-opening scene.

    Args:
        rng: random source.
        bottle: bottle type 0-6 (overrides ``unseen``).
        unseen: True draws one of the unseen types 1-6, False the seen type 0, None any.
        twists: number of twists 1-5.
        holding_arm: ``"left"`` or ``"right"``; None draws left three times in four.

    Raises:
        VariationError: an override is out of range.
    """
    if bottle is None:
        low = SEEN_BOTTLE + 1 if unseen else SEEN_BOTTLE
        high = SEEN_BOTTLE if unseen is False else len(BOTTLE_TYPES) - 1
        bottle = choose_int("bottle", None, low, high, rng)
    else:
        bottle = choose_int("bottle", bottle, 0, len(BOTTLE_TYPES) - 1, rng)
    twists = choose_int("twists", twists, 1, 5, rng)
    if holding_arm is None:
        holding_arm = "left" if rng.random() < 0.75 else "right"
    elif holding_arm not in ARMS:
        raise VariationError(f"holding_arm must be left or right, got {holding_arm!r}")
    ((x, y),) = scene.sample_positions(rng, [_BOTTLE_FOOTPRINT], ((-0.12, 0.12), (0.42, 0.56)))
    return OpenBottleVariation(
        bottle=bottle,
        twists=twists,
        twist_angle=float(TWIST_ANGLES[int(rng.integers(len(TWIST_ANGLES)))]),
        hold_force=force_in_tier(rng, "firm"),
        cap_force=force_in_tier(rng, "medium" if rng.random() < 0.5 else "firm"),
        holding_arm=holding_arm,  # type: ignore[arg-type]
        x=round(x, 4),
        y=round(y, 4),
        distractors=scene.sample_distractors(rng, [(x, y, _BOTTLE_FOOTPRINT + 0.05)]),
    )


def add_objects(spec: mujoco.MjSpec, variation: OpenBottleVariation) -> None:
    """Add the bottle with its cap on the thread (and the distractors) to a scene.

    The thread's friction torque is what a two-finger grip of ``THREAD_SLIP_GRIP`` carries on the
    cap (``thread_torque``), and the bottle's surface is as slippery as lets a grip of
    ``HOLD_SLIP_GRIP`` just hold that torque (``bottle_friction``). The scene gets elliptic
    friction cones (a held cap creeps in MuJoCo's pyramidal ones).
    """
    kind = BOTTLE_TYPES[variation.bottle]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = _IMPRATIO
    body = spec.worldbody.add_body(name="bottle", pos=[variation.x, variation.y, scene.TABLE_TOP_Z])
    body.add_freejoint(name="bottle_free")
    _add_bottle_body(body, kind)
    # The thread carries the cap's weight (gravity compensation): a soft joint equality alone
    # would sag under it by a good part of a turn's rise.
    cap = body.add_body(name="cap", pos=[0, 0, kind.neck_top], gravcomp=1.0)
    open_angle = math.radians(variation.open_angle)
    cap.add_joint(
        name="cap_hinge",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0, 0, 1],
        range=[0, open_angle],
        frictionloss=thread_torque(kind),
        solimp_friction=_THREAD_FRICTION_SOLIMP,
        damping=0.002,
        armature=_CAP_ARMATURE,
    )
    cap.add_joint(
        name="cap_slide",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0, 0, 1],
        range=[0, THREAD_PITCH * open_angle / (2 * math.pi)],
    )
    spec.add_equality(
        name="cap_thread",
        type=mujoco.mjtEq.mjEQ_JOINT,
        objtype=mujoco.mjtObj.mjOBJ_JOINT,
        name1="cap_slide",
        name2="cap_hinge",
        data=[0, THREAD_PITCH / (2 * math.pi), 0, 0, 0, 0, 0, 0, 0, 0, 0],
        solref=[_THREAD_TIME_CONSTANT, 1.0],
    )
    _add_cap(cap, kind)
    scene.add_distractors(spec, variation.distractors)


def thread_torque(kind: BottleType) -> float:
    """The thread's friction torque [N m]: what two fingers on the cap at ``THREAD_SLIP_GRIP`` hold."""
    return _CAP_FRICTION * 2 * THREAD_SLIP_GRIP * kind.cap_radius


def bottle_friction(kind: BottleType) -> float:
    """The bottle's friction coefficient: a ``HOLD_SLIP_GRIP`` grip just holds the thread's torque."""
    return thread_torque(kind) / (2 * HOLD_SLIP_GRIP * kind.radius)


def ground_truth_plan(variation: OpenBottleVariation) -> TaskPlan:
    """Hold the bottle, then per twist: grasp the cap, twist it off a bit, let go, turn back."""
    hold, twist = variation.holding_arm, variation.twisting_arm
    steps = [Step(skill="Grasp", arm=hold, object="bottle", force=variation.hold_force)]
    for _ in range(variation.twists):
        steps += [
            Step(skill="Grasp", arm=twist, object="cap", force=variation.cap_force),
            Step(skill="Twist", arm=twist, direction="counterclockwise", angle=variation.twist_angle),
            Step(skill="Release", arm=twist, object="cap"),
            Step(skill="Twist", arm=twist, direction="clockwise", angle=variation.twist_angle),
        ]
    return TaskPlan(steps=tuple(steps))


def perform(variation: OpenBottleVariation, rng: np.random.Generator) -> Performance:
    """A person opening the bottle, step by step along the ground-truth plan."""
    plan = ground_truth_plan(variation)
    kind = BOTTLE_TYPES[variation.bottle]
    hold, twist = variation.holding_arm, variation.twisting_arm
    script = Script(rng)
    angle = math.radians(variation.twist_angle)
    cap_width = 2 * kind.cap_radius
    s_hold, s_twist = mirror(hold), mirror(twist)
    hold_pose = Pose(
        point=(variation.x, variation.y, kind.body_height * _HOLD_HEIGHT),
        euler=(math.pi / 2 + s_hold * _HOLD_YAW, _HOLD_PITCH, s_hold * _HOLD_ROLL),
        gap=2 * kind.radius,
    )
    turned = 0.0  # cap rotation so far [rad]

    def cap_pose() -> Pose:
        rise = THREAD_PITCH * turned / (2 * math.pi)
        centre = (variation.x, variation.y, kind.neck_top + rise + kind.cap_height / 2)
        yaw = math.pi / 2 + s_twist * _CAP_YAW - angle / 2
        return Pose(point=centre, euler=(yaw, _CAP_PITCH, 0.0), gap=cap_width)

    for index, step in enumerate(plan.steps):
        if step.arm == hold:  # the one Grasp of the bottle
            script.reach(hold, hold_pose.with_gap(hold_pose.gap + _OPEN_GAP), lift=0.04)
            script.ready_to_contract(hold)
            start, end = script.move(hold, hold_pose, 0.3)
            script.contraction(hold, start + 0.05, math.inf, step.force)
            script.span(index, start, end)
            script.pause()
        elif step.skill == "Grasp":
            above = cap_pose().with_gap(cap_width + _OPEN_GAP).moved(dz=0.015)
            if index == 1:
                script.reach(twist, above, lift=0.05)
            script.move(twist, above.moved(dz=-0.015), 0.25)
            script.ready_to_contract(twist)
            start, end = script.move(twist, cap_pose(), 0.25)
            script.contraction(twist, start + 0.05, math.inf, step.force)
            script.span(index, start, end)
        elif step.skill == "Twist" and step.direction == "counterclockwise":
            before = turned
            turned += angle
            start, end = script.move(twist, cap_pose().turned(dyaw=angle), 0.3 + 0.25 * angle)
            for time, value in ((start, before), (end, turned)):
                script.joint("cap_hinge", time, value)
                script.joint("cap_slide", time, THREAD_PITCH * value / (2 * math.pi))
            script.sound(start, "friction", step.force or variation.cap_force, end - start, "plastic")
            script.span(index, start, end)
        elif step.skill == "Release":
            released = cap_pose().turned(dyaw=angle).with_gap(cap_width + _OPEN_GAP)
            start, end = script.move(twist, released, 0.2)
            script.extend_contraction(twist, start + 0.18)
            script.span(index, start, end)
        else:  # the open hand turns back clockwise, a little above the cap
            start, end = script.move(
                twist, cap_pose().with_gap(cap_width + _OPEN_GAP).moved(dz=0.015), 0.25 + 0.2 * angle
            )
            script.span(index, start, end)
            script.pause()
    return script.finish(plan, stay=(hold,))


def reference() -> OpenBottleVariation:
    """The seen bottle, held firmly by the left hand, opened by the right in three 120 deg twists."""
    rng = np.random.default_rng(_REFERENCE_SEED)
    variation = sample_variation(rng, bottle=SEEN_BOTTLE, twists=3, holding_arm="left")
    return trial_variation(
        dataclasses.replace(variation, twist_angle=120.0, hold_force=85.0, cap_force=80.0), rng, False
    )


def trial_variation(
    variation: OpenBottleVariation, rng: np.random.Generator, unseen: bool, robot: str = DEFAULT_ROBOT
) -> OpenBottleVariation:
    """The same twists, angle, grips and arms; a new bottle place (and type if ``unseen``).

    Raises:
        MissingArmError: the robot lacks the holding or the twisting arm.
    """
    model = get_robot(robot)
    model.require_arms((variation.holding_arm, variation.twisting_arm), TASK.name)
    bottle = int(rng.integers(SEEN_BOTTLE + 1, len(BOTTLE_TYPES))) if unseen else SEEN_BOTTLE
    taken = list(model.base_discs)
    region = (_TRIAL_X[variation.twisting_arm], _TRIAL_Y)
    ((x, y),) = scene.sample_positions(rng, [_BOTTLE_FOOTPRINT], region, taken)
    distractors = scene.sample_distractors(rng, [*taken, (x, y, _BOTTLE_FOOTPRINT + 0.05)])
    return dataclasses.replace(
        variation, bottle=bottle, x=round(x, 4), y=round(y, 4), distractors=distractors
    )


class OpenJudge:
    """The cap's turn on its thread and the bottle's (followed once per control period) and tilt."""

    def __init__(self, variation: OpenBottleVariation, sim) -> None:
        self._variation = variation
        self._sim = sim
        self._yaw = self._bottle_yaw()
        self._turned = 0.0  # [rad] the bottle's turn about the vertical so far
        sim.control_observers.append(self)

    def _bottle_yaw(self) -> float:
        matrix = self._sim.data.body("bottle").xmat
        return math.atan2(float(matrix[3]), float(matrix[0]))

    def __call__(self, sim) -> None:
        """Add the bottle's turn since the last control period (far less than half a turn)."""
        yaw = self._bottle_yaw()
        self._turned += (yaw - self._yaw + math.pi) % (2 * math.pi) - math.pi
        self._yaw = yaw

    def outcome(self) -> Outcome:
        """Success: the cap off its thread (``LOOSE_SHARE`` short of ``open_angle``), the bottle standing."""
        data = self._sim.data
        turned = math.degrees(float(data.joint("cap_hinge").qpos[0]))
        bottle_turn = math.degrees(self._turned)
        upright = float(data.body("bottle").xmat[8])
        needed = self._variation.open_angle - LOOSE_SHARE * self._variation.twist_angle
        off, standing = turned >= needed, upright >= _UPRIGHT
        state = "off its thread" if off else "still on"
        fallen = (
            ""
            if standing
            else f"; the bottle tipped over (tilt {math.degrees(math.acos(min(upright, 1))):.0f} deg)"
        )
        return Outcome(
            off and standing,
            f"cap turned {turned:.0f} deg of the {needed:.0f} deg that free it ({state}); "
            f"the bottle turned {bottle_turn:.0f} deg{fallen}",
            {
                "cap_turn_deg": round(turned, 1),
                "needed_deg": round(needed, 1),
                "bottle_turn_deg": round(bottle_turn, 1),
                "bottle_upright": round(upright, 3),
            },
        )


def oracle(variation: OpenBottleVariation) -> str:
    """Hold the bottle, then a grasp-twist-release-return cycle per twist."""
    hold, twist = variation.holding_arm, variation.twisting_arm
    angle = f"{variation.twist_angle:g}"
    return (
        "from skills import Grasp, Release, Twist\n"
        f"Grasp({hold!r}, 'bottle', {variation.hold_force:g})\n"
        f"for _ in range({variation.twists}):\n"
        f"    Grasp({twist!r}, 'cap', {variation.cap_force:g})\n"
        f"    Twist({twist!r}, 'counterclockwise', {angle})\n"
        f"    Release({twist!r})\n"
        f"    Twist({twist!r}, 'clockwise', {angle})\n"
    )


def _add_bottle_body(body: mujoco.MjsBody, kind: BottleType) -> None:
    cylinder, box = mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX
    r, h = kind.radius, kind.body_height
    body_rgba, label_rgba = list(kind.body_rgba), list(kind.label_rgba)
    if kind.shape == "square":
        body.add_geom(
            name="bottle_body",
            type=box,
            size=[r, r, h / 2],
            pos=[0, 0, h / 2],
            rgba=body_rgba,
            mass=kind.mass,
        )
        body.add_geom(
            name="bottle_label",
            type=box,
            size=[r + 0.0008, r + 0.0008, h * 0.17],
            pos=[0, 0, h * 0.5],
            rgba=label_rgba,
            mass=0.001,
        )
    elif kind.shape == "waisted":
        for name, z0, z1, radius in (
            ("bottle_body", 0, 0.36, r),
            ("bottle_waist", 0.34, 0.66, 0.84 * r),
            ("bottle_upper", 0.64, 1.0, r),
        ):
            body.add_geom(
                name=name,
                type=cylinder,
                size=[radius, h * (z1 - z0) / 2],
                pos=[0, 0, h * (z0 + z1) / 2],
                rgba=body_rgba,
                mass=kind.mass / 3,
            )
        body.add_geom(
            name="bottle_label",
            type=cylinder,
            size=[0.84 * r + 0.0008, h * 0.12],
            pos=[0, 0, h * 0.5],
            rgba=label_rgba,
            mass=0.001,
        )
    else:
        body.add_geom(
            name="bottle_body",
            type=cylinder,
            size=[r, h / 2],
            pos=[0, 0, h / 2],
            rgba=body_rgba,
            mass=kind.mass,
        )
        body.add_geom(
            name="bottle_label",
            type=cylinder,
            size=[r + 0.0008, h * 0.17],
            pos=[0, 0, h * 0.5],
            rgba=label_rgba,
            mass=0.001,
        )
    if kind.shoulder_height > 0:
        body.add_geom(
            name="bottle_shoulder",
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            size=[r * (1.0 if kind.shape != "square" else 1.2)] * 2 + [kind.shoulder_height],
            pos=[0, 0, h],
            rgba=body_rgba,
            mass=0.001,
        )
    neck_bottom = h + kind.shoulder_height * 0.6
    neck_length = kind.neck_top - neck_bottom
    body.add_geom(
        name="bottle_neck",
        type=cylinder,
        size=[kind.neck_radius, neck_length / 2],
        pos=[0, 0, neck_bottom + neck_length / 2],
        rgba=body_rgba,
        mass=0.001,
    )
    # The bottle's own friction rules its contacts (priority over the fingers' and the table's),
    # with the pads' torsional friction (condim 4), which keeps a tall bottle from tipping about
    # the fingers' closing axis when the cap's hand pushes its top.
    for geom in body.geoms:
        geom.friction = [bottle_friction(kind), _BOTTLE_TORSION, 0.0001]
        geom.condim = 4
        geom.priority = 1


def _add_cap(cap: mujoco.MjsBody, kind: BottleType) -> None:
    r, h = kind.cap_radius, kind.cap_height
    rgba = list(kind.cap_rgba)
    darker = [c * 0.7 for c in kind.cap_rgba[:3]] + [1.0]
    cap.add_geom(
        name="cap_body",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[r, h / 2],
        pos=[0, 0, h / 2],
        rgba=rgba,
        mass=0.006,
        friction=[_CAP_FRICTION, 0.01, 0.001],
    )
    # The ridges are drawn, not felt: as colliding boxes they catch the pads like cams, so that
    # a light grip carried the cap past the thread's friction.
    for k in range(_CAP_RIDGES):
        a = 2 * math.pi * k / _CAP_RIDGES
        cap.add_geom(
            name=f"cap_ridge_{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.0012, 0.0015, h * 0.42],
            pos=[r * math.cos(a), r * math.sin(a), h / 2],
            quat=scene.yaw_quat(a),
            rgba=darker,
            mass=0.0001,
            contype=0,
            conaffinity=0,
        )
    # A white tab on the top, off the axis, makes the cap's rotation visible.
    mark = [1.0, 1.0, 1.0, 1.0] if sum(kind.cap_rgba[:3]) < 2.4 else [0.1, 0.1, 0.1, 1.0]
    cap.add_geom(
        name="cap_mark",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[r * 0.35, r * 0.12, 0.0008],
        pos=[r * 0.45, 0, h],
        rgba=mark,
        mass=0.0001,
    )


TASK = module_task(
    __name__,
    summary="hold a bottle with one hand and twist its cap off with the other, in 1-5 twists",
    tags=frozenset({"analysis", "robot"}),
    force_modality="emg",
    objects=("bottle", "cap"),
    aliases={
        "bottle": ("water_bottle", "plastic_bottle", "container", "jar"),
        "cap": ("bottle_cap", "lid", "top", "screw_cap"),
    },
    overrides=(
        Override("bottle", int, "bottle type 0-6 (0 is the demonstrations' bottle, 1-6 are unseen)"),
        Override("unseen", bool, "draw one of the unseen bottle types 1-6 (the robot's generalisation test)"),
        Override("twists", int, "number of twists 1-5"),
        Override("holding_arm", str, "arm that holds the bottle: left or right (the other twists)"),
    ),
    variation_type=OpenBottleVariation,
    judge=OpenJudge,
)
