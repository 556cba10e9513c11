"""Sound recordings: any file PyAV reads (wav, flac, mp3, a video's audio track) as mono float samples."""

from __future__ import annotations

import math
import wave
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from chain_of_modality.errors import DemoFormatError
from chain_of_modality.media.files import file_label, require_file

_FIX = "re-export the sound as audio.wav (e.g. `ffmpeg -i in -ac 1 audio.wav`)"
_WAV_SAMPLE_WIDTH = 2  # bytes: 16-bit PCM, ample for loudness
_INT16_FULL_SCALE = 32767


@dataclass(frozen=True)
class AudioRecording:
    """A mono sound recording.

    Attributes:
        samples: (n,) float32 in [-1, 1]; sample i is at ``i / rate`` seconds on the demo's
            clock (a video's track is shifted so that sample 0 plays with frame 0).
        rate: sample rate [Hz].
        source: the file it came from, for messages.
    """

    samples: np.ndarray
    rate: float
    source: str = ""

    def __post_init__(self) -> None:
        samples = np.asarray(self.samples, dtype=np.float32)
        if samples.ndim != 1:
            raise ValueError(f"AudioRecording: samples must be (n,) mono, got shape {samples.shape}")
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"AudioRecording: rate must be a positive number of Hz, got {self.rate}")
        object.__setattr__(self, "samples", samples)

    @property
    def duration(self) -> float:
        """Length [s]."""
        return len(self.samples) / self.rate


def read_audio(path: str | Path) -> AudioRecording:
    """Decode the first audio track of a file to mono float32 at the track's own rate.

    Channels are averaged (no resampling, so no filtering artefacts in loudness). When the
    file also holds video, the samples are shifted onto the video's clock: samples before
    the first frame are dropped and a late start is padded with silence.

    Args:
        path: wav, flac, mp3, m4a, or a video with sound.

    Returns:
        The recording; ``source`` is the path.

    Raises:
        DemoFormatError: the file is missing, empty, unreadable, has no audio track, or the
            track holds no samples.
    """
    import av

    path = Path(path)
    label = file_label(path)
    chunks: list[np.ndarray] = []
    with _open(path) as container:
        if not container.streams.audio:
            raise DemoFormatError(f"{label}: has no audio track; {_FIX}")
        stream = container.streams.audio[0]
        rate = stream.codec_context.sample_rate or stream.rate
        first_time: float | None = None
        resampler: Any = None
        try:
            for frame in container.decode(stream):
                if resampler is None:
                    first_time = frame.time
                    # Planar float: one row per channel, whatever the codec's own sample format.
                    resampler = av.AudioResampler(format="fltp", layout=frame.layout, rate=frame.sample_rate)
                chunks.extend(out.to_ndarray().mean(axis=0) for out in resampler.resample(frame))
            if resampler is not None:
                chunks.extend(out.to_ndarray().mean(axis=0) for out in resampler.resample(None))
        except av.FFmpegError as error:
            raise DemoFormatError(f"{label}: decoding the audio failed ({error}); {_FIX}") from None
        video_start = _video_start(container)
    if not chunks or not rate:
        raise DemoFormatError(f"{label}: the audio track holds no samples; {_FIX}")
    samples = np.clip(np.concatenate(chunks), -1.0, 1.0).astype(np.float32)
    if video_start is not None and first_time is not None:
        samples = _shift(samples, round((first_time - video_start) * rate))
    return AudioRecording(samples=samples, rate=float(rate), source=str(path))


def write_wav(recording: AudioRecording, path: str | Path) -> None:
    """Write a recording as a 16-bit PCM mono wav file (rate rounded to whole Hz)."""
    pcm = np.round(np.clip(recording.samples, -1.0, 1.0) * _INT16_FULL_SCALE).astype("<i2")
    with wave.open(str(path), "wb") as file:
        file.setnchannels(1)
        file.setsampwidth(_WAV_SAMPLE_WIDTH)
        file.setframerate(int(round(recording.rate)))
        file.writeframes(pcm.tobytes())


def _open(path: Path) -> Any:
    import av

    require_file(path, _FIX)
    try:
        return av.open(str(path))
    except (av.FFmpegError, OSError) as error:
        reason = getattr(error, "strerror", None) or error
        raise DemoFormatError(f"{file_label(path)}: PyAV cannot open it ({reason}); {_FIX}") from None


def _video_start(container: Any) -> float | None:
    """Start time [s] of the container's first video stream, None without video."""
    if not container.streams.video:
        return None
    stream = container.streams.video[0]
    if stream.start_time is None:
        return 0.0
    return float(stream.start_time * stream.time_base)


def _shift(samples: np.ndarray, offset: int) -> np.ndarray:
    """Samples moved ``offset`` later (positive: pad with silence) or earlier (negative: drop)."""
    if offset > 0:
        return np.concatenate([np.zeros(offset, dtype=samples.dtype), samples])
    return samples[-offset:]
