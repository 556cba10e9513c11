"""The board task: ink under the pressed eraser vanishes, all of it, stroke by stroke."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np
import pytest

from chain_of_modality.sim.scene import table_spec
from chain_of_modality.tasks import VariationError, get_task
from chain_of_modality.tasks.wipe_board import MARKERS, SHAPES, ink_segments

TASK = get_task("wipe_board")


@pytest.mark.parametrize("shape", SHAPES)
def test_every_drawing_is_wiped_off_during_the_wipes(shape: str) -> None:
    variation = TASK.variation(np.random.default_rng(1), shape=shape)
    performance = TASK.perform(variation, np.random.default_rng(1))
    ink = ink_segments(variation)
    assert 10 <= len(ink) <= 110
    assert set(performance.vanish) == {f"ink_{k:03d}" for k in range(len(ink))}
    wipes = [s for s in performance.plan.steps if s.skill == "Wipe"]
    for time in performance.vanish.values():
        assert any(w.start <= time <= w.end for w in wipes)
    assert [w.direction for w in wipes] == ["right", "left"] * (len(wipes) // 2) + ["right"] * (
        len(wipes) % 2
    )
    assert [s.skill for s in performance.plan.steps] == ["Grasp"] + ["Wipe"] * len(wipes) + ["Release"]


@pytest.mark.parametrize("marker", list(MARKERS))
def test_the_marker_colour_is_the_ink_colour(marker: str) -> None:
    variation = TASK.variation(np.random.default_rng(2), marker=marker)
    spec = table_spec()
    TASK.add_objects(spec, variation)
    model = spec.compile()
    np.testing.assert_allclose(model.geom("ink_000").rgba, MARKERS[marker], atol=1e-6)
    np.testing.assert_allclose(model.geom("marker_cap").rgba, MARKERS[marker], atol=1e-6)


def test_unknown_shape_lists_the_shapes() -> None:
    with pytest.raises(VariationError, match="shape must be one of circle, square, triangle"):
        TASK.variation(np.random.default_rng(0), shape="heart")
