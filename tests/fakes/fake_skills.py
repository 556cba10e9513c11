"""A skills factory for sandbox tests: the eleven skills of the real API, recording instead of moving.

The sandbox child imports this module as ``fakes.fake_skills`` by name. Under ``spawn`` the
child receives the parent's ``sys.path`` (``multiprocessing.spawn.get_preparation_data``), so the
``tests/`` directory that pytest put there for the parent is there for the child too.
"""

from __future__ import annotations

import os
import signal
from typing import Any

from chain_of_modality.plan.skills import FORCE_RANGE
from chain_of_modality.plan.skills import PROGRAM_SKILLS as SKILL_NAMES
from chain_of_modality.robot.errors import RobotError

FACTORY = "fakes.fake_skills:make"
POSITION = (0.1, 0.5, 0.05)

_SCENE = """
<mujoco>
  <worldbody>
    <light pos="0 0 2"/>
    <camera name="top" pos="0 0 1"/>
    <geom type="box" size="1 1 0.1" rgba="1 0 0 1"/>
  </worldbody>
</mujoco>
"""


class FakeSkills:
    """Skills with the real signatures that log each call; ``fail_on`` and ``crash_on`` name a skill
    that raises a RobotError or kills the process with SIGSEGV, as a broken simulator would."""

    def __init__(self, fail_on: str | None, crash_on: str | None, frame_mean: float | None) -> None:
        self.fail_on = fail_on
        self.crash_on = crash_on
        self.frame_mean = frame_mean
        self.log: list[str] = []

    def namespace(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in SKILL_NAMES}

    def finish(self, error: str | None) -> dict[str, Any]:
        return {"error": error, "log": self.log, "frame_mean": self.frame_mean, "pid": os.getpid()}

    def _do(self, name: str, *values: Any) -> None:
        self.log.append(name)
        if name == self.crash_on:
            os.kill(os.getpid(), signal.SIGSEGV)
        if name == self.fail_on:
            raise RobotError(f"{name} failed on purpose (fail_on={name!r})")
        force = values[-1] if values else None
        if isinstance(force, int | float) and not FORCE_RANGE[0] <= force <= FORCE_RANGE[1]:
            raise RobotError(f"{name} force must be between 0 and 100, got {force}")

    def Find(self, name: str) -> tuple[float, float, float]:
        self._do("Find")
        return POSITION

    def Move_to(self, arm: str, target: Any, force: float | None = None) -> None:
        self._do("Move_to", force)

    def Grasp(self, arm: str, object: str | None = None, force: float = 50) -> None:
        self._do("Grasp", force)

    def Release(self, arm: str, object: str | None = None) -> None:
        self._do("Release")

    def Twist(self, arm: str, direction: str, angle: float) -> None:
        self._do("Twist")

    def Push_towards(self, arm: str, target: Any, force: float) -> None:
        self._do("Push_towards", force)

    def Insert(self, arm: str, target: Any, force: float) -> None:
        self._do("Insert", force)

    def Press(self, arm: str, object: Any, force: float) -> None:
        self._do("Press", force)

    def Hit(self, arm: str, object: Any, force: float) -> None:
        self._do("Hit", force)

    def Wipe(self, arm: str, object: Any, force: float, direction: str | None = None) -> None:
        self._do("Wipe", force)

    def Lift(self, arm: str, object: str | None = None) -> None:
        self._do("Lift")


def _render_one_frame() -> float:
    """Mean pixel of one EGL-rendered frame, to show that rendering works under the child's limits."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(_SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, 48, 64)
    try:
        renderer.update_scene(data, camera="top")
        return float(renderer.render().mean())
    finally:
        renderer.close()


def make(
    fail_on: str | None = None,
    crash_on: str | None = None,
    render: bool = False,
    pid_file: str | None = None,
) -> FakeSkills:
    """The factory ``run_program`` calls in the child.

    Args:
        fail_on: a skill that raises a RobotError when called.
        crash_on: a skill that kills the process with SIGSEGV when called.
        render: render one MuJoCo frame while building (reported as ``frame_mean`` by ``finish``).
        pid_file: a file to write the child's process id to, for tests that check it was reaped.
    """
    if pid_file is not None:
        with open(pid_file, "w") as file:
            file.write(str(os.getpid()))
    return FakeSkills(fail_on, crash_on, _render_one_frame() if render else None)
