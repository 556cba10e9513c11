"""Render the prompts' example demonstration and bundle what prompts need into ``reasoning/example/``.

The example is a synthetic demonstration of the task-irrelevant ``example_apple_can`` task (press an
apple, grasp and turn a can, let go, press the can). The same performance is sensed twice, by an
armband (EMG) and by a microphone, so that an audio demo is shown an audio example. The expected
findings come from the ground truth (``plan.json`` with time spans, and the contractions each
sensor registers); the detected force events give their spans and peaks, so the expected analysis
says what the bundled signal shows. A seed is used only if the detected events match the ground
truth (count and tiers) for both sensors, and the on-screen turn of the grip has the sign of the
plan's twist direction; otherwise the next seed is tried.

Usage::

    MUJOCO_GL=egl .venv/bin/python scripts/make_prompt_example.py [--first-seed N]

Then review the change of ``src/chain_of_modality/reasoning/example/`` and of the golden prompts
(``scripts/make_golden_prompts.py``), which show the example's expected analyses.
"""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # render headless

import argparse
import tempfile
from pathlib import Path

import numpy as np

from chain_of_modality.demo import MultimodalDemo, load_demo
from chain_of_modality.hands.features import hand_motion
from chain_of_modality.plan.schema import TaskPlan, load_plan
from chain_of_modality.reasoning.encode import encode_jpeg
from chain_of_modality.reasoning.example import (
    EXAMPLE_TASK,
    ExampleDemo,
    ExampleFrames,
    findings_from_plan,
    write_example,
)
from chain_of_modality.signals.events import detect_force_events
from chain_of_modality.sim.performance import contractions
from chain_of_modality.synth import GENERATOR_VERSION
from chain_of_modality.synth.generate import SynthOptions, generate_demo

OUT = Path(__file__).resolve().parent.parent / "src" / "chain_of_modality" / "reasoning" / "example"
SIZE = (320, 240)  # [px]: small frames; the example shows the form, the objects stay recognisable
FRAMES_FPS = 2.0  # bundled frames a second: K example frames are picked among them
JPEG_QUALITY = 70
SEEDS_TRIED = 40
MAX_BUNDLE_BYTES = 300_000


def render(seed: int, folder: Path) -> ExampleDemo:
    """Render the example with ``seed`` under ``folder`` and derive its bundle.

    Raises:
        ValueError: the rendering does not read as its ground truth (see the module docstring).
    """
    demos, forces, findings = {}, {}, {}
    for kind in (
        "emg",
        "audio",
    ):  # the EMG one first: it fails more often, and the audio one is not needed then
        path = generate_demo(
            EXAMPLE_TASK,
            folder / kind,
            seed=seed,
            options=SynthOptions(size=SIZE, force_modality=kind, tracks="simulated"),
        )
        demo = demos[kind] = load_demo(path)
        plan = load_plan(path / "plan.json")  # ground truth: this script may read it, reasoning never
        armband = demos["emg"].manifest.armband
        sensed = [c.steps for c in contractions(plan) if (c.arm == armband if kind == "emg" else c.audible)]
        forces[kind] = demo.force()
        try:
            findings[kind] = findings_from_plan(
                plan,
                detect_force_events(forces[kind]),
                sensed,
                force_kind=kind,
                armband=armband,
                tracks=demo.hands,
            )
        except ValueError as error:
            raise ValueError(f"{kind}: {error}") from None
        if kind == "emg":
            _check_twists(demo, plan)
    emg, audio = demos["emg"], demos["audio"]
    if load_plan(audio.path / "plan.json") != plan or not np.array_equal(
        emg.hands.points, audio.hands.points, equal_nan=True
    ):
        raise ValueError("the EMG and audio renderings of one seed differ in plan or hand tracks")
    times = np.arange(0.0, emg.duration, 1.0 / FRAMES_FPS)
    files = tuple(encode_jpeg(image, SIZE, JPEG_QUALITY) for _, image in emg.video.sample(times=times))
    provenance = {
        "task": EXAMPLE_TASK,
        "seed": seed,
        "generator_version": GENERATOR_VERSION,
        "size": list(SIZE),
        "noise": SynthOptions().noise,
        "made_by": "scripts/make_prompt_example.py",
    }
    return ExampleDemo(
        provenance=provenance,
        duration=emg.duration,
        fps=emg.fps,
        armband=emg.manifest.armband,
        force=forces,
        tracks=emg.hands,
        frames=ExampleFrames(FRAMES_FPS, SIZE, files),
        findings=findings,
        plan=plan,
    )


def _check_twists(demo: MultimodalDemo, plan: TaskPlan) -> None:
    """Each twist turns the grip on screen the way its direction says (counterclockwise: positive)."""
    for step in plan.steps:
        if step.skill != "Twist":
            continue
        turn = hand_motion(demo.hands, step.arm).rotation_between(step.start, step.end)
        if np.isnan(turn) or (turn > 0) != (step.direction == "counterclockwise"):
            raise ValueError(f"the {step.direction} twist turns the grip {turn:+.0f} degrees on screen")


def main() -> None:
    """Try seeds until one renders as its ground truth, and write its bundle."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first-seed", type=int, default=0, help="first seed to try")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="com-example-") as spool:
        for seed in range(args.first_seed, args.first_seed + SEEDS_TRIED):
            try:
                example = render(seed, Path(spool) / str(seed))
            except ValueError as error:
                print(f"seed {seed}: not used: {error}")
                continue
            write_example(example, OUT)
            size = sum(path.stat().st_size for path in OUT.rglob("*") if path.is_file())
            print(f"seed {seed}: written to {OUT} ({size / 1000:.0f} kB, {example.frames.n_frames} frames)")
            if size > MAX_BUNDLE_BYTES:
                raise SystemExit(f"the bundle is {size} bytes, over {MAX_BUNDLE_BYTES}: shrink the frames")
            return
    raise SystemExit(f"no seed from {args.first_seed} on renders as its ground truth")


if __name__ == "__main__":
    main()
