"""The drum on the robot: a harder ``Hit`` dips the skin deeper, and the judge hears the beat from it."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import dataclasses

import numpy as np
import pytest

from chain_of_modality.robot.api import SkillAPI
from chain_of_modality.robot.contact import strike_newtons
from chain_of_modality.robot.robots import DEFAULT_ROBOT, get_robot
from chain_of_modality.tasks import get_task
from chain_of_modality.tasks.play_drum import LOUD_DIP, DrumJudge
from chain_of_modality.trials import build_robot, trial_variations
from robot_support import run_here

TASK = get_task("play_drum")
ROBOTS = ("aloha", "kuka")


@pytest.fixture(scope="module", params=ROBOTS)
def drum(request):
    variation = TASK.robot.trial_variation(TASK.robot.reference(), np.random.default_rng(1), False)
    robot = build_robot(TASK, variation, request.param)
    judge = DrumJudge(variation, robot.sim)
    yield robot, judge
    robot.close()


@pytest.fixture(scope="module")
def reference():
    return TASK.robot.reference()


def _hits(variation, forces=None, order=None):
    """The oracle's program with other forces or another order of its hits."""
    lines = TASK.robot.oracle(variation).splitlines()
    head, hits = lines[:1], lines[1:]
    if forces is not None:
        hits = [f"Hit({arm!r}, 'drum', {force:g})" for arm, force in zip(variation.arms, forces, strict=True)]
    if order is not None:
        hits = [hits[i] for i in order]
    return "\n".join(head + hits) + "\n"


def test_light_medium_and_firm_hits_dip_the_skin_apart_on_both_arms(drum):
    robot, judge = drum
    forces = (20, 50, 90)
    for arm in ("right", "left"):
        for force in forces:
            SkillAPI(robot).Hit(arm, "drum", force)
    dips = [strike["dip_mm"] for strike in judge.strikes]
    assert len(dips) == 6  # one strike per hit: the rebound does not strike again
    for light, medium, firm in (dips[:3], dips[3:]):
        assert light < 3.3 < medium < 5.0 < firm
    # The peak is the force's Newtons whichever arm strikes, the heavy iiwa's as the light ViperX's.
    for strike, force in zip(judge.strikes, forces * 2, strict=True):
        assert strike["newtons"] == pytest.approx(strike_newtons(force), abs=0.8)
    strikers = [robot.sim.model.body(strike["by"]).id for strike in judge.strikes]
    for striker, arm in zip(strikers, ["right"] * 3 + ["left"] * 3, strict=True):
        assert striker in robot.sim.gripper_bodies(robot.arms[arm])
    heard = judge.outcome().measures["heard"]
    assert heard[0::3] == "SS" and heard[2::3] == "LL"


def test_the_hand_rebounds_off_the_skin(drum):
    robot, _ = drum
    SkillAPI(robot).Hit("right", "drum", 60)
    gripper = robot.sim.gripper_bodies(robot.arms["right"])
    assert robot.sim.contact_force(robot.sim.subtree(["drum"]), gripper) == 0
    assert abs(robot.sim.joint_pos(["drum_skin_slide"])[0]) < 0.001  # the skin is back at rest


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_oracle_plays_the_reference_beat(reference, robot):
    outcome = run_here(TASK.robot.oracle(reference), "play_drum", reference, robot)
    assert outcome["success"], outcome["detail"]
    assert outcome["measures"]["heard"] == reference.beat == "LSSL"


@pytest.mark.parametrize(("robot", "index"), [("aloha", 0), ("aloha", 1), ("kuka", 0), ("kuka", 1)])
def test_the_oracle_plays_the_beat_on_new_drums(reference, robot, index):
    variation = trial_variations(TASK, 2, seed=1, unseen=False)[index]
    outcome = run_here(TASK.robot.oracle(variation), "play_drum", variation, robot)
    assert outcome["success"], outcome["detail"]


def test_a_missing_hit_fails(reference):
    outcome = run_here(_hits(reference, order=[0, 1, 2]), "play_drum", reference)
    assert not outcome["success"]
    assert outcome["measures"]["heard"] == "LSS"


def test_loud_hits_played_light_fail(reference):
    beat = zip(reference.beat, reference.forces, strict=True)
    forces = [25 if letter == "L" else force for letter, force in beat]
    outcome = run_here(_hits(reference, forces=forces), "play_drum", reference)
    assert not outcome["success"]
    assert outcome["measures"]["heard"] == "SSSS"
    assert max(strike["dip_mm"] for strike in outcome["measures"]["strikes"]) < LOUD_DIP * 1000


def test_a_swapped_order_fails(reference):
    outcome = run_here(_hits(reference, order=[1, 0, 2, 3]), "play_drum", reference)
    assert not outcome["success"]
    assert outcome["measures"]["heard"] == "SLSL"


def test_trial_variations_keep_the_beat_and_move_the_drum(reference):
    variations = trial_variations(TASK, 6, seed=3, unseen=False)
    for variation in variations:
        assert (variation.beat, variation.arms, variation.forces) == (
            reference.beat,
            reference.arms,
            reference.forces,
        )
        assert dataclasses.replace(
            variation, radius=0.1, height=0.2, x=0, y=0.6, shell_rgba=(0, 0, 0, 1)
        ) == (dataclasses.replace(reference, radius=0.1, height=0.2, x=0, y=0.6, shell_rgba=(0, 0, 0, 1)))
        for base_x, base_y, clear in get_robot(DEFAULT_ROBOT).base_discs:
            assert np.hypot(variation.x - base_x, variation.y - base_y) > clear + variation.radius
    assert len({(v.x, v.y) for v in variations}) == len(variations)
