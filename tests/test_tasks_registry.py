"""Conformance of every registered task: variation, scene, plan, performance, force profile."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import json

import mujoco
import numpy as np
import pytest

from chain_of_modality.errors import UnknownTaskError
from chain_of_modality.plan.skills import ARMS
from chain_of_modality.signals.events import detect_force_events, tier_of
from chain_of_modality.signals.force import ForceSignal
from chain_of_modality.sim.performance import FORCE_RATE, contractions, force_event_count
from chain_of_modality.sim.scene import table_spec
from chain_of_modality.tasks import TASKS, VariationError, get_task, task_names

NAMES = sorted(TASKS)
SEEDS = (0, 1, 2)
_FRAME_RATE = 30.0


def _sample(name: str, seed: int):
    task = get_task(name)
    rng = np.random.default_rng(seed)
    variation = task.variation(rng)
    return task, variation, task.perform(variation, rng)


def test_registry_is_keyed_by_module_name() -> None:
    for name, task in TASKS.items():
        assert name == task.name
        assert task.perform.__module__ == f"chain_of_modality.tasks.{name}"
    assert "open_bottle" in task_names("robot")
    assert set(task_names()) == set(TASKS)


def test_unknown_task_suggests_the_closest_name() -> None:
    with pytest.raises(UnknownTaskError, match=r"unknown task 'open_botle'; did you mean 'open_bottle'\?"):
        get_task("open_botle")


@pytest.mark.parametrize("name", NAMES)
def test_variation_is_reproducible_and_round_trips_through_json(name: str) -> None:
    task = get_task(name)
    first = task.variation(np.random.default_rng(7))
    assert task.variation(np.random.default_rng(7)) == first
    assert any(task.variation(np.random.default_rng(seed)) != first for seed in range(8, 12))
    document = json.loads(json.dumps(first.to_json()))
    assert task.variation_from_json(document) == first


@pytest.mark.parametrize("name", NAMES)
def test_every_seed_gives_a_scene_with_objects_apart(name: str) -> None:
    task = get_task(name)
    for seed in range(40):
        variation = task.variation(np.random.default_rng(seed))
        spec = table_spec()
        task.add_objects(spec, variation)
        distractors = [(d.x, d.y) for d in getattr(variation, "distractors", ())]
        for i, a in enumerate(distractors):
            assert all(np.hypot(a[0] - b[0], a[1] - b[1]) > 0.05 for b in distractors[i + 1 :])


@pytest.mark.parametrize("name", NAMES)
def test_unknown_override_names_the_valid_ones(name: str) -> None:
    task = get_task(name)
    valid = ", ".join(sorted(o.name for o in task.overrides))
    with pytest.raises(VariationError, match=f"has no override 'colour'; valid overrides: {valid}"):
        task.variation(np.random.default_rng(0), colour="red")


@pytest.mark.parametrize("name", NAMES)
def test_scene_has_named_objects_and_steps_cleanly(name: str) -> None:
    task = get_task(name)
    spec = table_spec()
    base_bodies = len(spec.bodies)
    task.add_objects(spec, task.variation(np.random.default_rng(3)))
    model = spec.compile()
    for body in range(base_bodies, model.nbody):
        assert model.body(body).name, f"unnamed body {body}"
    for geom in range(model.ngeom):
        assert model.geom(geom).name, (
            f"unnamed geom {geom} of body {model.body(model.geom_bodyid[geom]).name}"
        )
    for joint in range(model.njnt):
        assert model.joint(joint).name
    for step in task.ground_truth_plan(task.variation(np.random.default_rng(3))).steps:
        for name in (step.object, step.target):
            if name is not None:
                assert name in task.objects and model.body(name).id > 0
    data = mujoco.MjData(model)
    for _ in range(int(0.2 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.isfinite(data.qpos).all()
    assert not any(w.number for w in data.warning), [w.number for w in data.warning]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", NAMES)
def test_performance_follows_the_ground_truth_plan(name: str, seed: int) -> None:
    task, variation, performance = _sample(name, seed)
    truth = task.ground_truth_plan(variation)
    strip = [s.model_copy(update={"start": None, "end": None}) for s in performance.plan.steps]
    assert strip == list(truth.steps)
    for step in performance.plan.steps:
        assert 0 < step.start < step.end <= performance.duration
    for arm in ARMS:
        starts = [s.start for s in performance.plan.steps if s.arm == arm]
        assert starts == sorted(starts)
    assert performance.force.shape == (int(round(performance.duration * FORCE_RATE)) + 1, 2)
    assert performance.force.min() >= 0 and performance.force.max() <= 100
    assert all(0 <= sound.time <= performance.duration for sound in performance.sounds)
    assert all(0 <= sound.loudness <= 1 for sound in performance.sounds)
    for side in ARMS:
        keys = performance.hands[side]
        assert np.all(np.diff(keys.times) > 0)
        assert keys.times[-1] <= performance.duration


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", NAMES)
def test_effort_shows_each_contraction_of_the_armband_arm_in_its_tier(name: str, seed: int) -> None:
    """The force-event detector, run on the armband arm's effort, finds the plan's contractions."""
    _, _, performance = _sample(name, seed)
    arm = performance.armband
    frames = np.arange(0.0, performance.duration, 1.0 / _FRAME_RATE)
    values = np.interp(frames, performance.force_times, performance.force[:, ARMS.index(arm)]) / 100.0
    events = detect_force_events(ForceSignal(values=values, fps=_FRAME_RATE, kind="emg"))
    expected = [c for c in contractions(performance.plan) if c.arm == arm]
    assert len(events) == len(expected) == force_event_count(performance.plan, arm)
    for event, contraction in zip(events, expected, strict=True):
        steps = [performance.plan.steps[i] for i in contraction.steps]
        forces = [s.force for s in steps if s.force is not None]
        assert event.tier == tier_of(max(forces) / 100.0)
        assert event.start < steps[-1].end and event.end > steps[0].start
