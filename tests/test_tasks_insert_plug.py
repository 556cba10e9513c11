"""The plug task: the paper's plan, its two contractions and the sounds."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np

from chain_of_modality.signals.events import tier_of
from chain_of_modality.sim.performance import contractions
from chain_of_modality.tasks import get_task

TASK = get_task("insert_plug")


def test_plan_is_light_grasp_push_then_firm_grasp_insert() -> None:
    variation = TASK.variation(np.random.default_rng(0), arm="left")
    plan = TASK.ground_truth_plan(variation)
    assert [(s.skill, s.arm, s.object or s.target) for s in plan.steps] == [
        ("Grasp", "left", "plug"),
        ("Move_to", "left", "box"),
        ("Grasp", "left", "plug"),
        ("Insert", "left", "power_strip"),
    ]
    assert [tier_of(s.force / 100) for s in plan.steps] == ["light", "light", "firm", "firm"]
    assert [c.steps for c in contractions(plan)] == [(0, 1), (2, 3)]


def test_the_push_and_the_insertion_are_heard_in_their_steps() -> None:
    variation = TASK.variation(np.random.default_rng(1))
    performance = TASK.perform(variation, np.random.default_rng(1))
    _, push, _, insert = performance.plan.steps
    knock, scrape, click = performance.sounds
    assert (knock.kind, scrape.kind, click.kind) == ("impact", "friction", "impact")
    assert push.start < knock.time < scrape.time < push.end
    assert insert.start < click.time <= insert.end
    assert click.loudness == insert.force / 100
