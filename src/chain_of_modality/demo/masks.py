"""Per-frame object masks by name: a label image per video frame, stored compactly in ``masks/``.

Layout of the ``masks/`` folder (synthetic demos have one; real demos usually do not)::

    masks/index.json   {"format": "chain-of-modality-masks", "version": 1,
                        "names": {"cap": 1, "bottle": 2}, "fps": 30.0, "n_frames": 600,
                        "width": 640, "height": 480}
    masks/labels.npz   one member per frame, "f000000" ... "f000599": a (height, width)
                       uint8 label image, 0 = background, otherwise the object's id from "names"

One label image a frame means each pixel belongs to the one object seen there (what a
renderer's segmentation gives, occlusions included). Each frame is its own deflate-compressed
member of one zip file, so reading frame k decompresses only frame k, and label images
(large flat regions) compress about a hundredfold: a 20 s, 30 fps, 640x480 demo takes a few MB
instead of 600 PNG files.
"""

from __future__ import annotations

import json
import math
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from chain_of_modality.errors import DemoFormatError
from chain_of_modality.media.files import file_label, require_file

MASKS_FORMAT = "chain-of-modality-masks"
MASKS_VERSION = 1
INDEX_FILE = "index.json"
LABELS_FILE = "labels.npz"

_MAX_ID = 255  # uint8 label images
_FIX = "regenerate the masks (they come with synthetic demos)"

Box = tuple[int, int, int, int]
"""(x0, y0, x1, y1) [px], x1 and y1 exclusive: ``image[y0:y1, x0:x1]`` is the box."""


class ObjectMasks:
    """Object masks of a demo, read lazily one frame at a time.

    Open with :meth:`open`; frame ``k`` is at ``k / fps`` seconds, as in the video.

    Attributes:
        path: the ``masks/`` folder.
        ids: object name -> label id (1..255).
        fps: frame rate [Hz].
        n_frames: number of label images.
        width: image width [px].
        height: image height [px].
    """

    def __init__(
        self, path: Path, ids: Mapping[str, int], fps: float, n_frames: int, width: int, height: int
    ) -> None:
        self.path = path
        self.ids = dict(ids)
        self.fps = fps
        self.n_frames = n_frames
        self.width = width
        self.height = height
        self._archive: Any = None
        self._cached: tuple[int, np.ndarray] | None = None

    @classmethod
    def open(cls, path: str | Path) -> ObjectMasks:
        """Read and check ``index.json`` and the member list of ``labels.npz`` (no image decoded).

        Raises:
            DemoFormatError: a file is missing or invalid, or the frame count disagrees.
        """
        path = Path(path)
        index_path = path / INDEX_FILE
        require_file(index_path, _FIX)
        label = file_label(index_path)
        try:
            document = json.loads(index_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
            raise DemoFormatError(f"{label}: cannot be read as JSON ({error}); {_FIX}") from None
        masks = cls(path, **_check_index(document, label))
        labels_path = path / LABELS_FILE
        require_file(labels_path, _FIX)
        try:
            with zipfile.ZipFile(labels_path) as archive:
                members = set(archive.namelist())
        except (OSError, zipfile.BadZipFile) as error:
            raise DemoFormatError(
                f"{file_label(labels_path)}: not a readable npz file ({error}); {_FIX}"
            ) from None
        missing = [k for k in range(masks.n_frames) if _member(k) not in members]
        if missing:
            raise DemoFormatError(
                f"{file_label(labels_path)}: lacks {len(missing)} of the {masks.n_frames} frames "
                f"index.json promises (first: frame {missing[0]}); {_FIX}"
            )
        return masks

    def __enter__(self) -> ObjectMasks:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the label archive (reopened if used again)."""
        if self._archive is not None:
            self._archive.close()
            self._archive = None

    @property
    def names(self) -> tuple[str, ...]:
        """Object names in label-id order."""
        return tuple(sorted(self.ids, key=self.ids.__getitem__))

    def labels(self, frame: int) -> np.ndarray:
        """Label image of one frame: (height, width) uint8, 0 = background.

        Raises:
            IndexError: ``frame`` is outside ``0 .. n_frames - 1``.
            DemoFormatError: the stored image is damaged or has the wrong shape.
        """
        if not 0 <= frame < self.n_frames:
            raise IndexError(f"{file_label(self.path)}: frame {frame} is outside 0..{self.n_frames - 1}")
        if self._cached is not None and self._cached[0] == frame:
            return self._cached[1]
        if self._archive is None:
            self._archive = np.load(self.path / LABELS_FILE, allow_pickle=False)
        try:
            image = self._archive[_member(frame).removesuffix(".npy")]
        except (OSError, ValueError, zipfile.BadZipFile) as error:
            raise DemoFormatError(
                f"{file_label(self.path)}: frame {frame} is damaged ({error}); {_FIX}"
            ) from None
        if image.dtype != np.uint8 or image.shape != (self.height, self.width):
            raise DemoFormatError(
                f"{file_label(self.path)}: frame {frame} is {image.dtype} {image.shape}, "
                f"expected uint8 ({self.height}, {self.width}); {_FIX}"
            )
        self._cached = (frame, image)
        return image

    def mask(self, frame: int, name: str) -> np.ndarray:
        """Where object ``name`` is seen in ``frame``: (height, width) bool.

        Raises:
            KeyError: ``name`` is not an object of these masks (the message lists them).
        """
        return self.labels(frame) == self._id(name)

    def boxes(self, frame: int) -> dict[str, Box]:
        """Bounding box of every object seen in ``frame``; objects not seen are left out."""
        image = self.labels(frame)
        boxes = {}
        for name in self.names:
            inside = image == self.ids[name]
            rows, cols = np.flatnonzero(inside.any(axis=1)), np.flatnonzero(inside.any(axis=0))
            if len(rows):
                boxes[name] = (int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1)
        return boxes

    def _id(self, name: str) -> int:
        if name not in self.ids:
            raise KeyError(f"no mask for {name!r}; objects: {', '.join(self.names)}")
        return self.ids[name]


def write_masks(path: str | Path, labels: Iterable[np.ndarray], ids: Mapping[str, int], fps: float) -> int:
    """Write a ``masks/`` folder: ``index.json`` and one compressed label image a frame.

    Args:
        path: the folder to create (its parents must exist).
        labels: (height, width) uint8 label images, one a video frame, all the same size;
            values are 0 (background) or ids from ``ids``.
        ids: object name -> label id in 1..255.
        fps: frame rate [Hz] of the video they belong to.

    Returns:
        Number of frames written.

    Raises:
        ValueError: bad ids, no frames, a frame of the wrong type or size, or a label value
            that names no object.
    """
    _check_ids(ids)
    path = Path(path)
    path.mkdir(exist_ok=True)
    known = np.zeros(_MAX_ID + 1, dtype=bool)
    known[[0, *ids.values()]] = True
    shape: tuple[int, ...] | None = None
    count = 0
    with zipfile.ZipFile(path / LABELS_FILE, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for image in labels:
            if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 2:
                raise ValueError(f"write_masks: frame {count} must be a (height, width) uint8 label image")
            if shape is not None and image.shape != shape:
                raise ValueError(f"write_masks: frame {count} has shape {image.shape}, the first had {shape}")
            shape = image.shape
            unknown = np.flatnonzero((np.bincount(image.ravel(), minlength=_MAX_ID + 1) > 0) & ~known)
            if len(unknown):
                raise ValueError(
                    f"write_masks: frame {count} has label values {unknown.tolist()} naming no object"
                )
            with archive.open(_member(count), "w") as member:
                np.lib.format.write_array(member, np.ascontiguousarray(image), allow_pickle=False)
            count += 1
    if shape is None:
        raise ValueError("write_masks: no frames to write")
    index = {
        "format": MASKS_FORMAT,
        "version": MASKS_VERSION,
        "names": dict(ids),
        "fps": float(fps),
        "n_frames": count,
        "width": int(shape[1]),
        "height": int(shape[0]),
    }
    (path / INDEX_FILE).write_text(json.dumps(index, indent=2) + "\n", encoding="utf-8")
    return count


def _member(frame: int) -> str:
    return f"f{frame:06d}.npy"


def _check_ids(ids: Mapping[str, int]) -> None:
    if not ids:
        raise ValueError("write_masks: no object names")
    for name, value in ids.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"write_masks: object names must be non-empty strings, got {name!r}")
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= _MAX_ID:
            raise ValueError(f"write_masks: id of {name!r} must be an integer in 1..{_MAX_ID}, got {value!r}")
    if len(set(ids.values())) != len(ids):
        raise ValueError(f"write_masks: two objects share an id: {dict(ids)}")


def _check_index(document: Any, label: str) -> dict[str, Any]:
    """The constructor arguments from a parsed ``index.json``."""
    if not isinstance(document, dict):
        raise DemoFormatError(f"{label}: must hold a JSON object; {_FIX}")
    if document.get("format") != MASKS_FORMAT or document.get("version") != MASKS_VERSION:
        raise DemoFormatError(
            f"{label}: format/version is {document.get('format')!r}/{document.get('version')!r}, "
            f"expected {MASKS_FORMAT!r}/{MASKS_VERSION}; {_FIX}"
        )
    names = document.get("names")
    try:
        _check_ids(names if isinstance(names, dict) else {})
    except ValueError as error:
        raise DemoFormatError(f"{label}: names: {str(error).removeprefix('write_masks: ')}; {_FIX}") from None
    fps = document.get("fps")
    if isinstance(fps, bool) or not isinstance(fps, int | float) or not (math.isfinite(fps) and fps > 0):
        raise DemoFormatError(f"{label}: fps must be a positive number, got {fps!r}; {_FIX}")
    sizes = {key: document.get(key) for key in ("n_frames", "width", "height")}
    for key, value in sizes.items():
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise DemoFormatError(f"{label}: {key} must be a positive integer, got {value!r}; {_FIX}")
    return {"ids": names, "fps": float(fps), **sizes}
