"""The built-in reasoner on small synthetic demos: plans, modality ablations, no peeking at the answer."""

from __future__ import annotations

import shutil
import warnings

import pytest

from chain_of_modality.demo.folder import load_demo
from chain_of_modality.plan import load_plan
from chain_of_modality.plan.metrics import score_plans
from chain_of_modality.reasoning.builtin import UNMEASURED_FORCE, BuiltinReasoner
from chain_of_modality.reasoning.config import MODALITY_SETS, AnalysisConfig
from chain_of_modality.synth.generate import SynthOptions, generate_demo
from chain_of_modality.tasks import get_task

_OPTIONS = SynthOptions(noise="low", size=(320, 240), tracks="simulated")
_TASKS = ("insert_plug", "play_drum")


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    """One small low-noise demo of each task in ``_TASKS`` (seed 0)."""
    root = tmp_path_factory.mktemp("builtin")
    return {task: generate_demo(task, root / task, seed=0, options=_OPTIONS) for task in _TASKS}


def _analyze(path, modalities="all"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # synthetic EMG files carry a few malformed lines on purpose
        with load_demo(path) as demo:
            return BuiltinReasoner().analyze(demo, AnalysisConfig(modalities=MODALITY_SETS[modalities]))


@pytest.mark.parametrize("task", _TASKS)
def test_plan_matches_ground_truth(demos, task):
    result = _analyze(demos[task])
    score = score_plans(result.plan, load_plan(demos[task] / "plan.json"), get_task(task).aliases)
    assert score.accuracy == 1, "\n".join(score.diff_lines())


def test_same_plan_without_the_answer_files(demos, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(demos["insert_plug"], copy)
    (copy / "plan.json").unlink()
    (copy / "synth.json").unlink()
    assert _analyze(copy).plan == _analyze(demos["insert_plug"]).plan


def test_without_image_objects_stay_unnamed(demos):
    result = _analyze(demos["insert_plug"], "no-image")
    assert result.plan.steps, "the force and hand stages still find the actions"
    assert all(step.object is None for step in result.plan.steps if step.skill == "Grasp")
    assert {step.target for step in result.plan.steps if step.target} == {"unnamed_object"}
    assert "image" not in result.stages
    assert "objects stay unnamed" in result.stages["final"]
    score = score_plans(
        result.plan, load_plan(demos["insert_plug"] / "plan.json"), get_task("insert_plug").aliases
    )
    assert score.accuracy == 0


def test_without_force_forces_are_the_stated_default(demos):
    result = _analyze(demos["play_drum"], "no-force")
    assert "force" not in result.stages
    assert not result.findings.force
    forces = {step.force for step in result.plan.steps if step.force is not None}
    assert forces <= {UNMEASURED_FORCE, 85.0}
    assert f"unmeasured default {UNMEASURED_FORCE:g}" in result.stages["final"]


def test_without_hand_each_sound_is_one_hit(demos):
    full, no_hand = _analyze(demos["play_drum"]), _analyze(demos["play_drum"], "no-hand")
    assert [step.skill for step in no_hand.plan.steps] == ["Hit"] * len(full.findings.force)
    assert "hand" not in no_hand.stages


def test_image_only_says_it_cannot_segment_actions(demos):
    result = _analyze(demos["play_drum"], "image")
    assert not result.plan.steps
    assert set(result.stages) == {"image", "final"}
    assert "No force analysed" in result.stages["final"]


def test_stage_texts_carry_the_findings(demos):
    result = _analyze(demos["insert_plug"])
    force_text, hand_text, image_text = (result.stages[s] for s in ("force", "hand", "image"))
    assert f"{len(result.findings.force)} force events" in force_text
    for event in result.findings.force:
        assert f"{event.start:.2f}-{event.end:.2f} s: {event.tier}" in force_text
    for action in result.findings.hands:
        assert f"the {action.arm} hand" in hand_text
    for found in result.findings.objects:
        for name in (found.object, found.target):
            if name:
                assert name in image_text
    assert result.plan.to_text() in result.stages["final"]


def test_deterministic(demos):
    first, second = _analyze(demos["play_drum"]), _analyze(demos["play_drum"])
    assert first.plan == second.plan and first.stages == second.stages


def _trace(aperture, x):
    import numpy as np

    from chain_of_modality.reasoning.builtin.trace import HandTrace

    times = np.arange(len(aperture)) / 30.0
    centre = np.stack([np.asarray(x, float), np.full(len(x), 240.0)], axis=1)
    return HandTrace("right", times, np.asarray(aperture, float), np.zeros(len(x)), centre, 640)


def test_a_grip_widening_while_carried_far_is_not_a_release():
    from chain_of_modality.reasoning.builtin.grips import opening

    n = 30
    widening = [25.0] * 10 + [25.0 + 1.8 * k for k in range(n - 10)]  # 25 -> 59 px: under 2.5 x
    carried = [600.0 - 15 * k for k in range(n)]  # 450 px/s across the view
    assert opening(_trace(widening, carried), 0.0, 1.0, 25.0) is None
    assert opening(_trace(widening, [600.0] * n), 0.0, 1.0, 25.0) is not None  # at rest: let go


def test_a_grip_that_widens_only_once_carried_off_is_not_let_go():
    """The hand leaves with what it holds as its contraction ends; the span grows on the way (the
    grip line turning to the camera). Travel is measured from where it held on, not from the end."""
    import numpy as np

    from chain_of_modality.reasoning.builtin.grips import read_event
    from chain_of_modality.signals import ForceEvent

    times = np.arange(60) / 30.0
    aperture = np.where(times < 0.5, 40.0, np.clip(30.0 + 90.0 * (times - 1.2), 30.0, 57.0))
    leaving = 500.0 - 450.0 * np.clip(times - 1.0, 0.0, None)  # off at 450 px/s from 1 s
    event = ForceEvent(0.5, 1.2, 0.3, "light", 0.25)
    assert not read_event(_trace(aperture, leaving), event).opens
    assert read_event(_trace(aperture, np.full(60, 500.0)), event).opens  # at rest: let go


def test_an_open_hand_turn_winds_back_the_last_twist_or_is_dropped():
    from chain_of_modality.reasoning.analysis_text import HandFinding
    from chain_of_modality.reasoning.builtin.twists import wind_back

    actions = [
        HandFinding("right", "twist", 0.0, 1.0, None, "clockwise", 60.0),  # nothing to undo yet
        HandFinding("right", "grasp", 1.0, 1.3, 0),
        HandFinding("right", "twist", 1.3, 2.0, 0, "counterclockwise", 180.0),
        HandFinding("right", "release", 2.0, 2.3, 0),
        HandFinding("right", "twist", 2.3, 3.0, None, "counterclockwise", 130.0),  # read foreshortened
    ]
    kept = wind_back(actions)
    assert [a.action for a in kept] == ["grasp", "twist", "release", "twist"]
    assert (kept[-1].direction, kept[-1].angle) == ("clockwise", 180.0)


def test_a_grasp_let_go_with_nothing_done_is_a_press():
    from chain_of_modality.reasoning.analysis_text import HandFinding
    from chain_of_modality.reasoning.builtin.grips import presses_of_idle_grips

    idle = [HandFinding("right", "grasp", 1.0, 1.3, 0), HandFinding("right", "release", 2.0, 2.3, 0)]
    assert [(a.action, a.start, a.end) for a in presses_of_idle_grips(idle)] == [("press", 1.0, 2.0)]
    used = [
        HandFinding("right", "grasp", 1.0, 1.3, 0),
        HandFinding("right", "twist", 1.3, 2.0, 0, "counterclockwise", 90.0),
        HandFinding("right", "release", 2.0, 2.3, 0),
    ]
    assert presses_of_idle_grips(used) == used


def test_a_narrow_grip_that_wanders_presses_one_that_stays_braces():
    import numpy as np

    from chain_of_modality.reasoning.builtin.strokes import braces_from_motion
    from chain_of_modality.reasoning.builtin.trace import HandTrace

    n = 150  # 5 s at 30 fps
    times = np.arange(n) / 30.0
    aperture = np.where((times > 0.5) & (times < 4.5), 20.0, 80.0)  # narrow for 4 s
    still = np.tile([320.0, 240.0], (n, 1))
    dipping = still.copy()
    dipping[:, 1] += 60.0 * np.exp(-(((times - 2.5) / 0.3) ** 2))  # down onto something and back up
    dipping[:, 0] += 100.0 * (times > 3.5)  # then on to the next place

    def trace(centre):
        return HandTrace("left", times, aperture, np.zeros(n), centre, 640)

    assert [a.action for a in braces_from_motion(trace(still))] == ["grasp"]
    presses = braces_from_motion(trace(dipping))
    assert [a.action for a in presses] == ["press"]
    assert presses[0].start < 2.5 < presses[0].end


def test_a_sound_by_a_resting_seen_hand_was_struck_by_the_unseen_one():
    import numpy as np

    from chain_of_modality.reasoning.builtin.strokes import hit_of
    from chain_of_modality.reasoning.builtin.trace import HandTrace
    from chain_of_modality.signals import ForceEvent

    n = 60
    times = np.arange(n) / 30.0
    resting = HandTrace("left", times, np.full(n, 50.0), np.zeros(n), np.tile([200.0, 300.0], (n, 1)), 640)
    unseen = HandTrace("right", times, np.full(n, np.nan), np.full(n, np.nan), np.full((n, 2), np.nan), 640)
    event = ForceEvent(1.0, 1.02, 0.8, "firm")
    assert hit_of({"left": resting, "right": unseen}, event, 0, False).arm == "right"


def test_a_release_followed_by_a_wipe_without_a_new_grasp_is_dropped():
    from chain_of_modality.reasoning.analysis_text import HandFinding
    from chain_of_modality.reasoning.builtin.grips import kept_grips

    actions = [
        HandFinding("right", "grasp", 1.0, 1.3, 0),
        HandFinding("right", "release", 2.0, 2.3),  # the grip only looked wider as the tool was carried
        HandFinding("right", "wipe", 3.0, 4.0, 1, "right"),
        HandFinding("right", "release", 5.0, 5.3),
    ]
    assert [a.action for a in kept_grips(actions)] == ["grasp", "wipe", "release"]


def test_a_grasp_to_twist_again_implies_the_unseen_wind_back():
    from chain_of_modality.reasoning.analysis_text import HandFinding
    from chain_of_modality.reasoning.builtin.twists import wind_back

    cycle = [
        HandFinding("right", "grasp", 1.0, 1.3, 0),
        HandFinding("right", "twist", 1.3, 2.0, 0, "counterclockwise", 120.0),
        HandFinding("right", "release", 2.0, 2.3, 0),
    ]
    again = [
        HandFinding("right", "grasp", 3.0, 3.3, 1),
        HandFinding("right", "twist", 3.3, 4.0, 1, "counterclockwise", 120.0),
    ]
    kept = wind_back(cycle + again)
    assert [a.action for a in kept] == ["grasp", "twist", "release", "twist", "grasp", "twist"]
    assert (kept[3].direction, kept[3].angle, kept[3].start, kept[3].end) == ("clockwise", 120.0, 2.3, 3.0)
    other_way = [
        HandFinding("right", "grasp", 3.0, 3.3, 1),
        HandFinding("right", "twist", 3.3, 4.0, 1, "clockwise", 120.0),
    ]
    assert len(wind_back(cycle + other_way)) == 5  # turning back while holding needs no wind-back


def test_a_ratcheting_hand_winds_back_after_its_last_twist_a_single_twist_may_stay_turned():
    from chain_of_modality.reasoning.analysis_text import HandFinding
    from chain_of_modality.reasoning.builtin.twists import wind_back

    def cycle(k):
        start = 3.0 * k
        return [
            HandFinding("right", "grasp", start, start + 0.3, k),
            HandFinding("right", "twist", start + 0.3, start + 1.0, k, "counterclockwise", 120.0),
            HandFinding("right", "release", start + 1.0, start + 1.3, k),
        ]

    back = HandFinding("right", "twist", 1.3, 1.9, None, "counterclockwise", 100.0)  # seen, sense unclear
    kept = wind_back(cycle(0) + [back] + cycle(1))
    assert [a.action for a in kept] == ["grasp", "twist", "release", "twist"] * 2
    assert (kept[-1].direction, kept[-1].angle, kept[-1].start) == ("clockwise", 120.0, 4.3)
    assert [a.action for a in wind_back(cycle(0))] == ["grasp", "twist", "release"]  # may stay turned


def _turning_grip(pitch_deg, turn_deg, lift=0.0, start_deg=120.0, frames=40):
    """(n, 2, 2) pixels of thumb and middle tips turning about a vertical axis below a pitched camera."""
    import numpy as np

    from chain_of_modality.demo.manifest import CameraIntrinsics

    camera = CameraIntrinsics(fx=400.0, fy=400.0, cx=320.0, cy=240.0)
    pitch = np.radians(pitch_deg)
    up, forward = (
        np.array([0.0, np.sin(pitch), np.cos(pitch)]),
        np.array([0.0, np.cos(pitch), -np.sin(pitch)]),
    )
    angles = np.radians(start_deg + np.linspace(0.0, turn_deg, frames))
    axis = np.array([0.08, 0.3, -0.3])  # right, ahead of and below the camera [m]
    pixels = []
    for sign, height in ((-1.0, 0.0), (1.0, lift)):  # thumb, middle on opposite sides of the axis
        points = axis + np.stack(
            [sign * 0.03 * np.cos(angles), sign * 0.03 * np.sin(angles), np.full(frames, height)], 1
        )
        depth = points @ forward
        pixels.append(
            np.stack([320.0 + 400.0 * points[:, 0] / depth, 240.0 - 400.0 * (points @ up) / depth], 1)
        )
    return np.stack(pixels, axis=1), camera


def _on_screen_turn(tips):
    import numpy as np

    line = tips[:, 1] - tips[:, 0]
    angle = np.degrees(np.unwrap(np.arctan2(-line[:, 1], line[:, 0])))
    return angle[-1] - angle[0]


@pytest.mark.parametrize("pitch", [25.0, 40.0, 65.0])
def test_twists_are_read_as_the_wrists_turn_not_the_turn_on_screen(pitch):
    from chain_of_modality.reasoning.twist_view import wrist_turns

    tips, camera = _turning_grip(pitch, 90.0)
    if pitch < 60.0:
        assert abs(_on_screen_turn(tips) - 90.0) > 15.0, "the view must distort the turn for the test to bite"
    (turn,) = wrist_turns([tips], camera)
    assert turn == pytest.approx(90.0, abs=2.0)


def test_tips_at_two_heights_still_give_the_wrists_turn():
    """The middle tip 1.2 cm above the thumb's (the hand tilted): the tips' ellipses differ."""
    from chain_of_modality.reasoning.twist_view import wrist_turns

    tips, camera = _turning_grip(40.0, 150.0, lift=0.012)
    (turn,) = wrist_turns([tips], camera)
    assert turn == pytest.approx(150.0, abs=3.0)


def test_the_twists_of_a_hand_share_one_axis_and_the_tracker_noise_is_tolerated():
    """Three twists of one grip, each read with a tracker's pixel noise and one guessed tip."""
    import numpy as np

    from chain_of_modality.reasoning.twist_view import wrist_turns

    rng = np.random.default_rng(0)
    twists = []
    for start in (100.0, 110.0, 95.0):
        tips, camera = _turning_grip(35.0, -120.0, start_deg=start, frames=25)
        tips = tips + rng.normal(0.0, 1.5, tips.shape)
        tips[12, 1] += 12.0  # a hidden tip guessed far off
        twists.append(tips)
    turns = wrist_turns(twists, camera)
    assert turns == pytest.approx([-120.0] * 3, abs=12.0)


def test_a_short_twist_tells_no_view():
    from chain_of_modality.reasoning.twist_view import wrist_turns

    tips, camera = _turning_grip(40.0, 90.0)
    assert wrist_turns([tips[:4]], camera) is None


def test_a_twist_too_short_to_read_among_long_ones_reads_nan():
    import math

    from chain_of_modality.reasoning.twist_view import wrist_turns

    tips, camera = _turning_grip(40.0, 90.0)
    long_turn, short_turn = wrist_turns([tips, tips[:1]], camera)
    assert long_turn == pytest.approx(90.0, abs=2.0)
    assert math.isnan(short_turn)


def test_repeated_grasps_after_letting_go_share_their_median_tier():
    from chain_of_modality.reasoning.analysis_text import Findings, HandFinding, ObjectFinding
    from chain_of_modality.reasoning.builtin import final_stage
    from chain_of_modality.signals import ForceEvent

    levels = [0.55, 0.72, 0.6]  # medium, firm (noise), medium
    force = tuple(
        ForceEvent(2.0 * i, 2.0 * i + 1, level, "firm" if level >= 0.67 else "medium", level)
        for i, level in enumerate(levels)
    )
    hands, objects = [], []
    for i in range(3):  # grasp, twist, let go, turn the wrist back: a cap unscrewed in three goes
        hands += [
            HandFinding("right", "grasp", 2.0 * i, 2.0 * i + 0.3, i),
            HandFinding("right", "twist", 2.0 * i + 0.3, 2.0 * i + 1, i, "counterclockwise", 90.0),
            HandFinding("right", "release", 2.0 * i + 1, 2.0 * i + 1.3, i),
            HandFinding("right", "twist", 2.0 * i + 1.3, 2.0 * i + 1.6, None, "clockwise", 90.0),
        ]
        objects += [ObjectFinding(4 * i, "cap"), ObjectFinding(4 * i + 2, "cap")]
    plan = final_stage(Findings("emg", "right", force, tuple(hands), tuple(objects)))
    assert [step.force for step in plan.steps if step.skill == "Grasp"] == [50.0, 50.0, 50.0]


def test_a_hand_that_grasps_again_what_it_let_go_regrasps_with_its_own_effort():
    """Grasp a plug lightly, carry it, loosen, grip it firmly to push it in: no release in the plan
    (the robot would drop the plug), and the firm grip is a new effort, not a repetition."""
    from chain_of_modality.reasoning.analysis_text import Findings, HandFinding, ObjectFinding
    from chain_of_modality.reasoning.builtin import final_stage
    from chain_of_modality.signals import ForceEvent

    force = (ForceEvent(1.0, 3.0, 0.2, "light", 0.15), ForceEvent(4.0, 6.0, 1.0, "firm", 0.9))
    hands = (
        HandFinding("right", "grasp", 1.0, 1.3, 0),
        HandFinding("right", "move", 1.3, 3.0, 0),
        HandFinding("right", "release", 3.0, 3.3, 0),
        HandFinding("right", "grasp", 4.0, 4.3, 1),
        HandFinding("right", "push", 4.3, 6.0, 1),
    )
    objects = (
        ObjectFinding(0, "plug"),
        ObjectFinding(1, None, "box"),
        ObjectFinding(2, "plug"),
        ObjectFinding(3, "plug"),
        ObjectFinding(4, None, "socket"),
    )
    plan = final_stage(Findings("emg", "right", force, hands, objects))
    assert [step.skill for step in plan.steps] == ["Grasp", "Move_to", "Grasp", "Insert"]
    assert [step.force for step in plan.steps if step.skill == "Grasp"] == [20.0, 85.0]


def test_a_wandering_grip_that_ends_held_down_ends_with_a_press():
    import numpy as np

    from chain_of_modality.reasoning.builtin.strokes import braces_from_motion
    from chain_of_modality.reasoning.builtin.trace import HandTrace

    n = 150  # 5 s at 30 fps
    times = np.arange(n) / 30.0
    aperture = np.where((times > 0.5) & (times < 4.5), 20.0, 80.0)  # narrow for 4 s
    centre = np.tile([320.0, 240.0], (n, 1))
    centre[:, 1] += 60.0 * np.exp(-(((times - 1.5) / 0.3) ** 2))  # a press lifted off again
    centre[:, 0] += 100.0 * (times > 2.2)  # on to the next place
    centre[:, 1] += 40.0 * np.clip((times - 3.0) / 0.3, 0.0, 1.0)  # down, held until the grip ends
    trace = HandTrace("left", times, aperture, np.zeros(n), centre, 640)
    presses = braces_from_motion(trace)
    assert [a.action for a in presses] == ["press", "press"]
    assert presses[1].start < 3.1 and presses[1].end > 4.0
    late = centre.copy()
    late[:, 1] -= 40.0 * np.clip((times - 3.0) / 0.3, 0.0, 1.0) - 40.0 * np.clip(
        (times - 4.2) / 0.1, 0.0, 1.0
    )
    # down only as the grip ends: not held long enough for a press
    assert len(braces_from_motion(HandTrace("left", times, aperture, np.zeros(n), late, 640))) == 1


def test_a_grasp_names_what_its_carry_moves():
    from chain_of_modality.reasoning.analysis_text import HandFinding
    from chain_of_modality.reasoning.builtin.hands import carry_after

    hands = [
        HandFinding("right", "grasp", 1.0, 1.3, 0),
        HandFinding("left", "move", 1.5, 2.0),
        HandFinding("right", "wipe", 2.0, 3.0, 1, "right"),
        HandFinding("right", "release", 3.0, 3.3),
        HandFinding("right", "grasp", 4.0, 4.3, 2),
        HandFinding("right", "release", 5.0, 5.3, 2),
    ]
    assert carry_after(hands, 0) == 3.0  # the other hand's move is not this grip's carry
    assert carry_after(hands, 4) is None  # let go with nothing carried


def _reading(dx, dy):
    import numpy as np

    from chain_of_modality.reasoning.builtin.grips import EventReading

    return EventReading(False, False, np.array([dx, dy], float), 0.0, np.zeros(0, dtype=int), 0.0)


def test_wipe_strokes_reverse_with_one_effort_and_may_run_diagonally_on_screen():
    from chain_of_modality.reasoning.builtin.strokes import stroke_events

    back_and_forth = [_reading(120, 5), _reading(-110, -4)]
    assert stroke_events(back_and_forth, [True, True], set(), [0.80, 0.70]) == {0, 1}
    # a light carry onto a box, then a firm push into the strip beside where it started: no wipe
    assert stroke_events(back_and_forth, [True, True], set(), [0.22, 0.85]) == set()
    seen_from_the_side = [_reading(62, 67), _reading(-62, -60)]  # a camera at the table's side
    assert stroke_events(seen_from_the_side, [True, True], set(), [0.5, 0.5]) == {0, 1}
    reaching_in_and_back = [_reading(20, 90), _reading(-20, -90)]
    assert stroke_events(reaching_in_and_back, [True, True], set(), [0.5, 0.5]) == set()


def test_repeated_turns_share_their_median_angle_a_single_one_keeps_its_own():
    from chain_of_modality.reasoning.analysis_text import HandFinding
    from chain_of_modality.reasoning.builtin.plan import repeated_angles

    hands = [
        HandFinding("right", "twist", 0.0, 1.0, 0, "counterclockwise", 100.0),
        HandFinding("right", "twist", 2.0, 3.0, 1, "counterclockwise", 150.0),
        HandFinding("right", "twist", 4.0, 5.0, 2, "counterclockwise", 120.0),
        HandFinding("left", "twist", 6.0, 7.0, 3, "clockwise", 70.0),
    ]
    assert repeated_angles(hands) == {0: 120.0, 1: 120.0, 2: 120.0}


def test_a_run_of_wipe_strokes_shares_the_tier_of_its_median_level():
    from chain_of_modality.reasoning.analysis_text import Findings, HandFinding
    from chain_of_modality.reasoning.builtin.plan import stroke_forces
    from chain_of_modality.signals import ForceEvent

    levels = [0.80, 0.62, 0.78]  # one firm stroke read medium
    force = tuple(
        ForceEvent(2.0 * k, 2.0 * k + 1, level, "firm" if level >= 0.67 else "medium", level)
        for k, level in enumerate(levels)
    )
    hands = tuple(HandFinding("right", "wipe", 2.0 * k, 2.0 * k + 1, k, "right") for k in range(3))
    findings = Findings("emg", "right", force, hands)
    assert set(stroke_forces(findings, {}).values()) == {85.0}


def test_a_hand_that_ends_the_demo_open_let_go_a_last_flicker_did_not():
    from chain_of_modality.reasoning.builtin.grips import ends_open

    withdrawing = [_trace([25.0] * 30 + [70.0] * 15, [300.0 + 8 * k for k in range(45)])]
    assert ends_open(withdrawing[0], 0.0, 25.0) == pytest.approx(1.0)
    flicker = _trace([25.0] * 44 + [70.0], [300.0] * 45)
    assert ends_open(flicker, 0.0, 25.0) is None
    closed = _trace([25.0] * 45, [300.0] * 45)
    assert ends_open(closed, 0.0, 25.0) is None


def test_a_grip_the_tracker_loses_for_good_as_it_closes_holds_to_the_end():
    import numpy as np

    from chain_of_modality.reasoning.builtin.strokes import braces_from_motion
    from chain_of_modality.reasoning.builtin.trace import HandTrace

    n = 150
    times = np.arange(n) / 30.0
    aperture = np.where(times < 1.0, 80.0, np.where(times < 1.3, 20.0, np.nan))  # hidden behind the bottle
    centre = np.where(np.isfinite(aperture)[:, None], np.array([320.0, 240.0]), np.nan)
    hand = HandTrace("left", times, aperture, np.zeros(n), centre, 640)
    grasps = braces_from_motion(hand)
    assert [a.action for a in grasps] == ["grasp"] and 0.9 <= grasps[0].start <= 1.1
    lost_open = HandTrace("left", times, np.where(times < 1.3, 80.0, np.nan), np.zeros(n), centre, 640)
    assert braces_from_motion(lost_open) == []


def test_a_turn_read_past_a_forearms_range_is_taken_as_its_range():
    from chain_of_modality.reasoning.builtin.twists import twist

    assert twist("right", 0.0, 1.0, 207.0, 0, False).angle == 180.0  # foreshortened in the view
    assert twist("right", 0.0, 1.0, -150.0, 0, False).angle == 150.0


def _masked_demo(tmp_path, xs):
    """A stand-in demo whose only object, the eraser, is a 6 px square at x = xs[frame] (64x48, 30 fps)."""
    from types import SimpleNamespace

    import numpy as np

    from chain_of_modality.demo.masks import ObjectMasks, write_masks

    frames = []
    for x in xs:
        labels = np.zeros((48, 64), np.uint8)
        labels[20:26, x : x + 6] = 1
        frames.append(labels)
    tmp_path.mkdir(parents=True)
    write_masks(tmp_path / "masks", frames, {"eraser": 1}, 30.0)
    return SimpleNamespace(masks=ObjectMasks.open(tmp_path / "masks"), fps=30.0)


def test_a_press_that_takes_its_object_along_was_a_grasp(tmp_path):
    from chain_of_modality.reasoning.analysis_text import HandFinding, ObjectFinding
    from chain_of_modality.reasoning.builtin import carries_seen

    hands = [
        HandFinding("right", "press", 0.2, 0.6, 0),
        HandFinding("right", "grasp", 1.2, 1.5, 1),
        HandFinding("right", "wipe", 1.5, 1.9, 1, "right"),
    ]
    objects = [ObjectFinding(0, "eraser"), ObjectFinding(1, "eraser"), ObjectFinding(2, "board")]
    carried = _masked_demo(tmp_path / "a", [10] * 30 + [50] * 30)
    mended, named = carries_seen(carried, hands, objects)
    assert [h.action for h in mended] == ["grasp", "wipe"]
    assert [(o.action_index, o.object) for o in named] == [(0, "eraser"), (1, "board")]
    still = _masked_demo(tmp_path / "b", [10] * 60)
    assert carries_seen(still, hands, objects) == (hands, objects)


def test_a_grasp_whose_object_stays_put_while_the_hand_moves_was_a_press(tmp_path):
    from chain_of_modality.reasoning.analysis_text import HandFinding, ObjectFinding
    from chain_of_modality.reasoning.builtin import carries_seen

    hands = [
        HandFinding("right", "grasp", 0.2, 0.5, 0),
        HandFinding("right", "move", 0.5, 1.2, 0),
        HandFinding("right", "release", 1.2, 1.5, 0),
    ]
    objects = [ObjectFinding(0, "eraser"), ObjectFinding(1, "eraser", "box"), ObjectFinding(2, "eraser")]
    mended, named = carries_seen(_masked_demo(tmp_path / "a", [10] * 60), hands, objects)
    assert [h.action for h in mended] == ["press"]
    assert [(o.action_index, o.object) for o in named] == [(0, "eraser")]
    carried = _masked_demo(tmp_path / "b", [10] * 20 + [50] * 40)
    assert carries_seen(carried, hands, objects) == (hands, objects)


def _degraded(tracks, seed):
    """The tracks as a real tracker spoils them: jitter, one hand reported on both sides, tips
    that jump for two frames (hidden behind the object), dropouts of up to a fifth of a second."""
    import dataclasses

    import numpy as np

    rng = np.random.default_rng(seed)
    n = tracks.n_frames
    points = tracks.points + rng.normal(0.0, 1.5, tracks.points.shape)
    for _ in range(6):
        k, h = rng.integers(0, n - 6), rng.integers(2)
        points[k : k + 4, 1 - h] = points[k : k + 4, h] + 2.0
    for _ in range(6):
        k, h = rng.integers(0, n - 3), rng.integers(2)
        points[k : k + 2, h, 0] += 0.12 * tracks.width
    for _ in range(6):
        k, h = rng.integers(0, n - 10), rng.integers(2)
        points[k : k + rng.integers(3, 7), h] = np.nan
    seen = np.isfinite(points).reshape(n, 2, 4).all(axis=2)
    points[~seen] = np.nan
    return dataclasses.replace(
        tracks,
        points=points,
        confidence=np.where(seen, 0.8, np.nan),
        interpolated=np.zeros((n, 2), dtype=bool),
        hand_size=np.where(seen, tracks.hand_size, np.nan),
    )


@pytest.mark.parametrize("task", _TASKS)
def test_plan_holds_on_tracks_spoilt_as_a_real_tracker_does(demos, task):
    import dataclasses

    truth = load_plan(demos[task] / "plan.json")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        demo = load_demo(demos[task])
    with demo:
        for seed in range(3):
            spoilt = dataclasses.replace(demo, hands=_degraded(demo.hands, seed))
            score = score_plans(BuiltinReasoner().analyze(spoilt).plan, truth, get_task(task).aliases)
            assert score.accuracy == 1, f"seed {seed}:\n" + "\n".join(score.diff_lines())


def test_plan_from_mediapipe_tracks_of_a_rendered_demo(tmp_path):
    """A real MediaPipe run (tests/data/mediapipe-tracks/README.md): the striking hand is only ever
    seen as the other hand reported twice; the beat and its hand still come out right."""
    import dataclasses
    from pathlib import Path

    from chain_of_modality.hands import load_hands_json

    path = generate_demo("play_drum", tmp_path / "drum", seed=102, options=SynthOptions(tracks="simulated"))
    tracks = load_hands_json(
        Path(__file__).parent / "data" / "mediapipe-tracks" / "play_drum-0102.hands.json"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        demo = load_demo(path)
    with demo:
        plan = BuiltinReasoner().analyze(dataclasses.replace(demo, hands=tracks)).plan
    score = score_plans(plan, load_plan(path / "plan.json"), get_task("play_drum").aliases)
    assert score.accuracy == 1, "\n".join(score.diff_lines())
