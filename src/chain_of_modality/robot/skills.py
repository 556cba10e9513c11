"""The first skills of the skill API (``Move_to``, ``Grasp``, ``Release``) on a simulated robot.

A program calls the skills by name; ``Skills`` binds them to one ``Simulation`` and the robot's
arms. Each skill blocks until the motion is done in simulation time.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from chain_of_modality.robot.aloha import Embodiment
from chain_of_modality.robot.errors import RobotError, UnknownArmError
from chain_of_modality.robot.ik import plan_motion, solve_ik
from chain_of_modality.robot.sim import Simulation

_JOINT_SPEED = 1.0  # [rad/s] of the joint that moves furthest in a Move_to
_MIN_MOVE_TIME = 0.5  # [s]
_SETTLE_TIME = 0.3  # [s] held at the end of a Move_to
_GRIPPER_TIME = 0.6  # [s] for the fingers to close or open


class Skills:
    """The skill API on one simulated robot.

    Args:
        sim: the simulation the robot is in.
        arms: the robot's arms by name (e.g. ``ALOHA_ARMS``).
    """

    def __init__(self, sim: Simulation, arms: Mapping[str, Embodiment]) -> None:
        self.sim = sim
        self.arms = dict(arms)

    def Move_to(self, arm: str, target: Sequence[float], orientation: Sequence[float] | None = None) -> None:
        """Move ``arm``'s end effector to ``target`` (x, y, z) [m] along a smooth joint-space path.

        ``orientation`` is an optional quaternion (w, x, y, z) of the end effector in the world.

        Raises:
            UnknownArmError: ``arm`` is not one of the robot's arms.
            UnreachableTargetError: the target is out of the arm's reach.
        """
        embodiment = self._arm(arm)
        solution = solve_ik(self.sim.model, embodiment, self.sim.data.qpos, target, orientation)
        start = self.sim.targets(embodiment.actuators)
        travel = float(np.max(np.abs(np.asarray(solution.joints) - start)))
        duration = max(_MIN_MOVE_TIME, travel / _JOINT_SPEED)
        for q in plan_motion(start, solution.joints, duration, self.sim.control_dt)[1:]:
            self.sim.set_targets(dict(zip(embodiment.actuators, q, strict=True)))
            self.sim.step_control()
        self.sim.run_for(_SETTLE_TIME)

    def Grasp(self, arm: str, force: float = 50) -> None:
        """Close ``arm``'s gripper, squeezing with ``force`` on a 0-100 scale.

        The force maps linearly onto each finger actuator's force limit:
        ``low + (high - low) * force / 100`` newtons, with (low, high) the arm's
        ``gripper_force_range`` (2-30 N per finger on the ViperX). The fingers' closing target lies
        past their closed limit, so a closed gripper pushes with exactly that force.

        Raises:
            UnknownArmError: ``arm`` is not one of the robot's arms.
            RobotError: ``force`` is outside 0-100.
        """
        embodiment = self._arm(arm)
        if not 0 <= force <= 100:
            raise RobotError(f"Grasp force must be between 0 and 100, got {force}")
        low, high = embodiment.gripper_force_range
        for actuator in embodiment.gripper_actuators:
            self.sim.set_force_limit(actuator, low + (high - low) * force / 100)
        self.sim.set_targets(dict(zip(embodiment.gripper_actuators, embodiment.gripper_closed, strict=True)))
        self.sim.run_for(_GRIPPER_TIME)

    def Release(self, arm: str) -> None:
        """Open ``arm``'s gripper fully.

        Raises:
            UnknownArmError: ``arm`` is not one of the robot's arms.
        """
        embodiment = self._arm(arm)
        for actuator in embodiment.gripper_actuators:
            self.sim.set_force_limit(actuator, embodiment.gripper_force_range[1])
        self.sim.set_targets(dict(zip(embodiment.gripper_actuators, embodiment.gripper_open, strict=True)))
        self.sim.run_for(_GRIPPER_TIME)

    def _arm(self, name: str) -> Embodiment:
        try:
            return self.arms[name]
        except (KeyError, TypeError):
            valid = ", ".join(repr(arm) for arm in self.arms)
            raise UnknownArmError(f"unknown arm {name!r}; the arms are: {valid}") from None
