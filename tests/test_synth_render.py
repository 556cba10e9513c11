"""Rendering a performance: frames, labels by object name, the camera model, reproducibility."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import dataclasses
import hashlib
import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np
import pytest

from chain_of_modality.synth.animate import hand_points
from chain_of_modality.synth.camera import camera_intrinsics, framed_camera, nominal_camera, project
from chain_of_modality.synth.look import Look, sample_look
from chain_of_modality.synth.render import BACKGROUND, render_performance
from chain_of_modality.tasks import get_task
from chain_of_modality.tasks.open_bottle import BOTTLE_TYPES

FPS = 10.0
SIZE = (160, 120)
TASK = get_task("open_bottle")


def _inputs(seed: int = 11):
    rng = np.random.default_rng(seed)
    variation = TASK.variation(rng, twists=1, bottle=0, holding_arm="left")
    performance = TASK.perform(variation, rng)
    return variation, performance, sample_look(rng, "chest")


def _render(variation, performance, look: Look):
    with render_performance(TASK, variation, performance, FPS, SIZE, look=look) as rendering:
        frames = list(rendering.frames())
        return rendering, frames, rendering.fingertips()


@pytest.fixture(scope="module")
def rendered():
    variation, performance, look = _inputs()
    rendering, frames, tips = _render(variation, performance, look)
    return variation, performance, look, rendering, frames, tips


def test_frames_cover_the_performance_with_labels_by_name(rendered) -> None:
    _, performance, _, rendering, frames, _ = rendered
    assert len(frames) == rendering.n_frames == math.floor(performance.duration * FPS) + 1
    assert [f.index for f in frames] == list(range(len(frames)))
    for frame in frames:
        assert frame.rgb.shape == (SIZE[1], SIZE[0], 3) and frame.rgb.dtype == np.uint8
        assert frame.labels.shape == (SIZE[1], SIZE[0]) and frame.labels.dtype == np.uint8
    assert rendering.names[0] == BACKGROUND
    for name in ("table", "bottle", "cap", "left_hand", "right_hand", "left_arm", "right_arm"):
        assert name in rendering.names
    seen = {rendering.names[i] for f in frames for i in np.unique(f.labels)}
    assert {"table", "bottle", "cap", "left_hand", "right_hand"} <= seen
    assert frames[0].rgb.std() > 10  # a lit scene, not a blank image


def test_objects_are_where_the_camera_model_projects_them(rendered) -> None:
    variation, _, look, rendering, frames, _ = rendered
    kind = BOTTLE_TYPES[variation.bottle]
    intrinsics = camera_intrinsics(look.camera.fovy, *SIZE)
    points = {
        "bottle": (variation.x, variation.y, kind.body_height * 0.8),
        "cap": (variation.x, variation.y, kind.neck_top + kind.cap_height),
    }
    for name, point in points.items():
        (x, y), depth = project(np.array(point), look.camera, intrinsics)
        assert depth > 0
        assert rendering.names[frames[0].labels[int(y), int(x)]] == name


def test_the_framed_camera_keeps_the_hands_of_the_whole_performance_in_the_picture() -> None:
    variation, performance, look = _inputs()
    hands = hand_points(performance, look.person, np.arange(0, performance.duration, 1 / FPS))
    aspect = SIZE[0] / SIZE[1]

    def inside(camera) -> float:
        pixels, depth = project(hands, camera, camera_intrinsics(camera.fovy, *SIZE))
        ok = (depth > 0) & (pixels >= 0).all(axis=-1) & (pixels < SIZE).all(axis=-1)
        return float(ok.mean())

    framed = framed_camera(look.camera, hands, aspect)
    assert inside(look.camera) < 1.0 and inside(framed) == 1.0  # the drawn camera cuts the cap's hand off
    assert framed.fovy <= 80.0 and framed.position[2] >= look.camera.position[2]
    assert framed_camera(framed, hands, aspect) == framed  # a camera that sees them all stays
    wide = nominal_camera("tripod")
    table = np.array([[0.0, 0.5, 0.0], [0.05, 0.45, 0.0]])
    assert framed_camera(wide, table, aspect) == wide


def test_intrinsics_are_the_pinhole_of_the_vertical_field_of_view() -> None:
    intrinsics = camera_intrinsics(90.0, 640, 480)
    assert (intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy) == pytest.approx((240, 240, 320, 240))
    np.testing.assert_allclose(intrinsics.matrix() @ [0, 0, 1], [320, 240, 1])


def test_the_twisting_hand_is_seen_on_the_cap_while_it_twists(rendered) -> None:
    _, performance, _, rendering, frames, (pixels, occluded, hand_size) = rendered
    twist = next(s for s in performance.plan.steps if s.skill == "Twist")
    during = [f for f in frames if twist.start <= f.time <= twist.end]
    assert during
    right = rendering.names.index("right_hand")
    cap = rendering.names.index("cap")
    for frame in during:
        ys, xs = np.nonzero(frame.labels == cap)
        assert len(xs) > 0
        near = frame.labels[max(ys.min() - 8, 0) : ys.max() + 8, max(xs.min() - 8, 0) : xs.max() + 8]
        assert (near == right).any()
    k = [f.index for f in during]
    inside = (pixels[k, 1] >= 0).all(axis=(1, 2)) & (pixels[k, 1, :, 0] < SIZE[0]).all(axis=1)
    assert inside.all()
    assert (~occluded[k, 1]).any(axis=1).mean() > 0.5  # mostly a tip of the hand is in view
    assert np.isfinite(hand_size).all() and (hand_size > 3).all()


def test_same_inputs_render_the_same_frames_and_tracks() -> None:
    variation, performance, look = _inputs()

    def digest():
        with render_performance(TASK, variation, performance, FPS, SIZE, look=look) as rendering:
            h = hashlib.sha256()
            for frame in rendering.frames():
                h.update(frame.rgb.tobytes())
                h.update(frame.labels.tobytes())
            tracks = rendering.hand_tracks("medium", np.random.default_rng(3))
        return h.hexdigest(), tracks.points

    first, second = digest(), digest()
    assert first[0] == second[0]
    np.testing.assert_array_equal(first[1], second[1])


def test_a_vanished_geom_is_no_longer_drawn_or_labelled(rendered) -> None:
    variation, performance, look, rendering, frames, _ = rendered
    vanish_at = performance.duration / 2
    changed = dataclasses.replace(performance, vanish={"bottle_body": vanish_at, "bottle_label": vanish_at})
    _, after, _ = _render(variation, changed, look)
    bottle = rendering.names.index("bottle")
    for old, new in zip(frames, after, strict=True):
        before_count, after_count = (old.labels == bottle).sum(), (new.labels == bottle).sum()
        if new.time < vanish_at:
            assert after_count == before_count
        else:
            assert after_count < 0.7 * before_count  # only the neck and shoulder are left
