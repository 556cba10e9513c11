"""``Hit`` on the drum: a strike lands on the skin at the arm's side, and a harder one pushes harder."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import dataclasses

import numpy as np
import pytest

from chain_of_modality.robot.api import SkillAPI
from chain_of_modality.tasks import get_task
from chain_of_modality.trials import build_robot


@pytest.fixture(scope="module")
def drum():
    task = get_task("play_drum")
    variation = dataclasses.replace(task.variation(np.random.default_rng(1), beat="LS"), distractors=())
    robot = build_robot(task, variation)
    skin = robot.sim.subtree(["drum_skin"])
    rest = frozenset(range(robot.sim.model.nbody)) - robot.sim.subtree(["drum"])
    peaks = []

    def watch(sim):
        peaks[-1] = max(peaks[-1], sim.contact_force(skin, rest))

    robot.sim.observers.append(watch)
    yield robot, variation, peaks
    robot.close()


def _strike(drum, force):
    robot, _, peaks = drum
    peaks.append(0.0)
    SkillAPI(robot).Hit("right", "drum", force)
    return peaks[-1]


def test_a_firm_hit_strikes_the_skin_harder_than_a_light_one(drum):
    light, firm = _strike(drum, 20), _strike(drum, 90)
    assert 0.5 < light < firm
    assert firm > 1.5 * light


def test_the_hand_rebounds_off_the_skin(drum):
    robot, variation, _ = drum
    _strike(drum, 60)
    assert (
        robot.sim.contact_force(robot.sim.subtree(["drum"]), robot.sim.gripper_bodies(robot.arms["right"]))
        == 0
    )
    assert abs(robot.sim.joint_pos(["drum_skin_slide"])[0]) < 0.001  # the skin is back at rest
