"""Inverse kinematics of one arm with mink, and smooth (minimum-jerk) joint-space motion.

The IK moves only the arm's joints (``Embodiment.joints``): every other degree of freedom of the
model (the other arm, the fingers, free objects) keeps its value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import UnreachableTargetError

REACH_TOLERANCE = 0.01
"""Largest end-effector position error of an accepted IK solution [m]."""

_CONVERGED = 1e-4  # [m] position error (and [rad] orientation error) at which iterating stops
_MAX_ITERATIONS = 300
_DT = 0.02  # [s] integration step of the differential IK (it only scales the velocities)
_SOLVER = "daqp"
_DAMPING = 1e-3
_POSTURE_COST = 1e-3  # pull towards the home pose, so that redundant solutions stay natural
_ORIENTATION_COST = 0.5


@dataclass(frozen=True)
class IKSolution:
    """Joint targets of one arm that put its end effector at a target.

    Attributes:
        joints: one value per ``Embodiment.joints`` [rad or m], within the joint limits.
        position_error: distance from the end effector to the target [m].
    """

    joints: tuple[float, ...]
    position_error: float


def solve_ik(
    model: mujoco.MjModel,
    arm: Embodiment,
    qpos: np.ndarray,
    position: Sequence[float],
    orientation: Sequence[float] | None = None,
) -> IKSolution:
    """Joint targets that bring ``arm``'s end-effector site to ``position`` (and ``orientation``).

    Args:
        model: the compiled model holding the arm.
        arm: which arm.
        qpos: the model's current joint positions, shape (model.nq,); the start of the search.
        position: target (x, y, z) of the end-effector site in the world [m].
        orientation: target quaternion (w, x, y, z) of the site in the world; None leaves it free.

    Returns:
        The solution.

    Raises:
        UnreachableTargetError: no joint values within the limits come within ``REACH_TOLERANCE``.
    """
    target = np.asarray(position, dtype=float)
    configuration = mink.Configuration(model, q=np.array(qpos, dtype=float))
    rotation = mink.SO3.identity() if orientation is None else mink.SO3(np.asarray(orientation, dtype=float))
    ee_task = mink.FrameTask(
        arm.end_effector,
        "site",
        position_cost=1.0,
        orientation_cost=0.0 if orientation is None else _ORIENTATION_COST,
        lm_damping=1.0,
    )
    ee_task.set_target(mink.SE3.from_rotation_and_translation(rotation, target))
    home = np.array(qpos, dtype=float)
    qpos_adr = [model.joint(name).qposadr[0] for name in arm.joints]
    home[qpos_adr] = arm.home
    posture_task = mink.PostureTask(model, cost=_POSTURE_COST)
    posture_task.set_target(home)
    limits = [mink.ConfigurationLimit(model)]
    others = np.ones(model.nv, dtype=bool)
    others[[model.joint(name).dofadr[0] for name in arm.joints]] = False
    for _ in range(_MAX_ITERATIONS):
        velocity = mink.solve_ik(
            configuration, [ee_task, posture_task], _DT, _SOLVER, damping=_DAMPING, limits=limits
        )
        velocity[others] = 0.0
        configuration.integrate_inplace(velocity, _DT)
        error = ee_task.compute_error(configuration)
        if np.linalg.norm(error[:3]) < _CONVERGED and (
            orientation is None or np.linalg.norm(error[3:]) < _CONVERGED
        ):
            break
    reached = configuration.get_transform_frame_to_world(arm.end_effector, "site").translation()
    miss = float(np.linalg.norm(reached - target))
    if miss > REACH_TOLERANCE:
        base_body = model.jnt_bodyid[model.joint(arm.joints[0]).id]
        base = configuration.data.xpos[base_body]
        raise UnreachableTargetError(
            f"arm {arm.name!r} cannot reach {_fmt(target)}: it is {np.linalg.norm(target - base):.3f} m from "
            f"the arm's base at {_fmt(base)}, and the closest the end effector gets is {miss:.3f} m away "
            f"(tolerance {REACH_TOLERANCE} m)"
        )
    return IKSolution(tuple(float(configuration.q[i]) for i in qpos_adr), miss)


def plan_motion(q0: Sequence[float], q1: Sequence[float], duration: float, dt: float) -> np.ndarray:
    """Minimum-jerk joint-space motion from ``q0`` to ``q1``, at rest at both ends.

    Args:
        q0: start joint values, shape (n,).
        q1: end joint values, shape (n,).
        duration: [s], > 0.
        dt: time between samples [s], > 0.

    Returns:
        Joint values, shape (steps + 1, n) with steps = ceil(duration / dt); the first row is ``q0``
        and the last is ``q1``.
    """
    if duration <= 0 or dt <= 0:
        raise ValueError(f"duration ({duration} s) and dt ({dt} s) must be > 0")
    start, end = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    tau = np.linspace(0.0, 1.0, math.ceil(duration / dt) + 1)[:, None]
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    return start + s * (end - start)


def _fmt(point: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in point) + ")"
