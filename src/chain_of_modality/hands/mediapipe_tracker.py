"""Fingertip tracking with MediaPipe Hands (the legacy ``solutions.hands`` API, full model).

Per frame and hand this keeps landmark 4 (thumb tip) and landmark 12 (middle fingertip) in
pixels, the hand size (landmark 0 wrist to landmark 9 middle-finger knuckle, for normalising
apertures) and MediaPipe's handedness score as confidence (the legacy API exposes no other
per-hand score).

Handedness: MediaPipe labels hands as if the image were a mirrored selfie. Demo cameras film
the scene unmirrored, so by default its "Left" is the person's right hand and vice versa;
``mirrored=True`` (a selfie-style, horizontally flipped video) keeps its labels. The labels are
only evidence: :class:`~chain_of_modality.hands.identity.SideAssigner` decides the sides with
continuity over time, so a hand keeps its side when its label flips for a frame and two hands
reported with one label still end up one left and one right.

Speed: videos run in MediaPipe's video mode (palm detection only when a hand is lost, landmark
tracking otherwise); ``stride`` > 1 runs the model on every stride-th frame only and
interpolates the rest (marked ``interpolated``), for videos whose frame rate exceeds what the
machine tracks in real time.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from chain_of_modality.errors import DemoFormatError, SignalError
from chain_of_modality.hands.identity import HandDetection, SideAssigner
from chain_of_modality.hands.tracks import DEFAULT_MAX_GAP_S, HANDS, HandTracks, fill_gaps
from chain_of_modality.media.video import VideoReader

_THUMB_TIP = 4
_MIDDLE_TIP = 12
_WRIST = 0
_MIDDLE_KNUCKLE = 9
_PALM = (0, 5, 9, 13, 17)  # wrist and the four finger knuckles: a palm centre that ignores finger pose
_MODEL_COMPLEXITY = 1  # 1 = the full landmark model (0 is the lite one)
_MIN_DETECTION_CONFIDENCE = 0.5
_MIN_TRACKING_CONFIDENCE = 0.5
_IMAGE_FPS = 1.0  # nominal clock of a single image: one frame at t = 0
_IMAGE_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff"})

# What MediaPipe's native code (TF-Lite, absl) writes to stderr when a graph starts: start-up
# chatter, not problems. Anything else it writes there is passed on to logging.
_NATIVE_STARTUP_NOISE = (
    "Created TensorFlow Lite XNNPACK delegate",
    "All log messages before absl::InitializeLog() is called",
    "inference_feedback_manager.cc",
    "landmark_projection_calculator.cc",
)

_LOG = logging.getLogger(__name__)
_STDERR_LOCK = threading.RLock()


def track_video(
    frames: Iterable[np.ndarray],
    fps: float,
    *,
    mirrored: bool = False,
    stride: int = 1,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    progress: Callable[[int], None] | None = None,
) -> HandTracks:
    """Track thumb and middle fingertips of both hands through a video.

    Args:
        frames: (H, W, 3) uint8 RGB images, all of one size, frame k at time k / fps.
        fps: the video's frame rate [Hz].
        mirrored: True if the video is horizontally flipped (selfie view); see the module doc.
        stride: run the model on every ``stride``-th frame (and the last one) and interpolate
            the frames between; 1 tracks every frame.
        max_gap_s: bridge a hand's disappearances up to this long [s] (see
            :func:`~chain_of_modality.hands.tracks.fill_gaps`); 0 keeps raw detections
            (frames skipped by ``stride`` are interpolated regardless).
        progress: called with the number of frames consumed so far, after each frame.

    Returns:
        Tracks with one row per frame.

    Raises:
        SignalError: no frame, a frame that is not (H, W, 3) uint8 or changes size, fps not
            positive, or stride below 1.
    """
    if not (math.isfinite(fps) and fps > 0):
        raise SignalError(f"track_video: fps must be a positive frame rate, got {fps!r}")
    if stride < 1:
        raise SignalError(f"track_video: stride must be 1 or more frames, got {stride}")
    if not (math.isfinite(max_gap_s) and max_gap_s >= 0):
        raise SignalError(f"track_video: max_gap_s must be a non-negative number of seconds, got {max_gap_s}")
    rows: list[_FrameHands] = []
    shape: tuple[int, ...] | None = None
    assigner = SideAssigner(fps)
    with _Hands(static_image_mode=False) as model:
        skipped: tuple[int, np.ndarray] | None = None
        for k, frame in enumerate(frames):
            shape = _check_frame(frame, k, shape)
            if k % stride == 0:
                rows.append(_FrameHands.from_detections(model.detect(frame), k, assigner, mirrored))
                skipped = None
            else:
                rows.append(_FrameHands.unseen())
                skipped = (k, frame)
            if progress is not None:
                progress(k + 1)
        if shape is None:
            raise SignalError("track_video: the video has no frame")
        if skipped is not None:  # always track the last frame, so no tail is left to guess
            k, frame = skipped
            rows[k] = _FrameHands.from_detections(model.detect(frame), k, assigner, mirrored)
    tracks = _assemble(rows, fps, shape, _source(stride))
    gap_limit_s = max(max_gap_s, (stride - 1) / fps)
    return fill_gaps(tracks, gap_limit_s) if gap_limit_s > 0 else tracks


def track_image(image: np.ndarray, *, mirrored: bool = False) -> HandTracks:
    """Find both hands' fingertips in one image (MediaPipe's static image mode).

    Args:
        image: (H, W, 3) uint8 RGB.
        mirrored: True if the image is horizontally flipped (selfie view); see the module doc.

    Returns:
        Tracks with one frame at t = 0 (nominal fps 1); a hand not found is empty, not an error.

    Raises:
        SignalError: ``image`` is not (H, W, 3) uint8.
    """
    shape = _check_frame(image, 0, None)
    with _Hands(static_image_mode=True) as model:
        row = _FrameHands.from_detections(model.detect(image), 0, SideAssigner(_IMAGE_FPS), mirrored)
    return _assemble([row], _IMAGE_FPS, shape, _source(1))


def track_path(
    path: str | os.PathLike[str],
    *,
    mirrored: bool = False,
    stride: int = 1,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    progress: Callable[[int], None] | None = None,
) -> HandTracks:
    """Track the fingertips in an image file or a video file.

    Images (by suffix: jpg, png, bmp, webp, tif) are read with OpenCV and go through
    :func:`track_image`; anything else is decoded by the demo's
    :class:`~chain_of_modality.media.video.VideoReader` (PyAV; first video stream, its mean
    frame rate as the clock, every frame checked to be there) and goes through :func:`track_video`.

    Args:
        path: the image or video file.
        mirrored: see :func:`track_video`.
        stride: see :func:`track_video` (ignored for an image).
        max_gap_s: see :func:`track_video` (ignored for an image).
        progress: see :func:`track_video` (ignored for an image).

    Returns:
        The tracks (one frame for an image).

    Raises:
        DemoFormatError: the file is missing, a folder, or cannot be decoded; the message
            names the file.
    """
    path = Path(path)
    if path.is_dir():
        raise DemoFormatError(
            f"{path}: is a folder; pass a video or image file (a demo's video is video.mp4)"
        )
    if not path.is_file():
        raise DemoFormatError(f"{path}: no such file")
    if is_image_path(path):
        return track_image(_read_image(path), mirrored=mirrored)
    with VideoReader(path) as video:
        return track_video(
            video.iter_frames(),
            video.fps,
            mirrored=mirrored,
            stride=stride,
            max_gap_s=max_gap_s,
            progress=progress,
        )


def is_image_path(path: str | os.PathLike[str]) -> bool:
    """Whether :func:`track_path` treats the file as a still image (by its suffix)."""
    return Path(path).suffix.lower() in _IMAGE_SUFFIXES


class _FrameHands:
    """One frame's tips, confidence and hand size per side (NaN where a side is empty)."""

    def __init__(self, points: np.ndarray, confidence: np.ndarray, hand_size: np.ndarray) -> None:
        self.points = points  # (2, 2, 2) [hand, tip, xy] px
        self.confidence = confidence  # (2,)
        self.hand_size = hand_size  # (2,) px

    @classmethod
    def unseen(cls) -> _FrameHands:
        n = len(HANDS)
        return cls(np.full((n, 2, 2), np.nan), np.full(n, np.nan), np.full(n, np.nan))

    @classmethod
    def from_detections(
        cls, hands: list[tuple[np.ndarray, float, str]], frame: int, assigner: SideAssigner, mirrored: bool
    ) -> _FrameHands:
        """Place MediaPipe's hands ((21, 2) px landmarks, score, label) on their sides."""
        row = cls.unseen()
        detections = [
            HandDetection(
                palm=landmarks[list(_PALM)].mean(axis=0),
                size=float(np.linalg.norm(landmarks[_MIDDLE_KNUCKLE] - landmarks[_WRIST])),
                # Unmirrored camera: MediaPipe's "Left" is the person's right hand (see the module doc).
                right_probability=score if (label == "Left") != mirrored else 1.0 - score,
            )
            for landmarks, score, label in hands
        ]
        sides = assigner.assign(frame, detections)
        for (landmarks, score, _), detection, side in zip(hands, detections, sides, strict=True):
            if side is None:  # a third hand reported: the assigner kept the two that fit best
                continue
            row.points[side] = landmarks[[_THUMB_TIP, _MIDDLE_TIP]]
            row.confidence[side] = score
            row.hand_size[side] = detection.size
        return row


class _Hands:
    """MediaPipe's legacy Hands graph: two hands, full model, quiet start-up.

    The graph opens its TF-Lite interpreters on its own threads, at some moment between
    construction and the first result, so the native-log capture spans that whole stretch.
    """

    def __init__(self, *, static_image_mode: bool) -> None:
        self._static_image_mode = static_image_mode
        self._model: Any = None
        self._startup = contextlib.ExitStack()

    def __enter__(self) -> _Hands:
        from mediapipe.python.solutions import hands as mp_hands

        self._startup.enter_context(_quiet_native_startup())
        try:
            self._model = mp_hands.Hands(
                static_image_mode=self._static_image_mode,
                max_num_hands=len(HANDS),
                model_complexity=_MODEL_COMPLEXITY,
                min_detection_confidence=_MIN_DETECTION_CONFIDENCE,
                min_tracking_confidence=_MIN_TRACKING_CONFIDENCE,
            )
        except BaseException:
            self._startup.close()
            raise
        return self

    def __exit__(self, *exc_info: object) -> None:
        self._startup.close()
        self._model.close()

    def detect(self, rgb: np.ndarray) -> list[tuple[np.ndarray, float, str]]:
        """Hands in one RGB frame: (21, 2) landmarks [px], handedness score, MediaPipe label."""
        image = np.ascontiguousarray(rgb)
        result = self._model.process(image)
        self._startup.close()  # the graph is fully up once it has produced a result
        if not result.multi_hand_landmarks:
            return []
        height, width = image.shape[:2]
        hands = []
        for landmarks, handedness in zip(result.multi_hand_landmarks, result.multi_handedness, strict=True):
            pixels = np.array([(p.x * width, p.y * height) for p in landmarks.landmark])
            best = handedness.classification[0]
            hands.append((pixels, float(best.score), best.label))
        return hands


@contextlib.contextmanager
def _quiet_native_startup() -> Iterator[None]:
    """Catch what native code writes to file descriptor 2, drop known start-up chatter, log the rest.

    MediaPipe's C++ and TF-Lite logging ignore Python's logging and GLOG variables, so the
    only handle on them is the descriptor. Held only while a graph starts (construction and
    first frame), so other output of the process is at most delayed, never lost: every line
    not on the known-chatter list goes to this module's logger as a warning.
    """
    with _STDERR_LOCK:
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError):  # no usable stderr (closed, or a detached stream): nothing to hide
            yield
            return
        with tempfile.TemporaryFile() as capture:
            os.dup2(capture.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
                os.close(saved)
                capture.seek(0)
                for line in capture.read().decode(errors="replace").splitlines():
                    if line.strip() and not any(noise in line for noise in _NATIVE_STARTUP_NOISE):
                        _LOG.warning("mediapipe: %s", line)


def _check_frame(frame: Any, index: int, shape: tuple[int, ...] | None) -> tuple[int, ...]:
    """Shape of a valid RGB frame; the first frame fixes the shape for the rest."""
    if not isinstance(frame, np.ndarray) or frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
        description = (
            f"{frame.dtype} {frame.shape}" if isinstance(frame, np.ndarray) else type(frame).__name__
        )
        raise SignalError(f"frame {index}: expected an (H, W, 3) uint8 RGB image, got {description}")
    if shape is not None and frame.shape != shape:
        raise SignalError(f"frame {index}: size {frame.shape} differs from the first frame's {shape}")
    return frame.shape


def _assemble(rows: list[_FrameHands], fps: float, shape: tuple[int, ...], source: str) -> HandTracks:
    n = len(rows)
    return HandTracks(
        fps=fps,
        width=shape[1],
        height=shape[0],
        source=source,
        times=np.arange(n) / fps,
        points=np.stack([row.points for row in rows]),
        confidence=np.stack([row.confidence for row in rows]),
        interpolated=np.zeros((n, len(HANDS)), dtype=bool),
        hand_size=np.stack([row.hand_size for row in rows]),
    )


def _source(stride: int) -> str:
    """Provenance string, e.g. ``mediapipe-hands-0.10.21-full`` (``-stride2`` when frames were skipped)."""
    name = f"mediapipe-hands-{metadata.version('mediapipe')}-full"
    return name if stride == 1 else f"{name}-stride{stride}"


def _read_image(path: Path) -> np.ndarray:
    import cv2

    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise DemoFormatError(f"{path}: cannot read as an image (corrupt or unsupported format)")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
