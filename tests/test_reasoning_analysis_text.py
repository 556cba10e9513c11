"""Stage analyses rendered from findings: what each stage says depends on what it builds on."""

from __future__ import annotations

import pytest

from chain_of_modality.plan import TaskPlan
from chain_of_modality.reasoning import (
    Findings,
    HandFinding,
    ObjectFinding,
    render_plan,
    render_sections,
    render_stage,
    split_sections,
)
from chain_of_modality.reasoning.analysis_text import STAGE_HEADINGS
from chain_of_modality.signals.events import ForceEvent

# A bottle opening by EMG on the right arm: the left hand holds the bottle without an armband.
FINDINGS = Findings(
    force_kind="emg",
    armband="right",
    force=(ForceEvent(1.2, 2.4, 0.81, "medium", held=0.55),),
    hands=(
        HandFinding("left", "grasp", 0.5, 0.7),
        HandFinding("right", "grasp", 1.2, 1.4, event_index=0),
        HandFinding("right", "twist", 1.4, 2.2, event_index=0, direction="counterclockwise", angle=120),
        HandFinding("right", "release", 2.2, 2.4, event_index=0),
    ),
    objects=(
        ObjectFinding(0, "bottle"),
        ObjectFinding(1, "cap"),
        ObjectFinding(2, "cap"),
        ObjectFinding(3, "cap"),
    ),
)


def test_the_force_analysis_lists_the_events_with_their_tiers():
    text = render_stage("force", FINDINGS)
    assert text.splitlines() == [
        "The force signal (armband on the right arm) shows 1 force event:",
        "1. 1.20-2.40 s: medium (held 0.55, peak 0.81)",
        "Force of the left arm does not show in this signal (no armband on it).",
    ]
    sound = Findings("audio", force=(ForceEvent(3.0, 3.1, 0.9, "firm"),))
    assert render_stage("force", sound).splitlines()[1:] == [
        "1. 3.00-3.10 s: firm (peak 0.90)",
        "Sound comes from either hand: which hand made each event is not known yet.",
    ]
    assert "shows no force event" in render_stage("force", Findings("emg", armband="left"))


def test_the_chained_hand_analysis_ties_actions_to_force_events_and_the_independent_one_does_not():
    chained = render_stage("hand", FINDINGS, known=["force"])
    assert "1. 0.50-0.70 s (no force measured: the left arm has no armband): the left hand grasps" in chained
    assert (
        "3. 1.40-2.20 s (force event 1, medium): the right hand twists 120 degrees counterclockwise"
        in chained
    )
    alone = render_stage("hand", FINDINGS)
    assert (
        "force" not in alone and "3. 1.40-2.20 s: the right hand twists 120 degrees counterclockwise" in alone
    )


def test_the_image_analysis_names_objects_and_only_what_earlier_stages_know():
    full = render_stage("image", FINDINGS, known=["force", "hand"])
    assert full.splitlines()[0] == "Objects: bottle, cap."
    assert (
        "3. 1.40-2.20 s (force event 1, medium): the right hand twists the cap 120 degrees counterclockwise."
        in full
    )
    alone = render_stage("image", FINDINGS)
    assert "3. 1.40-2.20 s: the right hand twists the cap counterclockwise." in alone  # no angle, no force
    assert "medium" not in render_stage("image", FINDINGS, known=["hand"])
    with pytest.raises(ValueError, match="unknown stage 'sound'"):
        render_stage("sound", FINDINGS)


def test_targets_read_as_where_the_action_goes():
    findings = Findings(
        "audio",
        hands=(HandFinding("right", "push", 0.0, 1.0), HandFinding("right", "move", 1.0, 2.0)),
        objects=(ObjectFinding(0, "plug", "socket"), ObjectFinding(1, None, "drum")),
    )
    text = render_stage("image", findings)
    assert "the right hand pushes the plug towards the socket." in text
    assert "the right hand moves to the drum." in text


def test_sections_read_back_as_they_were_written():
    sections = {
        "force": "two events",
        "hand": "right grasps",
        "image": "the cap",
        "final": "Release(arm='right')",
    }
    assert split_sections(render_sections(sections)) == sections
    written = (
        "Thoughts.\n**Force analysis:**\ntwo\n\n### 2. Hand pose analysis\nright\nImages analysis:\ncap\n"
    )
    assert split_sections(written) == {"force": "two", "hand": "right", "image": "cap"}
    assert split_sections("no headings at all") == {}
    stepped = (
        "**Step 1: Force Analysis**\ntwo\n**Step 2 - Hand-motion analysis**\nright\n"
        "### Stage 3. Visual Analysis\ncap\n**Step 4: Final Plan**\nRelease(arm='right')\n"
    )
    assert split_sections(stepped) == {
        "force": "two",
        "hand": "right",
        "image": "cap",
        "final": "Release(arm='right')",
    }
    assert split_sections("Step 1: pick the cap analysis\nx") == {}  # a step that names no stage
    assert list(STAGE_HEADINGS) == ["force", "hand", "image", "final"]


def test_the_plan_answer_starts_with_its_label_and_parses():
    from chain_of_modality.plan.parse import parse_plan

    plan = TaskPlan.from_text("Grasp(arm='left', object='can', force=80)\nRelease(arm='left')")
    text = render_plan(plan)
    assert text.splitlines()[0] == "Final plan:"
    assert parse_plan(text).plan == plan


def test_findings_round_trip_through_json():
    assert Findings.from_json(FINDINGS.to_json()) == FINDINGS
    with pytest.raises(ValueError, match="unknown hand action 'turn'"):
        HandFinding("left", "turn", 0, 1)
