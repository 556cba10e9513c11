"""HandTracks: validation, hands.json round trip and corruption, gap filling, resampling."""

import json

import numpy as np
import pytest

from chain_of_modality.errors import DemoFormatError, SignalError
from chain_of_modality.hands.tracks import (
    HandTracks,
    clean_tracks,
    fill_gaps,
    load_hands_json,
    save_hands_json,
)

FPS = 30.0


def make_tracks(n=30, fps=FPS, seen_left=None, seen_right=None, hand_size=True):
    """Left hand moving right at 30 px/s, right hand moving down at 60 px/s; masks hide frames."""
    times = np.arange(n) / fps
    points = np.empty((n, 2, 2, 2))
    points[:, 0, 0] = np.stack([100 + 30 * times, np.full(n, 200.0)], axis=1)
    points[:, 0, 1] = points[:, 0, 0] + [0.0, -40.0]
    points[:, 1, 0] = np.stack([np.full(n, 400.0), 100 + 60 * times], axis=1)
    points[:, 1, 1] = points[:, 1, 0] + [25.0, -30.0]
    confidence = np.stack([np.linspace(0.5, 0.9, n), np.full(n, 0.8)], axis=1)
    sizes = np.stack([np.full(n, 80.0), np.linspace(60, 90, n)], axis=1) if hand_size else None
    for h, seen in enumerate((seen_left, seen_right)):
        if seen is not None:
            points[~seen, h] = np.nan
            confidence[~seen, h] = np.nan
            if sizes is not None:
                sizes[~seen, h] = np.nan
    return HandTracks(
        fps=fps,
        width=640,
        height=480,
        source="synthetic",
        times=times,
        points=points,
        confidence=confidence,
        interpolated=np.zeros((n, 2), dtype=bool),
        hand_size=sizes,
    )


def hidden(n, *ranges):
    seen = np.ones(n, dtype=bool)
    for start, stop in ranges:
        seen[start:stop] = False
    return seen


def test_hand_view_and_frame_count():
    tracks = make_tracks()
    assert tracks.n_frames == 30
    left = tracks.hand("left")
    assert left.shape == (30, 2, 2)
    np.testing.assert_allclose(left[10, 0], [110.0, 200.0])
    np.testing.assert_allclose(tracks.hand("right")[15, 1], [425.0, 100 + 30 - 30])
    with pytest.raises(SignalError, match="unknown hand 'Left'; valid hands: left, right"):
        tracks.hand("Left")


def test_half_seen_hand_is_rejected():
    tracks = make_tracks()
    points = tracks.points.copy()
    points[3, 0, 1, 0] = np.nan  # one coordinate of one tip missing
    with pytest.raises(SignalError, match="both tips and its confidence finite"):
        HandTracks(**{**tracks.__dict__, "points": points})


def test_json_round_trip_keeps_tracks_gaps_and_flags(tmp_path):
    tracks = fill_gaps(make_tracks(seen_left=hidden(30, (5, 8), (12, 25)), seen_right=hidden(30, (0, 4))))
    path = tmp_path / "hands.json"
    save_hands_json(tracks, path)
    loaded = load_hands_json(path)
    assert (loaded.fps, loaded.width, loaded.height, loaded.source) == (FPS, 640, 480, "synthetic")
    np.testing.assert_allclose(loaded.times, tracks.times, atol=1e-6)
    np.testing.assert_allclose(loaded.points, tracks.points, atol=1e-3, equal_nan=True)
    np.testing.assert_allclose(loaded.confidence, tracks.confidence, atol=1e-4, equal_nan=True)
    np.testing.assert_allclose(loaded.hand_size, tracks.hand_size, atol=1e-3, equal_nan=True)
    np.testing.assert_array_equal(loaded.interpolated, tracks.interpolated)
    assert loaded.interpolated[5:8, 0].all() and not loaded.interpolated[:5, 0].any()
    # The file follows the documented layout: pixels as [x, y], null for an unseen hand, no NaN token.
    text = path.read_text()
    assert "NaN" not in text
    document = json.loads(text)
    assert document["frames"][0]["hands"]["right"] is None
    left = document["frames"][6]["hands"]["left"]
    assert set(left) == {"thumb_tip", "middle_tip", "confidence", "interpolated", "hand_size"}
    assert left["interpolated"] is True and len(left["thumb_tip"]) == 2
    assert not list(tmp_path.glob(".hands.json.*"))  # the temporary file was renamed away


def test_json_without_hand_size_loads_with_none():
    document = make_tracks(hand_size=False).to_json()
    assert "hand_size" not in document["frames"][0]["hands"]["left"]
    assert HandTracks.from_json(document).hand_size is None


def corrupt(document_edit):
    document = make_tracks(n=4).to_json()
    document_edit(document)
    return document


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda d: d.__setitem__("frames", 4),
            r"^hands.json: frames: Input should be a valid array \(got 4\)",
        ),
        (lambda d: d.pop("fps"), "^hands.json: lacks the key 'fps'"),
        (
            lambda d: d.__setitem__("width", "640"),
            r'^hands.json: width: Input should be a valid integer \(got "640"\)',
        ),
        (
            lambda d: d["frames"][2]["hands"]["left"]["thumb_tip"].__setitem__(0, float("nan")),
            r"^hands.json: frames\[2\].hands.left.thumb_tip\[0\]: Input should be a finite .* \(got nan\)",
        ),
        (
            lambda d: d["frames"][1]["hands"]["right"].pop("confidence"),
            r"^hands.json: frames\[1\].hands.right: lacks the key 'confidence'",
        ),
        (
            lambda d: d["frames"][3]["hands"]["right"].__setitem__("interpolated", 0),
            r"^hands.json: frames\[3\].hands.right.interpolated: Input should be a valid boolean \(got 0\)",
        ),
        (
            lambda d: d["frames"][0]["hands"]["left"].__setitem__("middle_tip", [1.0]),
            r"^hands.json: frames\[0\].hands.left.middle_tip: List should have at least 2 .* \(got \[1.0\]\)",
        ),
        (
            lambda d: d["frames"][2].__setitem__("t", 0.0),
            r"^hands.json: frames\[2\].t = 0.0 does not increase",
        ),
        (
            lambda d: d["frames"][0]["hands"].__setitem__("Left", None),
            r"^hands.json: frames\[0\].hands: unknown key 'Left'",
        ),
        (
            lambda d: d["frames"][0]["hands"]["left"].__setitem__("confidence", 1.5),
            r"^hands.json: frames\[0\].hands.left.confidence: Input should be less .* to 1 \(got 1.5\)",
        ),
    ],
)
def test_corrupt_document_names_frame_and_field(edit, message):
    with pytest.raises(DemoFormatError, match=message):
        HandTracks.from_json(corrupt(edit))


def test_corrupt_files_raise_demo_format_error_with_path(tmp_path):
    bad_json = tmp_path / "bad.json"
    bad_json.write_text('{"fps": 30, "frames": [')
    with pytest.raises(DemoFormatError, match=r"bad.json: not valid JSON .* line 1"):
        load_hands_json(bad_json)
    nan_json = tmp_path / "nan.json"
    document = make_tracks(n=3).to_json()
    nan_json.write_text(json.dumps(document).replace('"thumb_tip": [100.0', '"thumb_tip": [NaN', 1))
    assert "NaN" in nan_json.read_text()
    with pytest.raises(
        DemoFormatError,
        match=r"nan.json: frames\[0\].hands.left.thumb_tip\[0\]: Input should be a finite number",
    ):
        load_hands_json(nan_json)
    with pytest.raises(DemoFormatError, match="missing.json: no such file"):
        load_hands_json(tmp_path / "missing.json")


def test_fill_gaps_bridges_short_gaps_only():
    # At 30 fps, 0.2 s is 6 frames: a 3-frame gap is filled, a 13-frame gap and the leading gap are not.
    tracks = make_tracks(seen_left=hidden(30, (5, 8), (12, 25)), seen_right=hidden(30, (0, 4)))
    filled = fill_gaps(tracks, max_gap_s=0.2)
    truth = make_tracks()
    np.testing.assert_allclose(filled.points[5:8, 0], truth.points[5:8, 0])  # linear motion is recovered
    np.testing.assert_allclose(filled.confidence[5:8, 0], truth.confidence[5:8, 0])
    assert filled.interpolated[5:8, 0].all()
    assert np.isnan(filled.points[12:25, 0]).all() and not filled.interpolated[12:25, 0].any()
    assert np.isnan(filled.points[:4, 1]).all()  # nothing to interpolate from before the first sighting
    assert filled.interpolated.sum() == 3
    np.testing.assert_array_equal(
        filled.points[~np.isnan(tracks.points)], tracks.points[~np.isnan(tracks.points)]
    )
    assert np.isnan(tracks.points[5, 0]).all()  # the input is untouched


def test_fill_gaps_limit_is_inclusive_in_frames():
    tracks = make_tracks(seen_left=hidden(30, (2, 8), (10, 17)))  # gaps of 6 and 7 frames
    filled = fill_gaps(tracks, max_gap_s=6 / FPS)
    assert filled.seen[2:8, 0].all() and not filled.seen[10:17, 0].any()
    assert fill_gaps(tracks, max_gap_s=0).interpolated.sum() == 0
    with pytest.raises(SignalError, match="max_gap_s must be a non-negative"):
        fill_gaps(tracks, max_gap_s=-1)


def test_resample_linear_and_nearest():
    tracks = make_tracks(n=30, seen_right=hidden(30, (10, 20)))
    linear = tracks.resample(60.0, 62)
    assert linear.n_frames == 62 and linear.fps == 60.0
    np.testing.assert_allclose(linear.times, np.arange(62) / 60)
    # Left hand moves linearly, so linear resampling reproduces it between the source frames.
    np.testing.assert_allclose(linear.points[:59, 0, 0, 0], 100 + 30 * np.arange(59) / 60)
    # Half a source frame past the end holds the last frame; further out there is no hand.
    np.testing.assert_allclose(linear.points[59, 0], tracks.points[-1, 0])
    assert np.isnan(linear.points[60:, 0]).all()
    # Right hand: hidden over source frames 10..19 -> target frames 20..39 (plus the blended edge at 19).
    assert not linear.seen[19:40, 1].any() and linear.seen[18, 1] and linear.seen[40, 1]
    nearest = tracks.resample(10.0, 10, method="nearest")
    np.testing.assert_allclose(nearest.points[:, 0], tracks.points[::3, 0])
    with pytest.raises(SignalError, match="unknown method 'cubic'"):
        tracks.resample(10.0, 10, method="cubic")


def _with_points(tracks, points):
    return HandTracks(
        fps=tracks.fps,
        width=tracks.width,
        height=tracks.height,
        source=tracks.source,
        times=tracks.times,
        points=points,
        confidence=np.where(np.isfinite(points[:, :, 0, 0]), 0.8, np.nan),
        interpolated=tracks.interpolated,
        hand_size=tracks.hand_size,
    )


def test_clean_tracks_drops_a_hand_reported_on_both_sides_from_the_side_it_does_not_continue():
    tracks = make_tracks(n=40)
    points = tracks.points.copy()
    points[20:25, 1] = points[20:25, 0] + 3.0  # the left hand, reported as the right one as well
    cleaned = clean_tracks(_with_points(tracks, points))
    assert cleaned.seen[:, 0].all()
    assert not cleaned.seen[20:25, 1].any() and cleaned.seen[:20, 1].all() and cleaned.seen[25:, 1].all()
    np.testing.assert_array_equal(cleaned.points[:, 0], tracks.points[:, 0])
    # The right hand reported twice, on the left too: this time the left side loses those frames.
    points = tracks.points.copy()
    points[20:25, 0] = points[20:25, 1] - 3.0
    cleaned = clean_tracks(_with_points(tracks, points))
    assert cleaned.seen[:, 1].all() and not cleaned.seen[20:25, 0].any()


def test_clean_tracks_drops_a_tip_that_jumps_and_fill_gaps_bridges_it():
    tracks = make_tracks(n=40)
    points = tracks.points.copy()
    points[15:17, 1, 0] += [150.0, 60.0]  # the right thumb tip, hidden, jumps to the hand's far edge
    cleaned = clean_tracks(_with_points(tracks, points))
    assert not cleaned.seen[15:17, 1].any()
    assert cleaned.seen[:, 0].all() and cleaned.seen[:15, 1].all() and cleaned.seen[17:, 1].all()
    bridged = fill_gaps(cleaned)
    np.testing.assert_allclose(bridged.points[15:17, 1], tracks.points[15:17, 1], atol=1e-6)


def test_clean_tracks_keeps_fast_motion_of_the_whole_hand_and_jitter():
    # A strike: the whole hand swings down 40 px a frame and back up (both tips together), with
    # 3 px of jitter on every tip: nothing to drop, the very tracks come back.
    tracks = make_tracks(n=40)
    points = tracks.points.copy()
    swing = np.concatenate([np.zeros(10), 40.0 * np.arange(1, 11), 40.0 * np.arange(10, 0, -1), np.zeros(10)])
    points[:, 0, :, 1] += swing[:, None]
    points += np.random.default_rng(3).normal(0, 3.0, points.shape)
    jittered = _with_points(tracks, points)
    assert clean_tracks(jittered) is jittered
