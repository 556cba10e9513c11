"""Fingertip tracks (thumb tip and middle fingertip of each hand, in pixels) and hand-motion features.

MediaPipe is imported only when a tracking function runs, so importing this package is cheap.
"""

from chain_of_modality.hands.features import (
    ApertureChange,
    HandMotion,
    aperture_changes,
    both_hands_motion,
    hand_motion,
)
from chain_of_modality.hands.mediapipe_tracker import track_image, track_path, track_video
from chain_of_modality.hands.tracks import (
    DEFAULT_MAX_GAP_S,
    HANDS,
    TIPS,
    HandTracks,
    fill_gaps,
    load_hands_json,
    save_hands_json,
)

__all__ = [
    "DEFAULT_MAX_GAP_S",
    "HANDS",
    "TIPS",
    "ApertureChange",
    "HandMotion",
    "HandTracks",
    "aperture_changes",
    "both_hands_motion",
    "fill_gaps",
    "hand_motion",
    "load_hands_json",
    "save_hands_json",
    "track_image",
    "track_path",
    "track_video",
]
