"""What ``com hands PATH`` runs: fingertip tracks for a demo folder, a video file or an image.

It lives in ``demo/``, not ``hands/``: it reads a demo folder's manifest and file names, and
``hands/`` sits below ``demo/``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from chain_of_modality.demo.manifest import HANDS_FILE, MANIFEST_FILE, VIDEO_FILE, load_manifest
from chain_of_modality.hands.mediapipe_tracker import is_image_path, track_path
from chain_of_modality.hands.tracks import DEFAULT_MAX_GAP_S, HandTracks
from chain_of_modality.media.video import VideoReader

_REDRAW_EVERY = 10  # frames between progress-bar redraws

if TYPE_CHECKING:
    from rich.console import Console


def hands_file_for(path: str | os.PathLike[str]) -> Path:
    """Where the tracks of ``path`` belong when no ``-o`` says: never over another file's name.

    A demo folder's ``hands.json`` (also for a demo's ``video.mp4``), else ``NAME.hands.json``
    beside the video or image.
    """
    path = Path(path)
    if path.is_dir():
        return path / HANDS_FILE
    if path.name == VIDEO_FILE:
        return path.with_name(HANDS_FILE)
    return path.with_name(f"{path.stem}.{HANDS_FILE}")


def track_any(
    path: str | os.PathLike[str],
    *,
    mirrored: bool = False,
    stride: int = 1,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    progress_console: Console | None = None,
) -> tuple[HandTracks, Path]:
    """Track the fingertips of a demo folder's video, a video file or a single image.

    Args:
        path: a demo folder (its ``video.mp4`` is tracked; ``demo.json``, when present, can
            declare the camera mirrored), a video file, or an image file.
        mirrored: the camera image is mirrored (selfie view); a demo's ``"mirrored": true``
            also counts.
        stride: see :func:`~chain_of_modality.hands.mediapipe_tracker.track_video`.
        max_gap_s: see :func:`~chain_of_modality.hands.mediapipe_tracker.track_video`.
        progress_console: where to draw a transient progress bar for a video (the caller's
            console, typically stderr); None draws nothing.

    Returns:
        The tracks, and where they belong (:func:`hands_file_for`).

    Raises:
        DemoFormatError: a missing or undecodable video or image, or an invalid ``demo.json``.
    """
    path = Path(path)
    target = hands_file_for(path)
    if path.is_dir():
        manifest = path / MANIFEST_FILE
        if manifest.exists():
            mirrored = mirrored or load_manifest(manifest).mirrored
        path = path / VIDEO_FILE
    if progress_console is None or is_image_path(path) or not path.is_file():
        return track_path(path, mirrored=mirrored, stride=stride, max_gap_s=max_gap_s), target
    from rich.progress import Progress

    with VideoReader(path) as video:
        total = video.n_frames
    # Redrawn from the progress callback only (no refresh thread): the bar must not write to
    # stderr while the tracker holds it to catch MediaPipe's start-up chatter.
    with Progress(console=progress_console, transient=True, auto_refresh=False) as bar:
        task = bar.add_task(f"tracking hands in {path.name}", total=total)
        tracks = track_path(
            path,
            mirrored=mirrored,
            stride=stride,
            max_gap_s=max_gap_s,
            progress=lambda done: bar.update(task, completed=done, refresh=done % _REDRAW_EVERY == 0),
        )
    return tracks, target
