"""The scripted human performance: what the person does, when, how hard, and what it sounds like.

This module is the contract between the task scripts (``tasks/``), the renderer (``synth/render.py``)
and the sensor models (``synth/emg.py``, ``synth/audio.py``). A :class:`Performance` holds the
ground-truth plan with time spans, the muscle effort of each arm at ``FORCE_RATE``, the sounds the
scene makes, and the keyframes the renderer animates (hands, object joints, objects carried in a
hand, geoms that vanish).

Force events, defined once (:func:`contractions`):

A *contraction* is one period of muscle effort of one arm, with the arm resting (effort at its
floor for at least ``MIN_REST_S``) before and after. The plan's steps of each arm map to
contractions in order:

- ``Grasp`` ends the arm's current contraction, if any, and starts a new one: the hand squeezes.
- ``Twist``, ``Lift``, ``Insert``, ``Push_towards`` and ``Move_to`` *while the hand holds what it
  grasped* continue that grasp's contraction: grasp, twist and release of a cap is ONE event.
- ``Insert``, ``Push_towards`` and ``Move_to`` with a force, when nothing is held, are one
  contraction each; ``Twist``, ``Lift`` and ``Move_to`` without force and without a hold are none.
- ``Press``, ``Hit`` and ``Wipe`` are one contraction each, also with a tool in the hand (the
  grip on a light tool such as an eraser is held at rest level between strokes).
- ``Release`` ends the current contraction.

Every contraction lasts at least ``MIN_CONTRACTION_S`` (an EMG detector drops shorter twitches;
for a hit the arm is tense from the backswing to the rebound).

An armband on one arm registers that arm's contractions; a microphone registers the *audible*
contractions of both arms, those with a step that makes a sound (a twist while holding, an
insertion, a push, a press, a hit, a wipe; a grasp alone is silent). :func:`force_event_count`
gives that number, which a force-event detector must find in the synthetic signals.

Effort levels follow the plan's force of the step (0-100): light 18-30, medium 40-60, firm 75-95,
so every contraction's peak falls in the tier of its steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.skills import ARMS

FORCE_RATE = 200.0
"""Sample rate [Hz] of :attr:`Performance.force`."""

MIN_REST_S = 0.4
"""Shortest rest [s] of an arm between two of its contractions, and between two audible events."""

MIN_CONTRACTION_S = 0.65
"""Shortest contraction [s] of the scripts."""

REST_EFFORT = 4.0
"""Effort [0-100] of a relaxed arm (muscle tone, holding a light tool, moving without load)."""

EFFORT_TIERS: Mapping[str, tuple[float, float]] = {
    "light": (18.0, 30.0),
    "medium": (40.0, 60.0),
    "firm": (75.0, 95.0),
}
"""Effort range [0-100] of each force tier used by the scripts (tier bounds 34 and 67 lie between)."""

SoundKind = Literal["impact", "friction"]
Anchor = Literal["grip", "middle_tip", "palm"]

_HOLD_CONTINUERS = frozenset({"Twist", "Lift", "Insert", "Push_towards", "Move_to"})
_OWN_CONTRACTION = frozenset({"Press", "Hit", "Wipe"})
_UNHELD_FORCE = frozenset({"Insert", "Push_towards", "Move_to"})
_AUDIBLE = frozenset({"Insert", "Push_towards", "Press", "Hit", "Wipe"})


@dataclass(frozen=True)
class SoundEvent:
    """One sound the scene makes.

    Attributes:
        time: onset [s].
        kind: ``"impact"`` (hit, press, insertion click) or ``"friction"`` (wipe, twist).
        loudness: 0..1, from the force of the step (force / 100).
        duration: [s]; about 0 for impacts (the sound model decides the ring), the stroke
            length for friction.
        material: timbre hint: ``"drum"``, ``"wood"``, ``"plastic"``, ``"board"``, ``"metal"``, ...
    """

    time: float
    kind: SoundKind
    loudness: float
    duration: float
    material: str


@dataclass(frozen=True, eq=False)
class HandKeyframes:
    """Keyframes of one hand; the animator eases between consecutive keyframes (minimum jerk).

    A keyframe places one *anchor* of the hand at a point: ``"grip"`` is the midpoint between the
    thumb tip and the middle fingertip, ``"middle_tip"`` the middle fingertip, ``"palm"`` the
    centre of the palm's inner surface. Each segment between two keyframes moves the anchor of
    its END keyframe, so rotations (a twist) turn about that anchor and a grasped object stays put.

    Attributes:
        times: (k,) strictly increasing [s].
        points: (k, 3) world position of the anchor [m].
        euler: (k, 3) hand orientation as (yaw, pitch, roll) [rad]: R = Rz(yaw) Ry(pitch) Rx(roll)
            applied to the hand frame (x along the fingers, z out of the back of the hand);
            (0, 0, 0) is a flat hand, palm down, fingers along world +x.
        aperture: (k,) gap between the thumb and middle finger pads [m] (the width of what is
            held); the animator closes the fingers to it, within what the hand can do.
        anchors: (k,) anchor name of each keyframe.
    """

    times: np.ndarray
    points: np.ndarray
    euler: np.ndarray
    aperture: np.ndarray
    anchors: tuple[Anchor, ...]


@dataclass(frozen=True, eq=False)
class JointKeyframes:
    """Keyframes of one named object joint, eased like the hands.

    Attributes:
        times: (k,) strictly increasing [s].
        values: (k, dof) joint positions: hinge [rad] or slide [m] with dof 1, free joint
            (x, y, z [m], qw, qx, qy, qz) with dof 7.
    """

    times: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class Attachment:
    """An object carried by a hand: its free joint follows the hand's grip frame.

    Between ``start`` and ``end`` the object keeps the pose relative to the grip frame that it
    had at ``start`` (a grasp); at ``end`` it stays where the hand left it (a release). Before
    its first attachment it is where the scene put it. A carried object has no joint keyframes.

    Attributes:
        joint: name of the object's free joint.
        hand: ``"left"`` or ``"right"``.
        start: [s].
        end: [s].
        turn: optional in-hand rotation over the attachment, as (axis (3,) in the grip frame,
            angle [rad], t0 [s], t1 [s]): the object pivots in the fingers (reorienting a plug).
    """

    joint: str
    hand: str
    start: float
    end: float
    turn: tuple[tuple[float, float, float], float, float, float] | None = None


@dataclass(frozen=True, eq=False)
class Performance:
    """One scripted human demonstration of a task.

    Attributes:
        duration: [s].
        plan: the ground-truth plan, every step with its ``start``/``end`` [s].
        force: (n, 2) effort of the [left, right] arm, 0..100, at ``FORCE_RATE`` from t = 0
            (n = round(duration * FORCE_RATE) + 1): the muscle effort the person applies.
        sounds: the sounds the scene makes, in time order.
        armband: the arm an EMG armband is worn on (the acting arm, :func:`armband_arm`).
        hands: keyframes of the ``"left"`` and ``"right"`` hand.
        joints: keyframes of named object joints (cap hinge, drum skin, ...).
        attachments: objects carried in a hand.
        vanish: geom name -> time [s] from which the geom is no longer there (wiped ink).
        tremor_seed: seed of the hands' physiological tremor and sway, so that a rendering is
            reproducible from the performance alone.
    """

    duration: float
    plan: TaskPlan
    force: np.ndarray
    sounds: tuple[SoundEvent, ...]
    armband: str
    hands: Mapping[str, HandKeyframes]
    joints: Mapping[str, JointKeyframes] = field(default_factory=dict)
    attachments: tuple[Attachment, ...] = ()
    vanish: Mapping[str, float] = field(default_factory=dict)
    tremor_seed: int = 0

    @property
    def force_times(self) -> np.ndarray:
        """(n,) sample times of :attr:`force` [s]."""
        return np.arange(len(self.force)) / FORCE_RATE


@dataclass(frozen=True)
class Contraction:
    """One contraction of one arm, as the plan defines it (see the module docstring).

    Attributes:
        arm: ``"left"`` or ``"right"``.
        steps: indices into the plan's steps that the contraction covers, in order.
        audible: whether one of its steps makes a sound.
    """

    arm: str
    steps: tuple[int, ...]
    audible: bool


def contractions(plan: TaskPlan) -> list[Contraction]:
    """The plan's contractions, ordered by their first step.

    Args:
        plan: a plan (time spans are not needed).

    Returns:
        Every contraction of both arms.
    """
    found = [
        Contraction(arm, tuple(group), any(_audible(plan.steps[i]) for i in group))
        for arm in ARMS
        for group in _step_groups(plan, arm)
    ]
    found.sort(key=lambda contraction: contraction.steps[0])
    return found


def _step_groups(plan: TaskPlan, arm: str) -> list[list[int]]:
    """Indices of one arm's steps, grouped into contractions by the rules of the module docstring."""
    groups: list[list[int]] = []
    held: list[int] | None = None  # the contraction of the current grasp, while it lasts
    for index, step in enumerate(plan.steps):
        if step.arm != arm:
            continue
        if step.skill == "Grasp":
            held = [index]
            groups.append(held)
        elif step.skill == "Release":
            held = None
        elif step.skill in _OWN_CONTRACTION:
            held = None
            groups.append([index])
        elif step.skill in _HOLD_CONTINUERS and held is not None:
            held.append(index)
        elif step.skill in _UNHELD_FORCE and step.force is not None:
            groups.append([index])
    return groups


def force_event_count(plan: TaskPlan, arm: str | None = None) -> int:
    """How many force events the force sensor of a demonstration registers.

    Args:
        plan: the ground-truth plan.
        arm: the arm wearing the EMG armband; None for a microphone, which hears the audible
            contractions of both arms.

    Returns:
        The number of contractions the sensor sees (see the module docstring).
    """
    return sum(
        1
        for contraction in contractions(plan)
        if (contraction.arm == arm if arm is not None else contraction.audible)
    )


def armband_arm(plan: TaskPlan) -> str:
    """The acting arm, which wears the armband: the arm whose effort the force stage must read.

    That is the arm with more contractions; on a tie, the one doing more within them (a grip that
    twists a cap, not the bare hold of the bottle: with one twist both arms contract once, and an
    armband on the holding arm would hide the twist); right when they still tie.
    """
    counts = {arm: [0, 0] for arm in ARMS}  # [contractions, steps beyond the grasp]
    for contraction in contractions(plan):
        counts[contraction.arm][0] += 1
        counts[contraction.arm][1] += sum(plan.steps[i].skill != "Grasp" for i in contraction.steps)
    return "left" if counts["left"] > counts["right"] else "right"


def _audible(step: Step) -> bool:
    """Whether a step of a contraction makes a sound (a Twist in a contraction is one while holding)."""
    if step.skill == "Move_to":
        return step.force is not None
    return step.skill in _AUDIBLE or step.skill == "Twist"


def time_scaled(performance: Performance, factor: float) -> Performance:
    """The same demonstration performed ``factor`` times slower (> 1) or faster (< 1).

    Every time stretches: the plan's spans, the effort profile (resampled at ``FORCE_RATE``), the
    sounds' onsets and friction strokes (impacts keep their own ring), the hand and joint keyframes,
    carried objects and wiped ink. Forces, positions and the sequence of actions stay the same.
    """
    if factor <= 0:
        raise ValueError(f"time scale must be positive, not {factor:g}")
    duration = performance.duration * factor
    times = np.arange(int(round(duration * FORCE_RATE)) + 1) / FORCE_RATE
    source = performance.force_times * factor
    force = np.stack([np.interp(times, source, performance.force[:, arm]) for arm in range(2)], axis=1)
    steps = tuple(
        step.model_copy(
            update={
                "start": None if step.start is None else step.start * factor,
                "end": None if step.end is None else step.end * factor,
            }
        )
        for step in performance.plan.steps
    )
    sounds = tuple(
        replace(s, time=s.time * factor, duration=s.duration * factor if s.kind == "friction" else s.duration)
        for s in performance.sounds
    )
    hands = {side: replace(keys, times=keys.times * factor) for side, keys in performance.hands.items()}
    joints = {name: replace(keys, times=keys.times * factor) for name, keys in performance.joints.items()}
    attachments = tuple(
        replace(
            a,
            start=a.start * factor,
            end=a.end * factor,
            turn=None if a.turn is None else (a.turn[0], a.turn[1], a.turn[2] * factor, a.turn[3] * factor),
        )
        for a in performance.attachments
    )
    return replace(
        performance,
        duration=duration,
        plan=TaskPlan(steps=steps),
        force=force,
        sounds=sounds,
        hands=hands,
        joints=joints,
        attachments=attachments,
        vanish={geom: t * factor for geom, t in performance.vanish.items()},
    )
