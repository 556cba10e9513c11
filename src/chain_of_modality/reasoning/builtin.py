"""The built-in reasoner: Chain-of-Modality without a model, deterministic and offline.

It follows the chain's stage order and writes the same stage analyses as the prompt example teaches
(rendered by :mod:`~chain_of_modality.reasoning.analysis_text`):

1. **force** (:func:`force_stage`): the force events of the EMG or the sound, with their tiers;
2. **hand** (:func:`hand_stage`): for each event, which hand acts and how (grasp, release, twist,
   press, hit, wipe, move, push), from the fingertips (:mod:`~chain_of_modality.reasoning.builtin_hand`);
   without force, by hand motion alone;
3. **image** (:func:`image_stage`): which object each acting hand is at, from the demo's object
   masks at the action's key frame (synthetic demos have masks; naming objects in raw video needs a
   model backend, so without masks objects stay unnamed);
4. **final** (:func:`final_stage`): the plan.

It never reads ``plan.json`` or ``synth.json`` and knows no task: every rule is about signals.
With fewer modalities it says what it cannot know and leaves it out or at a stated default.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from chain_of_modality.demo.folder import MultimodalDemo
from chain_of_modality.demo.masks import ObjectMasks
from chain_of_modality.plan.schema import Step, TaskPlan
from chain_of_modality.reasoning.analysis_text import (
    Findings,
    ForceFinding,
    HandFinding,
    ObjectFinding,
    render_plan,
    render_stage,
)
from chain_of_modality.reasoning.analyze import AnalysisResult
from chain_of_modality.reasoning.builtin_hand import (
    HandTrace,
    actions_from_motion,
    actions_with_force,
    hand_traces,
)
from chain_of_modality.reasoning.config import MODALITY_ORDER, AnalysisConfig
from chain_of_modality.reasoning.errors import MissingModalityError
from chain_of_modality.signals import detect_force_events
from chain_of_modality.tiers import TIER_FORCE, tier_of

UNMEASURED_FORCE = 50.0
"""Force [0-100] of an action whose force no sensor measured: the middle of the scale, stated as such."""

BRACING_FORCE = 85.0
"""Force [0-100] of an unmeasured grasp that holds an object steady while the other hand works on it:
a brace must resist the other hand's push and torque, a firm grip (the firm tier's centre)."""

FINAL_STAGE = "final"

_PERSON_LABELS = frozenset({"left_hand", "right_hand", "left_arm", "right_arm", "person", "table"})
_SEARCH_FRACTION = 0.08  # objects within this share of the image width from the grip point count
_SOUND_MIN_INTERVAL_S = 0.25  # [s] one strike: raise, swing and rebound take at least this long
_HIDDEN_LOOK_S = (1.0, 1.5)  # [s] before / after an action, where an object the hand hides may show
# An object whose mask's centre moves this share of the image width was carried; the hand that
# presses or grips it hides part of it, which shifts the centre of what is seen far less.
_CARRIED_FRACTION = 0.06
_UNNAMED = "unnamed_object"  # a skill that needs an object name, when no image names it


@dataclass(frozen=True)
class BuiltinAnalysis(AnalysisResult):
    """What the built-in reasoner produced for one demo: an analysis result without model calls.

    Attributes:
        findings: the structured findings of every stage.
        notes: what it could not know with the modalities given, one line each.
    """

    findings: Findings | None = None
    notes: tuple[str, ...] = field(default=())


def force_stage(demo: MultimodalDemo) -> list[ForceFinding]:
    """The force events of the demo, one finding each (tier by the force held).

    Sounds closer than :data:`_SOUND_MIN_INTERVAL_S` are one strike (its ring or rebound).

    Raises:
        MissingModalityError: the demo records no force.
    """
    signal = demo.force()
    if signal is None:
        raise MissingModalityError(f"{demo.path.name}: the demo has no EMG or sound: analyse without force")
    options = {"min_interval_s": _SOUND_MIN_INTERVAL_S} if signal.kind == "audio" else {}
    return [ForceFinding.of_event(event) for event in detect_force_events(signal, **options)]


def hand_stage(demo: MultimodalDemo, force: Sequence[ForceFinding] | None) -> list[HandFinding]:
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
        force_kind=_force_kind(demo),
        armband=demo.manifest.armband,
        mirrored=mirrored,
        camera=demo.manifest.camera,
    )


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
        frame = _frame_at(demo, key_time)
        point = traces[action.arm].point(key_time) if traces is not None else np.full(2, np.nan)
        search = 1.0
        if not np.all(np.isfinite(point)):  # a hand the tracker never saw: where its own mask is
            point, search = _hand_mask_point(demo, frame, action.arm), 2.0
        holding = held.get(action.arm)
        if action.action in ("twist", "release"):
            found = ObjectFinding(index, holding)
        elif action.action in ("move", "push"):
            target = _object_at_held(demo, frame, holding, search)
            target = target or _object_near(demo, frame, point, search, exclude=holding)
            found = ObjectFinding(index, holding, target)
        elif action.action == "wipe":
            found = ObjectFinding(
                index, _object_near(demo, frame, point, search, exclude=holding, largest=True)
            )
        elif action.action == "grasp" and holding is not None:  # a firmer grip on what the hand holds
            found = ObjectFinding(index, holding)
        elif action.action == "grasp" and action.event_index is None and _holds_for_other(hands, index):
            # a brace wraps the body the other hand works on, not a small part near the grip point
            found = ObjectFinding(index, _object_near(demo, frame, point, search, largest=True))
        elif action.action == "grasp" and (carry := _carry_after(hands, index)) is not None:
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
            found = ObjectFinding(index, _object_near(demo, frame, point, search))
        if action.action == "grasp":
            held[action.arm] = found.object
        elif action.action == "release":
            held.pop(action.arm, None)
        findings.append(found)
    return findings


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
    shift = _shift(demo, _frame_at(demo, start), _frame_at(demo, end), name)
    return None if math.isnan(shift) else bool(shift > _CARRIED_FRACTION * demo.masks.width)


def final_stage(findings: Findings) -> TaskPlan:
    """The plan from the findings: one step per hand action.

    Forces: an action inside a force event takes its tier's centre (light 20, medium 50, firm 85),
    the value the tier stands for (the event's level is noisy within a tier; the tier is what the
    force stage reads reliably); a hand's repeated grasps of one object after letting it go share
    the tier of their median level (:func:`_repeated_forces`), and its repeated turns one angle
    (:func:`_repeated_angles`); a run of wipe strokes shares the tier of its median level
    (:func:`_stroke_forces`). An unmeasured grasp that holds to the end while the other hand
    works is a brace (:data:`BRACING_FORCE`); any other unmeasured force is
    :data:`UNMEASURED_FORCE`. A release followed by the same hand grasping the same thing again is
    a regrasp and left out (:func:`_regrasps`).
    """
    objects = {finding.action_index: finding for finding in findings.objects}
    regrasps = _regrasps(findings, objects)
    repeated = _repeated_forces(findings, objects, regrasps) | _stroke_forces(findings, objects)
    angles = _repeated_angles(findings.hands)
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


class BuiltinReasoner:
    """Chain-of-Modality by signal processing: the offline default backend.

    The strategy of the config does not apply (one deterministic analyser); its modalities do:
    a modality left out is not read, and the stage texts say what that leaves unknown.
    """

    name = "builtin"

    def analyze(self, demo: MultimodalDemo, config: AnalysisConfig | None = None) -> BuiltinAnalysis:
        """Analyse one demo with the modalities of ``config``.

        Raises:
            MissingModalityError: ``config`` asks for a modality the demo lacks.
        """
        modalities = (config or AnalysisConfig()).modalities
        notes = []
        force = force_stage(demo) if "force" in modalities else None
        force_kind = _force_kind(demo)
        if force is None:
            notes.append(f"No force analysed: every force is the unmeasured default {UNMEASURED_FORCE:g}.")
        if "hand" in modalities:
            hands = hand_stage(demo, force)
        elif force is not None:
            hands = _actions_without_hands(force, force_kind, demo)
            notes.append("No hand pose analysed: each force event is read as one action of the hand at it.")
        else:
            hands = []
            notes.append("No hand pose and no force analysed: no action can be told from frames alone.")
        if "image" in modalities and demo.masks is None:
            notes.append(
                "The demo has no object masks: naming objects in raw video needs a model backend; "
                "objects stay unnamed."
            )
        with_pose = "hand" in modalities
        objects = image_stage(demo, hands, with_hand_pose=with_pose) if "image" in modalities else []
        if objects:
            hands, objects = carries_seen(demo, hands, objects)
        if "image" not in modalities:
            notes.append("No images analysed: objects stay unnamed.")
        armband = demo.manifest.armband if force_kind == "emg" else None
        findings = Findings(force_kind, armband, tuple(force or ()), tuple(hands), tuple(objects))
        plan = final_stage(findings)
        stages = {}
        for i, modality in enumerate(m for m in MODALITY_ORDER if m in modalities):
            stages[modality] = render_stage(modality, findings, known=modalities[:i])
        if "image" in modalities and demo.masks is None:
            stages["image"] = notes[-1]
        text = render_plan(plan)
        stages[FINAL_STAGE] = "\n".join([*notes, text]) if notes else text
        return BuiltinAnalysis(plan=plan, stages=stages, findings=findings, notes=tuple(notes))


def _force_kind(demo: MultimodalDemo) -> str:
    return "audio" if demo.manifest.force_source == "audio" else "emg"


def _force_of(findings: Findings, index: int) -> float:
    action = findings.hands[index]
    if action.event_index is not None:
        return TIER_FORCE[findings.force[action.event_index].tier]
    if action.action == "grasp" and _braces(findings, index):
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


def _stroke_forces(findings: Findings, objects: dict[int, ObjectFinding]) -> dict[int, float]:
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


def _repeated_angles(hands: Sequence[HandFinding]) -> dict[int, float]:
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


def _braces(findings: Findings, index: int) -> bool:
    """Whether a grasp is never released and the other hand acts while it holds (a brace)."""
    return _holds_for_other(findings.hands, index)


def _holds_for_other(hands: Sequence[HandFinding], index: int) -> bool:
    """Whether grasp ``index`` is never released and the other hand acts at least twice meanwhile."""
    grasp = hands[index]
    later = hands[index + 1 :]
    released = any(a.arm == grasp.arm and a.action == "release" for a in later)
    others = sum(a.arm != grasp.arm for a in later)
    return not released and others >= 2


def _span(step: Step, action: HandFinding) -> Step:
    return step.model_copy(update={"start": round(action.start, 3), "end": round(action.end, 3)})


def _actions_without_hands(
    force: Sequence[ForceFinding], force_kind: str, demo: MultimodalDemo
) -> list[HandFinding]:
    """Without hand pose: each force event is one action of the armband arm (EMG) or a hit (sound)."""
    arm = demo.manifest.armband or "right"
    action = "hit" if force_kind == "audio" else "grasp"
    return [HandFinding(arm, action, f.start, f.end, i) for i, f in enumerate(force)]


def _carry_after(hands: Sequence[HandFinding], index: int) -> float | None:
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
    later = _frame_at(demo, carry_end)
    names = sorted(distances, key=distances.__getitem__)
    moved = {name: np.nan_to_num(_shift(demo, frame, later, name)) for name in names}  # unseen: 0
    best = max(names, key=moved.__getitem__)
    if moved[best] >= _SEARCH_FRACTION * demo.masks.width:
        return best
    return names[0] if distances[names[0]] <= reach * _SEARCH_FRACTION * demo.masks.width else None


def _shift(demo: MultimodalDemo, frame: int, later: int, name: str) -> float:
    """How far [px] the centroid of ``name``'s mask moves from ``frame`` to ``later``; NaN if unseen."""
    return float(np.hypot(*(_mask_point(demo, later, name) - _mask_point(demo, frame, name))))


def _frame_at(demo: MultimodalDemo, time: float) -> int:
    """The mask frame at ``time`` [s] on the video clock, clamped to the recording."""
    return min(max(int(round(time * demo.fps)), 0), demo.masks.n_frames - 1)


def _other(arm: str) -> str:
    return "left" if arm == "right" else "right"


def _grasped_object(
    demo: MultimodalDemo, frame: int, point: np.ndarray, reach: float, braced: str | None
) -> str | None:
    """What a hand grasps: the nearest object, but not the one the other hand holds steady.

    A hand holds a bottle so that the other can turn its cap: the gripping fingers hide the cap,
    whose bottle then lies nearer the grip point, often for the whole grasp; so beside a held
    object the grasped one is looked for around the grasp (:func:`_object_under_hand`).
    """
    if braced is None:
        return _object_near(demo, frame, point, reach)
    return _object_under_hand(demo, frame, point, reach, exclude=braced)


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
    return min(nearest, key=nearest.__getitem__) if nearest else None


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
    return min(scores, key=scores.__getitem__) if scores else None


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


def _object_near(
    demo: MultimodalDemo,
    frame: int,
    point: np.ndarray,
    reach: float,
    *,
    exclude: str | None = None,
    largest: bool = False,
) -> str | None:
    """The object label nearest ``point`` in ``frame`` (or the one covering most of its surroundings).

    Only labels within ``reach`` times :data:`_SEARCH_FRACTION` of the image width count; the
    demonstrator and the table never do (the table is under everything).
    """
    scores = _distances_near(demo, frame, point, reach, exclude=exclude, largest=largest)
    return min(scores, key=scores.__getitem__) if scores else None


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

    The score is the label's distance [px] from ``point``; with ``largest``, minus its pixel count.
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


__all__ = [
    "BRACING_FORCE",
    "UNMEASURED_FORCE",
    "BuiltinAnalysis",
    "BuiltinReasoner",
    "final_stage",
    "force_stage",
    "hand_stage",
    "image_stage",
]
