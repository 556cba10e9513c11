"""Synthetic demo folders: complete, loadable, reproducible, and agreeing with the force detector."""

from __future__ import annotations

import json

import numpy as np
import pytest

from chain_of_modality.demo.folder import load_demo, validate_demo
from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.plan import load_plan
from chain_of_modality.signals import audio_force, detect_force_events, emg_force
from chain_of_modality.sim.performance import force_event_count, time_scaled
from chain_of_modality.synth.emg import MYO_RATE
from chain_of_modality.synth.generate import _STREAMS, SynthOptions, generate_demo, load_synth, sense
from chain_of_modality.tasks import TASKS, get_task

SMALL = (160, 120)
FPS = 30.0
AGREEMENT_SEEDS = range(20)
# Light contractions at medium noise are sometimes lost in the rest activity, and a soft drum hit right
# after a loud one can be split in two (see the strict xfails in test_synth_emg.py and test_synth_audio.py);
# the other demos must give exactly the plan's count.
MIN_AGREEMENT = {"low": 0.9, "medium": 0.75}


@pytest.fixture(scope="module")
def bottle_demo(tmp_path_factory):
    path = tmp_path_factory.mktemp("synth") / "open_bottle-0000"
    options = SynthOptions(size=SMALL, overrides={"twists": 2}, duration_scale=0.6, tracks="simulated")
    return generate_demo("open_bottle", path, seed=7, options=options)


def test_a_synthetic_demo_is_a_complete_usable_demo_folder(bottle_demo):
    assert validate_demo(bottle_demo) == []
    names = {p.name for p in bottle_demo.iterdir()}
    assert {"demo.json", "video.mp4", "emg.csv", "hands.json", "masks", "plan.json", "synth.json"} <= names
    assert "hands_true.json" in names
    manifest = json.loads((bottle_demo / "demo.json").read_text())
    assert "task" not in manifest and "open_bottle" not in json.dumps(manifest)
    assert manifest["force_source"] == "emg" and manifest["emg"]["scale"] > 0
    with load_demo(bottle_demo) as demo:
        assert (demo.manifest.width, demo.manifest.height) == SMALL
        assert demo.audio is not None and demo.audio.source.endswith("video.mp4")  # sound muxed in the video
        assert demo.hands is not None and demo.hands.n_frames == demo.n_frames
        assert {"bottle", "cap"} <= set(demo.masks.names)
        last_twist = max(step.end for step in load_plan(bottle_demo / "plan.json").steps)
        assert last_twist < demo.duration
    synth = load_synth(bottle_demo / "synth.json")
    assert synth.task == "open_bottle" and synth.seed == 7 and synth.variation["twists"] == 2
    assert synth.tracks == "simulated"
    assert get_task(synth.task).variation_from_json(synth.variation).twists == 2


def test_the_ground_truth_plan_repeats_the_twist_cycle(bottle_demo):
    plan = load_plan(bottle_demo / "plan.json")
    twists = [s for s in plan.steps if s.skill == "Twist" and s.direction == "counterclockwise"]
    assert len(twists) == 2
    assert all(s.start is not None and s.end >= s.start for s in plan.steps)
    assert [s.start for s in plan.steps] == sorted(s.start for s in plan.steps)


def test_equal_seeds_give_equal_demos_and_other_seeds_differ(bottle_demo, tmp_path):
    options = SynthOptions(size=SMALL, overrides={"twists": 2}, duration_scale=0.6, tracks="simulated")
    again = generate_demo("open_bottle", tmp_path / "again", seed=7, options=options)
    for name in ("hands.json", "plan.json", "emg.csv"):
        assert (again / name).read_bytes() == (bottle_demo / name).read_bytes(), name
    other = generate_demo("open_bottle", tmp_path / "other", seed=8, options=options)
    assert (other / "emg.csv").read_bytes() != (bottle_demo / "emg.csv").read_bytes()


def test_audio_demos_take_their_force_from_the_sound_track(tmp_path):
    options = SynthOptions(size=SMALL, overrides={"beat": "LSL"}, tracks="simulated")
    path = generate_demo("play_drum", tmp_path / "drum", seed=1, options=options)
    with load_demo(path) as demo:
        assert demo.manifest.force_source == "audio" and demo.emg is None
        events = detect_force_events(demo.force())
    assert [e.tier for e in events] == ["firm", "light", "firm"]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(noise="loud"), "noise"),
        (dict(fps=25.0), "fps"),
        (dict(duration_scale=10.0), "duration scale"),
        (dict(tracks="hamer"), "tracks must be 'mediapipe' or 'simulated'"),
    ],
)
def test_bad_options_are_refused_with_a_reason(options, message):
    with pytest.raises(ChainOfModalityError, match=message):
        SynthOptions(**options)


def test_an_override_of_another_task_is_refused(tmp_path):
    with pytest.raises(ChainOfModalityError, match="twists"):
        generate_demo("play_drum", tmp_path / "x", seed=0, options=SynthOptions(overrides={"twists": 3}))


def test_time_scaling_stretches_every_time_and_keeps_the_plan():
    task = get_task("press_cube")
    rng = np.random.default_rng(3)
    performance = task.perform(task.variation(rng), rng)
    slow = time_scaled(performance, 1.5)
    assert slow.duration == pytest.approx(1.5 * performance.duration)
    assert [s.skill for s in slow.plan.steps] == [s.skill for s in performance.plan.steps]
    for fast, stretched in zip(performance.plan.steps, slow.plan.steps, strict=True):
        assert stretched.start == pytest.approx(1.5 * fast.start)
        assert stretched.force == fast.force
    assert slow.force[:, 1].max() == pytest.approx(performance.force[:, 1].max(), rel=0.02)
    assert [round(s.time / 1.5, 6) for s in slow.sounds] == [round(s.time, 6) for s in performance.sounds]


def _detected_and_expected(task_name: str, seed: int, noise: str) -> tuple[int, int]:
    """Force events the detector finds in a performance's sensor recording, and the plan's count."""
    task = get_task(task_name)
    streams = dict(zip(_STREAMS, np.random.default_rng(seed).spawn(len(_STREAMS)), strict=True))
    performance = task.perform(task.variation(streams["variation"]), streams["performance"])
    sensors = sense(performance, streams["emg"], streams["audio"], noise)
    if task.force_modality == "emg":
        signal = emg_force(sensors.emg, MYO_RATE, FPS, scale=sensors.emg_scale)
        expected = force_event_count(performance.plan, performance.armband)
    else:
        signal = audio_force(sensors.audio, 16_000, FPS)
        expected = force_event_count(performance.plan)
    return len(detect_force_events(signal)), expected


@pytest.mark.parametrize("noise", ["low", "medium"])
@pytest.mark.parametrize("task_name", sorted(TASKS))
def test_the_detector_counts_the_plans_force_steps(task_name, noise):
    results = [_detected_and_expected(task_name, seed, noise) for seed in AGREEMENT_SEEDS]
    exact = sum(found == expected for found, expected in results)
    assert exact >= MIN_AGREEMENT[noise] * len(results), results


@pytest.mark.parametrize("noise", ["low", "medium", "high"])
def test_every_task_is_sensed_at_every_noise_level(noise):
    for task_name in sorted(TASKS):
        task = get_task(task_name)
        streams = dict(zip(_STREAMS, np.random.default_rng(0).spawn(len(_STREAMS)), strict=True))
        performance = task.perform(task.variation(streams["variation"]), streams["performance"])
        sensors = sense(performance, streams["emg"], streams["audio"], noise)
        n = int(round(performance.duration * MYO_RATE)) + 1
        assert sensors.emg.shape == (n, 8) and np.abs(sensors.emg).max() <= 128
        assert sensors.emg_scale > 0 and len(sensors.emg_lines) == n
        assert np.isfinite(sensors.audio).all() and np.abs(sensors.audio).max() <= 1.0


def test_a_noisy_demo_is_still_a_usable_demo(tmp_path):
    options = SynthOptions(size=SMALL, noise="high", duration_scale=0.5, tracks="simulated")
    path = generate_demo("press_cube", tmp_path / "noisy", seed=2, options=options)
    assert validate_demo(path) == []
