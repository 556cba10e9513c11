"""How well MediaPipe Hands tracks the rendered demonstrator: per task, against the renderer's true tips.

For each task a few demos are synthesised (``com synth``'s code path: ``hands.json`` is MediaPipe
on the encoded video, as ``com hands`` writes it) and compared with their ``hands_true.json``:

- found: share of the frames in which a hand is visible (both tips inside the image, not both
  hidden behind an object) that a tracked hand matches it (tracked and true hands paired by
  their mean tip distance; a pair further apart than the true hand's size does not count);
- handedness: share of the found hands whose side (left/right) is the true one;
- tip error: median and 95th percentile of the thumb and middle tips of found hands with both
  tips in sight [px] (a tip behind an object can only be guessed, by any tracker).

The video does not depend on the noise level (only the sensors and the simulated tracker do),
so MediaPipe's figures are the same at every level; ``--tracks simulated --noise high`` measures
the simulated tracker instead.

    PYTHONPATH=src .venv/bin/python benchmarks/tracking.py [--tasks open_bottle,play_drum] [--demos 3]
        [--keep FOLDER [--reuse]]
"""

from __future__ import annotations

import argparse
import itertools
import os
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from chain_of_modality.hands.tracks import HANDS, HandTracks, load_hands_json  # noqa: E402
from chain_of_modality.synth.generate import (  # noqa: E402
    HANDS_TRUE_FILE,
    NOISE_LEVELS,
    TRACKERS,
    SynthOptions,
    generate_demo,
    load_synth,
)
from chain_of_modality.tasks import task_names  # noqa: E402


def compare(tracked: HandTracks, truth: HandTracks) -> dict[str, np.ndarray]:
    """Per frame and true hand: visible, found, side right; and the tip errors of found hands.

    Returns:
        ``visible``, ``found``, ``side_right``: (n, 2) bool; ``errors``: (m,) [px] tip errors of
        the found hands with both tips in sight.
    """
    n = truth.n_frames
    visible = truth.seen & (np.nan_to_num(truth.confidence) > 0)
    found = np.zeros((n, 2), dtype=bool)
    side_right = np.zeros((n, 2), dtype=bool)
    errors: list[float] = []
    for k in range(n):
        pairs = []
        for t, s in itertools.product(range(2), range(2)):
            if visible[k, t] and tracked.seen[k, s]:
                distance = np.linalg.norm(tracked.points[k, s] - truth.points[k, t], axis=-1)
                if distance.mean() <= truth.hand_size[k, t]:
                    pairs.append((distance.mean(), t, s, distance))
        used_true, used_tracked = set(), set()
        for _, t, s, distance in sorted(pairs, key=lambda pair: pair[0]):
            if t in used_true or s in used_tracked:
                continue
            used_true.add(t)
            used_tracked.add(s)
            found[k, t] = True
            side_right[k, t] = s == t
            if truth.confidence[k, t] == 1.0:
                errors.extend(distance.tolist())
    return {"visible": visible, "found": found, "side_right": side_right, "errors": np.array(errors)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(task_names()), help="comma-separated task names")
    parser.add_argument("--demos", type=int, default=3, help="demos per task (seeds SEED, SEED+1, ...)")
    parser.add_argument("--seed", type=int, default=1000, help="seed of each task's first demo")
    parser.add_argument("--tracks", choices=TRACKERS, default="mediapipe", help="tracker to measure")
    parser.add_argument("--noise", choices=NOISE_LEVELS, default="medium", help="simulated tracker's noise")
    parser.add_argument("--keep", type=Path, help="keep the demos in this folder (to look at them)")
    parser.add_argument(
        "--reuse", action="store_true", help="measure the demos already kept in --keep instead of making them"
    )
    args = parser.parse_args()

    header = f"{'task':<20}{'demo':>6}{'camera':>8}{'frames':>8}"
    header += f"{'left found':>12}{'right found':>12}{'side right':>12}{'median px':>11}{'p95 px':>8}"
    print(header)
    with tempfile.TemporaryDirectory() as spool:
        root = args.keep or Path(spool)
        for name in args.tasks.split(","):
            totals: dict[str, list[np.ndarray]] = {"visible": [], "found": [], "side_right": [], "errors": []}
            for index in range(args.demos):
                seed = args.seed + index
                options = SynthOptions(noise=args.noise, tracks=args.tracks)
                path = root / f"{name}-{seed}"
                if not (args.reuse and (path / HANDS_TRUE_FILE).is_file()):
                    generate_demo(name, path, seed=seed, options=options)
                tracked, truth = (load_hands_json(path / file) for file in ("hands.json", HANDS_TRUE_FILE))
                result = compare(tracked, truth)
                camera = load_synth(path / "synth.json").look.camera.viewpoint
                print(_row(name, str(seed), camera, result))
                for key, value in result.items():
                    totals[key].append(value)
            merged = {key: np.concatenate(values) for key, values in totals.items()}
            print(_row(name, "all", "", merged))


def _row(task: str, demo: str, camera: str, result: dict[str, np.ndarray]) -> str:
    """One table row: found per hand, side right among found, tip error median and p95."""
    visible, found = result["visible"], result["found"]
    shares = [found[:, h][visible[:, h]].mean() if visible[:, h].any() else np.nan for h in range(len(HANDS))]
    side = result["side_right"][found].mean() if found.any() else np.nan
    errors = result["errors"]
    median, p95 = (np.median(errors), np.percentile(errors, 95)) if len(errors) else (np.nan, np.nan)
    cells = "".join(f"{_share(s):>12}" for s in shares) + f"{_share(side):>12}"
    return f"{task:<20}{demo:>6}{camera:>8}{len(visible):>8}{cells}{median:>11.1f}{p95:>8.1f}"


def _share(value: float) -> str:
    """A share as a percentage, ``-`` where there was nothing to count."""
    return "-" if np.isnan(value) else f"{100 * value:.0f}%"


if __name__ == "__main__":
    main()
