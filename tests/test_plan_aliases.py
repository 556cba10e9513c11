"""Object names: one normal form, and a task's aliases."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from chain_of_modality.plan.aliases import NAME_PATTERN, AliasTable, normalise_name


@pytest.mark.parametrize(
    ("name", "normal"),
    [
        ("cap", "cap"),
        ("Bottle Cap", "bottle_cap"),
        ("bottle-cap", "bottle_cap"),
        ("  the  bottle__cap ", "bottle_cap"),
        ("a red marker", "red_marker"),
        ("An Apple", "apple"),
        ("the", "the"),
        ("apple", "apple"),
        ("Power_Strip-2", "power_strip_2"),
    ],
)
def test_normal_form(name, normal):
    assert normalise_name(name) == normal


@given(
    st.lists(st.sampled_from(["cap", "red", "power", "strip", "2", "box"]), min_size=1, max_size=4), st.data()
)
def test_spaces_hyphens_underscores_and_case_are_equal(words, data):
    separators = [data.draw(st.sampled_from([" ", "-", "_", " - ", "  "])) for _ in words[1:]]
    spelled = words[0] + "".join(sep + word for sep, word in zip(separators, words[1:], strict=True))
    spelled = spelled.upper() if data.draw(st.booleans()) else spelled
    assert normalise_name(spelled) == "_".join(words)
    assert NAME_PATTERN.fullmatch(normalise_name(spelled))
    assert normalise_name(normalise_name(spelled)) == normalise_name(spelled)


def test_alias_table_maps_aliases_to_canonical_names():
    table = AliasTable({"cap": ("bottle_cap", "Bottle Cap", "lid"), "bottle": ("water bottle",)})
    assert [table.canonical(n) for n in ("cap", "bottle-cap", "the lid", "Water_Bottle", "drum")] == [
        "cap",
        "cap",
        "cap",
        "bottle",
        "drum",
    ]
    assert len(table) == 5  # cap, bottle_cap, lid, bottle, water_bottle
    assert AliasTable().canonical("The Drum") == "drum"
