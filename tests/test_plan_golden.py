"""Golden model replies (tests/golden/plan/): what the parser makes of realistic GPT-4o and Gemini answers.

After an intended change of the parser, regenerate with ``tests/golden/plan/regenerate.py`` and
review the diff of the ``*.expected.json`` files.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan import Step, TaskPlan
from chain_of_modality.plan.metrics import score_plans
from chain_of_modality.plan.parse import looks_like_refusal, parse_plan

GOLDEN = Path(__file__).parent / "golden" / "plan"
REPLIES = sorted(GOLDEN.glob("*.reply.md"))


def expected_of(reply: Path) -> dict:
    return json.loads(reply.with_name(reply.name.removesuffix(".reply.md") + ".expected.json").read_text())


def test_there_are_golden_replies_of_both_models_with_plans_and_errors():
    names = [reply.name for reply in REPLIES]
    assert any(name.startswith("gpt4o_") for name in names) and any(
        name.startswith("gemini_") for name in names
    )
    outcomes = [("error" in expected_of(reply)) for reply in REPLIES]
    assert outcomes.count(False) >= 5 and outcomes.count(True) >= 2


@pytest.mark.parametrize("reply", REPLIES, ids=lambda path: path.name.removesuffix(".reply.md"))
def test_golden_reply(reply):
    expected = expected_of(reply)
    text = reply.read_text(encoding="utf-8")
    if "error" in expected:
        with pytest.raises(PlanParseError) as error:
            parse_plan(text)
        assert str(error.value) == expected["error"]
        return
    result = parse_plan(text)
    assert result.plan == TaskPlan.from_json(expected["plan"])
    assert list(result.repairs) == expected["repairs"]


def test_the_refusal_is_recognised_as_one():
    assert looks_like_refusal((GOLDEN / "gpt4o_refusal.reply.md").read_text())
    assert not looks_like_refusal((GOLDEN / "gpt4o_open_bottle_com.reply.md").read_text())


def test_the_bottle_reply_scores_one_against_its_ground_truth_through_aliases():
    cycle = (
        Step(skill="Grasp", arm="right", object="cap", force=50),
        Step(skill="Twist", arm="right", direction="counterclockwise", angle=180),
        Step(skill="Release", arm="right", object="cap"),
        Step(skill="Twist", arm="right", direction="clockwise", angle=180),
    )
    truth = TaskPlan(steps=(Step(skill="Grasp", arm="left", object="bottle", force=85), *cycle * 3))
    plan = parse_plan((GOLDEN / "gpt4o_open_bottle_com.reply.md").read_text()).plan
    report = score_plans(plan, truth, {"cap": ("bottle_cap", "lid")})
    assert (report.accuracy, report.similarity) == (1.0, 1.0)
    without_aliases = score_plans(plan, truth)
    assert without_aliases.accuracy == 0.0 and 0.0 < without_aliases.similarity < 1.0
