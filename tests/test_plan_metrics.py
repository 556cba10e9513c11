"""Plan metrics: step matching, exact accuracy, similarity against difflib, and the score report."""

from __future__ import annotations

import difflib
import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan import Step, TaskPlan, save_plan
from chain_of_modality.plan.aliases import AliasTable
from chain_of_modality.plan.metrics import (
    ANGLE_TOLERANCE_DEG,
    exact_accuracy,
    matching_blocks,
    score_files,
    score_plans,
    similarity,
    step_differences,
    steps_match,
)
from chain_of_modality.signals import FIRM_FROM, LIGHT_BELOW
from chain_of_modality.tiers import force_tier

CAP_ALIASES = {"cap": ["bottle_cap", "bottle cap", "lid"], "bottle": ["water_bottle"]}

# Steps whose values make the tolerant matching an exact equality: forces one a tier, angles more
# than 45 degrees apart, so that canonical text tokens are equal exactly when the steps match.
EXACT_STEPS = st.one_of(
    st.builds(
        Step,
        skill=st.just("Grasp"),
        arm=st.sampled_from(["left", "right"]),
        object=st.sampled_from(["cap", "bottle"]),
        force=st.sampled_from([20.0, 50.0, 85.0]),
    ),
    st.builds(
        Step,
        skill=st.just("Twist"),
        arm=st.sampled_from(["left", "right"]),
        direction=st.sampled_from(["clockwise", "counterclockwise"]),
        angle=st.sampled_from([90.0, 180.0, 360.0]),
    ),
    st.builds(Step, skill=st.just("Release"), arm=st.sampled_from(["left", "right"])),
)
EXACT_PLANS = st.lists(EXACT_STEPS, max_size=9).map(lambda steps: TaskPlan(steps=tuple(steps)))


def bottle(cap_force: float = 50, angle: float = 180, cap: str = "cap", twists: int = 1) -> TaskPlan:
    steps = [Step(skill="Grasp", arm="left", object="bottle", force=85)]
    for _ in range(twists):
        steps += [
            Step(skill="Grasp", arm="right", object=cap, force=cap_force),
            Step(skill="Twist", arm="right", direction="counterclockwise", angle=angle),
            Step(skill="Release", arm="right", object=cap),
            Step(skill="Twist", arm="right", direction="clockwise", angle=angle),
        ]
    return TaskPlan(steps=tuple(steps))


def test_force_tiers_are_those_of_the_force_signal():
    assert [force_tier(f) for f in (0, 33.99, 34, 66.99, 67, 100)] == [
        "light",
        "light",
        "medium",
        "medium",
        "firm",
        "firm",
    ]
    assert (LIGHT_BELOW, FIRM_FROM) == (0.34, 0.67)


@given(EXACT_PLANS)
def test_a_plan_against_itself_scores_one(plan):
    assert exact_accuracy(plan, plan) == 1.0
    assert similarity(plan, plan) == 1.0


def test_one_force_tier_off_costs_accuracy_and_some_similarity():
    truth, plan = bottle(cap_force=50), bottle(cap_force=70)
    assert exact_accuracy(plan, truth) == 0.0
    assert similarity(plan, truth) == pytest.approx(2 * 4 / 10)  # 4 of 5 steps in blocks (1 + 3)
    assert exact_accuracy(bottle(cap_force=40), truth) == 1.0  # same tier


def test_aliases_make_names_match():
    truth, plan = bottle(cap="cap"), bottle(cap="bottle_cap")
    assert exact_accuracy(plan, truth) == 0.0
    assert exact_accuracy(plan, truth, CAP_ALIASES) == 1.0
    assert exact_accuracy(bottle(cap="Bottle Cap"), truth, CAP_ALIASES) == 1.0
    assert exact_accuracy(bottle(cap="lid"), bottle(cap="bottle_cap"), CAP_ALIASES) == 1.0
    assert exact_accuracy(bottle(cap="Bottle-Cap"), bottle(cap="bottle_cap")) == 1.0  # normalised, no aliases
    assert exact_accuracy(bottle(cap="water_bottle"), truth, CAP_ALIASES) == 0.0


@pytest.mark.parametrize(
    ("angle", "truth", "match"),
    [
        (170, 200, True),
        (200, 170, True),
        (120, 180, False),
        (135, 180, True),
        (134.9, 180, False),
        (360, 0, False),
    ],
)
def test_angles_match_within_45_degrees(angle, truth, match):
    assert ANGLE_TOLERANCE_DEG == 45.0
    assert (exact_accuracy(bottle(angle=angle), bottle(angle=truth)) == 1.0) is match
    assert (similarity(bottle(angle=angle), bottle(angle=truth)) == 1.0) is match


def test_an_extra_or_a_missing_step_costs_accuracy():
    truth = bottle()
    extra = TaskPlan(steps=(*truth.steps, Step(skill="Lift", arm="left", object="bottle")))
    assert exact_accuracy(extra, truth) == 0.0
    assert similarity(extra, truth) == pytest.approx(2 * 5 / 11)
    missing = TaskPlan(steps=truth.steps[:-1])
    assert exact_accuracy(missing, truth) == 0.0
    assert similarity(missing, truth) == pytest.approx(2 * 4 / 9)


@pytest.mark.parametrize(
    ("step", "truth", "fields"),
    [
        (Step(skill="Release", arm="right"), Step(skill="Release", arm="right", object="cap"), []),
        (
            Step(skill="Release", arm="right", object="bottle"),
            Step(skill="Release", arm="right", object="cap"),
            ["object"],
        ),
        (
            Step(skill="Move_to", arm="left", target="box"),
            Step(skill="Move_to", arm="left", target="box", force=20),
            ["force tier"],
        ),
        (
            Step(skill="Move_to", arm="left", target="box", force=60),
            Step(skill="Move_to", arm="left", target="wall", force=20),
            ["target", "force tier"],
        ),
        (
            Step(skill="Wipe", arm="left", object="board", force=80),
            Step(skill="Wipe", arm="left", object="board", force=80, direction="left"),
            ["direction"],
        ),
        (Step(skill="Release", arm="left"), Step(skill="Lift", arm="right"), ["skill", "arm"]),
        (
            Step(skill="Grasp", arm="left", force=80, start=1.0, end=2.0),
            Step(skill="Grasp", arm="left", force=80),
            [],
        ),
    ],
)
def test_absent_values_differ_from_present_ones_and_spans_do_not_count(step, truth, fields):
    assert [d.field for d in step_differences(step, truth)] == fields
    assert steps_match(step, truth) is (not fields)


@given(st.lists(st.integers(0, 3), max_size=12), st.lists(st.integers(0, 3), max_size=12))
def test_matching_blocks_are_difflibs_for_an_exact_equality(a, b):
    matcher = difflib.SequenceMatcher(None, a, b, autojunk=False)
    blocks = matching_blocks(a, b, lambda x, y: x == y)
    assert blocks == [tuple(block) for block in matcher.get_matching_blocks()[:-1]]


def test_similarity_is_sequence_matcher_not_longest_common_subsequence():
    a, b = [0, 2, 1, 2, 0, 2], [2, 1, 1, 0, 2]
    assert sum(size for *_, size in matching_blocks(a, b, lambda x, y: x == y)) == 2  # an LCS has 4
    assert difflib.SequenceMatcher(None, a, b).ratio() == pytest.approx(2 * 2 / 11)


@given(EXACT_PLANS, EXACT_PLANS)
def test_similarity_equals_difflibs_ratio_over_canonical_step_text(plan, truth):
    tokens = [[step.to_text() for step in p.steps] for p in (plan, truth)]
    assert similarity(plan, truth) == difflib.SequenceMatcher(None, *tokens).ratio()
    assert (exact_accuracy(plan, truth) == 1.0) is (tokens[0] == tokens[1])


@given(EXACT_PLANS, EXACT_PLANS)
def test_the_diff_accounts_for_every_step_once(plan, truth):
    report = score_plans(plan, truth)
    assert [c.plan_index for c in report.comparisons if c.plan_index] == list(range(1, len(plan) + 1))
    assert [c.truth_index for c in report.comparisons if c.truth_index] == list(range(1, len(truth) + 1))
    matched = sum(c.status == "matched" for c in report.comparisons)
    assert report.similarity == pytest.approx(
        2 * matched / (len(plan) + len(truth)) if plan.steps or truth.steps else 1
    )
    assert (report.accuracy == 1.0) is all(c.status == "matched" for c in report.comparisons)
    assert all(c.differences for c in report.comparisons if c.status == "substituted")


def test_tolerant_similarity_uses_the_angle_tolerance_where_tokens_could_not():
    plan, truth = bottle(angle=170, twists=2), bottle(angle=200, twists=2)
    assert similarity(plan, truth) == 1.0
    tokens = [[step.to_text() for step in p.steps] for p in (plan, truth)]
    assert difflib.SequenceMatcher(None, *tokens).ratio() < 1.0


def test_score_report_diff_and_json():
    truth = bottle(cap="cap")
    plan = TaskPlan(
        steps=(
            Step(skill="Grasp", arm="left", object="water_bottle", force=90),
            Step(skill="Grasp", arm="right", object="lid", force=20),
            Step(skill="Twist", arm="right", direction="counterclockwise", angle=170),
            Step(skill="Release", arm="right", object="cap"),
            Step(skill="Lift", arm="right"),
            Step(skill="Hit", arm="left", object="drum", force=50),
        )
    )
    report = score_plans(plan, truth, CAP_ALIASES)
    assert report.accuracy == 0.0
    assert report.similarity == pytest.approx(2 * 3 / 11)
    assert report.summary() == "accuracy 0, similarity 0.545 (3 of 5 truth steps matched, plan has 6)"
    assert report.diff_lines() == [
        "matched     plan 1 truth 1  Grasp(arm='left', object='water_bottle', force=90) ~ truth "
        "Grasp(arm='left', object='bottle', force=85)",
        "substituted plan 2 truth 2  Grasp(arm='right', object='lid', force=20) != truth "
        "Grasp(arm='right', object='cap', force=50): force tier light (20) vs medium (50)",
        "matched     plan 3 truth 3  Twist(arm='right', direction='counterclockwise', angle=170) ~ "
        "truth Twist(arm='right', direction='counterclockwise', angle=180)",
        "matched     plan 4 truth 4  Release(arm='right', object='cap')",
        "substituted plan 5 truth 5  Lift(arm='right') != truth Twist(arm='right', "
        "direction='clockwise', angle=180): skill 'Lift' vs 'Twist'; direction none vs 'clockwise'; "
        "angle none vs 180",
        "extra       plan 6          Hit(arm='left', object='drum', force=50)",
    ]
    document = json.loads(json.dumps(report.to_json()))
    assert document["accuracy"] == 0.0 and document["plan_steps"] == 6 and document["truth_steps"] == 5
    assert [s["status"] for s in document["steps"]] == [
        "matched",
        "substituted",
        "matched",
        "matched",
        "substituted",
        "extra",
    ]
    assert document["steps"][1]["differences"] == [
        {"field": "force tier", "plan": "light (20)", "truth": "medium (50)"}
    ]
    assert document["steps"][5] == {
        "status": "extra",
        "plan_index": 6,
        "truth_index": None,
        "plan": "Hit(arm='left', object='drum', force=50)",
        "truth": None,
        "differences": [],
    }


def test_missing_steps_in_the_diff():
    report = score_plans(TaskPlan(steps=bottle().steps[:2]), bottle())
    assert report.diff_lines()[2:] == [
        "missing            truth 3  Twist(arm='right', direction='counterclockwise', angle=180)",
        "missing            truth 4  Release(arm='right', object='cap')",
        "missing            truth 5  Twist(arm='right', direction='clockwise', angle=180)",
    ]


def test_score_files_reads_plan_json_and_model_replies(tmp_path):
    truth = save_plan(bottle(), tmp_path / "truth" / "plan.json")
    plan = save_plan(bottle(cap="bottle_cap"), tmp_path / "plan.json")
    report = score_files(plan, truth, CAP_ALIASES)
    assert (report.accuracy, report.similarity, report.repairs) == (1.0, 1.0, ())
    reply = tmp_path / "reply.md"
    reply.write_text(
        "Analysis...\n\nFinal plan:\n" + bottle(cap_force=85).to_text().replace("force=85", "force=firm")
    )
    report = score_files(reply, truth)
    assert report.accuracy == 0.0 and report.similarity == pytest.approx(0.8)
    assert "line 5: force 'firm' read as 85" in report.repairs
    assert report.to_json()["repairs"] == list(report.repairs)


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("missing.json", None, "missing.json: no such file"),
        ("bad.json", "{", "bad.json: not valid JSON"),
        (
            "reply.txt",
            "I'm sorry, I can't do that.",
            "reply.txt: no plan steps found: the reply looks like a refusal",
        ),
        (
            "reply.txt",
            "Twist(arm=right, angle=180)",
            "reply.txt: line 1 'Twist(arm=right, angle=180)': Twist needs 'direction'",
        ),
        ("folder", "", "folder: cannot read it"),
    ],
)
def test_score_files_errors_name_the_file(tmp_path, name, content, message):
    truth = save_plan(bottle(), tmp_path / "truth.json")
    path = tmp_path / name
    if name == "folder":
        path.mkdir()
    elif content is not None:
        path.write_text(content)
    with pytest.raises(PlanParseError) as error:
        score_files(path, truth)
    assert str(error.value).startswith(f"{path}: ") and message.split(": ", 1)[1] in str(error.value)


def test_alias_tables_refuse_ambiguous_aliases():
    with pytest.raises(ValueError, match="alias 'top' names both 'cap' and 'bottle'"):
        AliasTable({"cap": ["lid", "top"], "bottle": ["top"]})
    with pytest.raises(ValueError, match="must be a list of names"):
        AliasTable({"cap": "lid"})
