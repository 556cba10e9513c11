"""Kinematic animation: hands ease along their keyframes and objects follow them consistently."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from chain_of_modality.sim.demonstrator import HandKinematics
from chain_of_modality.sim.kinematics import euler_matrix, minimum_jerk
from chain_of_modality.synth.animate import Animation
from chain_of_modality.synth.look import sample_look
from chain_of_modality.synth.render import demo_scene
from chain_of_modality.tasks import get_task
from chain_of_modality.tasks.insert_plug import INSERTION_DEPTH, PLUG_HALF, PRONG_LENGTH, socket_position

FPS = 50.0


def _animate(name: str, seed: int, **overrides):
    task = get_task(name)
    rng = np.random.default_rng(seed)
    variation = task.variation(rng, **overrides)
    performance = task.perform(variation, rng)
    look = sample_look(rng, "chest")
    model = demo_scene(task, variation, look, performance.armband).compile()
    times = np.arange(0.0, performance.duration, 1.0 / FPS)
    return variation, performance, Animation(model, performance, look.person, times)


def test_minimum_jerk_starts_and_ends_at_rest() -> None:
    s = np.linspace(0, 1, 101)
    eased = minimum_jerk(s)
    assert eased[0] == 0 and eased[-1] == 1 and np.all(np.diff(eased) >= 0)
    speed = np.gradient(eased, s)
    assert speed[0] == pytest.approx(0, abs=1e-3) and speed[-1] == pytest.approx(0, abs=1e-3)
    assert np.argmax(speed) == 50


def test_finger_gap_maps_to_a_closure_that_leaves_that_gap() -> None:
    kinematics = HandKinematics(1.0)
    low, high = kinematics.gap_range
    assert low < 0.02 and high > 0.1
    for gap in (0.03, 0.05, 0.08):
        closure = kinematics.closure_for_gap(gap)
        middle = kinematics.anchor("middle_tip", closure, "right")
        thumb = 2 * kinematics.anchor("grip", closure, "right") - middle
        assert np.linalg.norm(thumb - middle) - kinematics.pad == pytest.approx(gap, abs=0.001)
        assert 0.0 < closure < 1.0
    assert kinematics.closure_for_gap(0.03) > kinematics.closure_for_gap(0.08)
    assert kinematics.anchor("grip", 0.5, "left")[1] == pytest.approx(
        -kinematics.anchor("grip", 0.5, "right")[1]
    )


def test_the_hand_turns_with_the_cap_while_twisting() -> None:
    variation, performance, animation = _animate("open_bottle", 4, twists=2)
    twist = next(s for s in performance.plan.steps if s.skill == "Twist")
    k0, k1 = (int(round(t * FPS)) for t in (twist.start, twist.end))
    side = twist.arm
    hand = animation.hands[side]
    yaw = [math.atan2(r[1, 0], r[0, 0]) for r in hand.rotation[[k0, k1]]]
    turned = (yaw[1] - yaw[0]) % (2 * math.pi)
    assert math.degrees(turned) == pytest.approx(twist.angle, abs=4)
    cap = animation.joint_values["cap_hinge"][:, 0]
    assert math.degrees(cap[k1] - cap[k0]) == pytest.approx(twist.angle, abs=4)
    # The grip point stays on the cap's axis while the wrist turns about it.
    grips, _ = animation.tracks[side].grip_frames(animation.times[k0:k1])
    assert np.abs(grips[:, :2] - [variation.x, variation.y]).max() < 0.006


def test_the_plug_rides_in_the_fingers_and_ends_level_in_the_socket() -> None:
    variation, performance, animation = _animate("insert_plug", 2)
    plug = animation.joint_values["plug_free"]
    grasp, push, _, insert = performance.plan.steps
    times = animation.times
    track = animation.tracks[variation.arm]
    contact = performance.sounds[0].time  # the plug touches the box: it starts to square up in the hand
    carried = (times > grasp.end) & (times < contact)
    assert carried.sum() > 10
    grips, rotations = track.grip_frames(times[carried])
    offsets = np.einsum("nji,nj->ni", rotations, plug[carried, :3] - grips)
    np.testing.assert_allclose(offsets, offsets[0][None].repeat(len(offsets), 0), atol=1e-6)
    down = Rotation.from_quat(np.roll(plug[-1, 3:], -1)).as_matrix()[:, 2]
    assert down[2] > 0.99  # the plug lies level in the hand, its prongs pointing into the socket
    seated = socket_position(variation) - [0, PLUG_HALF[1] + PRONG_LENGTH - INSERTION_DEPTH, 0]
    assert np.linalg.norm(plug[-1, :3] - seated) < 0.006
    before = times < grasp.start
    np.testing.assert_allclose(plug[before], plug[0][None].repeat(before.sum(), 0))
    assert insert.end < performance.duration


def test_euler_angles_rotate_the_hand_frame_as_documented() -> None:
    flat = euler_matrix(np.zeros(3))
    np.testing.assert_allclose(flat, np.eye(3))
    forward_down = euler_matrix(np.array([math.pi / 2, math.pi / 4, 0.0]))
    np.testing.assert_allclose(forward_down[:, 0], [0, math.sqrt(0.5), -math.sqrt(0.5)], atol=1e-12)
