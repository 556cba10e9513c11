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


def _acting_arms(task_name: str, variation) -> set[str]:
    """The arms a variation says do the work the force stage must read (both where the work is shared)."""
    if task_name == "open_bottle":
        return {"left" if variation.holding_arm == "right" else "right"}
    if task_name in ("insert_plug", "wipe_board"):
        return {variation.arm}
    if task_name in ("press_cube", "play_drum"):
        counts = {arm: variation.arms.count(arm) for arm in ("left", "right")}
        return {arm for arm, count in counts.items() if count == max(counts.values())}
    return {"left", "right"}


_ACTING_OVERRIDES = {
    "open_bottle": [{"twists": t, "holding_arm": h} for t in range(1, 6) for h in ("left", "right")],
    "insert_plug": [{"arm": "left"}, {"arm": "right"}],
    "wipe_board": [{"arm": "left"}, {"arm": "right"}],
    "press_cube": [{"arm": a} for a in ("left", "right", "nearest")],
    "play_drum": [{"hands": h} for h in ("left", "right", "both")],
}


def test_the_armband_is_on_the_acting_arm_in_every_task_seed_and_twist_count() -> None:
    from itertools import chain

    import numpy as np

    from chain_of_modality.tasks import TASKS

    checked = 0
    for name, task in TASKS.items():
        for overrides in chain([{}], _ACTING_OVERRIDES.get(name, [])):
            for seed in range(12):
                variation = task.variation(np.random.default_rng(seed), **overrides)
                plan = task.ground_truth_plan(variation)
                arm = armband_arm(plan)
                assert arm in _acting_arms(name, variation), (name, overrides, seed, plan.to_text())
                assert force_event_count(plan, arm) >= 1, (name, overrides, seed)
                checked += 1
    assert checked == 12 * (len(TASKS) + sum(map(len, _ACTING_OVERRIDES.values())))


def test_with_one_twist_the_armband_is_on_the_twisting_arm_not_the_holding_one() -> None:
    for holding, twisting in (("left", "right"), ("right", "left")):
        plan = _plan(
            f"""
            Grasp(arm='{holding}', object='bottle', force=85)
            Grasp(arm='{twisting}', object='cap', force=60)
            Twist(arm='{twisting}', direction='counterclockwise', angle=180)
            Release(arm='{twisting}', object='cap')
            """
        )
        assert armband_arm(plan) == twisting
