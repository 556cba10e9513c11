"""Image stage of the built-in reasoner: which object each hand action is at, from the object masks.

Synthetic demos have masks; naming objects in raw video needs a model backend, so without masks
objects stay unnamed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.demo.masks import ObjectMasks
from chain_of_modality.reasoning.analysis_text import HandFinding, ObjectFinding
from chain_of_modality.reasoning.builtin.hands import carry_after, holds_for_other
from chain_of_modality.reasoning.builtin.trace import HandTrace, hand_traces

_PERSON_LABELS = frozenset({"left_hand", "right_hand", "left_arm", "right_arm", "person", "table"})
_SEARCH_FRACTION = 0.08  # objects within this share of the image width from the grip point count
_HIDDEN_LOOK_S = (1.0, 1.5)  # [s] before / after an action, where an object the hand hides may show


def image_stage(
    demo: MultimodalDemo, hands: Sequence[HandFinding], *, with_hand_pose: bool = True
) -> list[ObjectFinding]:
    """The object each hand action is at, from the object masks at its key frame.

    The grip point (midpoint of thumb and middle tips) of the acting hand at the key frame (a
    grasp's closing, a press's or hit's contact, a move's or push's arrival) is searched for the
    nearest object label, the demonstrator's body and the table left out; a twist or release acts
    on what the hand holds, and so does a new grasp of a hand that holds something; a wipe's
    surface is the nearest object other than the one held, a move's or push's target the object
    nearest the held one (where it was brought). What a press or hit acts on, and what a hand
    grasps beside an object the other holds, is looked for around the action, since the hand
    hides it (:func:`_object_under_hand`). Without hand pose (``with_hand_pose`` False, or
    no tracks), or for a hand the tracker never saw, the centre of the hand's own mask stands in
    for the grip point, searched twice as far (the grip is at the mask's edge).

    Returns:
        One finding per hand action, in order; empty when the demo has no masks.
    """
    if demo.masks is None:
        return []
    traces = hand_traces(demo.hands) if demo.hands is not None and with_hand_pose else None
    findings = []
    held: dict[str, str | None] = {}
    for index, action in enumerate(hands):
        key_time = (
            action.end if action.action in ("grasp", "move", "push") else (action.start + action.end) / 2
        )
        frame = frame_at(demo, key_time)
        point = traces[action.arm].point(key_time) if traces is not None else np.full(2, np.nan)
        search = 1.0
        if not np.all(np.isfinite(point)):  # a hand the tracker never saw: where its own mask is
            point, search = _hand_mask_point(demo, frame, action.arm), 2.0
        holding = held.get(action.arm)
        if action.action in ("twist", "release"):
            found = ObjectFinding(index, holding)
        elif action.action in ("move", "push"):
            target = _object_at_held(demo, frame, holding, search)
            target = target or _best(_distances_near(demo, frame, point, search, exclude=holding))
            found = ObjectFinding(index, holding, target)
        elif action.action == "wipe":
            found = ObjectFinding(
                index, _best(_distances_near(demo, frame, point, search, exclude=holding, largest=True))
            )
        elif action.action == "grasp" and holding is not None:  # a firmer grip on what the hand holds
            found = ObjectFinding(index, holding)
        elif action.action == "grasp" and action.event_index is None and holds_for_other(hands, index):
            # a brace wraps the body the other hand works on, not a small part near the grip point
            found = ObjectFinding(index, _best(_distances_near(demo, frame, point, search, largest=True)))
        elif action.action == "grasp" and (carry := carry_after(hands, index)) is not None:
            found = ObjectFinding(index, _carried_object(demo, frame, point, search, carry))
        elif action.action == "grasp":
            found = ObjectFinding(
                index, _grasped_object(demo, frame, point, search, held.get(_other(action.arm)))
            )
        elif action.action in ("press", "hit"):
            if action.action == "press" and traces is not None:  # a press holds still: its median point
                point = _median_point(traces[action.arm], action.start, action.end, point)
            found = ObjectFinding(index, _object_under_hand(demo, frame, point, search))
        else:
            found = ObjectFinding(index, _best(_distances_near(demo, frame, point, search)))
        if action.action == "grasp":
            held[action.arm] = found.object
        elif action.action == "release":
            held.pop(action.arm, None)
        findings.append(found)
    return findings


def _grasped_object(
    demo: MultimodalDemo, frame: int, point: np.ndarray, reach: float, braced: str | None
) -> str | None:
    """What a hand grasps: the nearest object, but not the one the other hand holds steady.

    A hand holds a bottle so that the other can turn its cap: the gripping fingers hide the cap,
    whose bottle then lies nearer the grip point, often for the whole grasp; so beside a held
    object the grasped one is looked for around the grasp (:func:`_object_under_hand`).
    """
    if braced is None:
        return _best(_distances_near(demo, frame, point, reach))
    return _object_under_hand(demo, frame, point, reach, exclude=braced)


def _carried_object(
    demo: MultimodalDemo, frame: int, point: np.ndarray, reach: float, carry_end: float
) -> str | None:
    """Of the objects at a grasping hand, the one its carry moves: what a hand holds goes with it.

    An object in the hand and the thing it lies on (a tool on a board, a plug in its box) are both
    near the grip point; the held one is where the hand took it when the carry ends. It is looked
    for twice as far as the nearest object (the gripping fingers hide the part of it they hold).
    None of them moved (the masks miss it, the carry is short): the nearest.
    """
    distances = _distances_near(demo, frame, point, 2.0 * reach)
    if not distances or demo.masks is None:
        return None
    later = frame_at(demo, carry_end)
    names = sorted(distances, key=distances.__getitem__)
    moved = {name: np.nan_to_num(mask_shift(demo, frame, later, name)) for name in names}  # unseen: 0
    best = max(names, key=moved.__getitem__)
    if moved[best] >= _SEARCH_FRACTION * demo.masks.width:
        return best
    return names[0] if distances[names[0]] <= reach * _SEARCH_FRACTION * demo.masks.width else None


def _median_point(trace: HandTrace, start: float, end: float, fallback: np.ndarray) -> np.ndarray:
    """(2,) median grip point [px] over [start, end] [s], steady against a tracker glitch."""
    points = trace.centre[trace.window(start, end)]
    points = points[np.isfinite(points[:, 0])]
    return np.median(points, axis=0) if len(points) else fallback


def _object_under_hand(
    demo: MultimodalDemo, frame: int, point: np.ndarray, reach: float, *, exclude: str | None = None
) -> str | None:
    """The object nearest the grip point over the frames around ``frame`` (:data:`_HIDDEN_LOOK_S`).

    A hand on a small object hides it (fingertips pressing a cube's top, fingers round a cap),
    often for as long as it acts, while a neighbour still shows beside the hand: the object acted
    on shows as the hand comes and once it leaves, nearer the grip point than any neighbour.
    """
    if demo.masks is None:
        return None
    before, after = (int(round(s * demo.fps)) for s in _HIDDEN_LOOK_S)
    nearest: dict[str, float] = {}
    for k in range(max(frame - before, 0), min(frame + after, demo.masks.n_frames - 1) + 1, 3):
        for name, distance in _distances_near(demo, k, point, reach, exclude=exclude).items():
            nearest[name] = min(distance, nearest.get(name, math.inf))
    return _best(nearest)


def _object_at_held(demo: MultimodalDemo, frame: int, held: str | None, reach: float) -> str | None:
    """The object nearest the held one's mask in ``frame``: where a carried thing was brought.

    A plug pushed into a strip touches it with its prongs, some way from the fingers that hold its
    other end, so the receptacle is searched from the held object, not from the grip point. None:
    nothing held, the held object unseen, or nothing within reach of it.
    """
    if demo.masks is None or held is None or held not in demo.masks.ids:
        return None
    from scipy import ndimage

    labels = demo.masks.labels(frame)
    own = labels == demo.masks.ids[held]
    if not own.any():
        return None
    distance = ndimage.distance_transform_edt(~own)
    scores = _label_scores(demo.masks, labels, distance, reach * _SEARCH_FRACTION * demo.masks.width, held)
    return _best(scores)


def _distances_near(
    demo: MultimodalDemo,
    frame: int,
    point: np.ndarray,
    reach: float,
    *,
    exclude: str | None = None,
    largest: bool = False,
) -> dict[str, float]:
    """Score of each object label within reach of ``point`` in ``frame``, lower is better.

    The score is the label's distance [px] from ``point``; with ``largest``, minus its pixel count
    (the label covering most of the surroundings wins). Only labels within ``reach`` times
    :data:`_SEARCH_FRACTION` of the image width count; the demonstrator and the table never do
    (the table is under everything).
    """
    if demo.masks is None or not np.all(np.isfinite(point)):
        return {}
    labels = demo.masks.labels(frame)
    radius = reach * _SEARCH_FRACTION * demo.masks.width
    x0, y0 = int(max(point[0] - radius, 0)), int(max(point[1] - radius, 0))
    x1, y1 = (
        int(min(point[0] + radius + 1, demo.masks.width)),
        int(min(point[1] + radius + 1, demo.masks.height)),
    )
    window = labels[y0:y1, x0:x1]
    if window.size == 0:
        return {}
    ys, xs = np.mgrid[y0:y1, x0:x1]
    distance = np.hypot(xs - point[0], ys - point[1])
    return _label_scores(demo.masks, window, distance, radius, exclude, largest=largest)


def _label_scores(
    masks: ObjectMasks,
    labels: np.ndarray,
    distance: np.ndarray,
    radius: float,
    exclude: str | None,
    *,
    largest: bool = False,
) -> dict[str, float]:
    """Score of each object label with pixels within ``radius`` on the ``distance`` map, lower is better.

    The score is the label's least distance; with ``largest``, minus its pixel count there. The
    demonstrator, the table and ``exclude`` are left out.
    """
    scores = {}
    for name, label in masks.ids.items():
        if name in _PERSON_LABELS or name == exclude:
            continue
        inside = (labels == label) & (distance <= radius)
        if inside.any():
            scores[name] = -float(inside.sum()) if largest else float(distance[inside].min())
    return scores


def _hand_mask_point(demo: MultimodalDemo, frame: int, arm: str) -> np.ndarray:
    """(2,) centroid [px] of the hand's own mask in ``frame``: where the hand is without tracks."""
    return _mask_point(demo, frame, f"{arm}_hand")


def _mask_point(demo: MultimodalDemo, frame: int, name: str) -> np.ndarray:
    """(2,) centroid [px] of ``name``'s mask in ``frame``; NaN where it is not seen."""
    if demo.masks is None or name not in demo.masks.ids:
        return np.full(2, np.nan)
    rows, cols = np.nonzero(demo.masks.mask(frame, name))
    if not len(rows):
        return np.full(2, np.nan)
    return np.array([cols.mean(), rows.mean()])


def mask_shift(demo: MultimodalDemo, frame: int, later: int, name: str) -> float:
    """How far [px] the centroid of ``name``'s mask moves from ``frame`` to ``later``; NaN if unseen."""
    return float(np.hypot(*(_mask_point(demo, later, name) - _mask_point(demo, frame, name))))


def frame_at(demo: MultimodalDemo, time: float) -> int:
    """The mask frame at ``time`` [s] on the video clock, clamped to the recording."""
    return min(max(int(round(time * demo.fps)), 0), demo.masks.n_frames - 1)


def _other(arm: str) -> str:
    return "left" if arm == "right" else "right"


def _best(scores: dict[str, float]) -> str | None:
    """The label of the lowest score (the nearest, or the largest); None when no label scored."""
    return min(scores, key=scores.__getitem__) if scores else None
