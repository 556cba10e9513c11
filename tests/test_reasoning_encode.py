"""Prompt material: signal tables that keep short hits, fingertip tables, frame choice, JPEGs, hints."""

from __future__ import annotations

import io
import math
import re

import numpy as np
import pytest

from chain_of_modality.hands.tracks import HandTracks
from chain_of_modality.reasoning.encode import (
    FRAME_MAX_SIZE,
    encode_jpeg,
    force_series,
    force_table,
    force_text,
    frame_indices,
    frame_size,
    hand_series,
    hand_table,
    hand_text,
    hints_text,
    time_decimals,
)
from chain_of_modality.signals.events import ForceEvent
from chain_of_modality.signals.force import ForceSignal


def parse_force_table(text: str) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) read back from a force table."""
    header, *rows = text.splitlines()
    offsets = [float(v) for v in header.removeprefix("t_s | force at t + ").removesuffix(" s").split()]
    times, values = [], []
    for row in rows:
        start, numbers = row.split(" | ")
        for offset, number in zip(offsets, numbers.split(), strict=False):
            times.append(float(start) + offset)
            values.append(float(number))
    return np.array(times), np.array(values)


def test_a_hit_shorter_than_a_bin_survives_downsampling():
    values = np.full(60, 0.05)
    values[17] = 0.9  # one frame at 30 fps: a third of a 10 Hz bin
    series = force_series(ForceSignal(values, 30.0, "audio"), 10.0)
    assert len(series.values) == 20
    assert series.values[5] == 0.9 and np.all(np.delete(series.values, 5) == 0.05)


@pytest.mark.parametrize("rate", [10.0, 5.0, 4.0, 2.0, 30.0])
def test_the_force_table_reads_back_as_the_downsampled_signal(rate):
    rng = np.random.default_rng(int(rate))
    values = np.clip(rng.random(137) ** 3, 0, 1)
    series = force_series(ForceSignal(values, 30.0, "emg"), rate)
    times, read = parse_force_table(force_table(series))
    assert np.allclose(times, series.times, atol=0.5 * 10 ** -time_decimals(rate) + 1e-9)
    assert np.allclose(read, series.values, atol=0.005 + 1e-9)  # rounded to 2 decimals, nothing else lost
    rows = force_table(series).splitlines()[1:]
    assert len(rows) == math.ceil(len(series.values) / max(1, round(rate)))  # one row a second


def test_a_rate_above_the_frame_rate_repeats_the_nearest_frame():
    values = np.linspace(0, 1, 10)
    series = force_series(ForceSignal(values, 10.0, "emg"), 30.0)
    assert len(series.values) == 30 and np.isfinite(series.values).all()
    assert series.values[3] == values[1] and series.values[-1] == values[-1]


def test_a_table_of_a_stretch_holds_only_its_rows():
    series = force_series(ForceSignal(np.linspace(0, 1, 90), 30.0, "emg"), 10.0)
    times, _ = parse_force_table(force_table(series, 1.25, 2.05))
    assert times[0] == pytest.approx(1.3) and times[-1] == pytest.approx(2.0)
    assert force_table(series, 5.0, 6.0) == ""


@pytest.mark.parametrize(
    ("rate", "decimals"), [(10, 1), (5, 1), (2, 1), (1, 1), (4, 2), (20, 2), (3, 2), (30, 2)]
)
def test_time_stamps_have_the_decimals_the_rate_needs(rate, decimals):
    assert time_decimals(rate) == decimals


def tracks(n: int = 90, fps: float = 30.0, size: tuple[int, int] = (640, 480)) -> HandTracks:
    """The right hand grips (aperture 60 -> 20 px by 1.0 s), turns its grip 90 degrees counterclockwise
    on screen from 1.1 to 2.0 s, opens again from 2.2 s; the left hand is never seen."""
    t = np.arange(n) / fps
    aperture = np.interp(t, [0, 0.8, 1.0, 2.2, 2.4, 10], [60, 60, 20, 20, 60, 60])
    angle = np.radians(np.interp(t, [0, 1.1, 2.0, 10], [0, 0, 90, 90]))
    centre = np.array([300.0, 200.0]) + np.stack([40 * t, np.zeros(n)], axis=1)
    half = (aperture / 2)[:, None] * np.stack([np.cos(angle), -np.sin(angle)], axis=1)  # y down on screen
    points = np.full((n, 2, 2, 2), np.nan)
    points[:, 1, 0], points[:, 1, 1] = centre - half, centre + half
    confidence = np.full((n, 2), np.nan)
    confidence[:, 1] = 0.9
    return HandTracks(fps, *size, "test", t, points, confidence, np.zeros((n, 2), dtype=bool))


def test_the_fingertip_table_gives_integer_pixels_of_the_frames_and_dashes_for_unseen_hands():
    hands = tracks()
    series = hand_series(hands, 10.0, (320, 240))
    header, first, *_ = hand_table(series).splitlines()
    assert header == "t_s L_thumb L_middle R_thumb R_middle"
    cells = first.split()
    assert cells[:3] == ["0.0", "-", "-"]
    # The mean over the bin's frames 0-2, halved from the 640x480 video to the 320x240 frames.
    thumb = hands.points[:3, 1, 0].mean(axis=0) / 2
    assert cells[3] == f"{round(thumb[0])},{round(thumb[1])}"
    assert all(
        re.fullmatch(r"-|\d+,\d+", cell)
        for row in hand_table(series).splitlines()[1:]
        for cell in row.split()[1:]
    )
    assert hand_text(hands, 10.0).splitlines()[1].split()[3] == f"{round(thumb[0] * 2)},{round(thumb[1] * 2)}"


@pytest.mark.parametrize(
    ("video", "expected"), [((640, 480), (512, 384)), ((256, 192), (256, 192)), ((1920, 1080), (512, 288))]
)
def test_frames_shrink_into_one_tile_and_never_grow(video, expected):
    assert frame_size(*video) == expected
    assert expected[0] <= FRAME_MAX_SIZE[0] and expected[1] <= FRAME_MAX_SIZE[1]


def test_frames_are_jpegs_of_the_asked_size():
    from PIL import Image

    rgb = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    with Image.open(io.BytesIO(encode_jpeg(rgb, (512, 384)))) as image:
        assert (image.format, image.size) == ("JPEG", (512, 384))


def test_even_frames_span_the_video():
    assert frame_indices(212, 30.0, 8, "even") == [0, 30, 60, 90, 121, 151, 181, 211]
    assert frame_indices(5, 30.0, 8, "even") == [0, 1, 2, 3, 4]


def test_event_frames_sit_at_the_event_boundaries_then_fill_the_largest_gaps():
    events = [ForceEvent(1.0, 2.0, 0.5, "medium"), ForceEvent(4.0, 5.0, 0.9, "firm")]
    chosen = frame_indices(300, 30.0, 8, "events", events)
    assert {30, 60, 120, 150} <= set(chosen) and {0, 299} <= set(chosen) and len(chosen) == 8
    few = frame_indices(300, 30.0, 3, "events", events)
    assert len(few) == 3 and set(few) <= {30, 60, 120, 150}  # more boundaries than frames: boundaries only
    assert frame_indices(300, 30.0, 4, "events", []) == [0, 149, 224, 299]


def test_hints_say_what_the_tools_detect_in_each_modality():
    hands = tracks()
    event = ForceEvent(0.85, 2.3, 0.81, "firm", held=0.72)
    hints = hints_text([event], hands)
    assert hints.force.splitlines()[1] == "1. 0.85-2.30 s: firm (held 0.72, peak 0.81)"
    grips = hints.hand
    close = re.search(
        r"(\d\.\d\d) s: right grip closes \((\d+) -> (\d+) px\), turns (\d+) degrees counterclockwise on "
        r"screen while fully closed \((\d\.\d\d)-(\d\.\d\d) s\)",
        grips,
    )
    assert close and 0.75 <= float(close[1]) <= 1.0 and int(close[2]) >= 55 and int(close[3]) <= 25
    assert 75 <= int(close[4]) <= 95 and float(close[1]) < float(close[5]) < float(close[6])
    assert re.search(r"\d\.\d\d s: right grip opens", grips)
    motion = grips.split("Hand motion during each force event")[1]
    turning = r"right hand path \d+ px, turns \d+ degrees counterclockwise on screen"
    assert re.search(rf"1\. 0\.85-2\.30 s: {turning}; left hand not seen", motion)
    # Without force events the hand hints cannot speak of them.
    alone = hints_text(None, hands)
    assert alone.force is None and "force event" not in alone.hand
    assert hints_text([], None) == type(hints)(
        "Detected force events (signal tools; they can miss or merge events):\nnone", None
    )


def test_force_text_is_the_whole_table():
    signal = ForceSignal(np.linspace(0, 1, 45), 30.0, "emg")
    assert force_text(signal, 10.0) == force_table(force_series(signal, 10.0))


def test_hints_leave_out_a_hand_reported_twice():
    """MediaPipe reports a hand on both sides at once: the phantom copy gets no grip changes."""
    n = 60
    times = np.arange(n) / 30.0
    aperture = np.interp(np.arange(n), [0, 20, 30, n - 1], [60.0, 60.0, 15.0, 15.0])
    points = np.full((n, 2, 2, 2), np.nan)
    points[:, 0, 0] = [200.0, 300.0]
    points[:, 0, 1, 0], points[:, 0, 1, 1] = 200.0 + aperture, 300.0
    points[10:40, 1] = points[10:40, 0] + 2.0  # the left hand, reported as the right one too
    seen = np.isfinite(points[:, :, 0, 0])
    tracks = HandTracks(
        fps=30.0,
        width=640,
        height=480,
        source="mediapipe",
        times=times,
        points=points,
        confidence=np.where(seen, 0.9, np.nan),
        interpolated=np.zeros((n, 2), dtype=bool),
        hand_size=np.where(seen, 70.0, np.nan),
    )
    hints = hints_text(None, tracks).hand
    assert "left grip closes" in hints and "right grip" not in hints
