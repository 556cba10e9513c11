"""The bundled example demonstration: small, task-irrelevant, and its expected analysis fits its data."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from chain_of_modality.hands.features import hand_motion
from chain_of_modality.plan import TaskPlan
from chain_of_modality.reasoning import AnalysisConfig, render_stage
from chain_of_modality.reasoning.example import EXAMPLE_TASK, findings_from_plan, load_example, seen_spans
from chain_of_modality.signals.events import ForceEvent, tier_of
from chain_of_modality.tasks import TASKS

BUNDLE = Path(str(resources.files("chain_of_modality.reasoning").joinpath("example")))
MAX_BUNDLE_BYTES = 300_000


def test_the_bundle_is_small_and_says_where_it_comes_from():
    size = sum(path.stat().st_size for path in BUNDLE.rglob("*") if path.is_file())
    assert size < MAX_BUNDLE_BYTES
    example = load_example()
    assert example.provenance["task"] == EXAMPLE_TASK == "example_apple_can"
    assert example.frames.n_frames >= AnalysisConfig().frames  # enough frames for the default K
    assert all(data.startswith(b"\xff\xd8\xff") for data in example.frames.files)
    assert set(example.force) == set(example.findings) == {"emg", "audio"}
    assert (
        example.tracks.n_frames == len(example.force["emg"].values) == round(example.duration * example.fps)
    )


def test_the_example_uses_no_object_of_a_test_task():
    example = load_example()
    names = {finding.object for findings in example.findings.values() for finding in findings.objects}
    names |= {step.object for step in example.plan.steps} - {None}
    others = {name for task_name, task in TASKS.items() if task_name != EXAMPLE_TASK for name in task.objects}
    others |= {
        alias for task_name, task in TASKS.items() if task_name != EXAMPLE_TASK for alias in task.aliases
    }
    assert names == {"apple", "can"} and not names & others
    text = (BUNDLE / "example.json").read_text()
    assert not [name for name in others if f'"{name}"' in text]


@pytest.mark.parametrize("kind", ["emg", "audio"])
def test_the_expected_force_analysis_is_what_the_bundled_signal_shows(kind):
    example = load_example()
    signal = example.force[kind]
    for finding in example.findings[kind].force:
        inside = (signal.times >= finding.start - 0.05) & (signal.times <= finding.end + 0.05)
        rest = float(np.median(signal.values))
        assert signal.values[inside].max() >= max(3 * rest, 0.2)  # a clear event in the data shown
        assert finding.tier == tier_of(finding.held if finding.held is not None else finding.peak)


def test_the_expected_analyses_agree_with_the_expected_plan():
    example = load_example()
    findings = example.findings["emg"]
    assert [action.action for action in findings.hands] == ["press", "grasp", "twist", "release", "press"]
    seen = seen_spans(example.plan, example.tracks)
    assert set(seen) == {1, 2, 3}  # the grasp, twist and release of the can, timed as the table shows
    for index, (step, action, found) in enumerate(
        zip(example.plan.steps, findings.hands, findings.objects, strict=True)
    ):
        assert (step.arm, *seen.get(index, (step.start, step.end))) == (action.arm, action.start, action.end)
        assert found.object == (step.object or "can")
    twist = example.plan.steps[2]
    assert f"twists the can {twist.angle:g} degrees {twist.direction}" in render_stage(
        "image", findings, ["force", "hand"]
    )
    # The armband arm's presses are the force events; the other arm's turn shows none.
    pressing = [a.event_index for a in findings.hands if a.arm == findings.armband]
    assert pressing == [0, 1] and all(
        a.event_index is None for a in findings.hands if a.arm != findings.armband
    )


def test_the_expected_hand_analysis_is_what_the_bundled_fingertips_show():
    example = load_example()
    grasp, twist, release = example.findings["emg"].hands[1:4]
    motion = hand_motion(example.tracks, "left")

    def aperture(at: float) -> float:
        return float(np.interp(at, motion.times[motion.seen], motion.aperture_px[motion.seen]))

    assert aperture(grasp.end) < 0.5 * aperture(grasp.start)  # the grip closes in the grasp
    assert aperture(release.end) > 2 * aperture(release.start)  # and opens in the release
    turn = motion.rotation_between(twist.start, twist.end)  # positive: counterclockwise on screen
    assert twist.direction == "clockwise" and -1.5 * twist.angle < turn < -0.5 * twist.angle


def test_the_example_follows_the_analysis_settings():
    example = load_example()
    slow = example.material(AnalysisConfig(signal_rate_hz=5, frames=4), "emg")
    fast = example.material(AnalysisConfig(signal_rate_hz=10, frames=8), "emg")
    assert len(slow.force.values) * 2 == pytest.approx(len(fast.force.values), abs=1)
    assert (len(slow.frames), len(fast.frames)) == (4, 8)
    assert example.material(AnalysisConfig(modalities=("image",)), None).force is None


PLAN = TaskPlan.from_text(
    "Press(arm='right', object='apple', force=20)\n"
    "Grasp(arm='left', object='can', force=85)\n"
    "Twist(arm='left', direction='clockwise', angle=90)\n"
    "Release(arm='left')"
)
SPANS = [(1.0, 2.0), (3.0, 3.2), (3.2, 4.0), (4.0, 4.2)]
TIMED = TaskPlan(
    steps=tuple(
        step.model_copy(update={"start": a, "end": b}) for step, (a, b) in zip(PLAN.steps, SPANS, strict=True)
    )
)


def test_findings_from_the_ground_truth_merge_the_hits_of_one_stretch():
    hits = [
        ForceEvent(1.3, 1.35, 0.2, "light"),
        ForceEvent(3.3, 3.32, 0.5, "medium"),  # a twist scraping: many hits, one event
        ForceEvent(3.6, 3.61, 0.9, "firm"),
        ForceEvent(6.0, 6.01, 0.01, "light"),  # too faint to show in the table: ignored
    ]
    findings = findings_from_plan(TIMED, hits, [(0,), (1, 2, 3)], force_kind="audio", armband=None)
    assert [(f.start, f.end, f.peak, f.tier) for f in findings.force] == [
        (1.3, 1.35, 0.2, "light"),
        (3.3, 3.61, 0.9, "firm"),
    ]
    assert [a.event_index for a in findings.hands] == [0, 1, 1, 1]
    assert [f.object for f in findings.objects] == [
        "apple",
        "can",
        "can",
        "can",
    ]  # twist and release: the held can


def test_findings_refuse_a_signal_that_reads_otherwise_than_the_truth():
    emg = [ForceEvent(1.1, 1.9, 0.6, "medium")]
    with pytest.raises(ValueError, match="force event 1 reads medium, but its steps are light"):
        findings_from_plan(TIMED, emg, [(0,)], force_kind="emg", armband="right")
    with pytest.raises(ValueError, match=r"no force event detected for steps \[2, 3, 4\]"):
        findings_from_plan(
            TIMED, [ForceEvent(1.1, 1.9, 0.2, "light")], [(0,), (1, 2, 3)], force_kind="emg", armband="right"
        )
    with pytest.raises(ValueError, match="at 8.00-8.50 s belongs to no step"):
        findings_from_plan(
            TIMED, [ForceEvent(8.0, 8.5, 0.5, "medium")], [(0,)], force_kind="emg", armband="right"
        )
    with pytest.raises(ValueError, match="has no time span"):
        findings_from_plan(PLAN, [], [], force_kind="emg", armband="right")


def test_the_bundle_document_has_its_version():
    document = json.loads((BUNDLE / "example.json").read_text())
    assert document["version"] == 1 and document["plan"]["format"] == "chain-of-modality-plan"
