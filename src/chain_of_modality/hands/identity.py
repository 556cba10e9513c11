"""Which detected hand is the left one and which the right: handedness labels plus continuity in time."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from chain_of_modality.hands.tracks import HANDS

# MediaPipe's handedness scores are overconfident: a flipped label often comes with a score of
# 0.95 or more. Scores are shrunk towards 0.5 by this factor, so a label is at most 95 % sure
# while the order of two scores (which decides between two hands of one label) is kept.
_LABEL_TRUST = 0.9
_HAND_SPEED_SPREAD = 5.0  # spread of palm speeds [hand sizes / s]: sets how far a palm plausibly moves
_UNSEEN_SIDE_SIGMAS = 4.0  # a side with no recent sighting costs like a jump of this many spreads
_DEFAULT_MEMORY_S = 0.5  # how long a side's last position still pulls detections towards it [s]


@dataclass(frozen=True)
class HandDetection:
    """One hand found in one frame, reduced to what identity needs.

    Attributes:
        palm: (2,) palm centre [px].
        size: hand size [px] (wrist to middle-finger knuckle), the unit of distance.
        right_probability: the classifier's probability that this is the person's right hand,
            already corrected for mirroring.
    """

    palm: np.ndarray
    size: float
    right_probability: float


@dataclass
class _Sighting:
    frame: int
    palm: np.ndarray
    size: float


class SideAssigner:
    """Gives each detection of a frame a side, frame after frame.

    The handedness classifier alone is not enough: it sometimes reports two hands with the
    same label (the bundled two-hands photo gets two "Left"s), or flips one hand's label
    for a frame. So every frame solves a tiny assignment problem (at most two detections
    to two sides, solved exactly by enumeration) whose cost per detection and side is a
    negative log-likelihood,

        -log P(side | label)  +  (jump / spread)^2 / 2,

    with the label probability shrunk into [0.05, 0.95], ``jump`` the palm's distance from
    that side's last sighting in hand sizes, and ``spread`` = 5 hand sizes/s times the time
    since that sighting. A side unseen for longer than ``memory_s`` costs a jump of four
    spreads. A hand that stays in view therefore keeps its side whatever the labels say
    (until it nearly overlaps the other hand, where only the labels can tell), two hands of
    one label are split by which label fits each better, and after a hand has been gone for
    a while the labels decide again. Two detections never get the same side. A tracker in video
    mode can report a third hand (a hand it tracks and the same hand found again by its palm
    detector, or a hand-like object): the two detections that fit the sides best are kept and
    the others get no side.
    """

    def __init__(self, fps: float, *, memory_s: float = _DEFAULT_MEMORY_S) -> None:
        """Start with no history.

        Args:
            fps: frame rate [Hz], to turn frame counts into time.
            memory_s: how long a last sighting is trusted [s].
        """
        self._fps = fps
        self._memory_s = memory_s
        self._last: list[_Sighting | None] = [None] * len(HANDS)

    def assign(self, frame: int, detections: Sequence[HandDetection]) -> list[int | None]:
        """Sides of this frame's detections, and remember them for the next frames.

        Args:
            frame: frame index (increasing from call to call; frames may be skipped).
            detections: the hands found in this frame (more than two: see the class doc).

        Returns:
            For each detection, the index of its side in ``HANDS`` (0 left, 1 right), all distinct,
            or None for a detection beyond the two kept.
        """
        n_sides = len(HANDS)
        cost = np.array([[self._cost(frame, d, side) for side in range(n_sides)] for d in detections])
        # Each detection takes a distinct slot: slots past the sides are "no side", at no cost, so
        # min(len(detections), 2) detections get sides and the rest none.
        slots = min(
            itertools.permutations(range(max(len(detections), n_sides)), len(detections)),
            key=lambda picks: sum(cost[d, slot] for d, slot in enumerate(picks) if slot < n_sides),
        )
        sides = [slot if slot < n_sides else None for slot in slots]
        for detection, side in zip(detections, sides, strict=True):
            if side is not None:
                self._last[side] = _Sighting(frame, np.asarray(detection.palm, dtype=float), detection.size)
        return sides

    def _cost(self, frame: int, detection: HandDetection, side: int) -> float:
        probability_right = 0.5 + _LABEL_TRUST * (min(max(detection.right_probability, 0.0), 1.0) - 0.5)
        label_cost = -math.log(probability_right if HANDS[side] == "right" else 1 - probability_right)
        last = self._last[side]
        elapsed_s = math.inf if last is None else (frame - last.frame) / self._fps
        if last is None or elapsed_s > self._memory_s:
            return label_cost + _UNSEEN_SIDE_SIGMAS**2 / 2
        jump = float(np.linalg.norm(np.asarray(detection.palm) - last.palm)) / max(last.size, 1.0)
        spread = _HAND_SPEED_SPREAD * max(elapsed_s, 1 / self._fps)
        return label_cost + (jump / spread) ** 2 / 2
