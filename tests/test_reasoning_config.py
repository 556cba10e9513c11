"""Analysis settings: strategies, modality sets by the paper's names, validation with suggestions."""

from __future__ import annotations

import pytest

from chain_of_modality.reasoning import (
    MODALITY_SETS,
    STRATEGIES,
    AnalysisConfig,
    ReasoningConfigError,
    modality_set_name,
    parse_modalities,
)
from chain_of_modality.reasoning.strategies import strategy_for


def test_the_default_is_chain_of_modality_over_every_modality_as_a_conversation():
    config = AnalysisConfig()
    assert (config.strategy, config.modalities, config.chain) == ("com", ("force", "hand", "image"), "multi")
    assert config.modality_set == "all"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("all", ("force", "hand", "image")),
        ("image", ("image",)),
        ("image-only", ("image",)),
        ("no-image", ("force", "hand")),
        ("no-force", ("hand", "image")),
        ("no-hand", ("force", "image")),
        ("force,hand", ("force", "hand")),
        ("image, hand", ("hand", "image")),  # always the chain order
        ("images,hands,emg", ("force", "hand", "image")),
        ("force,force", ("force",)),
    ],
)
def test_modalities_by_name_or_list(text, expected):
    assert parse_modalities(text) == expected


def test_the_paper_sets_have_their_names_back():
    for name, modalities in MODALITY_SETS.items():
        assert modality_set_name(reversed(modalities)) == name
    assert modality_set_name(["image", "force", "hand"]) == "all"
    assert AnalysisConfig(modalities=("hand",)).modality_set == "hand"


def test_an_unknown_modality_gets_the_closest_name():
    with pytest.raises(ReasoningConfigError, match=r"unknown modality 'forse' \(did you mean 'force'\?\)"):
        parse_modalities("forse,hand")
    with pytest.raises(ReasoningConfigError, match="no modality in ' , '"):
        parse_modalities(" , ")
    with pytest.raises(ReasoningConfigError, match="unknown modality 'audio'"):
        AnalysisConfig(modalities=("audio",))
    with pytest.raises(ReasoningConfigError, match="not the string 'force'"):
        AnalysisConfig(modalities="force")
    with pytest.raises(ReasoningConfigError, match="no modality given"):
        AnalysisConfig(modalities=())


def test_an_unknown_strategy_gets_the_closest_name():
    with pytest.raises(
        ReasoningConfigError, match=r"unknown strategy 'merged_sep' \(did you mean 'merged-sep'\?\)"
    ):
        AnalysisConfig(strategy="merged_sep")
    with pytest.raises(ReasoningConfigError, match=r"valid: com, merged, merged-sep, sep-merged, sep-sep"):
        AnalysisConfig(strategy="chain")


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"strategy": "merged", "chain": "single"}, "chain 'single' is a form of the com strategy"),
        ({"chain": "singel"}, r"unknown chain 'singel' \(did you mean 'single'\?\)"),
        ({"frames": 0}, "frames must be an integer from 1 to 32, got 0"),
        ({"frames": 2.5}, "frames must be an integer"),
        ({"frame_selection": "events", "modalities": ("hand", "image")}, "needs the force modality"),
        ({"frame_selection": "random"}, "unknown frame selection 'random'"),
        ({"signal_rate_hz": 0}, r"signal rate must be a number of Hz in \(0, 30\]"),
        ({"signal_rate_hz": float("nan")}, "signal rate"),
        ({"temperature": -1}, "temperature must be a number from 0 to 2"),
        ({"max_tokens": 0}, "max tokens must be a positive integer"),
        ({"hints": "yes"}, "hints must be True or False"),
    ],
)
def test_bad_settings_are_refused_with_the_fix(options, message):
    with pytest.raises(ReasoningConfigError, match=message):
        AnalysisConfig(**options)


def test_every_strategy_and_chain_has_its_procedure():
    names = {(s, "multi"): strategy_for(AnalysisConfig(strategy=s)).name for s in STRATEGIES}
    assert all(name == strategy for (strategy, _), name in names.items())
    assert type(strategy_for(AnalysisConfig(chain="single"))).__name__ == "ChainOfModalitySingle"


def test_a_config_saves_as_json():
    document = AnalysisConfig(strategy="sep-sep", modalities=("image", "force"), hints=True).to_json()
    assert document["modalities"] == ["force", "image"] and document["hints"] is True
    assert AnalysisConfig(**document) == AnalysisConfig(
        strategy="sep-sep", modalities=("force", "image"), hints=True
    )
