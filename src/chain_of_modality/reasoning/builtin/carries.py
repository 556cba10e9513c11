"""Carries seen in the frames: hand readings mended where the masks show what moved and what stayed."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.reasoning.analysis_text import HandFinding, ObjectFinding
from chain_of_modality.reasoning.builtin.objects import frame_at, mask_shift

# An object whose mask's centre moves this share of the image width was carried; the hand that
# presses or grips it hides part of it, which shifts the centre of what is seen far less.
_CARRIED_FRACTION = 0.06


def carries_seen(
    demo: MultimodalDemo, hands: Sequence[HandFinding], objects: Sequence[ObjectFinding]
) -> tuple[list[HandFinding], list[ObjectFinding]]:
    """The hand actions mended where the frames show what was carried and what stayed put.

    A press moves nothing, a grasp and carry takes the object along, and the masks show which:
    a hand that "presses" an object it then grasps again somewhere else held it all along (a
    light grip on a wide tool barely closes the hand), so the press is that grasp and the later
    grasp is gone; a hand that "grasps" an object and "moves" while the object stays where it
    was pressed it (fingers that close as they push), so the grasp is a press and the move, and
    the release of the object that was never held, are gone. An object unseen at either moment
    leaves the reading as it is.
    """
    hands, objects = list(hands), list(objects)
    dropped: set[int] = set()
    for index, action in enumerate(hands):
        name = objects[index].object
        if index in dropped or name is None or action.action not in ("press", "grasp"):
            continue
        later = [j for j in range(index + 1, len(hands)) if hands[j].arm == action.arm and j not in dropped]
        if not later:
            continue
        following = later[0]
        after = hands[following]
        regrasped = after.action == "grasp" and objects[following].object == name
        if action.action == "press" and regrasped and _moved(demo, name, action.start, after.start) is True:
            hands[index] = replace(action, action="grasp", end=min(action.end, action.start + 0.3))
            dropped.add(following)
        elif (
            action.action == "grasp"
            and after.action == "move"
            and _moved(demo, name, action.end, after.end) is False
        ):
            hands[index] = replace(action, action="press")
            dropped.add(following)
            release = next((j for j in later[1:] if hands[j].action in ("grasp", "release")), None)
            if release is not None and hands[release].action == "release":
                dropped.add(release)
    kept = [i for i in range(len(hands)) if i not in dropped]
    renumbered = [replace(objects[i], action_index=k) for k, i in enumerate(kept)]
    return [hands[i] for i in kept], renumbered


def _moved(demo: MultimodalDemo, name: str, start: float, end: float) -> bool | None:
    """Whether ``name``'s mask moved from ``start`` to ``end`` [s]; None when it is unseen at either."""
    shift = mask_shift(demo, frame_at(demo, start), frame_at(demo, end), name)
    return None if math.isnan(shift) else bool(shift > _CARRIED_FRACTION * demo.masks.width)
