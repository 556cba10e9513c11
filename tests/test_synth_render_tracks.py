"""Tracker-like fingertip tracks: noise by level, occlusion and image-border losses, swaps."""

# ruff: noqa: E402  (MUJOCO_GL must be set before mujoco is imported)

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render on the CPU, headless

import numpy as np
import pytest

from chain_of_modality.errors import SignalError
from chain_of_modality.hands.tracks import HandTracks
from chain_of_modality.synth.tracks import TRACKER_SOURCE, simulate_tracker

FPS = 30.0
SIZE = (640, 480)


def _truth(n: int = 900) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two hands moving in circles, far apart: left around (200, 300), right around (440, 300)."""
    t = np.arange(n) / FPS
    pixels = np.zeros((n, 2, 2, 2))
    for h, cx in enumerate((200.0, 440.0)):
        for tip, dx in enumerate((-15.0, 15.0)):
            pixels[:, h, tip, 0] = cx + dx + 40 * np.cos(t)
            pixels[:, h, tip, 1] = 300 + 40 * np.sin(t)
    return pixels, np.zeros((n, 2, 2), dtype=bool), np.full((n, 2), 60.0)


def _errors(tracks: HandTracks, pixels: np.ndarray) -> np.ndarray:
    seen = tracks.seen
    return np.linalg.norm(tracks.points[seen] - pixels[seen], axis=-1).ravel()


def test_tracker_error_grows_with_the_noise_level() -> None:
    pixels, occluded, size = _truth()
    medians = []
    for noise in ("low", "medium", "high"):
        tracks = simulate_tracker(pixels, occluded, size, FPS, SIZE, noise, np.random.default_rng(0))
        assert tracks.source == TRACKER_SOURCE and tracks.n_frames == len(pixels)
        medians.append(np.median(_errors(tracks, pixels)))
    assert medians[0] < medians[1] < medians[2]
    assert 0.3 < medians[0] < 3.0 and medians[2] < 12.0


def test_hidden_or_outside_hands_are_lost_and_one_hidden_tip_costs_accuracy() -> None:
    pixels, occluded, size = _truth(300)
    occluded[100:150, 0] = True  # both tips of the left hand behind an object
    occluded[150:300, 1, 1] = True  # the right middle fingertip behind an object
    pixels[200:220, 1, :, 0] += 700  # the right hand leaves the image
    tracks = simulate_tracker(pixels, occluded, size, FPS, SIZE, "low", np.random.default_rng(1))
    assert not tracks.seen[100:150, 0].any()
    assert not tracks.seen[200:220, 1].any()
    assert tracks.seen[:100].mean() > 0.9
    clear = np.linalg.norm(tracks.points[:100, 1] - pixels[:100, 1], axis=-1)[tracks.seen[:100, 1]]
    guessed = tracks.points[230:300, 1, 1] - pixels[230:300, 1, 1]
    guessed = np.linalg.norm(guessed[tracks.seen[230:300, 1]], axis=-1)
    assert np.median(guessed) > 2 * np.median(clear)
    assert np.nanmean(tracks.confidence[230:300, 1]) < np.nanmean(tracks.confidence[:100, 1])


def test_high_noise_swaps_hands_for_a_few_frames_and_loses_some() -> None:
    pixels, occluded, size = _truth(3000)
    tracks = simulate_tracker(pixels, occluded, size, FPS, SIZE, "high", np.random.default_rng(2))
    both = tracks.seen.all(axis=1)
    left_x = tracks.points[:, 0, 0, 0]
    swapped = both & (left_x > 320)
    assert 0 < swapped.sum() < 0.1 * len(pixels)
    assert 0.01 < (~tracks.seen).mean() < 0.2


def test_tracks_are_reproducible_and_valid_hands_json() -> None:
    pixels, occluded, size = _truth(200)
    one = simulate_tracker(pixels, occluded, size, FPS, SIZE, "medium", np.random.default_rng(5))
    two = simulate_tracker(pixels, occluded, size, FPS, SIZE, "medium", np.random.default_rng(5))
    np.testing.assert_array_equal(one.points, two.points)
    again = HandTracks.from_json(one.to_json())
    np.testing.assert_allclose(again.points, one.points, atol=1e-3)


def test_unknown_noise_level_is_refused() -> None:
    pixels, occluded, size = _truth(10)
    with pytest.raises(SignalError, match="unknown noise level 'extreme': choose one of low, medium, high"):
        simulate_tracker(pixels, occluded, size, FPS, SIZE, "extreme", np.random.default_rng(0))


def test_true_tracks_keep_hands_in_the_image_and_say_how_much_is_hidden() -> None:
    from chain_of_modality.synth.tracks import TRUTH_SOURCE, true_tracks

    pixels, occluded, size = _truth(60)
    pixels[10:20, 1, 0, 0] = 700.0  # the right thumb leaves the image
    occluded[30:40, 0, 1] = True  # the left middle fingertip behind an object
    occluded[40:50, 0] = True  # the whole left hand behind it
    tracks = true_tracks(pixels, occluded, size, FPS, SIZE)
    assert tracks.source == TRUTH_SOURCE
    assert not tracks.seen[10:20, 1].any() and tracks.seen[:10, 1].all()
    np.testing.assert_array_equal(tracks.points[tracks.seen], pixels[tracks.seen])
    assert (tracks.confidence[30:40, 0] == 0.5).all() and (tracks.confidence[40:50, 0] == 0.0).all()
    assert (tracks.confidence[:30, 0] == 1.0).all()
