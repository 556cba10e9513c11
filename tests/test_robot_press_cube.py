"""Pressing cubes on the robot: the cubes' slides decide, so order, force tiers and count matter."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import dataclasses

import numpy as np
import pytest

from chain_of_modality.robot.contact import PRESS_NEWTONS, press_newtons
from chain_of_modality.tasks import get_task
from chain_of_modality.tiers import force_tier
from chain_of_modality.trials import trial_variations
from robot_support import run_here

TASK = get_task("press_cube")
REFERENCE = TASK.robot.reference()


def _run(variation, program=None):
    return run_here(program or TASK.robot.oracle(variation), "press_cube", variation)


@pytest.fixture(scope="module")
def reference_outcome():
    return _run(REFERENCE)


def test_the_reference_has_one_cube_of_each_tier():
    assert sorted(force_tier(f) for f in REFERENCE.forces) == ["firm", "light", "medium"]


def test_the_oracle_presses_each_cube_in_order_with_its_force(reference_outcome):
    assert reference_outcome["success"], reference_outcome["detail"]
    presses = reference_outcome["measures"]["presses"]
    assert [p["cube"] for p in presses] == [f"{c}_cube" for c in REFERENCE.cubes]
    for press, force in zip(presses, REFERENCE.forces, strict=True):
        assert press["newtons"] == pytest.approx(press_newtons(force), rel=0.12)
    # a firmer press sinks its cube further
    depths = [p["depth_mm"] for p in sorted(presses, key=lambda p: p["newtons"])]
    assert depths == sorted(depths) and depths[0] < depths[-1] - 3


def test_the_oracle_succeeds_in_new_placements():
    for variation in trial_variations(TASK, 2, seed=5, unseen=False):
        outcome = _run(variation)
        assert outcome["success"], outcome["detail"]


def test_a_wrong_force_tier_fails_on_the_pressed_force():
    light = REFERENCE.forces.index(min(REFERENCE.forces))
    firm = REFERENCE.forces.index(max(REFERENCE.forces))
    forces = list(REFERENCE.forces)
    forces[light], forces[firm] = forces[firm], forces[light]
    outcome = _run(REFERENCE, TASK.robot.oracle(dataclasses.replace(REFERENCE, forces=tuple(forces))))
    assert not outcome["success"]
    tiers = outcome["measures"]["tiers"]
    assert tiers[light] == "firm" and tiers[firm] == "light"
    low, high = PRESS_NEWTONS
    assert outcome["measures"]["presses"][light]["newtons"] > low + (high - low) * 0.67


def test_a_wrong_order_fails():
    swapped = dataclasses.replace(
        REFERENCE, cubes=REFERENCE.cubes[::-1], forces=REFERENCE.forces[::-1], arms=REFERENCE.arms[::-1]
    )
    outcome = _run(REFERENCE, TASK.robot.oracle(swapped))
    assert not outcome["success"]
    assert outcome["measures"]["pressed"] == [f"{c}_cube" for c in REFERENCE.cubes[::-1]]


def test_a_missing_press_fails():
    fewer = dataclasses.replace(
        REFERENCE, cubes=REFERENCE.cubes[:-1], forces=REFERENCE.forces[:-1], arms=REFERENCE.arms[:-1]
    )
    outcome = _run(REFERENCE, TASK.robot.oracle(fewer))
    assert not outcome["success"]
    assert outcome["measures"]["pressed"] == [f"{c}_cube" for c in REFERENCE.cubes[:-1]]


def test_trial_variations_keep_the_presses_and_move_the_cubes():
    variations = trial_variations(TASK, 3, seed=1, unseen=False)
    for variation in variations:
        assert (variation.cubes, variation.forces, variation.arms) == (
            REFERENCE.cubes,
            REFERENCE.forces,
            REFERENCE.arms,
        )
        for (x, _), arm in zip(variation.positions, variation.arms, strict=True):
            assert (x <= 0.02) if arm == "left" else (x >= -0.02)
    assert len({v.positions for v in variations} | {REFERENCE.positions}) == 4
    assert np.all(np.abs(np.array(variations[0].positions)) < 0.7)
