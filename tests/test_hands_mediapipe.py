"""MediaPipe Hands on the bundled real photos, and on a video made by moving one of them."""

import io
import json
from pathlib import Path

import av
import cv2
import numpy as np
import pytest

from chain_of_modality.demo.manifest import DemoManifest
from chain_of_modality.demo.tracking import track_any
from chain_of_modality.errors import DemoFormatError, SignalError
from chain_of_modality.hands import track_image, track_path, track_video
from chain_of_modality.hands.tracks import HANDS

PHOTOS = Path(__file__).parent / "data" / "hand-photos"
TWO_HANDS = PHOTOS / "two-hands-gestures.jpg"

# Hand regions and fingertips in two-hands-gestures.jpg, annotated by eye (not by MediaPipe), [px].
OK_SIGN_BOX = (250, 150, 395, 350)  # x0, y0, x1, y1: the woman's raised hand making an OK sign
THUMBS_UP_BOX = (400, 275, 510, 435)  # the thumbs-up hand in the middle of the picture
OK_SIGN_MIDDLE_TIP = (326, 162)  # the tallest finger of the OK sign
THUMBS_UP_THUMB_TIP = (445, 289)  # the raised thumb
TIP_TOLERANCE_PX = 20.0

VIDEO_FPS = 25
VIDEO_FRAMES = 20
SHIFT_PER_FRAME = (2, 2)  # the picture moves right and down by this much every frame [px]
CROP = (40, 40, 800, 520)  # x0, y0 of frame 0, frame width, height


def inside(point, box):
    x0, y0, x1, y1 = box
    return x0 <= point[0] <= x1 and y0 <= point[1] <= y1


def read_rgb(path):
    return cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)


def moving_photo_frames():
    """Frame k shows the photo shifted by k * SHIFT_PER_FRAME: a window sliding the other way."""
    photo = read_rgb(TWO_HANDS)
    x0, y0, width, height = CROP
    dx, dy = SHIFT_PER_FRAME
    return [
        photo[y0 - k * dy : y0 - k * dy + height, x0 - k * dx : x0 - k * dx + width].copy()
        for k in range(VIDEO_FRAMES)
    ]


def photo_to_frame(point, k):
    """Where a photo pixel appears in frame k."""
    x0, y0, _, _ = CROP
    dx, dy = SHIFT_PER_FRAME
    return np.asarray(point, dtype=float) - [x0, y0] + k * np.asarray([dx, dy])


@pytest.fixture(scope="module")
def moving_video(tmp_path_factory):
    path = tmp_path_factory.mktemp("video") / "moving.mp4"
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=VIDEO_FPS)
        stream.width, stream.height, stream.pix_fmt = CROP[2], CROP[3], "yuv420p"
        for frame in moving_photo_frames():
            container.mux(stream.encode(av.VideoFrame.from_ndarray(frame, format="rgb24")))
        container.mux(stream.encode())
    return path


@pytest.fixture(scope="module")
def video_tracks(moving_video):
    return track_path(moving_video)


def test_both_hands_found_in_photo_with_tips_in_their_hands():
    tracks = track_path(TWO_HANDS)
    assert (tracks.n_frames, tracks.width, tracks.height) == (1, 848, 565)
    assert tracks.source == "mediapipe-hands-0.10.21-full"
    assert tracks.seen.all(), "both hands must be found"
    assert np.all((tracks.confidence > 0.5) & (tracks.confidence <= 1.0))
    # MediaPipe calls both hands "Left"; unmirrored, that means "right", and the hand it is surer
    # about (the thumbs-up) keeps it, so the OK sign becomes the left hand.
    sides = {"left": OK_SIGN_BOX, "right": THUMBS_UP_BOX}
    for side, box in sides.items():
        for tip in tracks.hand(side)[0]:
            assert inside(tip, box), f"{side} tip {tip} outside {box}"
    assert np.linalg.norm(tracks.hand("left")[0, 1] - OK_SIGN_MIDDLE_TIP) < TIP_TOLERANCE_PX
    assert np.linalg.norm(tracks.hand("right")[0, 0] - THUMBS_UP_THUMB_TIP) < TIP_TOLERANCE_PX
    # Hand sizes are plausible for hands about 100-200 px tall in this picture.
    assert np.all((tracks.hand_size > 40) & (tracks.hand_size < 150))


def test_mirrored_keeps_mediapipe_labels():
    tracks = track_image(read_rgb(TWO_HANDS), mirrored=True)
    assert inside(tracks.hand("left")[0, 0], THUMBS_UP_BOX)
    assert inside(tracks.hand("right")[0, 1], OK_SIGN_BOX)


def test_photo_without_detectable_hand_gives_empty_tracks():
    tracks = track_path(PHOTOS / "hands-2.jpg")
    assert tracks.n_frames == 1 and (tracks.width, tracks.height) == (600, 450)
    assert not tracks.seen.any()
    assert np.isnan(tracks.points).all() and np.isnan(tracks.confidence).all()
    assert tracks.to_json()["frames"][0]["hands"] == {"left": None, "right": None}


def test_video_tips_follow_the_motion_with_stable_identity(video_tracks):
    tracks = video_tracks
    assert (tracks.n_frames, tracks.width, tracks.height, tracks.fps) == (VIDEO_FRAMES, 800, 520, VIDEO_FPS)
    np.testing.assert_allclose(tracks.times, np.arange(VIDEO_FRAMES) / VIDEO_FPS)
    assert tracks.seen.sum(axis=0).min() >= VIDEO_FRAMES - 2, "tips found in most frames"
    frames = np.arange(VIDEO_FRAMES)
    for side in HANDS:
        seen = tracks.seen[:, HANDS.index(side)]
        for tip in range(2):
            for axis in range(2):
                slope = np.polyfit(frames[seen], tracks.hand(side)[seen, tip, axis], 1)[0]
                assert slope == pytest.approx(SHIFT_PER_FRAME[axis], abs=0.5), (side, tip, axis)
    # Identity: the same physical hand on the same side in every frame, as on the photo. Both hands
    # are labelled "Left" throughout and from frame 1 on the OK sign gets the higher score, so the
    # labels alone would swap the sides here; continuity must keep them.
    for k in frames:
        if tracks.seen[k, 1]:
            assert np.linalg.norm(tracks.hand("right")[k, 0] - photo_to_frame(THUMBS_UP_THUMB_TIP, k)) < 25
        if tracks.seen[k, 0]:
            assert np.linalg.norm(tracks.hand("left")[k, 1] - photo_to_frame(OK_SIGN_MIDDLE_TIP, k)) < 25


def test_demo_folder_uses_its_video_and_mirrored_flag(moving_video, video_tracks, tmp_path):
    from rich.console import Console

    (tmp_path / "video.mp4").write_bytes(moving_video.read_bytes())
    manifest = DemoManifest(
        fps=VIDEO_FPS,
        n_frames=VIDEO_FRAMES,
        width=CROP[2],
        height=CROP[3],
        modalities=("image", "hand"),
        mirrored=True,
    )
    (tmp_path / "demo.json").write_text(json.dumps(manifest.to_json()))
    console_output = io.StringIO()
    tracks, target = track_any(tmp_path, progress_console=Console(file=console_output, force_terminal=True))
    assert target == tmp_path / "hands.json"
    assert tracks.n_frames == VIDEO_FRAMES
    # demo.json says mirrored, so MediaPipe's labels are kept and the sides come out swapped.
    np.testing.assert_allclose(tracks.hand("left"), video_tracks.hand("right"), equal_nan=True)
    np.testing.assert_allclose(tracks.hand("right"), video_tracks.hand("left"), equal_nan=True)
    assert "tracking hands" in console_output.getvalue()
    tracks, target = track_any(TWO_HANDS)
    assert target == TWO_HANDS.with_name("two-hands-gestures.hands.json") and tracks.n_frames == 1


def test_stride_interpolates_skipped_frames_close_to_full_tracking(video_tracks):
    calls = []
    frames = moving_photo_frames()
    strided = track_video(frames, VIDEO_FPS, stride=3, progress=calls.append)
    assert calls == list(range(1, VIDEO_FRAMES + 1))
    assert strided.source.endswith("-stride3")
    skipped = np.arange(VIDEO_FRAMES) % 3 != 0
    skipped[-1] = False  # the last frame is always tracked
    both = strided.seen & video_tracks.seen
    assert strided.interpolated[skipped][both[skipped]].all()
    assert both.sum() >= 2 * VIDEO_FRAMES - 4
    # Video-codec frames differ slightly from the raw ones; the tips still agree within a few px.
    difference = np.abs(strided.points - video_tracks.points)[both]
    assert np.median(difference) < 3.0 and difference.max() < 12.0


def test_native_start_up_chatter_is_silenced(capfd):
    track_image(read_rgb(TWO_HANDS))
    err = capfd.readouterr().err
    assert "XNNPACK" not in err and "inference_feedback_manager" not in err


def test_bad_inputs_give_one_line_errors(tmp_path):
    with pytest.raises(SignalError, match=r"frame 0: expected an \(H, W, 3\) uint8 RGB image, got float64"):
        track_video([np.zeros((8, 8, 3))], 30)
    with pytest.raises(SignalError, match=r"frame 1: size \(8, 9, 3\) differs"):
        track_video([np.zeros((8, 8, 3), np.uint8), np.zeros((8, 9, 3), np.uint8)], 30)
    with pytest.raises(SignalError, match="the video has no frame"):
        track_video([], 30)
    with pytest.raises(SignalError, match="fps must be a positive frame rate"):
        track_video([], 0)
    garbage_video = tmp_path / "broken.mp4"
    garbage_video.write_bytes(b"\x00\x01 not a video" * 100)
    with pytest.raises(DemoFormatError, match=r"broken.mp4: .*cannot open"):
        track_path(garbage_video)
    garbage_image = tmp_path / "broken.jpg"
    garbage_image.write_bytes(b"not a jpeg")
    with pytest.raises(DemoFormatError, match="broken.jpg: cannot read as an image"):
        track_path(garbage_image)
    with pytest.raises(DemoFormatError, match="is a folder; pass a video or image file"):
        track_path(tmp_path)
    with pytest.raises(DemoFormatError, match="nothing.mp4: no such file"):
        track_path(tmp_path / "nothing.mp4")


def test_a_frame_with_three_hands_keeps_two_and_says_so_in_the_notes(monkeypatch):
    """MediaPipe's video mode can report more hands than it was asked for: tracking goes on."""
    from chain_of_modality.hands import mediapipe_tracker
    from chain_of_modality.hands.tracks import HandTracks

    def landmarks(x: float) -> np.ndarray:
        points = np.zeros((21, 2))
        points[:, 0], points[:, 1] = x, 100.0
        points[9] += (0.0, -40.0)  # the middle knuckle 40 px above the wrist: the hand's size
        points[[4, 12]] += ((-10.0, -50.0), (0.0, -80.0))
        return points

    class FakeHands:  # stands in for MediaPipe's graph: a left and a right hand, and a stranger in frame 2
        def __init__(self, *, static_image_mode: bool) -> None:
            self.frame = -1

        def __enter__(self):
            return self

        def __exit__(self, *exc_info) -> None:
            pass

        def detect(self, rgb):
            self.frame += 1
            hands = [(landmarks(100 + self.frame), 0.9, "Right"), (landmarks(300 - self.frame), 0.9, "Left")]
            return hands + [(landmarks(200), 0.99, "Left")] if self.frame == 2 else hands

    monkeypatch.setattr(mediapipe_tracker, "_Hands", FakeHands)
    frames = [np.zeros((160, 400, 3), dtype=np.uint8)] * 5
    tracks = track_video(frames, fps=30.0)
    assert tracks.seen.all()
    np.testing.assert_allclose(tracks.hand("left")[:, 1, 0], 100 + np.arange(5))  # the stranger is dropped
    np.testing.assert_allclose(tracks.hand("right")[:, 1, 0], 300 - np.arange(5))
    assert (
        tracks.notes == "1 frame had more than two hands; kept the two most consistent with the tracks so far"
    )
    assert HandTracks.from_json(json.loads(json.dumps(tracks.to_json()))).notes == tracks.notes


def test_a_hand_reported_twice_is_kept_once_and_distinct_extra_hands_stay():
    from chain_of_modality.hands.mediapipe_tracker import distinct_hands

    def hand(x: float) -> np.ndarray:  # 21 landmarks: wrist at (x, 300), the rest 60 px up
        landmarks = np.tile([x, 240.0], (21, 1))
        landmarks[0] = (x, 300.0)
        return landmarks

    reported = [(hand(100), 0.9, "Left"), (hand(104), 0.95, "Left"), (hand(400), 0.8, "Right")]
    kept = distinct_hands(reported)
    assert [score for _, score, _ in kept] == [0.95, 0.8]  # the more confident copy of the left one
    assert len(distinct_hands([(hand(100 + 200 * k), 0.9 - 0.1 * k, "Left") for k in range(3)])) == 3
