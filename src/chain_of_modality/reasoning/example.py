"""The ONE example demonstration every prompt shows: ``example_apple_can``, bundled in ``reasoning/example/``.

The paper's prompts show one task-irrelevant example video with its expected analysis (a person
pressing and rotating an apple and a can); ours is a synthetic demonstration of the
``example_apple_can`` task with a fixed seed, rendered once by ``scripts/make_prompt_example.py``.
Only what prompts need is bundled, so prompts build offline, deterministically and without
rendering:

- ``example.json``: provenance (task, seed, generator version), the clock (fps, frame count), the
  armband arm, the force per frame of the same performance sensed by an armband (``emg``) and by a
  microphone (``audio``), the expected findings for each force kind (rendered into the expected
  analyses by :mod:`~chain_of_modality.reasoning.analysis_text`, as the built-in reasoner's are),
  and the ground-truth plan;
- ``hands.json``: the fingertip tracks, in the ``hands.json`` format of demo folders;
- ``frames/NNN.jpg``: the video at ``frames.fps`` frames a second, small JPEGs; prompts pick their
  K example frames among these with the same rule as the demo's.

Raw series rather than rendered text are bundled, so the example follows the analysis settings
(signal rate, hints, frame count and selection) exactly as the demo does.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from chain_of_modality.hands.features import aperture_changes, hand_motion
from chain_of_modality.hands.tracks import HandTracks, save_hands_json
from chain_of_modality.plan.schema import Step, TaskPlan
from chain_of_modality.reasoning.analysis_text import (
    Findings,
    HandAction,
    HandFinding,
    ObjectFinding,
)
from chain_of_modality.reasoning.config import AnalysisConfig
from chain_of_modality.reasoning.material import Material, build_material
from chain_of_modality.signals.events import ForceEvent
from chain_of_modality.signals.force import ForceKind, ForceSignal
from chain_of_modality.tiers import force_tier

EXAMPLE_TASK = "example_apple_can"
"""The task of the example demonstration."""

BUNDLE_VERSION = 1
"""Version of the bundle layout (``example.json``'s ``version``)."""

BUNDLE_FILE = "example.json"
HANDS_FILE = "hands.json"
FRAMES_DIR = "frames"

_FORCE_DECIMALS = 4
# Steps whose sound is loud by their force (a grip is silent: the twist it holds scrapes).
_SOUNDING_BY_FORCE = frozenset({"Press", "Hit", "Wipe", "Insert", "Push_towards", "Move_to"})
_GROUP_MARGIN_S = 0.3  # [s] a detected event may start or end this much outside its steps' span
_SEEN_WITHIN_S = 1.0  # [s] a grip change this near its step's span in the plan is that step, as seen
_VISIBLE_PEAK = 0.05  # weaker events vanish in a 2-decimal force table
# The hand action each skill shows as.
_ACTIONS: dict[str, HandAction] = {
    "Grasp": "grasp",
    "Release": "release",
    "Twist": "twist",
    "Press": "press",
    "Hit": "hit",
    "Wipe": "wipe",
    "Push_towards": "push",
    "Insert": "push",
    "Move_to": "move",
    "Lift": "move",
}


@dataclass(frozen=True)
class ExampleFrames:
    """The bundled frames as a :class:`~chain_of_modality.reasoning.encode.FrameSource`.

    Attributes:
        fps: frames a second of the bundled frames [Hz]; frame k is at k / fps s.
        size: (width, height) [px].
        files: the JPEG files, in time order.
    """

    fps: float
    size: tuple[int, int]
    files: tuple[bytes, ...]

    @property
    def n_frames(self) -> int:
        """Number of bundled frames."""
        return len(self.files)

    def jpegs(self, indices: Sequence[int]) -> list[bytes]:
        """The bundled JPEG files at ``indices``."""
        return [self.files[index] for index in indices]


@dataclass(frozen=True)
class ExampleDemo:
    """The example demonstration with its expected analysis.

    Attributes:
        provenance: how it was made (task, seed, generator version, ...).
        duration: its length [s].
        fps: its frame rate [Hz] (the force signals' clock).
        armband: the arm wearing the armband in the ``emg`` version.
        force: force per frame of each force kind (``emg``, ``audio``).
        tracks: fingertip tracks, in pixels of the original video.
        frames: the bundled frames.
        findings: the expected findings for each force kind.
        plan: the expected (ground-truth) plan.
    """

    provenance: Mapping[str, Any]
    duration: float
    fps: float
    armband: str
    force: Mapping[str, ForceSignal]
    tracks: HandTracks
    frames: ExampleFrames
    findings: Mapping[str, Findings]
    plan: TaskPlan

    def material(self, config: AnalysisConfig, force_kind: ForceKind | None) -> Material:
        """The example encoded as ``config`` asks, with the force of ``force_kind`` (the demo's kind)."""
        kind = force_kind or "emg"
        return build_material(
            config,
            duration=self.duration,
            force=self.force[kind],
            tracks=self.tracks,
            frames=self.frames,
            armband=self.armband if kind == "emg" else None,
        )

    def findings_for(self, force_kind: ForceKind | None) -> Findings:
        """The expected findings when the demo's force is of ``force_kind`` (None: no force analysed)."""
        return self.findings[force_kind or "emg"]

    def to_json(self) -> dict[str, Any]:
        """The ``example.json`` document (tracks and frame files are written beside it)."""
        return {
            "version": BUNDLE_VERSION,
            "provenance": dict(self.provenance),
            "duration": self.duration,
            "fps": self.fps,
            "armband": self.armband,
            "frames": {"fps": self.frames.fps, "size": list(self.frames.size), "count": self.frames.n_frames},
            "force": {
                kind: np.round(signal.values, _FORCE_DECIMALS).tolist() for kind, signal in self.force.items()
            },
            "findings": {kind: findings.to_json() for kind, findings in self.findings.items()},
            "plan": self.plan.to_json(),
        }


@cache
def load_example() -> ExampleDemo:
    """The bundled example (read once per process).

    Raises:
        FileNotFoundError: the bundle is missing (a packaging error: it is package data).
    """
    return read_example(resources.files(__package__).joinpath("example"))


def read_example(folder: Any) -> ExampleDemo:
    """Read an example bundle from ``folder`` (a path or an ``importlib.resources`` traversable)."""
    folder = Path(folder) if isinstance(folder, str) else folder
    document = json.loads(folder.joinpath(BUNDLE_FILE).read_text(encoding="utf-8"))
    if document["version"] != BUNDLE_VERSION:
        raise ValueError(
            f"example bundle version {document['version']} is not {BUNDLE_VERSION}: regenerate it"
        )
    pool = document["frames"]
    files = tuple(folder.joinpath(FRAMES_DIR, frame_file(i)).read_bytes() for i in range(pool["count"]))
    fps = float(document["fps"])
    return ExampleDemo(
        provenance=document["provenance"],
        duration=float(document["duration"]),
        fps=fps,
        armband=document["armband"],
        force={
            kind: ForceSignal(np.asarray(values), fps, kind) for kind, values in document["force"].items()
        },
        tracks=HandTracks.from_json(json.loads(folder.joinpath(HANDS_FILE).read_text(encoding="utf-8"))),
        frames=ExampleFrames(float(pool["fps"]), (int(pool["size"][0]), int(pool["size"][1])), files),
        findings={kind: Findings.from_json(item) for kind, item in document["findings"].items()},
        plan=TaskPlan.from_json(document["plan"], source=BUNDLE_FILE),
    )


def write_example(example: ExampleDemo, folder: Path) -> None:
    """Write an example bundle into ``folder`` (created if missing; stale frame files removed)."""
    (folder / FRAMES_DIR).mkdir(parents=True, exist_ok=True)
    for stale in (folder / FRAMES_DIR).glob("*.jpg"):
        stale.unlink()
    for index, data in enumerate(example.frames.files):
        (folder / FRAMES_DIR / frame_file(index)).write_bytes(data)
    save_hands_json(example.tracks, folder / HANDS_FILE)
    text = json.dumps(example.to_json(), indent=1, allow_nan=False)
    (folder / BUNDLE_FILE).write_text(text + "\n", encoding="utf-8")


def senses(step: Step, force_kind: ForceKind) -> bool:
    """Whether the sensor measures the force of ``step``.

    An armband measures every force; a microphone only the force of a step that makes its sound by
    that force (not a grip's, whose twist scrapes).
    """
    if step.force is None:
        return False
    return force_kind == "emg" or step.skill in _SOUNDING_BY_FORCE


def seen_spans(plan: TaskPlan, tracks: HandTracks) -> dict[int, tuple[float, float]]:
    """The time span [s] each grasp, release and held twist of ``plan`` shows in the fingertip tracks.

    A grasp is the closing of its arm's grip nearest its span in the plan (within
    :data:`_SEEN_WITHIN_S`), a release the opening; a twist between a grasp and a release of its
    arm lasts from the one's end to the other's start. Steps not seen so keep the plan's span.
    """
    spans: dict[int, tuple[float, float]] = {}
    for arm in dict.fromkeys(step.arm for step in plan.steps):
        changes = aperture_changes(hand_motion(tracks, arm))
        for index, step in enumerate(plan.steps):
            if step.arm != arm or step.skill not in ("Grasp", "Release") or step.start is None:
                continue
            kind = "close" if step.skill == "Grasp" else "open"
            near = [
                change
                for change in changes
                if change.kind == kind
                and change.end >= step.start - _SEEN_WITHIN_S
                and change.start <= step.end + _SEEN_WITHIN_S
            ]
            if near:
                change = min(near, key=lambda change: abs(change.start - step.start))
                spans[index] = (round(change.start, 3), round(change.end, 3))
    for index, step in enumerate(plan.steps):
        own = [j for j, other in enumerate(plan.steps) if other.arm == step.arm]
        at = own.index(index)
        before, after = own[at - 1] if at else None, own[at + 1] if at + 1 < len(own) else None
        held = before in spans and after in spans and plan.steps[before].skill == "Grasp"
        if step.skill == "Twist" and held and plan.steps[after].skill == "Release":
            spans[index] = (spans[before][1], spans[after][0])
    return spans


def frame_file(index: int) -> str:
    """File name of bundled frame ``index``."""
    return f"{index:03d}.jpg"


def findings_from_plan(
    plan: TaskPlan,
    events: Sequence[ForceEvent],
    groups: Sequence[Sequence[int]],
    *,
    force_kind: ForceKind,
    armband: str | None,
    tracks: HandTracks | None = None,
) -> Findings:
    """The expected findings of a demonstration from its ground truth, checked against its force events.

    Each plan step becomes one hand action (with the step's time span, direction and angle) and
    one object finding (the step's object, else the object the arm holds; the step's target).
    With the fingertip ``tracks``, a grasp, release or twist is timed as the fingertip table shows
    it (:func:`seen_spans`), since the expected analysis must say what the table shows, not when
    the scripted performance meant the step.
    Each group of steps (a contraction the sensor registers) becomes one force finding, made of
    the detected events within the group's time span (give or take :data:`_GROUP_MARGIN_S`):
    from the first one's start to the last one's end, with their highest peak and held force. A
    sound detector finds many hits in one stretch of scraping; read by a person, as the expected
    analysis is, that stretch is one event. Events too faint to show in a force table (peak under
    :data:`_VISIBLE_PEAK`) are left out; a microphone may then not hear a group at all (a light
    press), whose steps belong to no event, while an armband must register every group.

    Args:
        plan: the ground-truth plan, every step with its time span.
        events: the force events detected in the demonstration's force signal.
        groups: the indices of the plan steps of each contraction the sensor registers, in time order.
        force_kind: ``emg`` or ``audio``.
        armband: the arm wearing the armband (``emg``).
        tracks: the demonstration's fingertip tracks, or None to keep the plan's spans.

    Returns:
        The findings.

    Raises:
        ValueError: a step without a time span; a detected event outside every group; an armband
            group without one; or a group whose events read another tier than the force the sensor
            measures of its steps (the example would teach a wrong reading: render it with another
            seed).
    """
    for index, step in enumerate(plan.steps):
        if step.start is None or step.end is None:
            raise ValueError(f"step {index + 1} ({step.to_text()}) has no time span")
    spans = [
        (
            min(plan.steps[j].start for j in group) - _GROUP_MARGIN_S,
            max(plan.steps[j].end for j in group) + _GROUP_MARGIN_S,
        )
        for group in groups
    ]
    members: list[list[ForceEvent]] = [[] for _ in groups]
    for event in events:
        if event.peak < _VISIBLE_PEAK:
            continue
        middle = (event.start + event.end) / 2
        owner = next((i for i, (start, end) in enumerate(spans) if start <= middle <= end), None)
        if owner is None:
            raise ValueError(f"a force event at {event.start:.2f}-{event.end:.2f} s belongs to no step")
        members[owner].append(event)
    force: list[ForceEvent] = []
    event_of: dict[int, int] = {}
    for group, found in zip(groups, members, strict=True):
        if not found:
            if force_kind == "emg":
                raise ValueError(f"no force event detected for steps {[j + 1 for j in group]}")
            continue
        held = max(event.level for event in found)
        finding = ForceEvent.detected(
            found[0].start, max(e.end for e in found), max(e.peak for e in found), held
        )
        forces = [plan.steps[j].force for j in group if senses(plan.steps[j], force_kind)]
        expected = force_tier(forces[0]) if forces else finding.tier
        if expected != finding.tier:
            raise ValueError(
                f"force event {len(force) + 1} reads {finding.tier}, but its steps are {expected}"
            )
        event_of.update(dict.fromkeys(group, len(force)))
        force.append(finding)
    hands, objects = [], []
    held_objects: dict[str, str | None] = {}
    seen = seen_spans(plan, tracks) if tracks is not None else {}
    for index, step in enumerate(plan.steps):
        direction = "up" if step.skill == "Lift" else step.direction
        action = _ACTIONS[step.skill]
        start, end = seen.get(index, (step.start, step.end))
        hands.append(HandFinding(step.arm, action, start, end, event_of.get(index), direction, step.angle))
        objects.append(ObjectFinding(index, step.object or held_objects.get(step.arm), step.target))
        if step.skill == "Grasp":
            held_objects[step.arm] = step.object
        elif step.skill == "Release":
            held_objects.pop(step.arm, None)
    return Findings(
        force_kind=force_kind,
        armband=armband if force_kind == "emg" else None,
        force=tuple(force),
        hands=tuple(hands),
        objects=tuple(objects),
    )
