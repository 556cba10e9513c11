"""The MuJoCo simulation a robot runs in: stepping, named read-outs, timing and divergence checks.

Only this module (and the IK) touch integer ids; everything else names bodies, sites, joints and
actuators.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence

import mujoco
import numpy as np

from chain_of_modality.robot.embodiment import Embodiment
from chain_of_modality.robot.errors import SimulationDivergedError

CONTROL_DT = 0.02
"""Time between control updates (new actuator targets) of the skills [s]."""

_DIVERGED = "the simulation diverged at t = {time:.3f} s: {what}"


class Simulation:
    """A compiled model and its data, stepped with position actuators.

    Attributes:
        model: the compiled model.
        data: its state.
    """

    def __init__(self, model: mujoco.MjModel, control_dt: float = CONTROL_DT) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.control_dt = control_dt
        self._steps_per_control = max(1, round(control_dt / model.opt.timestep))
        self._wall = 0.0  # [s] spent in mj_step
        self._simulated = 0.0  # [s] of physics time stepped
        self.observers: list[Callable[[Simulation], None]] = []
        """Called after every physics step (task judges catch brief contacts such as a drum strike)."""
        self.control_observers: list[Callable[[Simulation], None]] = []
        """Called after every control period (video frames)."""
        mujoco.mj_forward(model, self.data)

    @classmethod
    def from_spec(cls, spec: mujoco.MjSpec, control_dt: float = CONTROL_DT) -> Simulation:
        """Compile ``spec`` and wrap it."""
        return cls(spec.compile(), control_dt)

    @property
    def time(self) -> float:
        """Physics time [s]."""
        return float(self.data.time)

    @property
    def real_time_factor(self) -> float:
        """Physics time stepped per wall-clock second spent stepping (> 1: faster than real time)."""
        return self._simulated / self._wall if self._wall > 0 else math.inf

    def reset_home(self, arms: Iterable[Embodiment]) -> None:
        """Put every arm in its home pose with the gripper open, at rest, and hold it there."""
        for arm in arms:
            for joint, actuator, value in zip(arm.joints, arm.actuators, arm.home, strict=True):
                self.data.joint(joint).qpos = value
                self.data.actuator(actuator).ctrl = value
            for actuator, value in zip(arm.gripper_actuators, arm.gripper_open, strict=True):
                self.data.actuator(actuator).ctrl = value
                joint_id = self.model.actuator_trnid[self.model.actuator(actuator).id, 0]
                self.data.qpos[self.model.jnt_qposadr[joint_id]] = value
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_targets(self, targets: Mapping[str, float]) -> None:
        """Set actuator targets (ctrl) by actuator name."""
        for name, value in targets.items():
            self.data.actuator(name).ctrl = value

    def targets(self, names: Sequence[str]) -> np.ndarray:
        """Current targets (ctrl) of the named actuators, shape (len(names),)."""
        return np.array([self.data.actuator(name).ctrl[0] for name in names])

    def set_force_limit(self, actuator: str, limit: float) -> None:
        """Limit the named actuator's force to [-limit, limit] [N]."""
        actuator_id = self.model.actuator(actuator).id
        self.model.actuator_forcelimited[actuator_id] = 1
        self.model.actuator_forcerange[actuator_id] = (-limit, limit)

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps.

        Raises:
            SimulationDivergedError: the state became NaN or MuJoCo issued a warning.
        """
        if self.observers:
            for _ in range(n):
                self._advance(1)
                for observe in self.observers:
                    observe(self)
        else:
            self._advance(n)
        self._check()

    def _advance(self, n: int) -> None:
        started = time.perf_counter()
        mujoco.mj_step(self.model, self.data, nstep=n)
        self._wall += time.perf_counter() - started
        self._simulated += n * self.model.opt.timestep

    def step_control(self) -> None:
        """Advance one control period (``control_dt``)."""
        self.step(self._steps_per_control)
        for observe in self.control_observers:
            observe(self)

    def run_for(self, seconds: float) -> None:
        """Advance ``seconds`` of physics time with the current targets, in control periods."""
        for _ in range(max(0, round(seconds / self.control_dt))):
            self.step_control()

    def site_pos(self, name: str) -> np.ndarray:
        """World position of the named site [m], shape (3,)."""
        return self.data.site(name).xpos.copy()

    def body_pos(self, name: str) -> np.ndarray:
        """World position of the named body's frame [m], shape (3,)."""
        return self.data.body(name).xpos.copy()

    def joint_pos(self, names: Sequence[str]) -> np.ndarray:
        """Positions of the named 1-dof joints [rad or m], shape (len(names),)."""
        return np.array([self.data.joint(name).qpos[0] for name in names])

    def actuator_force(self, name: str) -> float:
        """Force the named actuator applies now [N or N m]."""
        return float(self.data.actuator(name).force[0])

    def subtree(self, names: Iterable[str]) -> frozenset[int]:
        """Ids of the named bodies and of all their descendants."""
        roots = {self.model.body(name).id for name in names}
        found = set()
        for body in range(1, self.model.nbody):
            walk = body
            while walk > 0 and walk not in roots:
                walk = int(self.model.body_parentid[walk])
            if walk > 0:
                found.add(body)
        return frozenset(found)

    def arm_base(self, arm: Embodiment) -> np.ndarray:
        """World position of the body the arm's first joint turns [m], shape (3,)."""
        return self.data.xpos[self.model.jnt_bodyid[self.model.joint(arm.joints[0]).id]].copy()

    def gripper_bodies(self, arm: Embodiment) -> frozenset[int]:
        """Ids of the arm's gripper: the body its last joint moves, with the fingers and all below."""
        model = self.model
        return self.subtree([model.body(model.jnt_bodyid[model.joint(arm.joints[-1]).id]).name])

    def contact_force(self, bodies_a: frozenset[int], bodies_b: frozenset[int]) -> float:
        """Sum of the normal contact forces [N] between geoms of ``bodies_a`` and of ``bodies_b`` now."""
        total = 0.0
        wrench = np.zeros(6)
        for i in range(self.data.ncon):
            contact = self.data.contact[i]
            b1, b2 = int(self.model.geom_bodyid[contact.geom1]), int(self.model.geom_bodyid[contact.geom2])
            if (b1 in bodies_a and b2 in bodies_b) or (b2 in bodies_a and b1 in bodies_b):
                mujoco.mj_contactForce(self.model, self.data, i, wrench)
                total += abs(wrench[0])
        return total

    def _check(self) -> None:
        for index, warning in enumerate(self.data.warning):
            if warning.number > 0:
                what = f"MuJoCo warning {mujoco.mjtWarning(index).name} (info {warning.lastinfo})"
                raise SimulationDivergedError(_DIVERGED.format(time=self.time, what=what))
        if not (np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()):
            raise SimulationDivergedError(_DIVERGED.format(time=self.time, what="NaN or infinite state"))
