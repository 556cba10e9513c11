"""Grips and contacts: what one hand's grip does during and between force events.

A **grasp** is the thumb-middle aperture closing on something (it falls by a good part of the open
hand's span); a **release** is it opening again while the hand holds something. Each contraction
of the armband arm is read once (:func:`read_event`); the readings are then sorted into grasps,
releases and presses.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from chain_of_modality.demo.manifest import CameraIntrinsics
from chain_of_modality.reasoning.analysis_text import HandFinding
from chain_of_modality.reasoning.builtin.trace import (
    MERGE_GAP_S,
    TRAVEL_FRACTION,
    HandTrace,
    final_run,
    grip_spans,
    mask_runs,
)
from chain_of_modality.reasoning.builtin.twists import MIN_TWIST_DEG, rotation_runs, twist
from chain_of_modality.reasoning.twist_view import wrist_turns
from chain_of_modality.signals import ForceEvent

_CLOSE_FRACTION = 0.8  # a grasp: the aperture falls below this share of the open hand's
OPEN_FACTOR = 1.5  # a release: the aperture grows by at least this factor
_GRASP_LOOK_S = (0.8, 0.8)  # [s] before / after an event onset, where its grasp happens
_RELEASE_LOOK_S = (0.5, 0.7)  # [s] before / after an event end, where its release happens
_MIN_OPEN_S = 0.15  # [s] a grip that opens stays open at least this long
_SPREAD_FACTOR = 2.5  # a grip spreading this much is let go even by a moving hand
_OPENING_REST_S = 0.3  # [s] a releasing hand has not been carried far in this long before its grip opens
_DEGENERATE_SHARE = 0.5  # a grip narrower than this share of its held median has no reliable direction


@dataclass(frozen=True)
class EventReading:
    """What one hand does during one force event (times [s], distances [px]).

    ``rotation`` is the turn of the thumb-to-middle line on screen [deg], over ``turn_frames``
    (frame indices, the grip held); ``angle`` the wrist's turn, the same unless read through the
    camera (:func:`seen_from_above`).
    """

    closes: bool
    opens: bool
    travel: np.ndarray
    rotation: float
    turn_frames: np.ndarray
    angle: float

    def travels(self, width: int) -> bool:
        """Whether the grip point was carried :data:`TRAVEL_FRACTION` of the image ``width`` or more."""
        return bool(np.hypot(*self.travel) >= TRAVEL_FRACTION * width)


def read_event(trace: HandTrace, event: ForceEvent) -> EventReading:
    """How the hand's grip, place and angle change over one contraction."""
    before, after = _GRASP_LOOK_S
    closed_after = trace.extreme(trace.aperture, event.start, event.start + after, "min")
    end_before, end_after = _RELEASE_LOOK_S
    held = trace.extreme(trace.aperture, event.end - end_before, event.end, "min")
    opened = trace.extreme(trace.aperture, event.end, event.end + end_after, "max")
    opens = bool(opened > OPEN_FACTOR * held)
    if opens:  # the grip opens where the hand rests; one that widens as it is carried far is perspective
        wide = trace.window(event.end, event.end + end_after) & (trace.aperture > OPEN_FACTOR * held)
        moment = float(trace.times[np.flatnonzero(wide)[0]])
        grip = _moment_of(trace, held, event.end - end_before, event.end)  # where it held on last
        opens = bool(np.hypot(*trace.displacement(grip, moment)) < TRAVEL_FRACTION * trace.width)
    # The grip closes from its widest before the narrowest moment, counted only where the hand
    # already is at the place it closes: a grip closes where the object is, one that narrows as it
    # is carried far is perspective. The widest may come after the onset: a hand that comes into
    # view (from beyond the image edge) as the contraction starts still closes on something.
    narrowest = _moment_of(trace, closed_after, event.start, event.start + after)
    near = trace.window(event.start - before, narrowest) & (
        np.hypot(*(trace.centre - trace.point(narrowest)).T) < TRAVEL_FRACTION * trace.width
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
    return EventReading(
        closes=closes,
        opens=bool(opens),
        travel=trace.displacement(event.start, event.end),
        rotation=rotation,
        turn_frames=frames,
        angle=rotation,
    )


def seen_from_above(
    trace: HandTrace, readings: list[EventReading], travels: list[bool], camera: CameraIntrinsics | None
) -> list[EventReading]:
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


def _closed_moment(trace: HandTrace, event: ForceEvent, open_near: float) -> float:
    """First time [s] from the onset with the aperture below :data:`_CLOSE_FRACTION` of ``open_near``."""
    closed = trace.window(event.start, event.end) & (trace.aperture < _CLOSE_FRACTION * open_near)
    frames = np.flatnonzero(closed)
    return float(trace.times[frames[0]]) if len(frames) else event.start


def _held_frames(trace: HandTrace, event: ForceEvent, gripped: float) -> np.ndarray:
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


def grasping_events(readings: list[EventReading], travels: list[bool]) -> set[int]:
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


def grasp_before_stroke(trace: HandTrace, event: ForceEvent, since: float, index: int) -> HandFinding:
    """The grasp of a hand whose first wipe stroke starts its grip.

    A tool picked up without a force event was held lightly (below the EMG detector's threshold):
    the grasp is the grip's closing after ``since`` [s] (the previous event's end), a force-free
    grasp; without a closing seen, the grasp opens the stroke's contraction.
    """
    closings = [start for start, _ in grip_spans(trace) if since <= start < event.start - 0.3]
    if closings:
        return HandFinding(trace.side, "grasp", max(closings[-1] - 0.3, since), closings[-1])
    return HandFinding(trace.side, "grasp", event.start, event.start + 0.3, index)


def between_events(
    trace: HandTrace, start: float, end: float, holding: bool, mirrored: bool
) -> tuple[list[HandFinding], bool]:
    """Force-free actions between two contractions: an open hand turning back, a late release."""
    actions = []
    if not holding:
        for run_start, run_end, rotation in rotation_runs(trace, start, end):
            actions.append(twist(trace.side, run_start, run_end, rotation, None, mirrored))
    else:
        # the grip as held, or as narrow as it has looked since (a tool carried away from the
        # camera looks narrower: its later opening is measured from what the grip looked like then)
        held = min(
            trace.extreme(trace.aperture, start - 0.5, start, "median"),
            trace.extreme(trace.aperture, start, end, "min"),
        )
        opened = trace.extreme(trace.aperture, start, end, "max")
        moment = opening(trace, start, end, held) if opened > OPEN_FACTOR * held else None
        if moment is None and end >= trace.times[-1]:
            moment = ends_open(trace, start, held)
        if moment is not None:
            actions.append(HandFinding(trace.side, "release", max(moment - 0.3, start), moment))
            holding = False
    return actions, holding


def ends_open(trace: HandTrace, start: float, held: float) -> float | None:
    """When [s] after ``start`` a holding hand's grip opened for good, if the demo ends with it open.

    A hand that puts its tool down often lets go as it withdraws (the opening and the carry at
    once, which :func:`opening` takes for perspective): a grip seen open from some moment to the
    end (at least :data:`_MIN_OPEN_S`), past :data:`OPEN_FACTOR` times ``held``, has let go then.
    None: it ends closed or unseen.
    """
    seen = np.flatnonzero(trace.window(start, trace.times[-1]) & np.isfinite(trace.aperture))
    first = final_run(seen, trace.aperture > OPEN_FACTOR * held)
    if first is None or trace.times[seen[-1]] - trace.times[first] < _MIN_OPEN_S:
        return None  # ends closed or unseen, or a last flicker of the tracker
    return float(trace.times[first])


def opening(trace: HandTrace, start: float, end: float, held: float) -> float | None:
    """When [s] in [start, end] the grip opens past :data:`OPEN_FACTOR` times ``held`` with the hand at rest.

    A hand lets go where it stands; a grip that only looks wider while the hand is carried far
    (the hand turns to the camera as it crosses the view: perspective) is no opening, unless it
    spreads to :data:`_SPREAD_FACTOR` times its grip of the moment before (more than perspective
    changes a length); nor is a widening shorter than :data:`_MIN_OPEN_S` (tracker jitter on a
    small, distant grip). None: no opening.
    """
    wide = trace.window(start, end) & (trace.aperture > OPEN_FACTOR * held)
    for first, last in mask_runs(wide, trace.times, MERGE_GAP_S):
        if trace.times[last] - trace.times[first] < _MIN_OPEN_S:
            continue
        moment = float(trace.times[first])
        carried = trace.displacement(moment - _OPENING_REST_S, moment)
        grip = trace.extreme(trace.aperture, moment - 0.5, moment, "min")
        spread = trace.extreme(trace.aperture, moment, float(trace.times[last]), "max")
        if np.hypot(*carried) < TRAVEL_FRACTION * trace.width or spread > _SPREAD_FACTOR * grip:
            return moment
    return None


def kept_grips(actions: list[HandFinding]) -> list[HandFinding]:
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


def presses_of_idle_grips(actions: list[HandFinding]) -> list[HandFinding]:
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
