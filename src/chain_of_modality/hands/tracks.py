"""Fingertip tracks (thumb tip, middle fingertip, per hand) on the video's frame clock."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, Field, model_validator

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.errors import DemoFormatError, SignalError
from chain_of_modality.jsonfile import STRICT, known_version, load_json, validate_document
from chain_of_modality.plan.skills import ARMS

HANDS = ARMS
TIPS = ("thumb_tip", "middle_tip")

HANDS_JSON_VERSION = 1
"""Version of the ``hands.json`` layout written by :func:`save_hands_json`."""

DEFAULT_MAX_GAP_S = 0.2
"""Longest gap [s] that :func:`fill_gaps` bridges; a hand unseen for longer is left empty."""

_DUPLICATE_HAND_SIZES = 0.5  # two "hands" whose tips all lie closer than this are one hand twice
_HAND_SPEED_SIZES_S = 5.0  # [hand sizes / s] how far a hand plausibly moves while out of sight
_JUMP_HAND_SIZES = (
    0.5  # [hand sizes] a grip this far from its neighbours' median has jumped (an occluded tip)
)
_JUMP_WINDOW_S = 0.1  # [s] each side of a frame: the neighbours a tip is compared with
_HAND_SIZE_PERCENTILE = 90.0  # a hand's size: as seen flat (it looks shorter pointing at the camera)
_FALLBACK_HAND_FRACTION = 0.1  # without a hand size, a hand is taken as this share of the image width
_PIXEL_DECIMALS = 3  # 1/1000 px: far below tracker noise, keeps hands.json small
_SCORE_DECIMALS = 4
_TIME_DECIMALS = 6  # 1 us
_FIX = "recompute it with `com hands`"


@dataclass(frozen=True)
class HandTracks:
    """Pixel tracks of two fingertips of each hand, one row per video frame.

    A hand is either fully seen in a frame (both tips and its confidence are finite) or
    not seen at all (all NaN); the constructor rejects anything in between, so every
    consumer can test one coordinate for visibility.

    Attributes:
        fps: frame rate [Hz].
        width: image width [px].
        height: image height [px].
        source: what produced the tracks (e.g. ``mediapipe-hands-0.10.21-full``, ``synthetic``).
        times: (n_frames,) frame times [s], strictly increasing.
        points: (n_frames, 2, 2, 2) float64 pixels, indexed [frame, hand (left, right),
            tip (thumb_tip, middle_tip), (x, y)], x to the right and y down; NaN where the
            hand was not seen.
        confidence: (n_frames, 2) float64 in [0, 1]; NaN where the hand was not seen.
        interpolated: (n_frames, 2) bool, True where a short gap was filled.
        hand_size: optional (n_frames, 2) float64 [px], the wrist to middle-finger-knuckle
            distance of each hand, used to normalise apertures; NaN where unknown, None
            when the source gives no hand size at all.
        notes: what the tracker noted (frames with extra detections it dropped); "" for none.
    """

    fps: float
    width: int
    height: int
    source: str
    times: np.ndarray
    points: np.ndarray
    confidence: np.ndarray
    interpolated: np.ndarray
    hand_size: np.ndarray | None = None
    notes: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.fps) and self.fps > 0):
            raise SignalError(f"hand tracks: fps must be a positive number, got {self.fps!r}")
        if self.width <= 0 or self.height <= 0:
            raise SignalError(f"hand tracks: image size must be positive, got {self.width}x{self.height}")
        times = np.asarray(self.times, dtype=np.float64)
        n = len(times)
        arrays = {
            "times": (times, (n,)),
            "points": (np.asarray(self.points, dtype=np.float64), (n, 2, 2, 2)),
            "confidence": (np.asarray(self.confidence, dtype=np.float64), (n, 2)),
            "interpolated": (np.asarray(self.interpolated, dtype=bool), (n, 2)),
        }
        if self.hand_size is not None:
            arrays["hand_size"] = (np.asarray(self.hand_size, dtype=np.float64), (n, 2))
        for name, (array, shape) in arrays.items():
            if array.shape != shape:
                raise SignalError(f"hand tracks: {name} has shape {array.shape}, expected {shape}")
            object.__setattr__(self, name, array)
        if n > 1 and not np.all(np.diff(times) > 0):
            raise SignalError("hand tracks: times must be strictly increasing")
        coords_seen = np.isfinite(self.points).reshape(n, 2, 4)
        seen = coords_seen.all(axis=2)
        if np.any(coords_seen.any(axis=2) != seen) or np.any(np.isfinite(self.confidence) != seen):
            raise SignalError(
                "hand tracks: a hand must have both tips and its confidence finite, or all NaN, in each frame"
            )

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return len(self.times)

    @property
    def seen(self) -> np.ndarray:
        """(n_frames, 2) bool: True where the hand (left, right) has fingertips."""
        return np.isfinite(self.points[:, :, 0, 0])

    def hand(self, side: str) -> np.ndarray:
        """Fingertips of one hand.

        Args:
            side: ``"left"`` or ``"right"``.

        Returns:
            (n_frames, 2, 2) view into ``points``: [frame, tip (thumb_tip, middle_tip), (x, y)] [px].

        Raises:
            SignalError: ``side`` is not a hand name.
        """
        return self.points[:, hand_index(side)]

    def to_json(self) -> dict[str, Any]:
        """The ``hands.json`` document: plain JSON types, ``null`` for an unseen hand, no NaN."""
        frames = []
        for k in range(self.n_frames):
            hands: dict[str, Any] = {}
            for h, side in enumerate(HANDS):
                if not np.isfinite(self.points[k, h, 0, 0]):
                    hands[side] = None
                    continue
                entry: dict[str, Any] = {
                    tip: [round(float(v), _PIXEL_DECIMALS) for v in self.points[k, h, t]]
                    for t, tip in enumerate(TIPS)
                }
                entry["confidence"] = round(float(self.confidence[k, h]), _SCORE_DECIMALS)
                entry["interpolated"] = bool(self.interpolated[k, h])
                if self.hand_size is not None and np.isfinite(self.hand_size[k, h]):
                    entry["hand_size"] = round(float(self.hand_size[k, h]), _PIXEL_DECIMALS)
                hands[side] = entry
            frames.append({"t": round(float(self.times[k]), _TIME_DECIMALS), "hands": hands})
        return {
            "format_version": HANDS_JSON_VERSION,
            "fps": float(self.fps),
            "width": int(self.width),
            "height": int(self.height),
            "source": self.source,
            **({"notes": self.notes} if self.notes else {}),
            "frames": frames,
        }

    @classmethod
    def from_json(cls, document: Any, *, label: str = "hands.json") -> HandTracks:
        """Validate a ``hands.json`` document and build the tracks.

        Args:
            document: the parsed JSON (see :meth:`to_json` for the layout).
            label: how messages name the file.

        Returns:
            The tracks; ``hand_size`` is None unless some hand in the file has one.

        Raises:
            DemoFormatError: a key is missing or unknown, a value has the wrong type, a coordinate
                is NaN or infinite, or times do not increase; the message names the frame and field.
        """
        return _build(validate_document(document, _HandsDocument, DemoFormatError, label=label, fix=_FIX))

    def resample(
        self, fps: float, n_frames: int, *, method: Literal["linear", "nearest"] = "linear"
    ) -> HandTracks:
        """The tracks on another frame clock, frame k at time k / fps.

        Used when the tracks were computed at another rate than the video's (e.g. an
        external tracker). A target time more than half a source frame outside the source
        span gets no hand.

        Args:
            fps: target frame rate [Hz].
            n_frames: target frame count.
            method: ``"linear"`` interpolates between the two source frames around each
                target time (no hand if either lacks it; flagged interpolated if either is);
                ``"nearest"`` copies the closest source frame.

        Returns:
            New tracks with ``n_frames`` rows.

        Raises:
            SignalError: ``fps`` or ``n_frames`` is not positive, ``method`` is unknown, or
                the tracks have no frame.
        """
        if not (math.isfinite(fps) and fps > 0) or n_frames <= 0:
            raise SignalError(f"resample: need fps > 0 and n_frames > 0, got fps={fps}, n_frames={n_frames}")
        if method not in ("linear", "nearest"):
            raise SignalError(f"resample: unknown method {method!r}; valid methods: linear, nearest")
        if self.n_frames == 0:
            raise SignalError("resample: the tracks have no frame")
        target = np.arange(n_frames) / fps
        half_frame = 0.5 / self.fps
        inside = (target >= self.times[0] - half_frame) & (target <= self.times[-1] + half_frame)
        clamped = np.clip(target, self.times[0], self.times[-1])
        if self.n_frames == 1:
            lower = upper = np.zeros(n_frames, dtype=int)
            weight = np.zeros(n_frames)
        else:
            upper = np.clip(np.searchsorted(self.times, clamped, side="right"), 1, self.n_frames - 1)
            lower = upper - 1
            weight = (clamped - self.times[lower]) / (self.times[upper] - self.times[lower])
        if method == "nearest":
            weight = np.where(weight < 0.5, 0.0, 1.0)

        def blend(values: np.ndarray) -> np.ndarray:
            w = weight.reshape((-1,) + (1,) * (values.ndim - 1))
            low, high = values[lower], values[upper]
            # Exact source samples take one side only, so a hand missing next door does not erase them.
            out = np.where(w <= 0, low, np.where(w >= 1, high, (1 - w) * low + w * high))
            out[~inside] = np.nan
            return out

        uses_lower = (weight < 1)[:, None]
        uses_upper = (weight > 0)[:, None]
        interpolated = (self.interpolated[lower] & uses_lower) | (self.interpolated[upper] & uses_upper)
        return HandTracks(
            fps=fps,
            width=self.width,
            height=self.height,
            source=self.source,
            times=target,
            points=blend(self.points),
            confidence=blend(self.confidence),
            interpolated=interpolated & inside[:, None],
            hand_size=None if self.hand_size is None else blend(self.hand_size),
            notes=self.notes,
        )


def hand_index(side: str) -> int:
    """Index of a hand name in ``HANDS``.

    Raises:
        SignalError: ``side`` is not ``"left"`` or ``"right"``.
    """
    if side not in HANDS:
        raise SignalError(f"unknown hand {side!r}; valid hands: left, right")
    return HANDS.index(side)


def fill_gaps(tracks: HandTracks, max_gap_s: float = DEFAULT_MAX_GAP_S) -> HandTracks:
    """Bridge short disappearances of a hand by linear interpolation in time.

    A gap is a run of frames where a hand is unseen between two frames where it is seen;
    its duration is (frames in the gap) / fps. Gaps up to ``max_gap_s`` are filled (tips,
    confidence and hand size interpolated linearly, ``interpolated`` set); longer gaps, and
    frames before the first or after the last sighting, stay empty: a tracker dropping a
    hand for a few frames is noise, a hand gone for longer is information.

    Args:
        tracks: the tracks to fill.
        max_gap_s: longest gap to fill [s]; 0 fills nothing.

    Returns:
        New tracks; the input is not modified.

    Raises:
        SignalError: ``max_gap_s`` is negative or not finite.
    """
    if not (math.isfinite(max_gap_s) and max_gap_s >= 0):
        raise SignalError(f"fill_gaps: max_gap_s must be a non-negative number of seconds, got {max_gap_s}")
    max_gap_frames = int(math.floor(max_gap_s * tracks.fps + 1e-9))
    points = tracks.points.copy()
    confidence = tracks.confidence.copy()
    interpolated = tracks.interpolated.copy()
    hand_size = None if tracks.hand_size is None else tracks.hand_size.copy()
    times = tracks.times
    for h in range(len(HANDS)):
        for start, stop in _bounded_gaps(tracks.seen[:, h]):
            if stop - start > max_gap_frames:
                continue
            before, after = start - 1, stop
            weight = (times[start:stop] - times[before]) / (times[after] - times[before])
            for values in (points, confidence, hand_size):
                if values is None:
                    continue
                w = weight.reshape((-1,) + (1,) * (values.ndim - 2))
                values[start:stop, h] = (1 - w) * values[before, h] + w * values[after, h]
            interpolated[start:stop, h] = True
    return HandTracks(
        fps=tracks.fps,
        width=tracks.width,
        height=tracks.height,
        source=tracks.source,
        times=times,
        points=points,
        confidence=confidence,
        interpolated=interpolated,
        hand_size=hand_size,
        notes=tracks.notes,
    )


def clean_tracks(tracks: HandTracks) -> HandTracks:
    """The tracks without what a real tracker gets wrong in single frames, for reading them.

    MediaPipe reports one hand on both sides at once (its palm detector finds a tracked hand
    again and labels it the other hand); it moves a fingertip hidden behind the object to
    some edge of the hand, for a few frames. Each of those frames loses that hand, so the
    hand is unseen there (and :func:`fill_gaps` bridges it) instead of wrong:

    - a **duplicate**: both sides seen with each tip within half a hand size of the other side's;
      the side whose own track (frames where the two are apart) passes nearer keeps it, the
      distance counted in hand sizes plus 5 hand sizes a second of time between;
    - a **jump**: the grip (the thumb-to-middle vector) more than half a hand size from the median of
      its sightings within 0.1 s: one tip moved without the other (the whole hand moving fast,
      a strike or a stroke, moves both and is kept).

    Distances are in hand sizes: the 90th percentile of each hand's ``hand_size`` (a hand
    pointing at the camera looks shorter), or a tenth of the image width without one.
    Tracks without such frames come back unchanged.

    Args:
        tracks: the tracks as the tracker wrote them.

    Returns:
        New tracks; the input is not modified.
    """
    size = _hand_scale(tracks)
    drop = _duplicates(tracks, size) | _jumps(tracks, size)
    if not drop.any():
        return tracks
    points = tracks.points.copy()
    confidence = tracks.confidence.copy()
    hand_size = None if tracks.hand_size is None else tracks.hand_size.copy()
    points[drop] = np.nan
    confidence[drop] = np.nan
    if hand_size is not None:
        hand_size[drop] = np.nan
    return dataclasses.replace(
        tracks,
        points=points,
        confidence=confidence,
        interpolated=tracks.interpolated & ~drop,
        hand_size=hand_size,
    )


def _hand_scale(tracks: HandTracks) -> np.ndarray:
    """(2,) size [px] of each hand seen flat (see :func:`clean_tracks`), else a tenth of the width."""
    scale = np.full(2, _FALLBACK_HAND_FRACTION * tracks.width)
    for h in range(2):
        sizes = np.array([]) if tracks.hand_size is None else tracks.hand_size[:, h]
        sizes = sizes[np.isfinite(sizes)]
        if len(sizes):
            scale[h] = np.percentile(sizes, _HAND_SIZE_PERCENTILE)
    return scale


def _duplicates(tracks: HandTracks, size: np.ndarray) -> np.ndarray:
    """(n, 2) bool: the side that loses each frame where one hand is reported on both sides."""
    centre = tracks.points.mean(axis=2)  # (n, hand, xy)
    both = tracks.seen.all(axis=1)
    apart = np.linalg.norm(tracks.points[:, 0] - tracks.points[:, 1], axis=-1).max(axis=-1)
    twice = both & (apart < _DUPLICATE_HAND_SIZES * size.mean())
    drop = np.zeros((tracks.n_frames, 2), dtype=bool)
    alone = tracks.seen & ~twice[:, None]
    for k in np.flatnonzero(twice):
        cost = np.full(2, np.inf)
        for h in range(2):
            own = np.flatnonzero(alone[:, h])
            if len(own):
                j = own[np.argmin(np.abs(tracks.times[own] - tracks.times[k]))]
                distance = np.linalg.norm(centre[k, h] - centre[j, h]) / size[h]
                cost[h] = distance + _HAND_SPEED_SIZES_S * abs(tracks.times[j] - tracks.times[k])
        if np.isinf(cost).all():
            cost = -tracks.confidence[k]  # no track to follow: the surer detection stays
        drop[k, int(np.argmax(cost))] = True
    return drop


def _jumps(tracks: HandTracks, size: np.ndarray) -> np.ndarray:
    """(n, 2) bool: frames where the hand's grip vector lies half a hand size off its neighbours' median."""
    drop = np.zeros((tracks.n_frames, 2), dtype=bool)
    for h in range(2):
        seen = np.flatnonzero(tracks.seen[:, h])
        times = tracks.times[seen]
        low = np.searchsorted(times, times - _JUMP_WINDOW_S, side="left")
        high = np.searchsorted(times, times + _JUMP_WINDOW_S, side="right")
        grip = tracks.points[seen, h, 1] - tracks.points[seen, h, 0]  # (m, xy)
        for i, k in enumerate(seen):
            if high[i] - low[i] < 3:  # too few neighbours to tell a jump from motion
                continue
            off = np.linalg.norm(grip[i] - np.median(grip[low[i] : high[i]], axis=0))
            drop[k, h] = off > _JUMP_HAND_SIZES * size[h]
    return drop


def load_hands_json(path: str | os.PathLike[str]) -> HandTracks:
    """Read and validate a ``hands.json`` file.

    Raises:
        DemoFormatError: the file is missing, is not JSON, or breaks the layout; the
            message starts with the path and names the frame and field.
    """
    return _build(load_json(path, _HandsDocument, DemoFormatError, fix=_FIX))


def save_hands_json(tracks: HandTracks, path: str | os.PathLike[str]) -> None:
    """Write ``hands.json`` atomically: a temporary file in the same folder, then a rename.

    A crash mid-write therefore never leaves a truncated file behind for the next run.
    """
    text = json.dumps(tracks.to_json(), allow_nan=False, separators=(",", ":"))
    write_text_atomic(path, text + "\n")


def _bounded_gaps(seen: np.ndarray) -> list[tuple[int, int]]:
    """Runs [start, stop) of False in ``seen`` with a True frame on both sides."""
    change = np.diff(seen.astype(np.int8))
    starts = np.flatnonzero(change == -1) + 1
    stops = np.flatnonzero(change == 1) + 1
    if len(starts) == 0:
        return []
    stops = stops[stops > starts[0]]
    return list(zip(starts[: len(stops)].tolist(), stops.tolist(), strict=True))


_Finite = Annotated[float, Field(allow_inf_nan=False)]
_Point = Annotated[list[_Finite], Field(min_length=2, max_length=2)]
"""[x, y] in pixels."""


class _Hand(BaseModel):
    """One seen hand in one frame of ``hands.json``."""

    model_config = STRICT

    thumb_tip: _Point
    middle_tip: _Point
    confidence: float = Field(ge=0.0, le=1.0, allow_inf_nan=False)
    interpolated: bool
    # Absent means unknown; NaN is never valid input, so it can stand for "absent" here.
    hand_size: float = Field(default=math.nan, gt=0.0, allow_inf_nan=False)


class _Hands(BaseModel):
    """Both hands of a frame, each null when unseen (both keys are required)."""

    model_config = STRICT

    left: _Hand | None
    right: _Hand | None


class _Frame(BaseModel):
    """One frame of ``hands.json``."""

    model_config = STRICT

    t: _Finite
    hands: _Hands


class _HandsDocument(BaseModel):
    """The ``hands.json`` document (see :meth:`HandTracks.to_json`)."""

    model_config = STRICT

    format_version: Annotated[int, known_version(HANDS_JSON_VERSION)] = HANDS_JSON_VERSION
    fps: float = Field(gt=0.0, allow_inf_nan=False)
    width: int = Field(gt=0)
    height: int = Field(gt=0)
    source: str
    notes: str = ""
    frames: list[_Frame]

    @model_validator(mode="after")
    def _increasing(self) -> _HandsDocument:
        for k in range(1, len(self.frames)):
            now, before = self.frames[k].t, self.frames[k - 1].t
            if now <= before:
                raise ValueError(f"frames[{k}].t = {now} does not increase (previous {before})")
        return self


def _build(document: _HandsDocument) -> HandTracks:
    """The tracks of a validated document; ``hand_size`` None unless some hand has one."""
    n = len(document.frames)
    points = np.full((n, 2, 2, 2), np.nan)
    confidence = np.full((n, 2), np.nan)
    interpolated = np.zeros((n, 2), dtype=bool)
    hand_size = np.full((n, 2), np.nan)
    for k, frame in enumerate(document.frames):
        for h, entry in enumerate((frame.hands.left, frame.hands.right)):
            if entry is None:
                continue
            points[k, h] = (entry.thumb_tip, entry.middle_tip)
            confidence[k, h] = entry.confidence
            interpolated[k, h] = entry.interpolated
            hand_size[k, h] = entry.hand_size
    return HandTracks(
        fps=document.fps,
        width=document.width,
        height=document.height,
        source=document.source,
        times=np.array([frame.t for frame in document.frames], dtype=np.float64),
        points=points,
        confidence=confidence,
        interpolated=interpolated,
        hand_size=hand_size if np.isfinite(hand_size).any() else None,
        notes=document.notes,
    )
