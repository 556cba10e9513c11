"""Rewrite the golden prompts: every request of each analysis setting on one fixed demo, as text.

``tests/golden/prompts/configs.json`` names the settings (strategy, modalities, hints, ...); for
each, ``<name>.txt`` holds the requests :func:`chain_of_modality.reasoning.preview` builds for the
fixed demo in ``tests/golden/prompts/demo/``, rendered by
:func:`chain_of_modality.reasoning.render_requests` (images as placeholders with their SHA-256).
``tests/test_reasoning_golden.py`` compares them exactly.

Usage::

    .venv/bin/python scripts/make_golden_prompts.py          # after an intended change of the prompts
    .venv/bin/python scripts/make_golden_prompts.py --demo   # also re-render the fixed demo (MuJoCo)

then read the diff of the ``.txt`` files before committing them.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

GOLDEN = Path(__file__).resolve().parent.parent / "tests" / "golden" / "prompts"
DEMO = GOLDEN / "demo"
CONFIGS = GOLDEN / "configs.json"
# The fixed demo: a short synthetic opening of a bottle (four twists), small frames; only the files
# a user's recording has are kept (no masks, no plan.json, no synth.json).
DEMO_TASK, DEMO_SEED, DEMO_SIZE, DEMO_DURATION_SCALE = "open_bottle", 1, (256, 192), 0.5
DEMO_FILES = ("demo.json", "video.mp4", "emg.csv", "hands.json")


def render_demo() -> None:
    """Render the fixed demo into ``DEMO`` (replacing it)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from chain_of_modality.synth.generate import SynthOptions, generate_demo

    # Simulated tracks: the golden prompts must not move with the MediaPipe version.
    options = SynthOptions(size=DEMO_SIZE, duration_scale=DEMO_DURATION_SCALE, tracks="simulated")
    with tempfile.TemporaryDirectory(prefix="com-golden-") as spool:
        rendered = generate_demo(DEMO_TASK, Path(spool) / "demo", seed=DEMO_SEED, options=options)
        shutil.rmtree(DEMO, ignore_errors=True)
        DEMO.mkdir(parents=True)
        for name in DEMO_FILES:
            shutil.copy2(rendered / name, DEMO / name)


def write_prompts() -> None:
    """Write ``<name>.txt`` for every setting of ``configs.json``."""
    from chain_of_modality.demo import load_demo
    from chain_of_modality.reasoning import AnalysisConfig, preview, render_requests

    configs = json.loads(CONFIGS.read_text(encoding="utf-8"))
    with load_demo(DEMO) as demo:
        for name, settings in configs.items():
            text = render_requests(preview(demo, AnalysisConfig(**settings)).requests)
            (GOLDEN / f"{name}.txt").write_text(text, encoding="utf-8")
            print(f"{name}.txt: {len(text)} characters")


def main() -> None:
    """Regenerate the golden prompts (and, with ``--demo``, the fixed demo first)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demo", action="store_true", help="re-render the fixed demo first")
    if parser.parse_args().demo or not DEMO.exists():
        render_demo()
    write_prompts()


if __name__ == "__main__":
    main()
