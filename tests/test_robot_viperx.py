"""A third robot from data alone: ALOHA's right ViperX as a one-armed robot (one module, one registry line).

It runs a one-arm task's oracle and succeeds; a task that needs two arms is refused with one line.
"""

from __future__ import annotations

import numpy as np
import pytest

from chain_of_modality.robot.aloha import ALOHA_ARMS
from chain_of_modality.robot.robots import DEFAULT_ROBOT, ROBOTS, MissingArmError, get_robot
from chain_of_modality.tasks import get_task
from robot_support import run_here, table_with


def test_the_viperx_is_alohas_right_arm_alone():
    robot = get_robot("viperx")
    assert dict(robot.arms) == {"right": ALOHA_ARMS["right"]}
    assert robot.spec().compile().nu == 8  # six joints and two fingers
    sim = table_with("viperx")
    np.testing.assert_allclose(sim.body_pos("vx300s_right"), [0.469, 0.5, 0.0], atol=1e-6)
    assert robot.base_discs == (ALOHA_ARMS["right"].reach.disc,)


def test_layouts_read_the_robots_bases():
    """ALOHA's and the KUKA's trial scenes are the default's; the one-armed robot's keep its base clear."""
    task = get_task("press_cube")
    base = task.variation(np.random.default_rng(2), cubes=2, arm="right")
    scenes = {
        name: task.robot.trial_variation(base, np.random.default_rng(4), False, robot=name) for name in ROBOTS
    }
    default = task.robot.trial_variation(base, np.random.default_rng(4), False)
    assert scenes[DEFAULT_ROBOT] == scenes["kuka"] == default
    ((x, y, clear),) = ROBOTS["viperx"].base_discs
    assert all(np.hypot(cx - x, cy - y) >= clear for cx, cy in scenes["viperx"].positions)


def test_a_one_arm_oracle_succeeds_on_the_viperx():
    task = get_task("press_cube")
    rng = np.random.default_rng(7)
    variation = task.robot.trial_variation(
        task.variation(rng, cubes=2, arm="right"), rng, False, robot="viperx"
    )
    outcome = run_here(task.robot.oracle(variation), "press_cube", variation, robot="viperx")
    assert outcome["success"], outcome["detail"]


@pytest.mark.parametrize("name", ["open_bottle", "play_drum"])
def test_a_two_arm_task_is_refused_with_one_line(name):
    side = get_task(name).robot
    with pytest.raises(MissingArmError) as refused:
        side.trial_variation(side.reference(), np.random.default_rng(0), False, robot="viperx")
    message = str(refused.value)
    assert "\n" not in message
    assert message == f"task {name!r} needs the arms 'left', 'right'; robot 'viperx' has 'right'"
