"""Twists: the thumb-to-middle line turning, and the open hand winding the wrist back.

A wrist rotation turns the line between the two fingertips with it, in the same sense as seen from
above; a camera in front of the table (chest or tripod, not mirrored) sees a counterclockwise turn
from above as counterclockwise on screen, so the sign of the on-screen rotation is the twist's
sense (flipped for a mirrored view).
"""

from __future__ import annotations

import numpy as np

from chain_of_modality.reasoning.analysis_text import HandFinding
from chain_of_modality.reasoning.builtin.trace import MERGE_GAP_S, HandTrace, mask_runs

MIN_TWIST_DEG = 45.0
"""Smallest wrist rotation [deg] read as a twist: the plan metric's angle tolerance, below which a
turn is as likely tracker drift as a deliberate twist."""

_ROTATION_RATE_DEG_S = 60.0  # a twist turns at least this fast, throughout
# A forearm turns through about 150-180 degrees from full pronation to full supination: a hand turns
# no more in one grip. A longer turn read through the camera is foreshortening (and a robot's wrist,
# taking the turn from mid-range, may not reach it).
_MAX_TURN_DEG = 180.0


_WIND_BACK_S = 0.5  # [s] an unseen last wind-back's span, after the release


def rotation_runs(
    trace: HandTrace, start: float | None = None, end: float | None = None
) -> list[tuple[float, float, float]]:
    """(start, end, net rotation) of each sustained turn of at least :data:`MIN_TWIST_DEG`."""
    rate = np.gradient(trace.angle, trace.times)
    runs = []
    for sign in (1.0, -1.0):
        turning = np.isfinite(rate) & (sign * rate > _ROTATION_RATE_DEG_S)
        if start is not None:
            turning &= trace.window(start, end)
        for first, last in mask_runs(turning, trace.times, MERGE_GAP_S):
            rotation = trace.rotation(float(trace.times[first]), float(trace.times[last]))
            if abs(rotation) >= MIN_TWIST_DEG:
                runs.append((float(trace.times[first]), float(trace.times[last]), rotation))
    return sorted(runs)


def twist(
    side: str, start: float, end: float, rotation: float, event: int | None, mirrored: bool
) -> HandFinding:
    """The twist finding of a turn of ``rotation`` [deg] on screen, its sense as seen from above.

    The angle is capped at :data:`_MAX_TURN_DEG`: a hand turns no further in one grip.
    """
    counterclockwise = (rotation > 0) != mirrored
    direction = "counterclockwise" if counterclockwise else "clockwise"
    angle = min(float(round(abs(rotation))), _MAX_TURN_DEG)
    return HandFinding(side, "twist", start, end, event, direction, angle)


def wind_back(actions: list[HandFinding]) -> list[HandFinding]:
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
