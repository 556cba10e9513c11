"""Stage analyses as text, from structured findings: the style of the example's expected analysis.

The example demonstration's expected analyses (``reasoning/example/``) and the built-in reasoner's
analyses are both rendered here, so that what the prompts teach and what the offline reasoner
writes are the same text. The findings:

- :class:`~chain_of_modality.signals.events.ForceEvent`: one period of applied force, with its peak and tier.
- :class:`HandFinding`: one hand action (grasp, release, twist, press, hit, wipe, push, move) with
  its time span, the force event it happens in (if any), and its direction and angle.
- :class:`ObjectFinding`: the object one hand action acts on (and the target it goes to).

A stage's text depends on what the analysis knows when it is written (:func:`render_stage`):
Chain-of-Modality's hand analysis builds on the force analysis, so it ties each action to its
force event; an independent hand analysis (``sep-sep``) has no force events to refer to. The
image analysis names the objects; it gives forces only when force is known and twist angles only
when hand pose is known (images show neither reliably).
"""

from __future__ import annotations

import re
from collections.abc import Collection, Mapping
from dataclasses import asdict, dataclass
from typing import Any, Literal

from chain_of_modality.plan.schema import TaskPlan
from chain_of_modality.plan.skills import Arm
from chain_of_modality.signals.events import ForceEvent
from chain_of_modality.signals.force import ForceKind

HandAction = Literal["grasp", "release", "twist", "press", "hit", "wipe", "push", "move"]
HAND_ACTIONS: tuple[HandAction, ...] = ("grasp", "release", "twist", "press", "hit", "wipe", "push", "move")

STAGE_HEADINGS: dict[str, str] = {
    "force": "Force analysis",
    "hand": "Hand analysis",
    "image": "Image analysis",
    "final": "Final plan",
}
"""The headings of the sections of a one-request answer, by stage."""

PLAN_LABEL = "Final plan:"
"""The line that starts the plan in an answer that is only the plan."""

# A heading line of a one-request answer: markdown heading, bold, numbering ("2.", "Step 2:"), a colon all
# optional; "Hand pose analysis", "Hand-motion analysis", "Images analysis" and "Visual analysis" count too.
_HEADING = re.compile(
    r"^[ \t]*(?:#{1,6}[ \t]*)?(?:\*\*|__)?[ \t]*(?:\d+[.)][ \t]*)?"
    r"(?:(?:step|stage|part)[ \t]*\d+[ \t]*[:.)\-\u2013\u2014][ \t]*)?"
    r"(?P<name>force|hand(?:[ \t-]+(?:pose|motion))?|images?|visual|final)[ \t]+(?:analysis|plan)"
    r"[ \t]*:?[ \t]*(?:\*\*|__)?[ \t]*:?[ \t]*$",
    re.IGNORECASE | re.MULTILINE,
)
_HEADING_STAGES = {"force": "force", "hand": "hand", "image": "image", "visual": "image", "final": "final"}
_TIME_DECIMALS = 2
# What the fingertips show for each action (hand stage), and the verb the image stage uses.
_HAND_EVIDENCE: dict[str, str] = {
    "grasp": "thumb and middle fingertip close on something",
    "release": "the grip opens",
    "twist": "the line from thumb to middle fingertip turns about the wrist",
    "press": "the fingertips move down and back up, the grip stays open",
    "hit": "a fast strike down and rebound",
    "wipe": "strokes back and forth along a surface",
    "push": "moves forwards while in contact",
    "move": "the hand travels without a grip change",
}
_VERBS: dict[str, str] = {
    "grasp": "grasps",
    "release": "releases",
    "twist": "twists",
    "press": "presses",
    "hit": "hits",
    "wipe": "wipes",
    "push": "pushes",
    "move": "moves",
}


@dataclass(frozen=True)
class HandFinding:
    """One action of one hand.

    Attributes:
        arm: ``left`` or ``right``.
        action: one of :data:`HAND_ACTIONS`.
        start: [s].
        end: [s].
        event_index: the force event (0-based, into the force findings) the action belongs to,
            None when it happens without measured force.
        direction: a twist's ``clockwise``/``counterclockwise`` (seen from above), or a wipe's,
            push's or move's motion direction; None if not known.
        angle: a twist's rotation [deg]; None otherwise.
    """

    arm: Arm
    action: HandAction
    start: float
    end: float
    event_index: int | None = None
    direction: str | None = None
    angle: float | None = None

    def __post_init__(self) -> None:
        if self.action not in HAND_ACTIONS:
            raise ValueError(f"unknown hand action {self.action!r}; actions are {', '.join(HAND_ACTIONS)}")


@dataclass(frozen=True)
class ObjectFinding:
    """What one hand action acts on, as the frames show it.

    Attributes:
        action_index: the hand finding (0-based) this names the object of.
        object: the object acted on (a short snake_case name), None if none (a move in the air).
        target: where the action goes (a push's or move's target), None if none.
    """

    action_index: int
    object: str | None = None
    target: str | None = None


@dataclass(frozen=True)
class Findings:
    """Everything the stages found about one demonstration.

    Attributes:
        force_kind: ``emg`` (an armband on one arm) or ``audio`` (a microphone: both hands).
        armband: the arm wearing the EMG armband; None for sound or when unknown.
        force: the force events in time order.
        hands: the hand actions in time order.
        objects: the objects of the hand actions.
    """

    force_kind: ForceKind
    armband: Arm | None = None
    force: tuple[ForceEvent, ...] = ()
    hands: tuple[HandFinding, ...] = ()
    objects: tuple[ObjectFinding, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types (the example bundle stores findings this way)."""
        return {
            "force_kind": self.force_kind,
            "armband": self.armband,
            "force": [asdict(finding) for finding in self.force],
            "hands": [asdict(finding) for finding in self.hands],
            "objects": [asdict(finding) for finding in self.objects],
        }

    @classmethod
    def from_json(cls, document: Mapping[str, Any]) -> Findings:
        """Rebuild findings from :meth:`to_json` output."""
        return cls(
            force_kind=document["force_kind"],
            armband=document["armband"],
            force=tuple(ForceEvent(**item) for item in document["force"]),
            hands=tuple(HandFinding(**item) for item in document["hands"]),
            objects=tuple(ObjectFinding(**item) for item in document["objects"]),
        )


def render_stage(stage: str, findings: Findings, known: Collection[str] = ()) -> str:
    """The analysis text of one stage.

    Args:
        stage: ``force``, ``hand`` or ``image``.
        findings: what the analysis found.
        known: the modalities analysed before this stage that it builds on (Chain-of-Modality:
            the earlier stages of the chain; an independent analysis: none).

    Returns:
        The stage's analysis, a few lines.

    Raises:
        ValueError: unknown stage.
    """
    if stage == "force":
        return render_force(findings)
    if stage == "hand":
        return render_hand(findings, with_force="force" in known)
    if stage == "image":
        return render_image(findings, with_force="force" in known, with_hand="hand" in known)
    raise ValueError(f"unknown stage {stage!r}; stages are force, hand, image")


def render_force(findings: Findings) -> str:
    """When force is applied, how many times and how hard."""
    source = _force_source(findings)
    count = len(findings.force)
    if not count:
        return f"{source} shows no force event: {_nobody_pushes(findings)}."
    lines = [f"{source} shows {count} force event{'s' * (count != 1)}:"]
    lines += [f"{i}. {_span(f.start, f.end)}: {f.strength}" for i, f in enumerate(findings.force, 1)]
    if findings.force_kind == "emg" and findings.armband is not None:
        other = "left" if findings.armband == "right" else "right"
        lines.append(f"Force of the {other} arm does not show in this signal (no armband on it).")
    elif findings.force_kind == "audio":
        lines.append("Sound comes from either hand: which hand made each event is not known yet.")
    return "\n".join(lines)


def render_hand(findings: Findings, *, with_force: bool) -> str:
    """The hand actions, each with what the fingertips show; tied to the force events when known."""
    if not findings.hands:
        return "The hands make no grasp, twist, press or other action: they stay still or move freely."
    lines = ["The hands:"]
    for i, action in enumerate(findings.hands, 1):
        label = _span(action.start, action.end)
        if with_force:
            label += f" ({_event_label(findings, action)})"
        lines.append(
            f"{i}. {label}: the {action.arm} hand {_hand_phrase(action)} ({_HAND_EVIDENCE[action.action]})."
        )
    return "\n".join(lines)


def render_image(findings: Findings, *, with_force: bool, with_hand: bool) -> str:
    """The objects each hand acts on, as a list of the actions with their objects."""
    objects = {finding.action_index: finding for finding in findings.objects}
    names = sorted(
        {
            name
            for finding in findings.objects
            for name in (finding.object, finding.target)
            if name is not None
        }
    )
    lines = [f"Objects: {', '.join(names) if names else 'none recognised'}."]
    for i, action in enumerate(findings.hands, 1):
        label = _span(action.start, action.end)
        if with_force:
            label += f" ({_event_label(findings, action)})"
        phrase = _object_phrase(action, objects.get(i - 1), with_hand=with_hand)
        lines.append(f"{i}. {label}: the {action.arm} hand {phrase}.")
    return "\n".join(lines)


def render_plan(plan: TaskPlan) -> str:
    """The plan as an answer: :data:`PLAN_LABEL`, then the canonical text, one step a line."""
    return f"{PLAN_LABEL}\n{plan.to_text()}"


def render_sections(sections: Mapping[str, str]) -> str:
    """A one-request answer: each stage's text under its heading (:data:`STAGE_HEADINGS`), in order given."""
    return "\n\n".join(f"## {STAGE_HEADINGS[stage]}\n{text}" for stage, text in sections.items())


def split_sections(answer: str) -> dict[str, str]:
    """The sections of a one-request answer by stage, read back from their heading lines.

    The inverse of :func:`render_sections`, tolerant of the forms models write headings in
    (``## Force analysis``, ``**Force analysis:**``, ``1. Hand pose analysis``, ``**Step 2: Hand-motion
    analysis**``, ``Visual analysis``, ``Final plan:``).

    Returns:
        Stage -> the text under its heading (stripped), for the headings found; a heading that
        appears twice keeps its last section.
    """
    matches = list(_HEADING.finditer(answer))
    sections = {}
    for index, match in enumerate(matches):
        name = re.split(r"[ \t-]", match.group("name").lower())[0].rstrip("s")
        end = matches[index + 1].start() if index + 1 < len(matches) else len(answer)
        sections[_HEADING_STAGES[name]] = answer[match.end() : end].strip()
    return sections


def _force_source(findings: Findings) -> str:
    if findings.force_kind == "audio":
        return "The sound"
    if findings.armband is not None:
        return f"The force signal (armband on the {findings.armband} arm)"
    return "The force signal"


def _nobody_pushes(findings: Findings) -> str:
    if findings.force_kind == "audio":
        return "nothing is struck, pressed or rubbed audibly"
    return "the arm with the armband stays at rest"


def _event_label(findings: Findings, action: HandFinding) -> str:
    if action.event_index is None:
        if findings.force_kind == "emg" and findings.armband is not None and action.arm != findings.armband:
            return f"no force measured: the {action.arm} arm has no armband"
        return "no force event"
    event = findings.force[action.event_index]
    return f"force event {action.event_index + 1}, {event.tier}"


def _hand_phrase(action: HandFinding) -> str:
    verb = _VERBS[action.action]
    if action.action == "twist":
        angle = f" {action.angle:g} degrees" if action.angle is not None else ""
        direction = f" {action.direction}" if action.direction else ""
        return f"{verb}{angle}{direction}"
    if action.direction:
        return f"{verb} {action.direction}"
    return verb


def _object_phrase(action: HandFinding, found: ObjectFinding | None, *, with_hand: bool) -> str:
    verb = _VERBS[action.action]
    thing = f" the {found.object}" if found is not None and found.object else ""
    towards = "towards" if action.action == "push" else "to"
    target = f" {towards} the {found.target}" if found is not None and found.target else ""
    detail = ""
    if action.action == "twist":
        angle = f" {action.angle:g} degrees" if with_hand and action.angle is not None else ""
        detail = f"{angle} {action.direction}" if action.direction else angle
    elif action.direction and action.action != "push":
        detail = f" {action.direction}"
    return f"{verb}{thing}{detail}{target}"


def _span(start: float, end: float) -> str:
    return f"{start:.{_TIME_DECIMALS}f}-{end:.{_TIME_DECIMALS}f} s"
