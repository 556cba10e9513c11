"""The drum task: beats, hands, the struck skin and its sounds."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np
import pytest

from chain_of_modality.signals.events import tier_of
from chain_of_modality.tasks import VariationError, get_task

TASK = get_task("play_drum")


@pytest.mark.parametrize(("beat", "hands"), [("LSSL", "right"), ("SL", "left"), ("LLSSLSLS", "both")])
def test_the_beat_override_sets_one_hit_per_letter_in_its_tier(beat: str, hands: str) -> None:
    variation = TASK.variation(np.random.default_rng(0), beat=beat, hands=hands)
    plan = TASK.ground_truth_plan(variation)
    assert [s.skill for s in plan.steps] == ["Hit"] * len(beat)
    assert "".join("L" if tier_of(s.force / 100) == "firm" else "S" for s in plan.steps) == beat
    assert all(tier_of(s.force / 100) in ("firm", "light") for s in plan.steps)
    if hands == "both":
        assert [s.arm for s in plan.steps] == ["right", "left"] * (len(beat) // 2)
    else:
        assert {s.arm for s in plan.steps} == {hands}


@pytest.mark.parametrize("beat", ["L", "LSXL", "LLLLLLLLL", ""])
def test_bad_beats_are_refused(beat: str) -> None:
    with pytest.raises(VariationError, match="beat must be 2 to 8 letters L \\(loud\\) or S \\(soft\\)"):
        TASK.variation(np.random.default_rng(0), beat=beat)


def test_each_hit_is_heard_dips_the_skin_and_louder_hits_dip_it_deeper() -> None:
    variation = TASK.variation(np.random.default_rng(3), beat="LSLS", hands="both")
    performance = TASK.perform(variation, np.random.default_rng(3))
    hits = performance.plan.steps
    assert [s.kind for s in performance.sounds] == ["impact"] * 4
    np.testing.assert_allclose([s.loudness for s in performance.sounds], [h.force / 100 for h in hits])
    skin = performance.joints["drum_skin_slide"]
    for hit, sound in zip(hits, performance.sounds, strict=True):
        assert hit.start < sound.time <= hit.end
        dip = skin.values[np.argmin(np.abs(skin.times - sound.time)), 0]
        assert dip == pytest.approx(-0.008 * hit.force / 100)
    gaps = np.diff([s.time for s in performance.sounds])
    assert gaps.min() > 0.5  # hits a microphone can tell apart
