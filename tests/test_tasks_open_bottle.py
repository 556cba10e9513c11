"""The bottle-opening task: bottle types, overrides, the cap's thread, the scripted twists."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import math

import mujoco
import numpy as np
import pytest

from chain_of_modality.sim.scene import table_spec
from chain_of_modality.tasks import VariationError, get_task
from chain_of_modality.tasks.open_bottle import BOTTLE_TYPES, SEEN_BOTTLE, THREAD_PITCH, thread_torque

TASK = get_task("open_bottle")


def test_seven_bottle_types_one_seen_six_unseen() -> None:
    assert len(BOTTLE_TYPES) == 7
    assert len({b.name for b in BOTTLE_TYPES}) == 7
    assert len({(b.shape, b.radius, b.cap_radius, b.body_rgba) for b in BOTTLE_TYPES}) == 7
    unseen = {TASK.variation(np.random.default_rng(s), unseen=True).bottle for s in range(60)}
    assert unseen == set(range(1, 7))
    seen = {TASK.variation(np.random.default_rng(s), unseen=False).bottle for s in range(10)}
    assert seen == {SEEN_BOTTLE}
    assert TASK.variation(np.random.default_rng(0), bottle=4).unseen
    assert not TASK.variation(np.random.default_rng(0), bottle=0).unseen


@pytest.mark.parametrize("twists", [1, 3, 5])
def test_twists_override_sets_the_plan_and_the_opening_angle(twists: int) -> None:
    variation = TASK.variation(np.random.default_rng(1), twists=twists)
    plan = TASK.ground_truth_plan(variation)
    assert len(plan) == 1 + 4 * twists
    lines = plan.to_text().splitlines()
    hold, twist = variation.holding_arm, variation.twisting_arm
    assert lines[0] == f"Grasp(arm='{hold}', object='bottle', force={variation.hold_force:g})"
    angle = f"{variation.twist_angle:g}"
    assert lines[1:5] == [
        f"Grasp(arm='{twist}', object='cap', force={variation.cap_force:g})",
        f"Twist(arm='{twist}', direction='counterclockwise', angle={angle})",
        f"Release(arm='{twist}', object='cap')",
        f"Twist(arm='{twist}', direction='clockwise', angle={angle})",
    ]
    assert variation.open_angle == twists * variation.twist_angle


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"twists": 6}, "twists must be an integer from 1 to 5, got 6"),
        ({"bottle": 7}, "bottle must be an integer from 0 to 6, got 7"),
        ({"holding_arm": "middle"}, "holding_arm must be left or right, got 'middle'"),
    ],
)
def test_bad_overrides_are_refused_with_the_valid_range(override: dict, message: str) -> None:
    with pytest.raises(VariationError, match=message):
        TASK.variation(np.random.default_rng(0), **override)


@pytest.mark.parametrize("bottle", range(7))
def test_cap_sits_on_the_neck_and_its_thread_lifts_it(bottle: int) -> None:
    variation = TASK.variation(np.random.default_rng(2), bottle=bottle, twists=2)
    spec = table_spec()
    TASK.add_objects(spec, variation)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    kind = BOTTLE_TYPES[bottle]
    assert data.body("cap").xpos[2] == pytest.approx(data.body("bottle").xpos[2] + kind.neck_top)
    assert model.jnt_range[model.joint("cap_hinge").id][1] == pytest.approx(
        math.radians(variation.open_angle)
    )
    # Half the thread's friction torque hardly creeps; twice it unscrews the cap, then let go: the
    # thread lifts it with the turn.
    hinge = model.joint("cap_hinge").dofadr[0]
    for k in range(650):
        data.qfrc_applied[hinge] = thread_torque(kind) * (0.5 if k < 250 else 2.0 if k < 500 else 0.0)
        mujoco.mj_step(model, data)
        if k == 249:
            assert data.joint("cap_hinge").qpos[0] < math.radians(2)
    turned = data.joint("cap_hinge").qpos[0]
    assert turned > 1.0
    assert data.joint("cap_slide").qpos[0] == pytest.approx(THREAD_PITCH * turned / (2 * math.pi), abs=3e-4)
    assert np.linalg.norm(data.body("bottle").xpos[:2] - [variation.x, variation.y]) < 1e-3


def test_scripted_twists_turn_the_cap_by_the_opening_angle() -> None:
    variation = TASK.variation(np.random.default_rng(5), twists=3)
    performance = TASK.perform(variation, np.random.default_rng(5))
    hinge = performance.joints["cap_hinge"]
    slide = performance.joints["cap_slide"]
    assert hinge.values[-1, 0] == pytest.approx(math.radians(variation.open_angle))
    np.testing.assert_allclose(slide.values[:, 0], THREAD_PITCH * hinge.values[:, 0] / (2 * math.pi))
    # The cap turns only while the hand twists it counterclockwise (holding it).
    twists = [s for s in performance.plan.steps if s.skill == "Twist" and s.direction == "counterclockwise"]
    moving = [
        (t0, t1)
        for t0, t1, v0, v1 in zip(
            hinge.times[:-1], hinge.times[1:], hinge.values[:-1], hinge.values[1:], strict=True
        )
        if v1 > v0
    ]
    np.testing.assert_allclose(moving, [(s.start, s.end) for s in twists], atol=1e-3)
    # Each twist is heard as friction while it lasts.
    assert [e.kind for e in performance.sounds] == ["friction"] * len(twists)
    np.testing.assert_allclose([e.time for e in performance.sounds], [s.start for s in twists], atol=1e-3)
