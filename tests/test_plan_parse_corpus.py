"""The reply corpus (tests/data/replies): every style is read as its truth says, or re-asked saying why."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan.parse import parse_plan
from chain_of_modality.tasks import get_task

REPLIES = Path(__file__).parent / "data" / "replies"
TRUTH = json.loads((REPLIES / "truth.json").read_text())


def test_every_reply_has_its_truth_and_every_truth_its_reply():
    assert {path.stem for path in REPLIES.glob("*.md")} == set(TRUTH["cases"])


@pytest.mark.parametrize("name", sorted(TRUTH["cases"]))
def test_reply_is_read_right_or_reasked(name):
    case = TRUTH["cases"][name]
    reply = (REPLIES / f"{name}.md").read_text()
    aliases = get_task("open_bottle").aliases if case.get("aliases") else None
    if "reask" in case:
        with pytest.raises(PlanParseError, match=case["reask"]):
            parse_plan(reply, aliases)
        return
    result = parse_plan(reply, aliases)
    assert result.plan.to_text().splitlines() == TRUTH["plans"][case["plan"]]
    spans = [[step.start, step.end] for step in result.plan.steps]
    assert spans == case.get("spans", [[None, None]] * len(spans))
    if "guess" in case:
        assert any(case["guess"] in guess for guess in result.guesses), result.repairs
    else:
        assert result.guesses == (), "a reading without doubt is no guess"
