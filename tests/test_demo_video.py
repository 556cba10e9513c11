"""VideoReader and write_video: real H.264 files written and decoded through PyAV."""

import av
import numpy as np
import pytest

from chain_of_modality.errors import DemoFormatError
from chain_of_modality.media.video import VideoReader, write_video
from conftest import frame_image, frame_number


class CountingContainer:
    """A PyAV container that records the timestamp of every frame its decoder produces."""

    def __init__(self, inner):
        self.inner = inner
        self.decoded = []

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def decode(self, *args, **kwargs):
        for frame in self.inner.decode(*args, **kwargs):
            self.decoded.append(frame.pts)
            yield frame


def counting_reader(path):
    reader = VideoReader(path)
    reader._container = CountingContainer(reader._open_container())
    return reader


@pytest.fixture
def video_path(make_demo):
    return make_demo(n_frames=90, fps=30.0, size=(64, 48), emg=False).path / "video.mp4"


def test_metadata_is_exact(make_demo):
    spec = make_demo(n_frames=45, fps=25.0, size=(80, 60), emg=False)
    with VideoReader(spec.path / "video.mp4") as video:
        assert video.fps == 25.0
        assert video.n_frames == video.declared_frames == 45
        assert (video.width, video.height) == (80, 60)
        assert video.duration == pytest.approx(1.8)
        assert not video.has_audio


def test_ntsc_rate_is_kept_exactly(tmp_path):
    path = tmp_path / "ntsc.mp4"
    write_video(path, (frame_image(k, 32, 24) for k in range(10)), 30000 / 1001)
    assert VideoReader(path).fps == pytest.approx(29.97002997, rel=1e-9)


def test_frame_k_shows_frame_k(video_path):
    with VideoReader(video_path) as video:
        for k in (0, 1, 29, 30, 61, 89, 2):
            assert frame_number(video.frame(k)) == k


def test_frames_in_any_order_equal_single_frames(video_path):
    indices = [70, 3, 3, 45, 0, 89, 44]
    with VideoReader(video_path) as video:
        batch = video.frames(indices)
        assert batch.shape == (7, 48, 64, 3) and batch.dtype == np.uint8
        for image, k in zip(batch, indices, strict=True):
            assert frame_number(image) == k
            assert np.array_equal(image, VideoReader(video_path).frame(k))


def test_no_frame_is_decoded_twice(video_path):
    reader = counting_reader(video_path)
    everything = reader.frames(range(90))
    assert [frame_number(image) for image in everything] == list(range(90))
    assert sorted(reader._container.decoded) == sorted(set(reader._container.decoded))
    assert len(reader._container.decoded) == 90

    reader = counting_reader(video_path)
    reader.frames([89, 88, 5, 6])
    decoded = reader._container.decoded
    assert len(decoded) == len(set(decoded))
    assert len(decoded) < 90  # it seeks past the frames between 6 and 88 instead of decoding them


def test_iter_frames_yields_every_frame_in_order(video_path):
    with VideoReader(video_path) as video:
        frames = list(video.iter_frames())
        assert [frame_number(image) for image in frames] == list(range(90))
        assert np.array_equal(np.stack(frames[40:43]), video.frames([40, 41, 42]))


def test_sample_spreads_frames_with_their_times(video_path):
    with VideoReader(video_path) as video:
        samples = video.sample(4)
        times = [t for t, _ in samples]
        assert times == pytest.approx([0.0, 30 / 30, 59 / 30, 89 / 30])
        assert [frame_number(image) for _, image in samples] == [0, 30, 59, 89]
        at = video.sample(times=[0.5, 1.0, 2.99])
        assert [frame_number(image) for _, image in at] == [15, 30, 89]
        assert [t for t, _ in at] == pytest.approx([0.5, 1.0, 89 / 30])
        assert len(video.sample(500)) == 90
        with pytest.raises(ValueError, match="outside the video"):
            video.sample(times=[3.01])
        with pytest.raises(ValueError, match="either n or times"):
            video.sample()


def test_frame_outside_the_video_is_an_index_error(video_path):
    with pytest.raises(IndexError, match="frame 90 is outside 0..89"):
        VideoReader(video_path).frame(90)


def test_mkv_declares_no_count_and_is_counted_by_demuxing(tmp_path):
    path = tmp_path / "clip.mkv"
    write_video(path, (frame_image(k, 32, 24) for k in range(40)), 20.0)
    with VideoReader(path) as video:
        assert video.declared_frames == 0
        assert video.n_frames == 40
        assert frame_number(video.frame(33)) == 33


def test_raw_stream_without_timestamps_is_decoded_from_the_start(tmp_path):
    path = tmp_path / "clip.h264"  # an H.264 elementary stream: no container, no timestamps, no seeking
    write_video(path, (frame_image(k, 32, 24) for k in range(50)), 25.0)
    with VideoReader(path) as video:
        assert video.n_frames == 50 and video.fps == 25.0
        assert [frame_number(image) for image in video.frames([30, 3, 49])] == [30, 3, 49]
        assert frame_number(video.frame(10)) == 10  # a second request starts over


def test_truncated_mp4_is_detected(make_demo):
    spec = make_demo(emg=False, corrupt="truncated-video")
    with pytest.raises(
        DemoFormatError, match=r"demo/video.mp4: the container declares 60 frames but only \d+ are"
    ):
        VideoReader(spec.path / "video.mp4").verify()


def test_truncated_mp4_without_front_index_cannot_be_opened(tmp_path):
    path = tmp_path / "cut.mp4"
    with av.open(str(path), "w") as container:  # index at the end, as a camera crashing mid-recording leaves
        stream = container.add_stream("libx264", rate=30)
        stream.width, stream.height, stream.pix_fmt = 32, 24, "yuv420p"
        for k in range(30):
            container.mux(stream.encode(av.VideoFrame.from_ndarray(frame_image(k, 32, 24), format="rgb24")))
        container.mux(stream.encode())
    path.write_bytes(path.read_bytes()[:-200])
    with pytest.raises(DemoFormatError, match=r"cut.mp4: PyAV cannot open it \(.+\); re-encode"):
        VideoReader(path).verify()


@pytest.mark.parametrize(
    ("corruption", "message"),
    [
        ("empty-video", "demo/video.mp4: file is empty"),
        ("garbage-video", r"demo/video.mp4: PyAV cannot open it"),
        ("no-video", "demo/video.mp4: no such file"),
    ],
)
def test_unusable_files_give_one_line_errors(make_demo, corruption, message):
    spec = make_demo(emg=False, corrupt=corruption)
    with pytest.raises(DemoFormatError, match=message) as error:
        VideoReader(spec.path / "video.mp4").verify()
    assert "\n" not in str(error.value)


def test_a_sound_file_is_no_video(make_demo):
    spec = make_demo(emg=False, audio="wav")
    with pytest.raises(DemoFormatError, match="demo/audio.wav: has no video stream"):
        VideoReader(spec.path / "audio.wav").verify()


def test_write_video_refuses_bad_frames(tmp_path):
    with pytest.raises(ValueError, match="no frames"):
        write_video(tmp_path / "a.mp4", [], 30)
    with pytest.raises(ValueError, match="must be even"):
        write_video(tmp_path / "b.mp4", [np.zeros((9, 16, 3), np.uint8)], 30)
    with pytest.raises(ValueError, match="uint8 RGB array, got float64"):
        write_video(tmp_path / "c.mp4", [np.zeros((8, 16, 3))], 30)
    with pytest.raises(ValueError, match="frame 1 is 16x10, the first frame was 16x8"):
        write_video(tmp_path / "d.mp4", [np.zeros((8, 16, 3), np.uint8), np.zeros((10, 16, 3), np.uint8)], 30)
    with pytest.raises(ValueError, match="fps must be positive"):
        write_video(tmp_path / "e.mp4", [np.zeros((8, 16, 3), np.uint8)], 0)


def test_written_colours_survive_encoding(tmp_path):
    rng = np.random.default_rng(3)
    colours = rng.integers(30, 225, (6, 3))
    frames = [np.broadcast_to(c.astype(np.uint8), (32, 48, 3)).copy() for c in colours]
    write_video(tmp_path / "colours.mp4", frames, 10)
    decoded = VideoReader(tmp_path / "colours.mp4").frames(range(6))
    assert np.abs(decoded.mean(axis=(1, 2)) - colours).max() < 4
