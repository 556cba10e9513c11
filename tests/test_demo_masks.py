"""masks/: label images per frame, written compressed and read back one frame at a time."""

import json

import numpy as np
import pytest

from chain_of_modality.demo.masks import ObjectMasks, write_masks
from chain_of_modality.errors import DemoFormatError


def scene(k, width=64, height=48):
    """A still 'bottle' (id 2) and a 'cap' (id 1) moving right by one pixel a frame, gone at k >= 30."""
    labels = np.zeros((height, width), dtype=np.uint8)
    labels[20:48, 10:20] = 2
    if k < 30:
        labels[5:15, 2 + k : 12 + k] = 1
    return labels


@pytest.fixture
def masks_dir(tmp_path):
    path = tmp_path / "masks"
    assert write_masks(path, (scene(k) for k in range(40)), {"cap": 1, "bottle": 2}, 30.0) == 40
    return path


def test_round_trip_and_geometry(masks_dir):
    with ObjectMasks.open(masks_dir) as masks:
        assert masks.names == ("cap", "bottle")
        assert (masks.n_frames, masks.fps, masks.width, masks.height) == (40, 30.0, 64, 48)
        for k in (0, 7, 29, 35):
            np.testing.assert_array_equal(masks.labels(k), scene(k))
            np.testing.assert_array_equal(masks.mask(k, "cap"), scene(k) == 1)
        assert masks.boxes(7) == {"cap": (9, 5, 19, 15), "bottle": (10, 20, 20, 48)}
        assert masks.boxes(35) == {"bottle": (10, 20, 20, 48)}  # the cap is gone: no box
        assert not masks.mask(35, "cap").any()


def test_unknown_object_and_frame(masks_dir):
    masks = ObjectMasks.open(masks_dir)
    with pytest.raises(KeyError, match="no mask for 'lid'; objects: cap, bottle"):
        masks.mask(0, "lid")
    with pytest.raises(IndexError, match="frame 40 is outside 0..39"):
        masks.labels(40)


def test_label_images_compress_well(tmp_path):
    path = tmp_path / "masks"
    write_masks(path, (scene(k % 30, 320, 240) for k in range(90)), {"cap": 1, "bottle": 2}, 30.0)
    raw = 90 * 320 * 240
    assert (path / "labels.npz").stat().st_size < raw / 50


def test_index_must_match_the_archive(masks_dir):
    index = json.loads((masks_dir / "index.json").read_text())
    (masks_dir / "index.json").write_text(json.dumps({**index, "n_frames": 45}))
    with pytest.raises(
        DemoFormatError, match=r"masks/labels.npz: lacks 5 of the 45 frames index.json promises"
    ):
        ObjectMasks.open(masks_dir)
    (masks_dir / "index.json").write_text(json.dumps({**index, "names": {"cap": 0}}))
    with pytest.raises(
        DemoFormatError, match=r"masks/index.json: names: id of 'cap' must be an integer in 1..255"
    ):
        ObjectMasks.open(masks_dir)
    (masks_dir / "index.json").write_text(json.dumps({**index, "fps": "fast"}))
    with pytest.raises(DemoFormatError, match="masks/index.json: fps must be a positive number, got 'fast'"):
        ObjectMasks.open(masks_dir)


def test_damaged_archive(masks_dir):
    (masks_dir / "labels.npz").write_bytes(b"PK not really a zip")
    with pytest.raises(DemoFormatError, match="masks/labels.npz: not a readable npz file"):
        ObjectMasks.open(masks_dir)


def test_write_refuses_bad_labels(tmp_path):
    with pytest.raises(ValueError, match=r"frame 0 has label values \[3\] naming no object"):
        write_masks(tmp_path / "a", [np.full((4, 4), 3, np.uint8)], {"cap": 1}, 30.0)
    with pytest.raises(ValueError, match="two objects share an id"):
        write_masks(tmp_path / "b", [np.zeros((4, 4), np.uint8)], {"cap": 1, "lid": 1}, 30.0)
    with pytest.raises(ValueError, match=r"frame 1 has shape \(5, 4\), the first had \(4, 4\)"):
        write_masks(
            tmp_path / "c", [np.zeros((4, 4), np.uint8), np.zeros((5, 4), np.uint8)], {"cap": 1}, 30.0
        )
    with pytest.raises(ValueError, match="no frames"):
        write_masks(tmp_path / "d", [], {"cap": 1}, 30.0)
