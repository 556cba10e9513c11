"""Strokes, presses and hits: travels that reciprocate, dips of the grip point, strikes heard.

Travels of a holding hand that go back and forth are **wipe** strokes (wiping reciprocates); a
**press** is fingertips pushed into something, which the hand without an armband shows as a dip
of its grip point while it wanders (a hold stays put); a **hit** is an impact heard while a hand
swings down fast.
"""

from __future__ import annotations

import math

import numpy as np

from chain_of_modality.reasoning.analysis_text import HandFinding
from chain_of_modality.reasoning.builtin.grips import EventReading
from chain_of_modality.reasoning.builtin.trace import (
    MAX_GAP_S,
    MIN_HOLD_S,
    TRAVEL_FRACTION,
    HandTrace,
    final_run,
    grip_spans,
    open_span,
    usable_aperture,
)
from chain_of_modality.signals import ForceEvent

STROKE_FRACTION = 0.05  # a wipe stroke sweeps this share of the width (a rub needs no long carry)
_RETURN_FRACTION = 0.4  # a wipe's return stroke ends within this share of the longer stroke from the start
_SIDEWAYS_SHARE = 0.5  # a stroke left or right moves across the image at least half as much as along it
_STROKE_LEVEL_RATIO = 2.0  # a wipe's strokes hold forces within this factor of each other
_DIP_FRACTION = 0.03  # a press or strike without force: the grip point dips this share of the width
_STILL_SPEED_FRACTION = 0.06  # [image widths / s] slower than this before a sound, a hand rests
_STRIKE_LOOK_S = 0.3  # [s] before a sound, where the striking hand swings
_SETTLE_S = 0.5  # [s] a closing grip settles on what it holds within this long
_BRACE_MIN_S = 2.0  # [s] a hold this long steadies an object for the other hand
_BRACE_CLOSED_FRACTION = 0.7  # a hold of a wide body (a bottle) closes the hand less; stillness confirms it
_PRESS_LIFT_SHARE = 0.5  # a pressing hand lifts about half as far as it pushed, then moves on
_STILL_FRACTION = 0.03  # a brace's grip point stays within this share of the image width (5th-95th pct)


def stroke_events(
    readings: list[EventReading], sweeps: list[bool], grasps: set[int], levels: list[float]
) -> set[int]:
    """Events that are wipe strokes: consecutive sideways sweeps that reverse, with one effort.

    ``sweeps`` marks the events whose grip point sweeps at least :data:`STROKE_FRACTION` of the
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


def grip_dips(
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
    span ends counts too when the hand has held at its bottom for :data:`MIN_HOLD_S` (a press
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
        if trace.times[seen[-1]] - trace.times[settled[0]] >= MIN_HOLD_S:
            descent = float(np.nanmax(velocity[top : bottom + 1]))
            dips.append(
                (float(trace.times[top]), float(trace.times[bottom]), float(trace.times[seen[-1]]), descent)
            )
    return dips


def braces_from_motion(trace: HandTrace) -> list[HandFinding]:
    """The hand without an armband, beside a measured one: its long narrow-grip spans (seconds).

    Its brief motions are not read: without its own force they cannot be told from reaching and
    adjusting, and a wrong action costs more than a missing one. Grips apart by less than a
    tracker dropout (:data:`MAX_GAP_S`), or by a time the grip is never seen open (a fingertip
    hidden behind the held bottle), with the hand in place are one hold (not a regrip), and so is
    a grip the tracker loses for good as it closes (:func:`_vanishing_grip`). A span
    whose grip point stays put after its first :data:`_SETTLE_S` is a hold (a brace), its grasp
    spanning them (the hand settles on the object as the grip closes, still arriving over it).
    A span that wanders is presses, one per dip of the grip point (see below).
    """
    holds: list[tuple[float, float]] = []
    opened = usable_aperture(trace) & (trace.aperture >= _BRACE_CLOSED_FRACTION * open_span(trace))
    for start, end in grip_spans(trace, _BRACE_CLOSED_FRACTION):
        hidden = holds and not opened[trace.window(holds[-1][1], start)].any()
        if holds and (start - holds[-1][1] < MAX_GAP_S or hidden):
            still = np.hypot(*trace.displacement(holds[-1][1], start)) < TRAVEL_FRACTION * trace.width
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
            for dip_start, _, dip_end, _ in grip_dips(trace, _PRESS_LIFT_SHARE, (start, end), held_end=True)
        ]
    return actions


def _vanishing_grip(trace: HandTrace, opened: np.ndarray) -> float | None:
    """When [s] a hand last seen gripping closed its grip, if the tracker then lost it for good.

    A hand that wraps a bottle to hold it for the other hand is often hidden behind it, or its
    fingertips are: the tracker loses it as the grip closes and does not find it again. Its last
    sighting closed (not ``opened``) and nothing seen for :data:`_BRACE_MIN_S` to the end is a
    grip held to the end. None: the hand is seen to the end, or last seen open.
    """
    seen = np.flatnonzero(usable_aperture(trace))
    first = final_run(seen, ~opened)
    if first is None or trace.times[-1] - trace.times[seen[-1]] < _BRACE_MIN_S:
        return None
    return float(trace.times[first])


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


def hit_of(traces: dict[str, HandTrace], event: ForceEvent, index: int, mirrored: bool) -> HandFinding:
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
