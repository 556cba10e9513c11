"""Golden prompts (tests/golden/prompts/): every request of each strategy on one fixed demo, exactly.

After an intended change of the prompts, regenerate with ``scripts/make_golden_prompts.py`` and
read the diff of the ``.txt`` files: they are the prompts' review copy.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from chain_of_modality.demo import load_demo
from chain_of_modality.reasoning import STRATEGIES, AnalysisConfig, preview, render_requests

GOLDEN = Path(__file__).parent / "golden" / "prompts"
CONFIGS = json.loads((GOLDEN / "configs.json").read_text())


@pytest.fixture(scope="module")
def demo():
    with load_demo(GOLDEN / "demo") as loaded:
        yield loaded


def test_every_strategy_and_the_single_chain_have_a_golden_prompt():
    settings = [AnalysisConfig(**options) for options in CONFIGS.values()]
    assert {config.strategy for config in settings} == set(STRATEGIES)
    assert any(config.chain == "single" for config in settings) and any(config.hints for config in settings)


@pytest.mark.parametrize("name", list(CONFIGS))
def test_golden_prompt(demo, name):
    expected = (GOLDEN / f"{name}.txt").read_text(encoding="utf-8")
    actual = render_requests(preview(demo, AnalysisConfig(**CONFIGS[name])).requests)
    assert actual == expected, f"{name}.txt differs: run scripts/make_golden_prompts.py and review the diff"
