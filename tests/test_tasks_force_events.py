"""How plans map to force events: contractions of an arm, audible ones for a microphone."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

from chain_of_modality.plan import TaskPlan
from chain_of_modality.sim.performance import armband_arm, contractions, force_event_count


def _plan(text: str) -> TaskPlan:
    return TaskPlan.from_text(text)


BOTTLE = _plan(
    """
    Grasp(arm='left', object='bottle', force=85)
    Grasp(arm='right', object='cap', force=60)
    Twist(arm='right', direction='counterclockwise', angle=180)
    Release(arm='right', object='cap')
    Twist(arm='right', direction='clockwise', angle=180)
    Grasp(arm='right', object='cap', force=60)
    Twist(arm='right', direction='counterclockwise', angle=180)
    Release(arm='right', object='cap')
    Twist(arm='right', direction='clockwise', angle=180)
    """
)


def test_a_grasp_held_through_a_twist_is_one_contraction() -> None:
    found = contractions(BOTTLE)
    assert [(c.arm, c.steps, c.audible) for c in found] == [
        ("left", (0,), False),
        ("right", (1, 2), True),
        ("right", (5, 6), True),
    ]
    assert force_event_count(BOTTLE, "right") == 2
    assert force_event_count(BOTTLE, "left") == 1
    assert force_event_count(BOTTLE) == 2  # the silent holding grip is not heard
    assert armband_arm(BOTTLE) == "right"


def test_regrasp_starts_a_new_contraction_and_insert_continues_the_hold() -> None:
    plan = _plan(
        """
        Grasp(arm='right', object='plug', force=20)
        Move_to(arm='right', target='box', force=20)
        Grasp(arm='right', object='plug', force=90)
        Insert(arm='right', target='power_strip', force=95)
        """
    )
    assert [c.steps for c in contractions(plan)] == [(0, 1), (2, 3)]
    assert force_event_count(plan, "right") == force_event_count(plan) == 2


def test_presses_hits_and_wipes_are_one_contraction_each_even_with_a_tool() -> None:
    plan = _plan(
        """
        Grasp(arm='right', object='eraser', force=25)
        Wipe(arm='right', object='board', force=80, direction='right')
        Wipe(arm='right', object='board', force=80, direction='left')
        Hit(arm='left', object='drum', force=30)
        Press(arm='left', object='red_cube', force=50)
        Release(arm='right', object='eraser')
        """
    )
    assert [(c.arm, c.steps) for c in contractions(plan)] == [
        ("right", (0,)),
        ("right", (1,)),
        ("right", (2,)),
        ("left", (3,)),
        ("left", (4,)),
    ]
    assert force_event_count(plan, "right") == 3
    assert force_event_count(plan) == 4  # the grip on the eraser makes no sound
    assert armband_arm(plan) == "right"


def test_moves_and_twists_without_a_hold_or_force_are_rest() -> None:
    plan = _plan(
        """
        Move_to(arm='right', target='box')
        Twist(arm='right', direction='clockwise', angle=90)
        Lift(arm='right')
        Push_towards(arm='left', target='box', force=40)
        """
    )
    assert [(c.arm, c.steps, c.audible) for c in contractions(plan)] == [("left", (3,), True)]
    assert armband_arm(plan) == "left"
