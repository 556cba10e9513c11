"""Hand stage of the built-in reasoner: hand actions from fingertip kinematics, with or without force events.

Each rule reads one physical trace of a hand (:class:`~chain_of_modality.reasoning.builtin.trace.HandTrace`):
grasps and releases (:mod:`~chain_of_modality.reasoning.builtin.grips`), twists
(:mod:`~chain_of_modality.reasoning.builtin.twists`), wipe strokes, presses and hits
(:mod:`~chain_of_modality.reasoning.builtin.strokes`); a **travel** is the grip point carried a
long way (a tenth of the image or more), and a single travel carries the held object to a target
(**move**, or **push** when it is the last one: the object is pushed into the place it stays).

With force events (Chain-of-Modality: the hand stage builds on the force stage) each event of the
armband arm (EMG) or each sound (audio) is read as one action, and the moments between events are
searched for force-free actions (an open hand turning back, a release). Without force, every hand
is segmented by its motion alone; the hand without an armband always is.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.demo.manifest import CameraIntrinsics
from chain_of_modality.hands.tracks import HANDS
from chain_of_modality.reasoning.analysis_text import HandFinding
from chain_of_modality.reasoning.builtin.force import force_kind_of
from chain_of_modality.reasoning.builtin.grips import (
    between_events,
    grasp_before_stroke,
    grasping_events,
    kept_grips,
    presses_of_idle_grips,
    read_event,
    seen_from_above,
)
from chain_of_modality.reasoning.builtin.strokes import (
    STROKE_FRACTION,
    braces_from_motion,
    grip_dips,
    hit_of,
    stroke_events,
)
from chain_of_modality.reasoning.builtin.trace import (
    TRAVEL_FRACTION,
    HandTrace,
    grip_spans,
    hand_traces,
    side_of,
)
from chain_of_modality.reasoning.builtin.twists import MIN_TWIST_DEG, rotation_runs, twist, wind_back
from chain_of_modality.reasoning.errors import MissingModalityError
from chain_of_modality.signals import ForceEvent

_STRIKE_SPEED_FRACTION = 0.6  # [image widths / s] a hit swings down at least this fast
_TWIST_NEAR_GRIP_S = 1.0  # [s] without force, a turn counts while holding or just after letting go


def hand_stage(demo: MultimodalDemo, force: Sequence[ForceEvent] | None) -> list[HandFinding]:
    """The hand actions, tied to the force events when there are any (None: without force).

    Raises:
        MissingModalityError: the demo has no fingertip tracks.
    """
    if demo.hands is None:
        raise MissingModalityError(f"{demo.path.name}: no hands.json: run `com hands` first")
    traces = hand_traces(demo.hands)
    mirrored = demo.manifest.mirrored
    if force is None:
        actions = [a for trace in traces.values() for a in actions_from_motion(trace, mirrored)]
        return sorted(actions, key=lambda a: a.start)
    return actions_with_force(
        traces,
        list(force),
        force_kind=force_kind_of(demo),
        armband=demo.manifest.armband,
        mirrored=mirrored,
        camera=demo.manifest.camera,
    )


def actions_with_force(
    traces: dict[str, HandTrace],
    force: list[ForceEvent],
    *,
    force_kind: str,
    armband: str | None,
    mirrored: bool = False,
    camera: CameraIntrinsics | None = None,
) -> list[HandFinding]:
    """Hand actions read event by event (Chain-of-Modality's hand stage after its force stage).

    Args:
        traces: both hands' kinematics.
        force: the force stage's events.
        force_kind: ``emg`` (the events are the armband arm's contractions) or ``audio`` (sounds,
            made by either hand).
        armband: the arm wearing the EMG armband; None: unknown (taken as the hand that moves
            most during the events).
        mirrored: the video is mirrored (a selfie view): on-screen left/right and turning sense flip.
        camera: the camera's intrinsics, to read twist angles on the table plane; None: on screen.

    Returns:
        The actions of both hands, in time order.
    """
    if force_kind == "audio":
        actions = [hit_of(traces, event, i, mirrored) for i, event in enumerate(force)]
        return sorted(actions, key=lambda a: a.start)
    arm = armband or _busiest_hand(traces, force)
    actions = _armband_actions(traces[arm], force, mirrored, camera)
    for side in HANDS:
        if side != arm:
            actions += braces_from_motion(traces[side])
    return sorted(actions, key=lambda a: a.start)


def actions_from_motion(trace: HandTrace, mirrored: bool = False) -> list[HandFinding]:
    """One hand's actions from its motion alone: grip closings and openings, turns, dips, travels.

    Used without force (the hand stage segments by hand motion only) and for the hand without an
    armband. Aperture changes during fast turns are left out: a turning grip seen edge-on looks
    closed (foreshortening), though the fingers do not move.
    """
    actions: list[HandFinding] = []
    grips = grip_spans(trace)
    for start, end in grips:
        actions.append(HandFinding(trace.side, "grasp", max(start - 0.3, 0.0), start))
        if end < trace.times[-1]:
            actions.append(HandFinding(trace.side, "release", end, end + 0.3))
    for start, end, rotation in rotation_runs(trace):
        near_grip = any(s - _TWIST_NEAR_GRIP_S <= start and end <= e + _TWIST_NEAR_GRIP_S for s, e in grips)
        if near_grip:
            actions.append(twist(trace.side, start, end, rotation, None, mirrored))
    travels = [
        (start, end)
        for start, end in grips
        if np.hypot(*trace.displacement(start, end)) >= TRAVEL_FRACTION * trace.width
    ]
    for start, end in travels:
        actions.append(
            HandFinding(
                trace.side, "move", start, end, direction=side_of(trace.displacement(start, end), mirrored)
            )
        )
    for start, bottom, end, speed in grip_dips(trace):
        if any(s <= bottom <= e for s, e in grips):
            continue
        strike = speed >= _STRIKE_SPEED_FRACTION * trace.width
        actions.append(HandFinding(trace.side, "hit" if strike else "press", start, end))
    return sorted(actions, key=lambda a: a.start)


def _armband_actions(
    trace: HandTrace, force: list[ForceEvent], mirrored: bool, camera: CameraIntrinsics | None
) -> list[HandFinding]:
    """The armband hand's actions: one reading per contraction, force-free actions between them.

    A contraction of a hand that holds nothing and then carries something grasped it (nothing is
    carried without a grip), even when the aperture hardly changes (a grip as wide as the open
    hand); one whose grip closes and opens again without a turn or a carry is a press.
    """
    readings = [read_event(trace, event) for event in force]
    travels = [r.travels(trace.width) for r in readings]
    readings = seen_from_above(trace, readings, travels, camera)
    grasps = grasping_events(readings, travels)
    sweeps = [bool(np.hypot(*r.travel) >= STROKE_FRACTION * trace.width) for r in readings]
    strokes = stroke_events(readings, sweeps, grasps, [event.level for event in force])
    # A holding hand that tightens its grip and shifts what it holds (a plug from the box it was
    # squared on into the strip beside it) carries it, however short the way.
    shoves = [
        r.closes and i not in grasps and sweep
        for i, (r, sweep) in enumerate(zip(readings, sweeps, strict=True))
    ]
    transports = [i for i, moves in enumerate(travels) if (moves or shoves[i]) and i not in strokes]
    actions: list[HandFinding] = []
    holding = False
    for i, (event, reading) in enumerate(zip(force, readings, strict=True)):
        grasped = i in grasps and not holding
        twists = abs(reading.rotation) >= MIN_TWIST_DEG
        if grasped and reading.opens and not twists and not travels[i]:
            actions.append(HandFinding(trace.side, "press", event.start, event.end, i))
            continue
        stroke_start = event.start
        if grasped and i in strokes:
            actions.append(grasp_before_stroke(trace, event, force[i - 1].end if i else 0.0, i))
            holding, stroke_start = True, actions[-1].end
        elif grasped:
            actions.append(HandFinding(trace.side, "grasp", event.start, event.start + 0.3, i))
            holding = True
        if i in strokes:
            direction = side_of(reading.travel, mirrored)
            actions.append(
                HandFinding(trace.side, "wipe", max(stroke_start, event.start), event.end, i, direction)
            )
            holding = True  # a wiping hand holds its tool, whatever its grip looked like between strokes
        elif i in transports:
            if not grasped:  # a new contraction of a holding hand tightens its grip first
                actions.append(HandFinding(trace.side, "grasp", event.start, event.start + 0.3, i))
            kind = "push" if i == transports[-1] and i != transports[0] else "move"
            actions.append(HandFinding(trace.side, kind, event.start + 0.3, event.end, i))
        elif holding and twists:
            start = event.start + 0.3 if grasped else event.start
            actions.append(twist(trace.side, start, event.end, reading.angle, i, mirrored))
        elif not grasped:
            actions.append(HandFinding(trace.side, "press", event.start, event.end, i))
        if holding and reading.opens:
            actions.append(HandFinding(trace.side, "release", event.end, event.end + 0.3, i))
            holding = False
        following = force[i + 1].start if i + 1 < len(force) else trace.times[-1]
        between, holding = between_events(trace, event.end, following, holding, mirrored)
        actions += between
    return wind_back(presses_of_idle_grips(kept_grips(actions)))


def _busiest_hand(traces: dict[str, HandTrace], force: list[ForceEvent]) -> str:
    """The hand whose grip point travels most during the force events (the arm whose muscles work)."""

    def path(trace: HandTrace) -> float:
        steps = np.hypot(*np.diff(trace.centre, axis=0).T)
        inside = np.zeros(len(steps), dtype=bool)
        for event in force:
            inside |= trace.window(event.start, event.end)[1:]
        return float(np.nansum(steps[inside]))

    return max(HANDS, key=lambda side: path(traces[side]))


def holds_for_other(hands: Sequence[HandFinding], index: int) -> bool:
    """Whether grasp ``index`` is never released and the other hand acts at least twice meanwhile."""
    grasp = hands[index]
    later = hands[index + 1 :]
    released = any(a.arm == grasp.arm and a.action == "release" for a in later)
    others = sum(a.arm != grasp.arm for a in later)
    return not released and others >= 2


def carry_after(hands: Sequence[HandFinding], index: int) -> float | None:
    """End [s] of the first carry (move, push, wipe) of grasp ``index``'s hand before it lets go, or None."""
    arm = hands[index].arm
    for action in hands[index + 1 :]:
        if action.arm != arm:
            continue
        if action.action == "release":
            return None
        if action.action in ("move", "push", "wipe"):
            return action.end
    return None
