"""Video through PyAV (FFmpeg): exact frame counts, frames by index without decoding twice, writing.

Frame ``k`` of a video is the ``k``-th frame in presentation order and sits at time ``k / fps``
seconds on the demo's frame clock. To find frames without decoding everything, the reader
builds an index of the video packets once (demuxing only: it reads the compressed packets'
timestamps and keyframe flags, it does not decode), then seeks to the keyframe at or before
the first wanted frame and decodes forward, jumping ahead by another seek only when the next
wanted frame lies beyond the next keyframe.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from chain_of_modality.errors import DemoFormatError
from chain_of_modality.media.files import file_label, require_file

if TYPE_CHECKING:
    from chain_of_modality.media.audio import AudioRecording

_FIX = "re-encode it (e.g. `ffmpeg -i in.mov -c:v libx264 video.mp4`) or re-record"
_RGB = "rgb24"

# Writing: H.264 yuv420p plays everywhere; CRF 18 is visually lossless and keeps tiny renders small.
_VIDEO_CODEC = "libx264"
_PIXEL_FORMAT = "yuv420p"
_CRF = 18
_PRESET = "veryfast"
_KEYFRAME_INTERVAL_S = 2.0  # a seek decodes at most this much video [s] before the wanted frame
_MAX_RATE_DENOMINATOR = 1001  # NTSC rates are n * 1000 / 1001
_FASTSTART_FORMATS = (".mp4", ".mov", ".m4v")  # index at the front: truncation becomes detectable
_AUDIO_CODEC = "aac"
_AAC_RATES = (96000, 88200, 64000, 48000, 44100, 32000, 24000, 22050, 16000, 12000, 11025, 8000, 7350)
_AAC_FALLBACK_RATE = 48000  # [Hz] for sources at a rate AAC cannot carry


@dataclass(frozen=True)
class _PacketIndex:
    """Where every frame and keyframe is, from the packets' timestamps.

    Attributes:
        pts: (n_frames,) int64 presentation timestamps in the stream's time base, sorted
            (so position k is frame k); None when the container has no timestamps, in
            which case frames are found by decoding from the start.
        keyframes: (n_keyframes,) int64 sorted frame positions of the keyframes.
        n_frames: number of frames (video packets).
    """

    pts: np.ndarray | None
    keyframes: np.ndarray
    n_frames: int

    def position(self, pts: int | None, fallback: int) -> int:
        """Frame position of a decoded frame's timestamp, or ``fallback`` when it is unknown."""
        if pts is None or self.pts is None:
            return fallback
        k = int(np.searchsorted(self.pts, pts))
        return k if k < len(self.pts) and self.pts[k] == pts else fallback

    def keyframes_before(self, position: int) -> list[int]:
        """Keyframe positions at or before ``position``, nearest first, ending with frame 0."""
        stop = int(np.searchsorted(self.keyframes, position, side="right"))
        candidates = self.keyframes[:stop][::-1].tolist()
        return candidates if candidates and candidates[-1] == 0 else [*candidates, 0]


class VideoReader:
    """A video file opened lazily through PyAV.

    Frames come out as (height, width, 3) uint8 RGB arrays; frame ``k`` is at ``k / fps``
    seconds. Use as a context manager, or call :meth:`close`.

    Args:
        path: any container and codec FFmpeg reads (mp4, mov, mkv, webm, avi, ...).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._label = file_label(self.path)
        self._container: Any = None
        self._index: _PacketIndex | None = None

    def __enter__(self) -> VideoReader:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"VideoReader({str(self.path)!r})"

    def close(self) -> None:
        """Release the decoder; the reader reopens the file if used again."""
        if self._container is not None:
            self._container.close()
            self._container = None

    # --- metadata -------------------------------------------------------------------------

    @property
    def fps(self) -> float:
        """Mean frame rate [Hz] (frames over duration, as the container reports it)."""
        stream = self._stream()
        rate = stream.average_rate or stream.guessed_rate or stream.base_rate
        if not rate or rate <= 0:
            raise DemoFormatError(f"{self._label}: the video has no frame rate; {_FIX}")
        return float(rate)

    @property
    def width(self) -> int:
        """Frame width [px]."""
        return int(self._stream().codec_context.width)

    @property
    def height(self) -> int:
        """Frame height [px]."""
        return int(self._stream().codec_context.height)

    @property
    def n_frames(self) -> int:
        """Exact number of frames, counted from the packets (demuxed once, never decoded).

        Container headers are not trusted: a truncated mp4 with its index at the front
        still declares every frame it was meant to hold (see :meth:`verify`).
        """
        return self._packet_index().n_frames

    @property
    def declared_frames(self) -> int:
        """Frame count the container header declares, 0 when it declares none (mkv, webm)."""
        return int(self._stream().frames)

    @property
    def duration(self) -> float:
        """Length on the frame clock [s]: ``n_frames / fps``."""
        return self.n_frames / self.fps

    @property
    def has_audio(self) -> bool:
        """Whether the file also carries an audio track."""
        return bool(self._open().streams.audio)

    def verify(self) -> None:
        """Check that the whole video is usable: frames present, header consistent, decodable.

        Raises:
            DemoFormatError: no frame, fewer readable frames than the header declares
                (a truncated file), or the first frame cannot be decoded.
        """
        n = self.n_frames
        if n == 0:
            raise DemoFormatError(f"{self._label}: the video stream has no frames; {_FIX}")
        declared = self.declared_frames
        if declared and declared != n:
            raise DemoFormatError(
                f"{self._label}: the container declares {declared} frames but only {n} are readable "
                f"(truncated file?); {_FIX}"
            )
        self.frame(0)

    # --- frames ---------------------------------------------------------------------------

    def frame(self, k: int) -> np.ndarray:
        """Frame ``k``: (height, width, 3) uint8 RGB.

        Raises:
            IndexError: ``k`` is outside ``0 .. n_frames - 1``.
            DemoFormatError: the frame cannot be decoded.
        """
        return self.frames([k])[0]

    def frames(self, indices: Sequence[int] | np.ndarray) -> np.ndarray:
        """Several frames, in the order asked, each decoded once.

        Seeks to the keyframe at or before the first wanted frame and decodes forward; it
        seeks again only to skip a stretch that holds a keyframe and no wanted frame.
        Repeated indices are decoded once and copied.

        Args:
            indices: frame positions, any order, repeats allowed.

        Returns:
            (len(indices), height, width, 3) uint8 RGB.

        Raises:
            IndexError: an index is outside ``0 .. n_frames - 1``.
            DemoFormatError: a frame cannot be decoded.
        """
        positions = np.asarray(indices, dtype=np.int64).reshape(-1)
        n = self.n_frames
        bad = positions[(positions < 0) | (positions >= n)]
        if len(bad):
            raise IndexError(f"{self._label}: frame {int(bad[0])} is outside 0..{n - 1}")
        if len(positions) == 0:
            return np.empty((0, self.height, self.width, 3), dtype=np.uint8)
        decoded = dict(self._decode_positions(np.unique(positions).tolist()))
        return np.stack([decoded[k] for k in positions.tolist()])

    def iter_frames(self) -> Iterator[np.ndarray]:
        """Every frame in order, decoded sequentially: (height, width, 3) uint8 RGB each.

        Uses its own decoder, so it can run alongside :meth:`frames`.

        Raises:
            DemoFormatError: the stream cannot be decoded or ends before ``n_frames``.
        """
        import av

        expected = self.n_frames
        count = 0
        container = self._open_container()
        try:
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            for frame in container.decode(stream):
                yield frame.to_ndarray(format=_RGB)
                count += 1
        except av.FFmpegError as error:
            raise DemoFormatError(
                f"{self._label}: decoding failed after frame {count} ({error}); {_FIX}"
            ) from None
        finally:
            container.close()
        if count != expected:
            raise DemoFormatError(
                f"{self._label}: decoded {count} frames but {expected} were indexed; {_FIX}"
            )

    def sample(
        self, n: int | None = None, times: Sequence[float] | np.ndarray | None = None
    ) -> list[tuple[float, np.ndarray]]:
        """Time-stamped frames: ``n`` evenly spaced ones (first and last included), or those at ``times``.

        Args:
            n: how many frames, spread from the first to the last (capped at ``n_frames``).
            times: instead of ``n``, the wanted times [s] in ``0 .. duration``; each gives
                the nearest frame (the last one for times in its display interval).

        Returns:
            ``(time [s], (height, width, 3) uint8 RGB)`` pairs in time order of the request,
            the time being the frame's own ``k / fps``.

        Raises:
            ValueError: neither or both of ``n`` and ``times``, ``n < 1``, or a time outside
                ``0 .. duration``.
        """
        if (n is None) == (times is None):
            raise ValueError("sample: give either n or times")
        fps, count = self.fps, self.n_frames
        if times is None:
            if n < 1:
                raise ValueError(f"sample: n must be at least 1, got {n}")
            positions = np.round(np.linspace(0, count - 1, min(n, count))).astype(np.int64)
        else:
            wanted = np.asarray(times, dtype=np.float64).reshape(-1)
            outside = wanted[~((wanted >= 0) & (wanted <= count / fps))]
            if len(outside):
                raise ValueError(f"sample: time {outside[0]} s is outside the video (0..{count / fps:.3f} s)")
            positions = np.clip(np.round(wanted * fps), 0, count - 1).astype(np.int64)
        images = self.frames(positions)
        return [(k / fps, image) for k, image in zip(positions.tolist(), images, strict=True)]

    # --- internals ------------------------------------------------------------------------

    def _open_container(self) -> Any:
        import av

        require_file(self.path, _FIX)
        try:
            container = av.open(str(self.path))
        except (av.FFmpegError, OSError) as error:
            raise DemoFormatError(f"{self._label}: PyAV cannot open it ({_reason(error)}); {_FIX}") from None
        if not container.streams.video:
            container.close()
            raise DemoFormatError(f"{self._label}: has no video stream; {_FIX}")
        return container

    def _open(self) -> Any:
        if self._container is None:
            self._container = self._open_container()
            self._container.streams.video[0].thread_type = "AUTO"
        return self._container

    def _stream(self) -> Any:
        return self._open().streams.video[0]

    def _packet_index(self) -> _PacketIndex:
        """Demux (not decode) every video packet once: timestamps and keyframe flags."""
        if self._index is not None:
            return self._index
        import av

        pts: list[int | None] = []
        keyframe_pts: list[int | None] = []
        container = self._open_container()
        try:
            stream = container.streams.video[0]
            for packet in container.demux(stream):
                if packet.size == 0:  # end-of-stream flush packet
                    continue
                pts.append(packet.pts)
                if packet.is_keyframe:
                    keyframe_pts.append(packet.pts)
        except av.FFmpegError as error:
            raise DemoFormatError(
                f"{self._label}: unreadable after {len(pts)} packets ({_reason(error)}); {_FIX}"
            ) from None
        finally:
            container.close()
        if any(p is None for p in pts):
            # No timestamps (e.g. a raw elementary stream): frames are counted from the start.
            self._index = _PacketIndex(pts=None, keyframes=np.zeros(1, dtype=np.int64), n_frames=len(pts))
        else:
            sorted_pts = np.sort(np.asarray(pts, dtype=np.int64))
            keyframes = np.unique(np.searchsorted(sorted_pts, np.asarray(keyframe_pts, dtype=np.int64)))
            self._index = _PacketIndex(pts=sorted_pts, keyframes=keyframes, n_frames=len(pts))
        return self._index

    def _decode_positions(self, wanted: list[int]) -> Iterator[tuple[int, np.ndarray]]:
        """Decode the frames at the sorted, unique ``wanted`` positions, each exactly once."""
        import av

        index = self._packet_index()
        decoder: Iterator[Any] | None = None
        last = -1  # position of the last frame decoded
        try:
            for target in wanted:
                if decoder is None or index.keyframes_before(target)[0] > last:
                    decoder, last = self._seek_before(index, target)
                for frame in decoder:
                    last = index.position(frame.pts, fallback=last + 1)
                    if last == target:
                        yield target, frame.to_ndarray(format=_RGB)
                        break
                    if last > target:
                        raise DemoFormatError(
                            f"{self._label}: frame {target} is missing (skipped to {last}); {_FIX}"
                        )
                else:
                    raise DemoFormatError(
                        f"{self._label}: frame {target} is missing (ended at {last}); {_FIX}"
                    )
        except av.FFmpegError as error:
            raise DemoFormatError(
                f"{self._label}: decoding failed near frame {last + 1} ({error}); {_FIX}"
            ) from None

    def _seek_before(self, index: _PacketIndex, target: int) -> tuple[Iterator[Any], int]:
        """Seek so the decoder's next frame is at or before ``target``.

        Tries the nearest keyframe first and earlier ones if the demuxer lands too late
        (open GOPs), finally the start. Without timestamps (a raw stream, which cannot seek)
        the file is reopened and decoded from its first frame.

        Returns:
            The decoder positioned there (its first frame not yet consumed) and the
            position of the frame before it.
        """
        if index.pts is None:
            self.close()
            container = self._open()
            return container.decode(container.streams.video[0]), -1
        container = self._open()
        stream = container.streams.video[0]
        for keyframe in index.keyframes_before(target):
            container.seek(int(index.pts[keyframe]), stream=stream, backward=True, any_frame=False)
            decoder = container.decode(stream)
            first = next(decoder, None)
            if first is None:
                continue
            position = index.position(first.pts, fallback=0)
            if position <= target:
                return itertools.chain([first], decoder), position - 1
        raise DemoFormatError(f"{self._label}: cannot seek to frame {target}; {_FIX}")


def write_video(
    path: str | Path,
    frames: Iterable[np.ndarray],
    fps: float,
    audio: AudioRecording | None = None,
) -> int:
    """Encode frames as H.264 (libx264, yuv420p), optionally with an AAC audio track.

    The audio is interleaved with the video as it is written; its first sample plays with
    the first frame. mp4/mov files get their index at the front (``faststart``), so a file
    cut short is detected on reading rather than half-played.

    Args:
        path: output file; the suffix picks the container (``.mp4`` normally).
        frames: (height, width, 3) uint8 RGB images, all the same even size (yuv420p halves
            the chroma resolution, so odd sizes cannot be encoded).
        fps: frame rate [Hz].
        audio: mono sound to mux in; resampled to 48 kHz if AAC cannot carry its rate.

    Returns:
        Number of frames written.

    Raises:
        ValueError: no frames, a frame of the wrong type or size, or a bad ``fps``.
    """
    import av

    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"write_video: fps must be positive, got {fps}")
    path = Path(path)
    iterator = iter(frames)
    first = next(iterator, None)
    if first is None:
        raise ValueError("write_video: no frames to write")
    height, width = _check_frame(first, None, 0)
    rate = Fraction(fps).limit_denominator(_MAX_RATE_DENOMINATOR)
    options = {"movflags": "+faststart"} if path.suffix.lower() in _FASTSTART_FORMATS else {}
    count = 0
    with av.open(str(path), "w", options=options) as container:
        stream = container.add_stream(_VIDEO_CODEC, rate=rate)
        stream.width, stream.height, stream.pix_fmt = width, height, _PIXEL_FORMAT
        stream.options = {
            "crf": str(_CRF),
            "preset": _PRESET,
            "g": str(max(1, round(_KEYFRAME_INTERVAL_S * fps))),
        }
        track = _AudioTrack(container, audio) if audio is not None else None
        for image in itertools.chain([first], iterator):
            _check_frame(image, (height, width), count)
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format=_RGB)
            frame.pts = count
            container.mux(stream.encode(frame))
            count += 1
            if track is not None:
                track.encode_until(count / rate)
        container.mux(stream.encode(None))
        if track is not None:
            track.finish()
    return count


class _AudioTrack:
    """An AAC track fed in step with the video, so the file is interleaved."""

    def __init__(self, container: Any, recording: AudioRecording) -> None:
        source_rate = int(round(recording.rate))
        encoder_rate = source_rate if source_rate in _AAC_RATES else _AAC_FALLBACK_RATE
        # PyAV resamples and re-frames whatever it is given to the encoder's format and rate.
        self._stream = container.add_stream(_AUDIO_CODEC, rate=encoder_rate, layout="mono")
        self._container = container
        self._samples = np.ascontiguousarray(recording.samples, dtype=np.float32)
        self._rate = source_rate
        self._cursor = 0

    def encode_until(self, seconds: Fraction | float) -> None:
        """Encode the samples up to ``seconds`` from the start."""
        self._encode(min(len(self._samples), int(seconds * self._rate)))

    def finish(self) -> None:
        """Encode the rest and flush the encoder."""
        self._encode(len(self._samples))
        self._container.mux(self._stream.encode(None))

    def _encode(self, stop: int) -> None:
        import av

        if stop <= self._cursor:
            return
        frame = av.AudioFrame.from_ndarray(
            self._samples[None, self._cursor : stop], format="flt", layout="mono"
        )
        frame.sample_rate = self._rate
        frame.pts = self._cursor
        frame.time_base = Fraction(1, self._rate)
        self._container.mux(self._stream.encode(frame))
        self._cursor = stop


def _check_frame(image: Any, shape: tuple[int, int] | None, k: int) -> tuple[int, int]:
    """Check one frame for writing; returns its (height, width)."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        described = f"{image.dtype} {image.shape}" if isinstance(image, np.ndarray) else type(image).__name__
        raise ValueError(
            f"write_video: frame {k} must be a (height, width, 3) uint8 RGB array, got {described}"
        )
    height, width = image.shape[:2]
    if shape is None and (height % 2 or width % 2):
        raise ValueError(
            f"write_video: frame size {width}x{height} must be even for yuv420p; crop or pad a pixel"
        )
    if shape is not None and (height, width) != shape:
        raise ValueError(
            f"write_video: frame {k} is {width}x{height}, the first frame was {shape[1]}x{shape[0]}"
        )
    return height, width


def _reason(error: Exception) -> str:
    """FFmpeg's own words for a failure, without the errno and repeated file name."""
    text = getattr(error, "strerror", None) or str(error)
    return str(text).rstrip(".")
