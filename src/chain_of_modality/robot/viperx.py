"""One ViperX 300 S: ALOHA's right arm alone, a robot for the tasks one arm does.

It is ALOHA's data with one arm left out: the same arm, gains, gripper and place on the table
(see ``aloha.py``); a task that needs a left arm is refused on it.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco

from chain_of_modality.robot.aloha import ALOHA_ARMS, aloha_spec
from chain_of_modality.robot.embodiment import Embodiment

VIPERX_ARMS: Mapping[str, Embodiment] = {"right": ALOHA_ARMS["right"]}
"""The one arm, ``"right"``."""


def viperx_spec() -> mujoco.MjSpec:
    """A new spec of ALOHA's right ViperX alone: joints, actuators, gripper and end-effector site."""
    return aloha_spec(VIPERX_ARMS)
