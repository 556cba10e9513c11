"""Force-event detection against the labels of Myo armband recordings (myo-readings-dataset layout).

Each file holds 8 EMG channels and a label column (0 = rest, gesture number otherwise, alternating
every 5 s; file 0.txt is rest only); the label's 0 -> gesture changes are the true onsets. Prints,
for the development sessions and for the held-aside ones apart, per gesture: the files whose
contractions are counted exactly, the median onset error (people react a few hundred ms late, so the
error is reported, not corrected) and, for the rest files, how many show any event. ``--files``
lists every file; ``--prior`` fits the uncalibrated full scale (the median fist plateau) on the
development sessions. Point it at any folder of such recordings, e.g. unseen sessions:

    .venv/bin/python benchmarks/emg_events.py [FOLDER] [--held-aside 12345-2,44444-1] [--fps 30]
"""

from __future__ import annotations

import argparse
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from chain_of_modality.demo.emg import read_emg_csv
from chain_of_modality.signals import detect_force_events, emg_force
from chain_of_modality.signals.emg import emg_activation, plateau_level

DEFAULT_FOLDER = Path(__file__).resolve().parents[1] / "tests" / "data" / "myo-emg"
MYO_RATE = 200.0
CHANNELS = 8
GESTURES = {
    0: "rest",
    1: "flexion",
    2: "extension",
    3: "radial deviation",
    4: "ulnar deviation",
    5: "pronation",
    6: "supination",
    7: "fist",
}
# The development/held-aside split of the shared data: one right-hand session of the participant
# seen twice and the only left-hand one are kept aside.
HELD_ASIDE = "12345-2,44444-1"


@dataclass(frozen=True)
class FileScore:
    """Detection against one file's labels."""

    path: Path
    session: str
    gesture: int
    found: int
    true: int
    errors: np.ndarray


def labels_of(path: Path) -> np.ndarray:
    """The label column (the 9th field) of a Myo file, one value per well-formed line."""
    labels = []
    for line in path.read_text().splitlines():
        fields = line.split(",")
        if len(fields) == CHANNELS + 1 and all(f.strip().lstrip("-").isdigit() for f in fields):
            labels.append(int(fields[-1]))
    return np.array(labels)


def true_onsets(path: Path) -> np.ndarray:
    """Times [s] where the label changes from rest to the gesture."""
    labels = labels_of(path)
    return (np.flatnonzero((labels[:-1] == 0) & (labels[1:] > 0)) + 1) / MYO_RATE


def read_myo(path: Path) -> np.ndarray:
    """(n, 8) raw EMG of a Myo file (malformed lines interpolated over, silently)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_emg_csv(path, channels=CHANNELS, rate=MYO_RATE).samples


def score_file(path: Path, fps: float) -> FileScore:
    """Contractions found in ``path`` against its labels."""
    truth = true_onsets(path)
    events = detect_force_events(emg_force(read_myo(path), MYO_RATE, fps))
    starts = np.array([e.start for e in events])
    errors = np.array([starts[np.argmin(np.abs(starts - t))] - t for t in truth]) if len(starts) else []
    return FileScore(path, path.parent.name, int(path.stem), len(events), len(truth), np.asarray(errors))


def fist_plateaus(paths: list[Path]) -> list[float]:
    """The held level [noise floors] of each labelled fist (5 s from its onset) in ``paths``."""
    levels = []
    for path in paths:
        activation = emg_activation(read_myo(path), MYO_RATE)
        for onset in true_onsets(path):
            a = int(onset * MYO_RATE)
            levels.append(plateau_level(activation[a : a + int(5 * MYO_RATE)], MYO_RATE))
    return levels


def print_group(name: str, scores: list[FileScore]) -> None:
    """Per-gesture figures of one group of sessions."""
    sessions = sorted({s.session for s in scores})
    print(f"\n{name}: sessions {', '.join(sessions)}")
    print(f"{'gesture':<20}{'files':>6}{'exact count':>13}{'median |onset error|':>23}{'with events':>13}")
    for gesture, label in GESTURES.items():
        group = [s for s in scores if s.gesture == gesture]
        if not group:
            continue
        if gesture == 0:
            with_events = sum(s.found > 0 for s in group)
            print(f"{label:<20}{len(group):>6}{'-':>13}{'-':>23}{f'{with_events}/{len(group)}':>13}")
            continue
        exact = sum(s.found == s.true for s in group)
        errors = np.concatenate([s.errors for s in group])
        error = f"{np.median(np.abs(errors)):.3f} s" if len(errors) else "-"
        counted = f"{exact}/{len(group)} ({exact / len(group):.0%})"
        print(f"{label:<20}{len(group):>6}{counted:>13}{error:>23}")
    moving = [s for s in scores if s.gesture != 0]
    if moving:
        exact = sum(s.found == s.true for s in moving)
        errors = np.concatenate([s.errors for s in moving])
        print(
            f"{'all gestures':<20}{len(moving):>6}{f'{exact}/{len(moving)} ({exact / len(moving):.0%})':>13}"
            f"{np.median(np.abs(errors)):>21.3f} s  (signed {np.median(errors):+.3f} s, + is late)"
        )


def main() -> None:
    """Score every Myo file under the folder and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", type=Path, default=DEFAULT_FOLDER)
    parser.add_argument("--fps", type=float, default=30.0, help="frame rate of the force signal [Hz]")
    parser.add_argument("--held-aside", default=HELD_ASIDE, help="sessions kept aside, comma-separated")
    parser.add_argument("--files", action="store_true", help="list every file")
    parser.add_argument("--prior", action="store_true", help="fit the uncalibrated full scale on development")
    args = parser.parse_args()
    held_aside = set(args.held_aside.split(",")) if args.held_aside else set()
    paths = sorted(p for p in args.folder.rglob("*.txt") if p.stem.isdigit() and int(p.stem) in GESTURES)
    scores = [score_file(path, args.fps) for path in paths]
    if args.files:
        print(f"{'file':<40}{'found':>7}{'true':>6}{'median onset error':>21}")
        for s in scores:
            median = f"{np.median(s.errors):+.2f} s" if len(s.errors) else "-"
            flag = "" if s.found == s.true else "   <-"
            print(f"{str(s.path.relative_to(args.folder)):<40}{s.found:>7}{s.true:>6}{median:>21}{flag}")
    development = [s for s in scores if s.session not in held_aside]
    if development:
        print_group("development", development)
    if aside := [s for s in scores if s.session in held_aside]:
        print_group("held aside", aside)
    if args.prior:
        levels = fist_plateaus([s.path for s in development if s.gesture == 7])
        print(
            f"\nfist plateaus of development ({len(levels)}): median {np.median(levels):.1f} noise floors, "
            f"quartiles {np.percentile(levels, 25):.1f}-{np.percentile(levels, 75):.1f}, "
            f"range {min(levels):.1f}-{max(levels):.1f}"
        )


if __name__ == "__main__":
    main()
