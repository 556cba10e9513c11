"""Playing a drum: a beat of loud and soft hand strikes on a drum, with one hand or both.

Description:
    A hand drum stands on the table. The person strikes its skin with the flat of the hand,
    following a beat of 2 to 8 hits, each loud (L) or soft (S), e.g. ``LSSL``.

Objects:
    ``drum``: a shell with a rim and a skin (body ``drum_skin`` on the slide joint
    ``drum_skin_slide``, a stiff spring that gives under a strike).

Success:
    The drum is heard with the beat's pattern of loud and soft hits, in order. On a robot: each
    strike is a dip of the skin (dips less than 0.1 s apart are one strike, a bounce), loud if the
    skin gives at least ``LOUD_DIP``, soft if less; the heard letters must be the beat.

Demonstration:
    The striking hand waits above the skin, lifts higher before a loud hit, swings down, and
    rebounds; with both hands they take turns. A loud hit is firm effort, a soft one light.

Control parameters:
    the beat (number of hits and the loudness of each), which hand strikes each hit.

Version history:
    v1: first version.
    v2: robot trials (the skin's dip as loudness), reference beat, trial scenes and oracle.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import ARMS, Arm
from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.sim import scene
from chain_of_modality.sim.choreography import Pose, Script, force_in_tier
from chain_of_modality.sim.demonstrator import mirror
from chain_of_modality.sim.performance import Performance
from chain_of_modality.sim.scene import Distractor
from chain_of_modality.tasks.base import (
    Outcome,
    Override,
    Variation,
    VariationError,
    choose_str,
    module_task,
    skill_program,
)

BEAT_LENGTHS = (2, 8)
"""Fewest and most hits of a beat."""

HAND_MODES = ("right", "left", "both")
"""Which hands strike: one of them, or both taking turns."""

_SHELL_COLOURS = ((0.62, 0.12, 0.1, 1), (0.15, 0.25, 0.55, 1), (0.55, 0.36, 0.2, 1), (0.12, 0.12, 0.12, 1))
_SKIN_RGBA = (0.93, 0.88, 0.76, 1.0)
_RIM_RGBA = (0.7, 0.7, 0.72, 1.0)
_SKIN_STIFFNESS = 3000.0  # [N/m] of the skin's slide
# Contacts are soft in proportion to the moving mass: a bare 50 g skin would let a hand sink into it
# rather than give. The slide's reflected inertia (a drum skin's air and tension) makes it give.
_SKIN_ARMATURE = 0.3  # [kg]
_SKIN_TRAVEL = 0.01  # [m] the skin's give
_SKIN_HALF_THICKNESS = 0.008  # [m]: the skin's top is 3 mm above the drum's nominal height
_MAX_DEPTH = 0.008  # [m] dip of the skin under a full-force strike
_HIT_INTERVAL = (0.75, 1.1)  # [s] between hits of a beat (one person's tempo)
_HOVER = 0.07  # [m] the waiting hand's palm above the skin
_BACKSWING = {"L": 0.16, "S": 0.05}  # [m] extra lift before a loud / soft hit


@dataclass(frozen=True, kw_only=True)
class PlayDrumVariation(Variation):
    """One drum scene and beat.

    Attributes:
        beat: ``L`` (loud) and ``S`` (soft) per hit, 2-8 letters.
        arms: the arm striking each hit.
        forces: the force of each hit [0-100] (firm for L, light for S).
        interval: time between hits [s].
        radius: drum radius [m].
        height: drum height [m].
        shell_rgba: shell colour.
        x: drum position [m].
        y: drum position [m].
        distractors: task-irrelevant objects.
    """

    beat: str
    arms: tuple[Arm, ...]
    forces: tuple[float, ...]
    interval: float
    radius: float
    height: float
    shell_rgba: tuple[float, float, float, float]
    x: float
    y: float
    distractors: tuple[Distractor, ...] = ()


def sample_variation(
    rng: np.random.Generator, *, beat: str | None = None, hands: str | None = None
) -> PlayDrumVariation:
    """A random drum scene and beat.

    Args:
        rng: draws the beat, the hands, the tempo, the drum and its place.
        beat: the beat as L/S letters (e.g. ``"LSSL"``); None draws 2-8 mixed hits.
        hands: ``"right"``, ``"left"`` or ``"both"`` (taking turns, right first).

    Raises:
        VariationError: the beat has other letters or a length outside 2-8, or ``hands`` is unknown.
    """
    if beat is None:
        n = int(rng.integers(BEAT_LENGTHS[0], BEAT_LENGTHS[1] + 1))
        letters = ["L", "S"] + ["L" if rng.random() < 0.5 else "S" for _ in range(n - 2)]
        beat = "".join(letters[i] for i in rng.permutation(n))
    beat = beat.upper()
    if not (BEAT_LENGTHS[0] <= len(beat) <= BEAT_LENGTHS[1]) or set(beat) - {"L", "S"}:
        raise VariationError(f"beat must be 2 to 8 letters L (loud) or S (soft), e.g. LSSL, got {beat!r}")
    mode = choose_str("hands", hands, HAND_MODES, rng) if hands is not None else _default_mode(rng)
    arms = tuple(ARMS[(1 + i) % 2] if mode == "both" else mode for i in range(len(beat)))
    radius = round(float(rng.uniform(0.1, 0.13)), 4)
    ((x, y),) = scene.sample_positions(rng, [radius + 0.03], ((-0.1, 0.1), (0.56, 0.64)))
    return PlayDrumVariation(
        beat=beat,
        arms=arms,  # type: ignore[arg-type]
        forces=tuple(force_in_tier(rng, "firm" if hit == "L" else "light") for hit in beat),
        interval=round(float(rng.uniform(*_HIT_INTERVAL)), 3),
        radius=radius,
        height=round(float(rng.uniform(0.15, 0.22)), 4),
        shell_rgba=_SHELL_COLOURS[int(rng.integers(len(_SHELL_COLOURS)))],
        x=round(x, 4),
        y=round(y, 4),
        distractors=scene.sample_distractors(rng, [(x, y, radius + 0.08)]),
    )


def add_objects(spec: mujoco.MjSpec, variation: PlayDrumVariation) -> None:
    """Add the drum (and the distractors) to a scene."""
    r, h = variation.radius, variation.height
    cylinder = mujoco.mjtGeom.mjGEOM_CYLINDER
    drum = spec.worldbody.add_body(name="drum", pos=[variation.x, variation.y, scene.TABLE_TOP_Z])
    # The shell stops below the skin, which is thick enough to stay above it at its deepest dip.
    shell = h - _SKIN_HALF_THICKNESS - _MAX_DEPTH
    drum.add_geom(
        name="drum_shell",
        type=cylinder,
        size=[r, shell / 2, 0],
        pos=[0, 0, shell / 2],
        rgba=list(variation.shell_rgba),
        mass=2.0,
    )
    drum.add_geom(
        name="drum_rim",
        type=cylinder,
        size=[r + 0.005, 0.007, 0],
        pos=[0, 0, shell - 0.004],
        rgba=list(_RIM_RGBA),
        mass=0.2,
    )
    drum.add_geom(
        name="drum_foot",
        type=cylinder,
        size=[r * 0.85, 0.006, 0],
        pos=[0, 0, 0.006],
        rgba=[0.1, 0.1, 0.1, 1],
        mass=0.1,
    )
    skin = drum.add_body(name="drum_skin", pos=[0, 0, h])
    skin.add_joint(
        name="drum_skin_slide",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0, 0, 1],
        range=[-_SKIN_TRAVEL, 0],
        stiffness=_SKIN_STIFFNESS,
        damping=5.0,
    )
    skin.add_geom(
        name="drum_skin",
        type=cylinder,
        size=[r - 0.002, _SKIN_HALF_THICKNESS, 0],
        pos=[0, 0, 0.003 - _SKIN_HALF_THICKNESS],
        rgba=list(_SKIN_RGBA),
        mass=0.05,
    )
    skin.add_site(name="drum_skin_centre", pos=[0, 0, 0.002], size=[0.005, 0, 0])
    # The skin's underside is level with the rim's top: only the spring may hold it, or it could not give.
    spec.add_exclude(bodyname1="drum", bodyname2="drum_skin")
    scene.add_distractors(spec, variation.distractors)


def ground_truth_plan(variation: PlayDrumVariation) -> TaskPlan:
    """One Hit per beat letter, by its arm, with its force."""
    return TaskPlan(
        steps=tuple(
            Step(skill="Hit", arm=arm, object="drum", force=force)
            for arm, force in zip(variation.arms, variation.forces, strict=True)
        )
    )


def perform(variation: PlayDrumVariation, rng: np.random.Generator) -> Performance:
    """A person drumming the beat."""
    plan = ground_truth_plan(variation)
    script = Script(rng)
    top = variation.height + 0.003

    def contact(side: str) -> Pose:
        s = mirror(side)
        # Each hand strikes its own half of the skin near the rim, fingers forward, not crossing over.
        point = (variation.x + s * variation.radius * 0.5, variation.y - variation.radius * 0.45, top)
        return Pose(point=point, euler=(math.pi / 2 - s * 0.08, 0.1, s * 0.08), gap=0.09, anchor="palm")

    for side in sorted(set(variation.arms)):
        script.reach(side, contact(side).moved(dz=_HOVER), lift=0.04, advance=False)
    script.t = max(script.key_time(side) for side in set(variation.arms))
    script.pause()
    next_hit = script.t + script.duration(0.5)
    for index, (step, letter) in enumerate(zip(plan.steps, variation.beat, strict=True)):
        side = step.arm
        lift = _BACKSWING[letter]
        swing = script.duration(0.28 if letter == "L" else 0.2)
        strike = script.duration(0.1 if letter == "L" else 0.13)
        script.t = max(script.t, next_hit - swing - strike, script.key_time(side))
        script.ready_to_contract(side, audible=True)
        raise_start, _ = script.move(side, contact(side).moved(dz=_HOVER + lift), swing)
        start, hit_time = script.move(side, contact(side), strike)
        _, rebound_end = script.move(side, contact(side).moved(dz=_HOVER), 0.25)
        script.contraction(side, raise_start, rebound_end, step.force)
        depth = _MAX_DEPTH * step.force / 100.0
        script.joint("drum_skin_slide", hit_time - 0.03, 0.0)
        script.joint("drum_skin_slide", hit_time, -depth)
        script.joint("drum_skin_slide", hit_time + 0.12, 0.0)
        script.sound(hit_time, "impact", step.force, 0.0, "drum")
        script.span(index, start, hit_time + 0.05)
        next_hit = hit_time + variation.interval * float(np.exp(rng.normal(0, 0.06)))
    return script.finish(plan)


_REFERENCE_SEED = 5
# Both arms strike their own half of the skin: the drum stays where each reaches pointing down.
_TRIAL_X = (-0.08, 0.08)  # [m]
_TRIAL_Y = (0.5, 0.65)  # [m]
# A strike starts 10 cm above the skin, half a radius in from the centre: on a tall drum at the far
# corners that is out of an arm's reach.
_STRIKE_START = 0.1  # [m]
_LAYOUT_TRIES = 50
LOUD_DIP = 0.0043
"""[m] skin dip from which a strike is loud: about a force-50 ``Hit``'s, between the tiers. A ``Hit`` peaks
at its force's Newtons on any arm, so the dip is that over the skin's stiffness: measured on both arms
of both robots (ALOHA and KUKA), 6 trial drums each, light hits (18-23) dip 1.8-2.7 mm, firm ones
(81-92) 6.7-7.8 mm; single hits of force 33 dip at most 3.4 mm, of 50 4.25-4.6 mm, of 67 at least
5.7 mm."""
_STRUCK_DIP = 0.001  # [m] a strike begins (at rest the skin sags 0.2 mm; the lightest strike dips 1.8 mm)
_RELEASED_DIP = 0.0005  # [m] ... and ends
_BOUNCE = 0.1  # [s] a dip this soon after the last one is the same strike bouncing


def reference() -> PlayDrumVariation:
    """A four-hit beat, loud and soft, both hands taking turns."""
    rng = np.random.default_rng(_REFERENCE_SEED)
    return trial_variation(sample_variation(rng, beat="LSSL", hands="both"), rng, False)


def trial_variation(
    variation: PlayDrumVariation, rng: np.random.Generator, unseen: bool, robot: str = DEFAULT_ROBOT
) -> PlayDrumVariation:
    """The same beat, hands, forces and tempo; a new drum (size, colour) where every arm of ``robot`` reaches.

    Raises:
        MissingArmError: the robot lacks an arm that strikes.
    """
    del unseen  # drums have no unseen kinds
    model = get_robot(robot)
    model.require_arms(variation.arms, TASK.name)
    for _ in range(_LAYOUT_TRIES):
        radius = round(float(rng.uniform(0.1, 0.13)), 4)
        height = round(float(rng.uniform(0.15, 0.22)), 4)
        ((x, y),) = scene.sample_positions(rng, [radius + 0.03], (_TRIAL_X, _TRIAL_Y), model.base_discs)
        if _every_arm_reaches(model.arms.values(), x, y, radius, height):
            break
    else:
        raise VariationError(f"cannot place a drum where every arm of {robot!r} reaches its skin")
    return dataclasses.replace(
        variation,
        radius=radius,
        height=height,
        shell_rgba=_SHELL_COLOURS[int(rng.integers(len(_SHELL_COLOURS)))],
        x=round(x, 4),
        y=round(y, 4),
        distractors=(),
    )


def _every_arm_reaches(arms: Iterable[Embodiment], x: float, y: float, radius: float, height: float) -> bool:
    """Whether each arm reaches the start of its strike, above its own half of the skin."""
    return all(
        arm.reach.reaches([x + np.sign(arm.reach.base[0]) * radius / 2, y, height + _STRIKE_START])
        for arm in arms
    )


class DrumJudge:
    """Hears the drum from its skin's slide every physics step: each strike's dip, peak force, striker."""

    def __init__(self, variation: PlayDrumVariation, sim) -> None:
        self._beat = variation.beat
        self._adr = sim.model.joint("drum_skin_slide").qposadr[0]
        self._skin = sim.subtree(["drum_skin"])
        self._rest = frozenset(range(sim.model.nbody)) - sim.subtree(["drum"])
        self._open: dict | None = None
        self._released = -math.inf
        self.strikes: list[dict] = []
        sim.observers.append(self)

    def __call__(self, sim) -> None:
        """Watch the skin after one physics step (a brief strike lasts a few dozen of them)."""
        dip = -float(sim.data.qpos[self._adr])
        strike = self._open
        if strike is None and dip > _STRUCK_DIP:
            if self.strikes and sim.time - self._released < _BOUNCE:
                strike = self.strikes[-1]
            else:
                strike = {"time": round(sim.time, 3), "by": self._striker(sim), "dip_mm": 0.0, "newtons": 0.0}
                self.strikes.append(strike)
            self._open = strike
        if strike is None:
            return
        strike["dip_mm"] = max(strike["dip_mm"], round(dip * 1000, 2))
        strike["newtons"] = max(strike["newtons"], round(sim.contact_force(self._skin, self._rest), 2))
        if dip < _RELEASED_DIP:
            self._open = None
            self._released = sim.time

    def _striker(self, sim) -> str | None:
        """The body that touches the skin (a robot's finger), if any."""
        model, contacts = sim.model, sim.data.contact
        for geom1, geom2 in zip(
            contacts.geom1[: sim.data.ncon], contacts.geom2[: sim.data.ncon], strict=True
        ):
            bodies = {int(model.geom_bodyid[geom1]), int(model.geom_bodyid[geom2])}
            if bodies & self._skin and bodies & self._rest:
                return model.body(next(iter(bodies & self._rest))).name
        return None

    def outcome(self) -> Outcome:
        """Success: the strikes heard, loud or soft by the skin's dip, are the beat's letters in order."""
        heard = "".join("L" if s["dip_mm"] >= LOUD_DIP * 1000 else "S" for s in self.strikes)
        dips = ", ".join(f"{s['dip_mm']:g}" for s in self.strikes) or "none"
        return Outcome(
            heard == self._beat,
            f"heard {heard or 'nothing'} (skin dips {dips} mm, loud from {LOUD_DIP * 1000:g}); "
            f"needed {self._beat}",
            {"strikes": self.strikes, "heard": heard, "beat": self._beat},
        )


def oracle(variation: PlayDrumVariation) -> str:
    """One Hit per beat letter, in order, by its hand, with its force."""
    hits = zip(variation.arms, variation.forces, variation.beat, strict=True)
    return skill_program(
        "Hit", (f"Hit({arm!r}, 'drum', {force:g})  # {letter}" for arm, force, letter in hits)
    )


def _default_mode(rng: np.random.Generator) -> str:
    roll = rng.random()
    return "right" if roll < 0.5 else ("both" if roll < 0.85 else "left")


TASK = module_task(
    __name__,
    summary="strike a hand drum in a beat of loud and soft hits, with one hand or both",
    tags=frozenset({"analysis", "robot"}),
    force_modality="audio",
    objects=("drum",),
    aliases={"drum": ("drum_skin", "hand_drum", "bongo", "djembe", "tom")},
    overrides=(
        Override("beat", str, "the beat as letters L (loud) and S (soft), 2-8 hits, e.g. LSSL"),
        Override("hands", str, "which hands strike: right, left or both (taking turns)"),
    ),
    variation_type=PlayDrumVariation,
    judge=DrumJudge,
)
