import math

import numpy as np
import pytest

from chain_of_modality.robot.aloha import ALOHA_ARMS
from chain_of_modality.robot.errors import SimulationDivergedError
from robot_support import table_with


@pytest.fixture
def sim():
    sim = table_with()
    sim.reset_home(ALOHA_ARMS.values())
    return sim


def test_run_for_advances_time_and_reports_speed(sim):
    assert math.isinf(sim.real_time_factor)
    sim.run_for(0.5)
    assert sim.time == pytest.approx(0.5)
    assert sim.real_time_factor > 1.0  # far faster than real time without rendering


def test_named_read_outs(sim):
    assert sim.site_pos("vx300s_left/gripper").shape == (3,)
    np.testing.assert_allclose(sim.joint_pos(ALOHA_ARMS["left"].joints), ALOHA_ARMS["left"].home, atol=1e-9)
    np.testing.assert_allclose(sim.targets(ALOHA_ARMS["right"].actuators), ALOHA_ARMS["right"].home)
    with pytest.raises(KeyError):
        sim.site_pos("no_such_site")


def test_divergence_raises(sim, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT in the working directory
    sim.data.qvel[0] = np.nan
    with pytest.raises(SimulationDivergedError, match=r"diverged at t = .*MuJoCo warning mjWARN_BADQVEL"):
        sim.step()
