"""Force signal on the video's frame clock, from EMG (muscle activity) or audio (loudness)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

ForceKind = Literal["emg", "audio"]


@dataclass(frozen=True)
class ForceSignal:
    """One force value per video frame, normalised to 0..1.

    Attributes:
        values: (n_frames,) float64 in [0, 1]; frame k is at time k / fps seconds.
        fps: frame rate of the video clock [Hz].
        kind: which sensor the force comes from.
    """

    values: np.ndarray
    fps: float
    kind: ForceKind

    @property
    def times(self) -> np.ndarray:
        """(n_frames,) frame times [s]."""
        return np.arange(len(self.values)) / self.fps
