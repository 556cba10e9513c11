"""Hand stage of the built-in reasoner: hand actions from fingertip kinematics, with or without force events.

Each rule reads one physical trace of a hand (see :class:`HandTrace`):

- a **grasp** is the thumb-middle aperture closing on something (it falls by a good part of the
  open hand's span); a **release** is it opening again while the hand holds something;
- a **twist** is the thumb-to-middle vector turning: a wrist rotation turns the line between the
  two fingertips with it, in the same sense as seen from above; a camera in front of the table
  (chest or tripod, not mirrored) sees a counterclockwise turn from above as counterclockwise on
  screen, so the sign of the on-screen rotation is the twist's sense (flipped for a mirrored view);
- a **travel** is the grip point carried a long way (a tenth of the image or more); travels of a
  holding hand that go back and forth are **wipe** strokes (wiping reciprocates), a single travel
  carries the held object to a target (**move**, or **push** when it is the last one: the object is
  pushed into the place it stays);
- a **press** is a contraction with the hand open and in place (fingertips pushed into something),
  also one that looks like a grasp but is let go with nothing twisted, carried or wiped meanwhile;
  the hand without an armband presses where its grip point dips while it wanders (a hold stays put);
  a **hit** is an impact heard while a hand swings down fast.

With force events (Chain-of-Modality: the hand stage builds on the force stage) each event of the
armband arm (EMG) or each sound (audio) is read as one action, and the moments between events are
searched for force-free actions (an open hand turning back, a release). Without force, every hand
is segmented by its motion alone; the hand without an armband always is.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from chain_of_modality.demo.manifest import CameraIntrinsics
from chain_of_modality.hands.features import hand_motion
from chain_of_modality.hands.tracks import HANDS, HandTracks, fill_gaps
from chain_of_modality.reasoning.analysis_text import ForceFinding, HandFinding
from chain_of_modality.reasoning.twist_view import wrist_turns

MIN_TWIST_DEG = 45.0
"""Smallest wrist rotation [deg] read as a twist: the plan metric's angle tolerance, below which a
turn is as likely tracker drift as a deliberate twist."""

_SMOOTHING_S = 0.1  # [s] fingertip smoothing: tracker jitter is faster than any hand action
_MAX_GAP_S = 0.5  # [s] tracker dropouts shorter than this are interpolated over
_CLOSE_FRACTION = 0.8  # a grasp: the aperture falls below this share of the open hand's
_CLOSED_FRACTION = 0.5  # without force, a hand is closed below this share of its open aperture
_BRACE_CLOSED_FRACTION = 0.7  # a hold of a wide body (a bottle) closes the hand less; stillness confirms it
_OPEN_PERCENTILE = 98.0  # the open hand's span: a high percentile of the aperture (a tracker glitch is rarer)
_OPEN_FACTOR = 1.5  # a release: the aperture grows by at least this factor
_WIND_BACK_S = 0.5  # [s] an unseen last wind-back's span, after the release
_GRASP_LOOK_S = (0.8, 0.8)  # [s] before / after an event onset, where its grasp happens
_RELEASE_LOOK_S = (0.5, 0.7)  # [s] before / after an event end, where its release happens
_MIN_OPEN_S = 0.15  # [s] a grip that opens stays open at least this long
_SPREAD_FACTOR = 2.5  # a grip spreading this much is let go even by a moving hand
_OPENING_REST_S = 0.3  # [s] a releasing hand has not been carried far in this long before its grip opens
_TRAVEL_FRACTION = 0.12  # a travel: the grip point moves this share of the image width or more
_STROKE_FRACTION = 0.05  # a wipe stroke sweeps this share of the width (a rub needs no long carry)
_RETURN_FRACTION = 0.4  # a wipe's return stroke ends within this share of the longer stroke from the start
_SIDEWAYS_SHARE = 0.5  # a stroke left or right moves across the image at least half as much as along it
_STROKE_LEVEL_RATIO = 2.0  # a wipe's strokes hold forces within this factor of each other
_DIP_FRACTION = 0.03  # a press or strike without force: the grip point dips this share of the width
_STRIKE_SPEED_FRACTION = 0.6  # [image widths / s] a hit swings down at least this fast
_STILL_SPEED_FRACTION = 0.06  # [image widths / s] slower than this before a sound, a hand rests
_STRIKE_LOOK_S = 0.3  # [s] before a sound, where the striking hand swings
_ROTATION_RATE_DEG_S = 60.0  # a twist turns at least this fast, throughout
_FAST_ROTATION_DEG_S = 150.0  # aperture changes during turns this fast are foreshortening
# A forearm turns through about 150-180 degrees from full pronation to full supination: a hand turns
# no more in one grip. A longer turn read through the camera is foreshortening (and a robot's wrist,
# taking the turn from mid-range, may not reach it).
_MAX_TURN_DEG = 180.0
_MERGE_GAP_S = 0.15  # [s] rotation runs closer than this are one twist
_MIN_HOLD_S = 0.4  # [s] a motion-only grasp holds at least this long
_SETTLE_S = 0.5  # [s] a closing grip settles on what it holds within this long
_BRACE_MIN_S = 2.0  # [s] a hold this long steadies an object for the other hand
_TWIST_NEAR_GRIP_S = 1.0  # [s] without force, a turn counts while holding or just after letting go
_PRESS_LIFT_SHARE = 0.5  # a pressing hand lifts about half as far as it pushed, then moves on
_DEGENERATE_SHARE = 0.5  # a grip narrower than this share of its held median has no reliable direction
_STILL_FRACTION = 0.03  # a brace's grip point stays within this share of the image width (5th-95th pct)


@dataclass(frozen=True)
class HandTrace:
    """One hand's kinematics on the frame clock, tracker gaps up to half a second filled.

    Attributes:
        side: ``left`` or ``right``.
        times: (n,) [s].
        aperture: (n,) thumb tip to middle fingertip distance [px], NaN unseen.
        angle: (n,) unwrapped angle of the thumb-to-middle vector [deg], counterclockwise on
            screen positive.
        centre: (n, 2) grip point, the midpoint of the two tips [px], NaN unseen.
        width: image width [px], the scale of every distance rule.
        tips: (n, 2, 2) smoothed thumb tip ([:, 0]) and middle fingertip ([:, 1]) [px], for
            reading turns through the camera (:mod:`~chain_of_modality.reasoning.twist_view`);
            None: not kept (turns are read on screen).
    """

    side: str
    times: np.ndarray
    aperture: np.ndarray
    angle: np.ndarray
    centre: np.ndarray
    width: int
    tips: np.ndarray | None = None

    def window(self, start: float, end: float) -> np.ndarray:
        """(n,) bool: frames within [start, end] [s]."""
        return (self.times >= start) & (self.times <= end)

    def extreme(self, values: np.ndarray, start: float, end: float, kind: str) -> float:
        """``max``/``min``/``median`` of ``values`` over the seen frames in [start, end]; NaN if none."""
        chosen = values[self.window(start, end)]
        chosen = chosen[np.isfinite(chosen)]
        if not len(chosen):
            return math.nan
        return float({"max": np.max, "min": np.min, "median": np.median}[kind](chosen))

    def point(self, time: float) -> np.ndarray:
        """(2,) grip point [px] at the seen frame nearest ``time``; NaN if the hand is never seen."""
        seen = np.flatnonzero(np.isfinite(self.centre[:, 0]))
        if not len(seen):
            return np.full(2, np.nan)
        return self.centre[seen[np.argmin(np.abs(self.times[seen] - time))]]

    def displacement(self, start: float, end: float) -> np.ndarray:
        """(2,) grip-point travel [px] from ``start`` to ``end`` (nearest seen frames)."""
        return self.point(end) - self.point(start)

    def rotation(self, start: float, end: float) -> float:
        """Net turn of the thumb-to-middle vector [deg] from the first to the last seen frame in the span."""
        frames = np.flatnonzero(self.window(start, end) & np.isfinite(self.angle))
        return math.nan if len(frames) < 2 else float(self.angle[frames[-1]] - self.angle[frames[0]])


def hand_traces(tracks: HandTracks) -> dict[str, HandTrace]:
    """The :class:`HandTrace` of each hand."""
    filled = fill_gaps(tracks, _MAX_GAP_S)
    traces = {}
    for h, side in enumerate(HANDS):
        motion = hand_motion(filled, side, smoothing_s=_SMOOTHING_S)
        sigma = _SMOOTHING_S * filled.fps
        centre = _smoothed(filled.points[:, h].mean(axis=1), sigma)
        tips = _smoothed(filled.points[:, h].reshape(filled.n_frames, 4), sigma).reshape(-1, 2, 2)
        traces[side] = HandTrace(
            side, filled.times, motion.aperture_px, motion.angle_deg, centre, tracks.width, tips
        )
    return traces


@dataclass(frozen=True)
class _EventReading:
    """What one hand does during one force event (times [s], distances [px]).

    ``rotation`` is the turn of the thumb-to-middle line on screen [deg], over ``turn_frames``
    (frame indices, the grip held); ``angle`` the wrist's turn, the same unless read through the
    camera (:func:`_seen_from_above`).
    """

    closes: bool
    opens: bool
    travel: np.ndarray
    rotation: float
    turn_frames: np.ndarray
    angle: float

    def travels(self, width: int) -> bool:
        return bool(np.hypot(*self.travel) >= _TRAVEL_FRACTION * width)


def actions_with_force(
    traces: dict[str, HandTrace],
    force: list[ForceFinding],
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
        actions = [_strike(traces, event, i, mirrored) for i, event in enumerate(force)]
        return sorted(actions, key=lambda a: a.start)
    arm = armband or _busiest_hand(traces, force)
    actions = _armband_actions(traces[arm], force, mirrored, camera)
    for side in HANDS:
        if side != arm:
            actions += _braces_from_motion(traces[side])
    return sorted(actions, key=lambda a: a.start)


def _braces_from_motion(trace: HandTrace) -> list[HandFinding]:
    """The hand without an armband, beside a measured one: its long narrow-grip spans (seconds).

    Its brief motions are not read: without its own force they cannot be told from reaching and
    adjusting, and a wrong action costs more than a missing one. Grips apart by less than a
    tracker dropout (:data:`_MAX_GAP_S`), or by a time the grip is never seen open (a fingertip
    hidden behind the held bottle), with the hand in place are one hold (not a regrip), and so is
    a grip the tracker loses for good as it closes (:func:`_vanishing_grip`). A span
    whose grip point stays put after its first :data:`_SETTLE_S` is a hold (a brace), its grasp
    spanning them (the hand settles on the object as the grip closes, still arriving over it).
    A span that wanders is presses, one per dip of the grip point (see below).
    """
    holds: list[tuple[float, float]] = []
    opened = _usable_aperture(trace) & (trace.aperture >= _BRACE_CLOSED_FRACTION * _open_span(trace))
    for start, end in _grip_spans(trace, _BRACE_CLOSED_FRACTION):
        hidden = holds and not opened[trace.window(holds[-1][1], start)].any()
        if holds and (start - holds[-1][1] < _MAX_GAP_S or hidden):
            still = np.hypot(*trace.displacement(holds[-1][1], start)) < _TRAVEL_FRACTION * trace.width
            if still:
                holds[-1] = (holds[-1][0], end)
                continue
        holds.append((start, end))
    vanishing = _vanishing_grip(trace, opened)
    if vanishing is not None and (not holds or holds[-1][1] < vanishing):
        holds.append((vanishing, float(trace.times[-1])))
    actions = []
    for start, end in holds:
        if end - start < _BRACE_MIN_S:
            continue
        if _stays_put(trace, start + _SETTLE_S, end):
            actions.append(HandFinding(trace.side, "grasp", start, start + _SETTLE_S))
            continue
        # A narrow "grip" that wanders is no hold: an object held steady for the other hand keeps
        # the grip point in place. It is an open hand reaching into the scene with its fingers
        # pointing away from the camera (the thumb-middle span foreshortened); what it does there
        # is press, each press a dip of the grip point onto the thing pressed and back up.
        # The last press can end the span without a lift: the hand withdraws from the thing pressed
        # straight back to rest (down the image), turning back to the camera as it goes.
        actions += [
            HandFinding(trace.side, "press", dip_start, dip_end)
            for dip_start, _, dip_end, _ in _dips(trace, _PRESS_LIFT_SHARE, (start, end), held_end=True)
        ]
    return actions


def _vanishing_grip(trace: HandTrace, opened: np.ndarray) -> float | None:
    """When [s] a hand last seen gripping closed its grip, if the tracker then lost it for good.

    A hand that wraps a bottle to hold it for the other hand is often hidden behind it, or its
    fingertips are: the tracker loses it as the grip closes and does not find it again. Its last
    sighting closed (not ``opened``) and nothing seen for :data:`_BRACE_MIN_S` to the end is a
    grip held to the end. None: the hand is seen to the end, or last seen open.
    """
    seen = np.flatnonzero(_usable_aperture(trace))
    first = _final_run(seen, ~opened)
    if first is None or trace.times[-1] - trace.times[seen[-1]] < _BRACE_MIN_S:
        return None
    return float(trace.times[first])


def _final_run(seen: np.ndarray, state: np.ndarray) -> int | None:
    """The first of the ``seen`` frames from which ``state`` (n,) holds on every one to the last.

    None: no frame is seen, or ``state`` does not hold on the last one seen.
    """
    if not len(seen) or not state[seen[-1]]:
        return None
    broken = seen[~state[seen]]
    return int(seen[seen > broken[-1]][0]) if len(broken) else int(seen[0])


def _stays_put(trace: HandTrace, start: float, end: float) -> bool:
    """Whether the grip point stays within :data:`_STILL_FRACTION` of the width over [start, end] [s].

    The 5th to 95th percentile range on each axis: a tracker glitch or a jolt from the other hand
    working on the held object is brief and left out.
    """
    centre = trace.centre[trace.window(start, end)]
    centre = centre[np.isfinite(centre[:, 0])]
    if not len(centre):
        return True
    spread = np.percentile(centre, 95, axis=0) - np.percentile(centre, 5, axis=0)
    return bool(np.all(spread <= _STILL_FRACTION * trace.width))


def actions_from_motion(trace: HandTrace, mirrored: bool = False) -> list[HandFinding]:
    """One hand's actions from its motion alone: grip closings and openings, turns, dips, travels.

    Used without force (the hand stage segments by hand motion only) and for the hand without an
    armband. Aperture changes during fast turns are left out: a turning grip seen edge-on looks
    closed (foreshortening), though the fingers do not move.
    """
    actions: list[HandFinding] = []
    grips = _grip_spans(trace)
    for start, end in grips:
        actions.append(HandFinding(trace.side, "grasp", max(start - 0.3, 0.0), start))
        if end < trace.times[-1]:
            actions.append(HandFinding(trace.side, "release", end, end + 0.3))
    for start, end, rotation in _rotation_runs(trace):
        near_grip = any(s - _TWIST_NEAR_GRIP_S <= start and end <= e + _TWIST_NEAR_GRIP_S for s, e in grips)
        if near_grip:
            actions.append(_twist(trace.side, start, end, rotation, None, mirrored))
    travels = [
        (start, end)
        for start, end in grips
        if np.hypot(*trace.displacement(start, end)) >= _TRAVEL_FRACTION * trace.width
    ]
    for start, end in travels:
        actions.append(
            HandFinding(
                trace.side, "move", start, end, direction=_side_of(trace.displacement(start, end), mirrored)
            )
        )
    for start, bottom, end, speed in _dips(trace):
        if any(s <= bottom <= e for s, e in grips):
            continue
        strike = speed >= _STRIKE_SPEED_FRACTION * trace.width
        actions.append(HandFinding(trace.side, "hit" if strike else "press", start, end))
    return sorted(actions, key=lambda a: a.start)


def _armband_actions(
    trace: HandTrace, force: list[ForceFinding], mirrored: bool, camera: CameraIntrinsics | None
) -> list[HandFinding]:
    """The armband hand's actions: one reading per contraction, force-free actions between them.

    A contraction of a hand that holds nothing and then carries something grasped it (nothing is
    carried without a grip), even when the aperture hardly changes (a grip as wide as the open
    hand); one whose grip closes and opens again without a turn or a carry is a press.
    """
    readings = [_read_event(trace, event) for event in force]
    travels = [r.travels(trace.width) for r in readings]
    readings = _seen_from_above(trace, readings, travels, camera)
    grasps = _grasping_events(readings, travels)
    sweeps = [bool(np.hypot(*r.travel) >= _STROKE_FRACTION * trace.width) for r in readings]
    strokes = _stroke_events(readings, sweeps, grasps, [event.level for event in force])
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
            actions.append(_grasp_before_stroke(trace, event, force[i - 1].end if i else 0.0, i))
            holding, stroke_start = True, actions[-1].end
        elif grasped:
            actions.append(HandFinding(trace.side, "grasp", event.start, event.start + 0.3, i))
            holding = True
        if i in strokes:
            direction = _side_of(reading.travel, mirrored)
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
            actions.append(_twist(trace.side, start, event.end, reading.angle, i, mirrored))
        elif not grasped:
            actions.append(HandFinding(trace.side, "press", event.start, event.end, i))
        if holding and reading.opens:
            actions.append(HandFinding(trace.side, "release", event.end, event.end + 0.3, i))
            holding = False
        following = force[i + 1].start if i + 1 < len(force) else trace.times[-1]
        between, holding = _between_events(trace, event.end, following, holding, mirrored)
        actions += between
    return _wind_back(_presses_of_idle_grips(_kept_grips(actions)))


def _seen_from_above(
    trace: HandTrace, readings: list[_EventReading], travels: list[bool], camera: CameraIntrinsics | None
) -> list[_EventReading]:
    """The readings with the wrist's turn of each twist in place, read through the camera.

    The contractions that turn the grip in place (a carry's turn is the arm swinging) are fitted
    as one rigid grip turning about a vertical axis through the camera
    (:mod:`~chain_of_modality.reasoning.twist_view`). Without intrinsics, tips, or twists long
    enough to tell the view, the on-screen turn stands.
    """
    twisting = [i for i, r in enumerate(readings) if abs(r.rotation) >= MIN_TWIST_DEG and not travels[i]]
    if camera is None or trace.tips is None or not twisting:
        return readings
    tips = [trace.tips[readings[i].turn_frames] for i in twisting]
    tips = [t[np.all(np.isfinite(t), axis=(1, 2))] for t in tips]
    turns = wrist_turns(tips, camera)
    if turns is None:
        return readings
    corrected = list(readings)
    for i, turn in zip(twisting, turns, strict=True):
        if math.isfinite(turn):
            corrected[i] = dataclasses.replace(readings[i], angle=turn)
    return corrected


def _kept_grips(actions: list[HandFinding]) -> list[HandFinding]:
    """Force-free releases, and carries, dropped where the hand wipes next without grasping again.

    Wiping rubs a held tool over the surface: a hand that strokes right after a "release" with
    no new grasp never let go; its grip only looked wider (the hand turned as it carried the tool
    across the view: perspective). A carry straight into the first stroke brings the tool to the
    surface: it is the wipe's approach (the grasp's contraction lasting into it), not a step.
    """
    kept = []
    for i, action in enumerate(actions):
        if (action.action == "release" and action.event_index is None) or action.action == "move":
            following = next((a for a in actions[i + 1 :] if a.arm == action.arm), None)
            if following is not None and following.action == "wipe":
                continue
        kept.append(action)
    return kept


def _presses_of_idle_grips(actions: list[HandFinding]) -> list[HandFinding]:
    """A contraction read as a grasp that is let go with nothing done in between is a press.

    Nothing is grasped to be let go again untouched: a grip with no twist, carry or stroke between
    its closing and its opening (only further pushes, or nothing) is fingertips pushed into
    something. The "closing" is the hand's span foreshortened as it reaches into the scene (fingers
    pointing away from the camera) and the "opening" the hand turning back to the camera as it
    withdraws, not a grip. The press spans the contraction (the force event is the push).
    """
    dropped: set[int] = set()
    kept = list(actions)
    for i, action in enumerate(actions):
        if action.action != "grasp" or action.event_index is None:
            continue
        later = [(j, a) for j, a in enumerate(actions[i + 1 :], i + 1) if a.arm == action.arm]
        release = next((j for j, a in later if a.action == "release"), None)
        if release is None:
            continue
        if all(a.action == "press" for j, a in later if j < release):
            same_event = actions[release].event_index == action.event_index
            end = actions[release].start if same_event else action.end
            kept[i] = HandFinding(action.arm, "press", action.start, end, action.event_index)
            dropped.add(release)
    return [a for j, a in enumerate(kept) if j not in dropped]


def _wind_back(actions: list[HandFinding]) -> list[HandFinding]:
    """Force-free turns of the open hand, read as the wrist winding back after a twist.

    An open hand turns nothing, so its one purposeful turn is winding the wrist back after a held
    twist (the wrist's range is limited: a long unscrewing is ratcheted). The turn back undoes the
    twist: its sense is the opposite and its angle the same (the held twist's angle is read with
    the grip at its clearest; the open hand's turn is foreshortened and its sense can read either
    way). An open-hand turn with no twist to undo is the hand repositioning, not a plan step.
    A hand that grasps again to twist the same way once more has wound back in between even when
    its open turn was too foreshortened to see: the wrist cannot keep turning one way. A hand that
    ratchets (it wound back after an earlier twist) and lets go after its last twist winds back
    after that one too, seen or not; a single twist let go may be left turned.
    """
    kept: list[HandFinding] = []
    to_undo: HandFinding | None = None
    ratchets = False
    for i, action in enumerate(actions):
        if action.action == "twist" and action.event_index is not None:
            to_undo = action
        elif action.action == "twist":
            if to_undo is None:
                continue
            action, to_undo, ratchets = _undone(to_undo, action.start, action.end), None, True
        elif action.action == "grasp" and to_undo is not None:
            following = next((a for a in actions[i + 1 :] if a.action == "twist"), None)
            again = following is not None and following.event_index is not None
            if again and following.direction == to_undo.direction:
                kept.append(_undone(to_undo, kept[-1].end, action.start))
                to_undo, ratchets = None, True
        kept.append(action)
    if to_undo is not None and ratchets and kept[-1].action == "release":
        kept.append(_undone(to_undo, kept[-1].end, kept[-1].end + _WIND_BACK_S))
    return kept


def _undone(twist: HandFinding, start: float, end: float) -> HandFinding:
    """The open hand's turn back over [start, end] [s] that undoes ``twist``."""
    back = "clockwise" if twist.direction == "counterclockwise" else "counterclockwise"
    return HandFinding(twist.arm, "twist", start, end, None, back, twist.angle)


def _grasping_events(readings: list[_EventReading], travels: list[bool]) -> set[int]:
    """Events that begin with a grasp: the grip closes, or an empty hand starts to carry something.

    A carry that starts with no closing of its own took its grip at the contraction just before
    when that one stayed in place and did not open (nothing is carried without a grip, and a grip
    taken where the hand stands, e.g. at the image edge or with the fingers hidden, shows no
    closing): the grasp is that earlier contraction.
    """
    grasps, holding = set(), False
    for i, reading in enumerate(readings):
        if not holding and (reading.closes or travels[i]):
            earlier = i - 1
            gripped_before = (
                not reading.closes
                and earlier >= 0
                and earlier not in grasps
                and not travels[earlier]
                and not readings[earlier].opens
                and not readings[earlier].closes
            )
            grasps.add(earlier if gripped_before else i)
            holding = True
        if reading.opens:
            holding = False
    return grasps


def _grasp_before_stroke(trace: HandTrace, event: ForceFinding, since: float, index: int) -> HandFinding:
    """The grasp of a hand whose first wipe stroke starts its grip.

    A tool picked up without a force event was held lightly (below the EMG detector's threshold):
    the grasp is the grip's closing after ``since`` [s] (the previous event's end), a force-free
    grasp; without a closing seen, the grasp opens the stroke's contraction.
    """
    closings = [start for start, _ in _grip_spans(trace) if since <= start < event.start - 0.3]
    if closings:
        return HandFinding(trace.side, "grasp", max(closings[-1] - 0.3, since), closings[-1])
    return HandFinding(trace.side, "grasp", event.start, event.start + 0.3, index)


def _read_event(trace: HandTrace, event: ForceFinding) -> _EventReading:
    """How the hand's grip, place and angle change over one contraction."""
    before, after = _GRASP_LOOK_S
    closed_after = trace.extreme(trace.aperture, event.start, event.start + after, "min")
    end_before, end_after = _RELEASE_LOOK_S
    held = trace.extreme(trace.aperture, event.end - end_before, event.end, "min")
    opened = trace.extreme(trace.aperture, event.end, event.end + end_after, "max")
    opens = bool(opened > _OPEN_FACTOR * held)
    if opens:  # the grip opens where the hand rests; one that widens as it is carried far is perspective
        wide = trace.window(event.end, event.end + end_after) & (trace.aperture > _OPEN_FACTOR * held)
        moment = float(trace.times[np.flatnonzero(wide)[0]])
        grip = _moment_of(trace, held, event.end - end_before, event.end)  # where it held on last
        opens = bool(np.hypot(*trace.displacement(grip, moment)) < _TRAVEL_FRACTION * trace.width)
    # The grip closes from its widest before the narrowest moment, counted only where the hand
    # already is at the place it closes: a grip closes where the object is, one that narrows as it
    # is carried far is perspective. The widest may come after the onset: a hand that comes into
    # view (from beyond the image edge) as the contraction starts still closes on something.
    narrowest = _moment_of(trace, closed_after, event.start, event.start + after)
    near = trace.window(event.start - before, narrowest) & (
        np.hypot(*(trace.centre - trace.point(narrowest)).T) < _TRAVEL_FRACTION * trace.width
    )
    open_near = np.nanmax(trace.aperture[near]) if np.isfinite(trace.aperture[near]).any() else math.nan
    closes = bool(closed_after < _CLOSE_FRACTION * open_near)
    gripped = _closed_moment(trace, event, open_near) if closes else event.start
    frames = _held_frames(trace, event, gripped)
    rotation = (
        float(trace.angle[frames[-1]] - trace.angle[frames[0]])
        if len(frames) >= 2
        else trace.rotation(event.start, event.end)
    )
    return _EventReading(
        closes=closes,
        opens=bool(opens),
        travel=trace.displacement(event.start, event.end),
        rotation=rotation,
        turn_frames=frames,
        angle=rotation,
    )


def _closed_moment(trace: HandTrace, event: ForceFinding, open_near: float) -> float:
    """First time [s] from the onset with the aperture below :data:`_CLOSE_FRACTION` of ``open_near``."""
    closed = trace.window(event.start, event.end) & (trace.aperture < _CLOSE_FRACTION * open_near)
    frames = np.flatnonzero(closed)
    return float(trace.times[frames[0]]) if len(frames) else event.start


def _held_frames(trace: HandTrace, event: ForceFinding, gripped: float) -> np.ndarray:
    """Frame indices over which a contraction's turn is read: the grip held, its line well defined.

    From ``gripped`` [s] (the moment the grip has closed, for a contraction that closes it: before
    that the fingers closing on the object swing the line in depth, which is no wrist turn) to the
    contraction's end, over frames whose aperture is at least :data:`_DEGENERATE_SHARE` of the
    held grip's median: a line between two nearly touching tips points anywhere (tracker noise).
    Empty when fewer than two frames qualify.
    """
    window = trace.window(gripped, event.end) & np.isfinite(trace.angle)
    if window.sum() < 2:
        return np.zeros(0, dtype=int)
    held = float(np.median(trace.aperture[window]))
    frames = np.flatnonzero(window & (trace.aperture >= _DEGENERATE_SHARE * held))
    return frames if len(frames) >= 2 else np.zeros(0, dtype=int)


def _moment_of(trace: HandTrace, aperture: float, start: float, end: float) -> float:
    """The time [s] in [start, end] where the aperture is ``aperture`` (a max or min of the span)."""
    frames = np.flatnonzero(trace.window(start, end) & (trace.aperture == aperture))
    return float(trace.times[frames[0]]) if len(frames) else start


def _stroke_events(
    readings: list[_EventReading], sweeps: list[bool], grasps: set[int], levels: list[float]
) -> set[int]:
    """Events that are wipe strokes: consecutive sideways sweeps that reverse, with one effort.

    ``sweeps`` marks the events whose grip point sweeps at least :data:`_STROKE_FRACTION` of the
    width: a rub over a surface can be short (a small board, or one far from the camera), what makes
    it a wipe is that it goes back and forth; a press stays in place and a carry does not return.

    A carry to a place goes one way; wiping reciprocates. The first stroke may be the event that
    starts the grip (the tool is picked up lightly, below the EMG threshold, and the first firm
    contraction is the first stroke), so a grasping event can be a stroke; the later one of a pair
    cannot (a hand does not take a new grip mid-wipe). The return stroke comes back over the
    first one's path (ending within :data:`_RETURN_FRACTION` of the longer one's length from where the
    first began; a wipe may start mid-board): carries between places do not.
    A person wipes back and forth pressing about the same (``levels``: the force each event holds,
    within :data:`_STROKE_LEVEL_RATIO` of each other); a light carry to one place and a firm push
    back to another (a plug squared on a box, then pushed into a strip beside it) are no wipe.
    """
    strokes: set[int] = set()
    for i in range(len(readings) - 1):
        a, b = readings[i], readings[i + 1]
        steady = max(levels[i], levels[i + 1]) <= _STROKE_LEVEL_RATIO * min(levels[i], levels[i + 1])
        candidates = sweeps[i] and sweeps[i + 1] and i + 1 not in grasps and steady
        longer = max(np.hypot(*a.travel), np.hypot(*b.travel))
        returns = np.hypot(*(a.travel + b.travel)) < _RETURN_FRACTION * longer
        if candidates and returns and a.travel[0] * b.travel[0] < 0:
            sideways = all(abs(t[0]) >= _SIDEWAYS_SHARE * abs(t[1]) for t in (a.travel, b.travel))
            if sideways:
                strokes |= {i, i + 1}
    return strokes


def _between_events(
    trace: HandTrace, start: float, end: float, holding: bool, mirrored: bool
) -> tuple[list[HandFinding], bool]:
    """Force-free actions between two contractions: an open hand turning back, a late release."""
    actions = []
    if not holding:
        for run_start, run_end, rotation in _rotation_runs(trace, start, end):
            actions.append(_twist(trace.side, run_start, run_end, rotation, None, mirrored))
    else:
        # the grip as held, or as narrow as it has looked since (a tool carried away from the
        # camera looks narrower: its later opening is measured from what the grip looked like then)
        held = min(
            trace.extreme(trace.aperture, start - 0.5, start, "median"),
            trace.extreme(trace.aperture, start, end, "min"),
        )
        opened = trace.extreme(trace.aperture, start, end, "max")
        moment = _opening(trace, start, end, held) if opened > _OPEN_FACTOR * held else None
        if moment is None and end >= trace.times[-1]:
            moment = _ends_open(trace, start, held)
        if moment is not None:
            actions.append(HandFinding(trace.side, "release", max(moment - 0.3, start), moment))
            holding = False
    return actions, holding


def _ends_open(trace: HandTrace, start: float, held: float) -> float | None:
    """When [s] after ``start`` a holding hand's grip opened for good, if the demo ends with it open.

    A hand that puts its tool down often lets go as it withdraws (the opening and the carry at
    once, which :func:`_opening` takes for perspective): a grip seen open from some moment to the
    end (at least :data:`_MIN_OPEN_S`), past :data:`_OPEN_FACTOR` times ``held``, has let go then.
    None: it ends closed or unseen.
    """
    seen = np.flatnonzero(trace.window(start, trace.times[-1]) & np.isfinite(trace.aperture))
    first = _final_run(seen, trace.aperture > _OPEN_FACTOR * held)
    if first is None or trace.times[seen[-1]] - trace.times[first] < _MIN_OPEN_S:
        return None  # ends closed or unseen, or a last flicker of the tracker
    return float(trace.times[first])


def _opening(trace: HandTrace, start: float, end: float, held: float) -> float | None:
    """When [s] in [start, end] the grip opens past :data:`_OPEN_FACTOR` times ``held`` with the hand at rest.

    A hand lets go where it stands; a grip that only looks wider while the hand is carried far
    (the hand turns to the camera as it crosses the view: perspective) is no opening, unless it
    spreads to :data:`_SPREAD_FACTOR` times its grip of the moment before (more than perspective
    changes a length); nor is a widening shorter than :data:`_MIN_OPEN_S` (tracker jitter on a
    small, distant grip). None: no opening.
    """
    wide = trace.window(start, end) & (trace.aperture > _OPEN_FACTOR * held)
    for first, last in _runs(wide, trace.times, _MERGE_GAP_S):
        if trace.times[last] - trace.times[first] < _MIN_OPEN_S:
            continue
        moment = float(trace.times[first])
        carried = trace.displacement(moment - _OPENING_REST_S, moment)
        grip = trace.extreme(trace.aperture, moment - 0.5, moment, "min")
        spread = trace.extreme(trace.aperture, moment, float(trace.times[last]), "max")
        if np.hypot(*carried) < _TRAVEL_FRACTION * trace.width or spread > _SPREAD_FACTOR * grip:
            return moment
    return None


def _strike(traces: dict[str, HandTrace], event: ForceFinding, index: int, mirrored: bool) -> HandFinding:
    """A sound's action: a hit by the hand that swings fastest just before the sound (the striking one)."""
    speeds = {side: _speed(trace, event.end - _STRIKE_LOOK_S, event.end) for side, trace in traces.items()}
    known = {side: speed for side, speed in speeds.items() if math.isfinite(speed)}
    unseen = [side for side in speeds if side not in known]
    side = max(known, key=known.__getitem__) if known else "right"
    if unseen and known and known[side] < _STILL_SPEED_FRACTION * traces[side].width:
        side = unseen[0]  # the seen hand rests: the sound was struck by the hand out of the tracker's view
    return HandFinding(side, "hit", event.start, event.end, index)


def _speed(trace: HandTrace, start: float, end: float) -> float:
    """Fastest speed of the grip point in [start, end] [px/s]; NaN where the hand is unseen."""
    frames = trace.window(start, end)
    velocity = np.hypot(*(np.gradient(trace.centre[:, axis], trace.times) for axis in range(2)))
    chosen = velocity[frames]
    chosen = chosen[np.isfinite(chosen)]
    return float(chosen.max()) if len(chosen) else math.nan


def _busiest_hand(traces: dict[str, HandTrace], force: list[ForceFinding]) -> str:
    """The hand whose grip point travels most during the force events (the arm whose muscles work)."""

    def path(trace: HandTrace) -> float:
        steps = np.hypot(*np.diff(trace.centre, axis=0).T)
        inside = np.zeros(len(steps), dtype=bool)
        for event in force:
            inside |= trace.window(event.start, event.end)[1:]
        return float(np.nansum(steps[inside]))

    return max(HANDS, key=lambda side: path(traces[side]))


def _twist(
    side: str, start: float, end: float, rotation: float, event: int | None, mirrored: bool
) -> HandFinding:
    counterclockwise = (rotation > 0) != mirrored
    direction = "counterclockwise" if counterclockwise else "clockwise"
    angle = min(float(round(abs(rotation))), _MAX_TURN_DEG)
    return HandFinding(side, "twist", start, end, event, direction, angle)


def _side_of(travel: np.ndarray, mirrored: bool) -> str:
    """``right`` or ``left``: the sideways sense of a travel as the demonstrator sees it."""
    return "right" if (travel[0] > 0) != mirrored else "left"


def _grip_spans(trace: HandTrace, closed_fraction: float = _CLOSED_FRACTION) -> list[tuple[float, float]]:
    """(closed, reopened) times [s] of each grip: the aperture below the close share of the open hand's.

    The open hand's span is the aperture's :data:`_OPEN_PERCENTILE` th percentile (a hand that
    holds something for most of the demo is open only briefly, before and after); frames turning
    fast are skipped (a grip seen edge-on looks closed); a grip shorter than ``_MIN_HOLD_S`` is a
    flicker of the tracker.
    """
    usable = _usable_aperture(trace)
    if usable.sum() < 2:
        return []
    closed = usable & (trace.aperture < closed_fraction * _open_span(trace))
    spans = []
    for first, last in _runs(closed, trace.times, _MERGE_GAP_S * 2):
        if trace.times[last] - trace.times[first] >= _MIN_HOLD_S:
            spans.append((float(trace.times[first]), float(trace.times[last])))
    return spans


def _usable_aperture(trace: HandTrace) -> np.ndarray:
    """(n,) bool: frames whose aperture is seen and not foreshortened by a fast turn."""
    return np.isfinite(trace.aperture) & (
        np.abs(np.gradient(trace.angle, trace.times)) < _FAST_ROTATION_DEG_S
    )


def _open_span(trace: HandTrace) -> float:
    """The open hand's aperture [px]: a high percentile of the usable apertures (NaN: none seen)."""
    usable = _usable_aperture(trace)
    return float(np.percentile(trace.aperture[usable], _OPEN_PERCENTILE)) if usable.any() else math.nan


def _rotation_runs(
    trace: HandTrace, start: float | None = None, end: float | None = None
) -> list[tuple[float, float, float]]:
    """(start, end, net rotation) of each sustained turn of at least :data:`MIN_TWIST_DEG`."""
    rate = np.gradient(trace.angle, trace.times)
    runs = []
    for sign in (1.0, -1.0):
        turning = np.isfinite(rate) & (sign * rate > _ROTATION_RATE_DEG_S)
        if start is not None:
            turning &= trace.window(start, end)
        for first, last in _runs(turning, trace.times, _MERGE_GAP_S):
            rotation = trace.rotation(float(trace.times[first]), float(trace.times[last]))
            if abs(rotation) >= MIN_TWIST_DEG:
                runs.append((float(trace.times[first]), float(trace.times[last]), rotation))
    return sorted(runs)


def _dips(
    trace: HandTrace,
    rise_share: float = 1.0,
    span: tuple[float, float] | None = None,
    *,
    held_end: bool = False,
) -> list[tuple[float, float, float, float]]:
    """(start, bottom, end, fastest descent [px/s]) of each down-and-up dip of the grip point.

    On a camera that looks down at the table, a hand lowered onto something moves down the
    image (+y) and back up when lifted; a dip of a few percent of the image width is a press or
    a strike, slower hand travel between places is not a dip (it does not come back up). The
    lift back up must reach ``rise_share`` of the dip depth (:data:`_DIP_FRACTION` of the width).
    ``span`` [s]: only the frames within it; with ``held_end``, a descent still unlifted when the
    span ends counts too when the hand has held at its bottom for :data:`_MIN_HOLD_S` (a press
    the hand withdraws from without lifting).
    """
    y = trace.centre[:, 1]
    inside = np.ones(len(y), dtype=bool) if span is None else trace.window(*span)
    seen = np.flatnonzero(np.isfinite(y) & inside)
    if len(seen) < 3:
        return []
    depth = _DIP_FRACTION * trace.width
    velocity = np.gradient(y, trace.times)
    dips = []
    top = bottom = seen[0]
    falling = False
    for i in seen[1:]:
        if not falling:
            if y[i] < y[top]:
                top = i
            elif y[i] - y[top] >= depth:
                falling, bottom = True, i
        elif y[i] > y[bottom]:
            bottom = i
        elif y[bottom] - y[i] >= rise_share * depth:
            descent = velocity[top : bottom + 1]
            dips.append(
                (
                    float(trace.times[top]),
                    float(trace.times[bottom]),
                    float(trace.times[i]),
                    float(np.nanmax(descent)),
                )
            )
            falling, top = False, i
    if held_end and falling:
        settled = seen[(seen > top) & (y[seen] >= y[bottom] - rise_share * depth)]
        if trace.times[seen[-1]] - trace.times[settled[0]] >= _MIN_HOLD_S:
            descent = float(np.nanmax(velocity[top : bottom + 1]))
            dips.append(
                (float(trace.times[top]), float(trace.times[bottom]), float(trace.times[seen[-1]]), descent)
            )
    return dips


def _runs(mask: np.ndarray, times: np.ndarray, max_gap_s: float) -> list[tuple[int, int]]:
    """(first, last) frame of each run of True, runs apart by at most ``max_gap_s`` joined."""
    frames = np.flatnonzero(mask)
    if not len(frames):
        return []
    runs = []
    first = previous = frames[0]
    for frame in frames[1:]:
        if times[frame] - times[previous] > max_gap_s:
            runs.append((int(first), int(previous)))
            first = frame
        previous = frame
    runs.append((int(first), int(previous)))
    return runs


def _smoothed(points: np.ndarray, sigma_frames: float) -> np.ndarray:
    """(n, 2) NaN-aware Gaussian smoothing of positions; unseen frames stay NaN."""
    half = max(1, int(math.ceil(3 * sigma_frames)))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / max(sigma_frames, 1e-9)) ** 2)
    out = np.full_like(points, np.nan, dtype=np.float64)
    for axis in range(points.shape[1]):
        values = points[:, axis]
        known = np.isfinite(values)
        weight = np.convolve(known.astype(float), kernel, mode="same")
        total = np.convolve(np.where(known, values, 0.0), kernel, mode="same")
        out[known, axis] = total[known] / weight[known]
    return out
