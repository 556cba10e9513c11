"""Force-event detection against the labels of Myo armband recordings (myo-readings-dataset layout).

Each file holds 8 EMG channels and a label column (0 = rest, gesture number otherwise, alternating
every 5 s); the label's 0 -> gesture changes are the true onsets. Prints, per file, the contractions
found against the labelled ones and the onset error (people react a few hundred ms late, so the
error is reported, not corrected). Point it at any folder of such recordings, e.g. unseen sessions:

    .venv/bin/python benchmarks/emg_events.py [FOLDER] [--fps 30] [--gestures 7]
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from chain_of_modality.demo.emg import read_emg_csv
from chain_of_modality.signals import detect_force_events, emg_force

DEFAULT_FOLDER = Path(__file__).resolve().parents[1] / "tests" / "data" / "myo-emg"
MYO_RATE = 200.0
CHANNELS = 8


def labels_of(path: Path) -> np.ndarray:
    """The label column (the 9th field) of a Myo file, one value per well-formed line."""
    labels = []
    for line in path.read_text().splitlines():
        fields = line.split(",")
        if len(fields) == CHANNELS + 1 and all(f.strip().lstrip("-").isdigit() for f in fields):
            labels.append(int(fields[-1]))
    return np.array(labels)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", type=Path, default=DEFAULT_FOLDER)
    parser.add_argument("--fps", type=float, default=30.0, help="frame rate of the force signal [Hz]")
    parser.add_argument("--gestures", default="1,2,3,4,5,6,7", help="gesture files to score, e.g. 7 (fist)")
    args = parser.parse_args()
    wanted = {f"{g}.txt" for g in args.gestures.split(",")}

    rows, errors, exact = [], [], 0
    for path in sorted(args.folder.rglob("*.txt")):
        if path.name not in wanted:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            emg = read_emg_csv(path, channels=CHANNELS, rate=MYO_RATE)
        labels = labels_of(path)
        truth = (np.flatnonzero((labels[:-1] == 0) & (labels[1:] > 0)) + 1) / MYO_RATE
        events = detect_force_events(emg_force(emg.samples, emg.rate, args.fps))
        starts = np.array([e.start for e in events])
        error = (
            np.array([starts[np.argmin(np.abs(starts - t))] - t for t in truth])
            if len(starts)
            else np.array([])
        )
        exact += len(events) == len(truth)
        errors.extend(error)
        rows.append((path.relative_to(args.folder), len(events), len(truth), error))

    print(f"{'file':<40}{'found':>7}{'true':>6}{'median onset error':>21}")
    for name, found, true, error in rows:
        median = f"{np.median(error):+.2f} s" if len(error) else "-"
        print(f"{str(name):<40}{found:>7}{true:>6}{median:>21}{'' if found == true else '   <-'}")
    if rows:
        errors = np.asarray(errors)
        print(
            f"exact count in {exact}/{len(rows)} files ({exact / len(rows):.0%}); median |onset error| "
            f"{np.median(np.abs(errors)):.3f} s (signed {np.median(errors):+.3f} s, + is late)"
        )


if __name__ == "__main__":
    main()
