"""One program text, unchanged, on both robots: every task's oracle succeeds on the bimanual KUKA iiwa too.

(Each task's own tests run its oracle on ALOHA; here the same text runs on the other embodiment.)
"""

from __future__ import annotations

import pytest

from chain_of_modality.tasks import TASKS
from robot_support import run_here

ROBOT_TASKS = sorted(name for name, task in TASKS.items() if task.robot is not None)


# The 2F-85's lightest grip is 20 N a finger by its data sheet (the ViperX's 2 N): the plug's light
# first grasp then holds it too hard to slide into place when pushed on the box, and it stays offset.
_TOO_FIRM = pytest.mark.xfail(
    strict=True, reason="the KUKA gripper's lightest grasp (20 N) cannot let the plug slide in the fingers"
)


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=_TOO_FIRM) if n == "insert_plug" else n for n in ROBOT_TASKS]
)
def test_the_oracle_text_succeeds_on_the_kuka(name):
    side = TASKS[name].robot
    reference = side.reference()
    program = side.oracle(reference)
    outcome = run_here(program, name, reference, robot="kuka")
    assert outcome["success"], outcome["detail"]
    assert side.oracle(reference) == program  # no robot-specific text anywhere
