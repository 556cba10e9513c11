"""Prompt tokens per minute of demonstration, and per 10 s demo, for each strategy and modality set.

Renders synthetic demonstrations (or takes a demo folder), builds every request each analysis
setting would send (``reasoning.preview``: stand-in replies of realistic length, no model), and
prints the estimated prompt tokens summed over the requests, per minute of the demo, for the
OpenAI, Gemini and Anthropic tokenizers. A multi-request strategy pays its system message and the
analyses so far in every request, so its sum is over what is sent, not over what is new; and
every prompt carries the same example demonstration, so the figure per minute falls as demos get
longer. The second table splits that: a fixed cost per demo and a cost per minute of it, fitted
on two demos of the task (1 and 5 twists of open_bottle, or the ``--short``/``--long`` overrides),
and what a demo of ``--seconds`` (10 s) costs.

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
FIT_SETTINGS = tuple(STRATEGIES) + ("com --chain single",)
"""The settings of the fixed + per-minute table (the strategies a user picks between)."""


def measure(demo_path: Path, settings: dict[str, AnalysisConfig]) -> tuple[float, dict[str, list[int]]]:
    """The demo's duration [s] and, per setting, its request count and tokens for each provider."""
    with load_demo(demo_path) as demo:
        figures = {}
        for name, config in settings.items():
            previews = [preview(demo, config, provider=provider) for provider in PROVIDERS]
            figures[name] = [len(previews[0].requests), *(p.prompt_tokens for p in previews)]
        return demo.duration, figures


def report(demo_path: Path) -> None:
    """The per-minute table of one demo."""
    seconds, figures = measure(demo_path, SETTINGS)
    print(f"demo: {demo_path.name}, {seconds:.1f} s")
    header = f"{'setting':28s} {'requests':>8s} {'openai tok':>10s} " + " ".join(
        f"{p + ' tok/min':>16s}" for p in PROVIDERS
    )
    print(header)
    print("-" * len(header))
    for name, (requests, *tokens) in figures.items():
        per_minute = " ".join(f"{count / (seconds / 60):16,.0f}" for count in tokens)
        print(f"{name:28s} {requests:8d} {tokens[0]:10,d} {per_minute}")
    print("(every prompt carries the same example demonstration: tokens per minute fall with length)")


def fit_report(short: Path, long: Path, seconds: float) -> None:
    """Fixed tokens per demo, tokens per demo-minute, and a demo of ``seconds``, from two demos."""
    settings = {name: SETTINGS[name] for name in FIT_SETTINGS}
    (t0, low), (t1, high) = measure(short, settings), measure(long, settings)
    print(f"\nfit over two demos: {t0:.1f} s and {t1:.1f} s (openai tokenizer; others within ~15 %)")
    demo = f"{seconds:g} s demo"
    header = f"{'setting':28s} {'requests':>8s} {'fixed tok':>10s} {'tok/demo-min':>13s} {demo:>12s}"
    print(header)
    print("-" * len(header))
    for name in settings:
        slope = (high[name][1] - low[name][1]) / ((t1 - t0) / 60)
        fixed = low[name][1] - slope * t0 / 60
        total = fixed + slope * seconds / 60
        print(f"{name:28s} {low[name][0]:8d} {fixed:10,.0f} {slope:13,.0f} {total:12,.0f}")


def main() -> None:
    """Print the tables for a demo folder, or for synthetic demos of ``--task``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="open_bottle", help="task of the synthetic demo")
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic demo")
    parser.add_argument("--demo", type=Path, help="a demo folder to measure instead (needs hands.json)")
    parser.add_argument("--seconds", type=float, default=10.0, help="demo length of the per-demo figure [s]")
    args = parser.parse_args()
    warnings.simplefilter("ignore", UserWarning)  # malformed synthetic EMG lines, as a real armband writes
    if args.demo is not None:
        report(args.demo)
        return
    from chain_of_modality.synth.generate import SynthOptions, generate_demo

    with tempfile.TemporaryDirectory(prefix="com-tokens-") as folder:
        report(generate_demo(args.task, Path(folder) / f"{args.task}-{args.seed}", seed=args.seed))
        if args.task == "open_bottle":
            short, long = (
                generate_demo(
                    "open_bottle",
                    Path(folder) / f"twists-{twists}",
                    seed=args.seed,
                    options=SynthOptions(overrides={"twists": twists}),
                )
                for twists in (1, 5)
            )
            fit_report(short, long, args.seconds)


if __name__ == "__main__":
    main()
