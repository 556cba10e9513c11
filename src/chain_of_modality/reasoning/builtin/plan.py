"""Final stage of the built-in reasoner: the plan assembled from the findings, one step per hand action."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from chain_of_modality.plan.schema import Step, TaskPlan
from chain_of_modality.reasoning.analysis_text import Findings, HandFinding, ObjectFinding
from chain_of_modality.reasoning.builtin.hands import holds_for_other
from chain_of_modality.tiers import TIER_FORCE, tier_of

UNMEASURED_FORCE = TIER_FORCE["medium"]
"""Force [0-100] of an action whose force no sensor measured: the middle of the scale, stated as such."""

BRACING_FORCE = TIER_FORCE["firm"]
"""Force [0-100] of an unmeasured grasp that holds an object steady while the other hand works on it:
a brace must resist the other hand's push and torque, a firm grip (the firm tier's centre)."""

_UNNAMED = "unnamed_object"  # a skill that needs an object name, when no image names it


def final_stage(findings: Findings) -> TaskPlan:
    """The plan from the findings: one step per hand action.

    Forces: an action inside a force event takes its tier's centre (light 20, medium 50, firm 85),
    the value the tier stands for (the event's level is noisy within a tier; the tier is what the
    force stage reads reliably); a hand's repeated grasps of one object after letting it go share
    the tier of their median level (:func:`_repeated_forces`), and its repeated turns one angle
    (:func:`repeated_angles`); a run of wipe strokes shares the tier of its median level
    (:func:`stroke_forces`). An unmeasured grasp that holds to the end while the other hand
    works is a brace (:data:`BRACING_FORCE`); any other unmeasured force is
    :data:`UNMEASURED_FORCE`. A release followed by the same hand grasping the same thing again is
    a regrasp and left out (:func:`_regrasps`).
    """
    objects = {finding.action_index: finding for finding in findings.objects}
    regrasps = _regrasps(findings, objects)
    repeated = _repeated_forces(findings, objects, regrasps) | stroke_forces(findings, objects)
    angles = repeated_angles(findings.hands)
    steps = []
    held: dict[str, str | None] = {}
    for index, action in enumerate(findings.hands):
        found = objects.get(index, ObjectFinding(index))
        force = repeated.get(index, _force_of(findings, index))
        name = found.object
        if action.action == "grasp":
            steps.append(Step(skill="Grasp", arm=action.arm, object=name, force=force))
            held[action.arm] = name
        elif action.action == "release":
            steps.append(Step(skill="Release", arm=action.arm, object=held.pop(action.arm, None) or name))
        elif action.action == "twist":
            direction = action.direction or "counterclockwise"
            angle = angles.get(index, action.angle or 90.0)
            steps.append(Step(skill="Twist", arm=action.arm, direction=direction, angle=angle))
        elif action.action in ("press", "hit", "wipe"):
            skill = {"press": "Press", "hit": "Hit", "wipe": "Wipe"}[action.action]
            direction = action.direction if action.action == "wipe" else None
            steps.append(
                Step(skill=skill, arm=action.arm, object=name or _UNNAMED, force=force, direction=direction)
            )
        elif action.action == "push":
            steps.append(Step(skill="Insert", arm=action.arm, target=found.target or _UNNAMED, force=force))
        else:
            in_event = action.event_index is not None
            steps.append(
                Step(
                    skill="Move_to",
                    arm=action.arm,
                    target=found.target or _UNNAMED,
                    force=force if in_event else None,
                )
            )
    return TaskPlan(
        steps=tuple(
            _span(step, action)
            for index, (step, action) in enumerate(zip(steps, findings.hands, strict=True))
            if index not in regrasps
        )
    )


def _regrasps(findings: Findings, objects: dict[int, ObjectFinding]) -> set[int]:
    """Releases of a hand that grasps the same thing again next, doing nothing between: regrasps.

    Such a hand loosens, shifts and closes again (as a plug is taken afresh to be pushed in): it
    never let go, and a release in the plan would have the robot drop the object.
    """
    hands = findings.hands
    found = set()
    grasped: dict[str, str | None] = {}  # what each hand grasped last
    for index, action in enumerate(hands):
        if action.action == "grasp":
            grasped[action.arm] = objects.get(index, ObjectFinding(index)).object
        elif action.action == "release" and grasped.get(action.arm) is not None:
            following = next((i for i in range(index + 1, len(hands)) if hands[i].arm == action.arm), None)
            if (
                following is not None
                and hands[following].action == "grasp"
                and objects.get(following, ObjectFinding(following)).object == grasped[action.arm]
            ):
                found.add(index)
    return found


def _force_of(findings: Findings, index: int) -> float:
    action = findings.hands[index]
    if action.event_index is not None:
        return TIER_FORCE[findings.force[action.event_index].tier]
    if action.action == "grasp" and holds_for_other(findings.hands, index):
        return BRACING_FORCE
    if action.action == "grasp" and findings.force_kind == "emg" and action.arm == findings.armband:
        return TIER_FORCE["light"]  # the armband measures this arm: a grip it missed is below its threshold
    return UNMEASURED_FORCE


def _repeated_forces(
    findings: Findings, objects: dict[int, ObjectFinding], regrasps: set[int]
) -> dict[int, float]:
    """Forces of a hand's repeated grasps of one object, each after letting it go: one tier, the median's.

    A hand that lets an object go and grips it again to do the same once more (re-gripping a cap
    to unscrew it further) repeats its effort; one contraction's EMG level is noisy within a
    tier's width, the median over the repetitions reads the tier steadily. A re-grip while still
    holding, or after a release that is a regrasp (``regrasps``), is a new effort (tightening to
    push), not a repetition.
    """
    groups: dict[tuple[str, str], list[int]] = {}
    released: dict[str, str | None] = {}
    for index, action in enumerate(findings.hands):
        name = objects.get(index, ObjectFinding(index)).object
        if action.action == "release":
            released[action.arm] = None if index in regrasps else name
        elif action.action == "grasp" and action.event_index is not None and name is not None:
            key = (action.arm, name)
            if key in groups and released.get(action.arm) != name:
                continue
            groups.setdefault(key, []).append(index)
    return _median_tiers(findings, list(groups.values()))


def stroke_forces(findings: Findings, objects: dict[int, ObjectFinding]) -> dict[int, float]:
    """Forces of a hand's run of wipe strokes over one surface: one tier, the median's.

    A person wipes back and forth pressing about the same; one stroke's EMG level is noisy within
    a tier's width (a firm stroke read medium), the median over the run reads it steadily.
    """
    runs: list[list[int]] = []
    last: dict[str, tuple[str | None, int]] = {}
    for index, action in enumerate(findings.hands):
        if action.action != "wipe" or action.event_index is None:
            if action.action != "wipe":
                last.pop(action.arm, None)
            continue
        name = objects.get(index, ObjectFinding(index)).object
        previous = last.get(action.arm)
        if previous is not None and previous[0] == name:
            runs[previous[1]].append(index)
        else:
            runs.append([index])
            last[action.arm] = (name, len(runs) - 1)
    return _median_tiers(findings, runs)


def _median_tiers(findings: Findings, groups: list[list[int]]) -> dict[int, float]:
    """Each group of two or more force-event actions gets the tier of its events' median level."""
    forces = {}
    for members in groups:
        if len(members) < 2:
            continue
        events = [findings.force[findings.hands[i].event_index] for i in members]
        level = float(np.median([e.level for e in events]))
        forces |= dict.fromkeys(members, TIER_FORCE[tier_of(level)])
    return forces


def repeated_angles(hands: Sequence[HandFinding]) -> dict[int, float]:
    """Angles of a hand's repeated turns one way (and their winding back): the median of them.

    Re-gripping a cap to unscrew it further repeats one turn, the wrist's comfortable range; one
    turn's angle read through the camera is off by up to 50 degrees where the grip's line points
    along the line of sight, the median over the repetitions much less. A turn of its own (one
    twist each way) keeps its angle.
    """
    groups: dict[tuple[str, str | None], list[int]] = {}
    for index, action in enumerate(hands):
        if action.action == "twist" and action.angle is not None:
            groups.setdefault((action.arm, action.direction), []).append(index)
    angles = {}
    for members in groups.values():
        if len(members) >= 2:
            median = float(round(np.median([hands[i].angle for i in members])))
            angles |= dict.fromkeys(members, median)
    return angles


def _span(step: Step, action: HandFinding) -> Step:
    return step.model_copy(update={"start": round(action.start, 3), "end": round(action.end, 3)})
