"""Prompt tokens per minute of demonstration, for each strategy, modality set and provider.

Renders one synthetic demonstration (or takes a demo folder), builds every request each analysis
setting would send (``reasoning.preview``: stand-in replies of realistic length, no model), and
prints the estimated prompt tokens summed over the requests, per minute of the demo, for the
OpenAI, Gemini and Anthropic tokenizers. A multi-request strategy pays its conversation again in
every request, so its sum is over what is sent, not over what is new; and every prompt carries the
same example demonstration, so the figure per minute falls as demos get longer.

    MUJOCO_GL=egl .venv/bin/python benchmarks/prompt_tokens.py [--task open_bottle] [--seed 0] [--demo DIR]
"""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import tempfile
import warnings
from pathlib import Path

from chain_of_modality.demo import load_demo
from chain_of_modality.reasoning import STRATEGIES, AnalysisConfig, preview

PROVIDERS = ("openai", "gemini", "anthropic")
SETTINGS: dict[str, AnalysisConfig] = {
    **{strategy: AnalysisConfig(strategy=strategy) for strategy in STRATEGIES},
    "com --chain single": AnalysisConfig(chain="single"),
    "com --hints": AnalysisConfig(hints=True),
    "com --modalities no-image": AnalysisConfig(modalities=("force", "hand")),
    "com --modalities no-hand": AnalysisConfig(modalities=("force", "image")),
    "com --modalities image": AnalysisConfig(modalities=("image",)),
    "com --frames 16": AnalysisConfig(frames=16),
    "com --signal-rate 5": AnalysisConfig(signal_rate_hz=5.0),
}


def report(demo_path: Path) -> None:
    with load_demo(demo_path) as demo:
        minutes = demo.duration / 60
        print(f"demo: {demo_path.name}, {demo.duration:.1f} s, {demo.manifest.width}x{demo.manifest.height}")
        header = f"{'setting':28s} {'requests':>8s} {'openai tok':>10s} " + " ".join(
            f"{p + ' tok/min':>16s}" for p in PROVIDERS
        )
        print(header)
        print("-" * len(header))
        for name, config in SETTINGS.items():
            previews = [preview(demo, config, provider=provider) for provider in PROVIDERS]
            per_minute = " ".join(f"{p.prompt_tokens / minutes:16,.0f}" for p in previews)
            print(f"{name:28s} {len(previews[0].requests):8d} {previews[0].prompt_tokens:10,d} {per_minute}")
        print("(every prompt carries the same example demonstration: tokens per minute fall with length)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="open_bottle", help="task of the synthetic demo")
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic demo")
    parser.add_argument("--demo", type=Path, help="a demo folder to measure instead (needs hands.json)")
    args = parser.parse_args()
    warnings.simplefilter("ignore", UserWarning)  # malformed synthetic EMG lines, as a real armband writes
    if args.demo is not None:
        report(args.demo)
        return
    from chain_of_modality.synth.generate import generate_demo

    with tempfile.TemporaryDirectory(prefix="com-tokens-") as folder:
        report(generate_demo(args.task, Path(folder) / f"{args.task}-{args.seed}", seed=args.seed))


if __name__ == "__main__":
    main()
