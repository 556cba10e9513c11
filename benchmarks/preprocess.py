"""Preprocessing speed: decoding + hand tracking + force signal, against the video's own frame rate.

Builds a 640x480 video from the bundled real photo of two hands (moved a little every frame so the
tracker has to follow), pairs it with a real Myo EMG recording, and times each stage of turning it
into per-frame modalities. Also times force-event detection per minute of EMG and of sound.

    .venv/bin/python benchmarks/preprocess.py [--seconds 10] [--fps 30]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from chain_of_modality.demo.emg import read_emg_csv
from chain_of_modality.hands.mediapipe_tracker import track_video
from chain_of_modality.media.video import VideoReader, write_video
from chain_of_modality.signals import audio_force, detect_force_events, emg_force

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
PHOTO = DATA / "hand-photos" / "two-hands-gestures.jpg"
EMG = DATA / "myo-emg" / "12345-1" / "7.txt"
DRUMS = DATA / "drums"


def moving_photo_frames(n_frames: int, width: int = 640, height: int = 480):
    """(height, width, 3) RGB frames of the photo, panned smoothly by up to 20 px."""
    import cv2

    photo = cv2.cvtColor(cv2.imread(str(PHOTO)), cv2.COLOR_BGR2RGB)
    photo = cv2.resize(photo, (width + 40, int((width + 40) * photo.shape[0] / photo.shape[1])))
    for k in range(n_frames):
        shift = np.float32([[1, 0, -20 + 20 * np.sin(k / 15)], [0, 1, 10 * np.cos(k / 20)]])
        yield cv2.warpAffine(photo, shift, (width, height), borderValue=(200, 200, 200))


def timed(function, *args, repeats: int = 1, **kwargs):
    """(result, best wall time [s]) of ``repeats`` calls."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        result = function(*args, **kwargs)
        best = min(best, time.perf_counter() - start)
    return result, best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="video length [s]")
    parser.add_argument("--fps", type=float, default=30.0, help="video frame rate [Hz]")
    args = parser.parse_args()
    n_frames = int(round(args.seconds * args.fps))

    with tempfile.TemporaryDirectory() as folder:
        video_path = Path(folder) / "video.mp4"
        write_video(video_path, moving_photo_frames(n_frames), args.fps)
        with VideoReader(video_path) as video:
            _, decode_s = timed(lambda: sum(1 for _ in video.iter_frames()))
            start = time.perf_counter()
            tracks = track_video(video.iter_frames(), video.fps)
            track_s = time.perf_counter() - start
            start = time.perf_counter()
            track_video(video.iter_frames(), video.fps, stride=2)
            stride_s = time.perf_counter() - start
        emg = read_emg_csv(EMG, channels=8, rate=200.0)
        samples = emg.samples[: int(args.seconds * emg.rate)]
        _, force_s = timed(lambda: detect_force_events(emg_force(samples, emg.rate, args.fps)), repeats=5)

    total_s = track_s + force_s
    print(f"video: {n_frames} frames, 640x480 at {args.fps:g} fps ({args.seconds:g} s)")
    print(f"{'stage':<34}{'frames/s':>10}{'x real time':>13}")
    for stage, seconds in [
        ("decode (PyAV)", decode_s),
        ("decode + hand tracking (MediaPipe)", track_s),
        ("  the same, --stride 2", stride_s),
        ("EMG force + events", force_s),
        ("all: decode + hands + force", total_s),
    ]:
        print(f"{stage:<34}{n_frames / seconds:>10.1f}{n_frames / seconds / args.fps:>13.2f}")
    print(f"hands seen in {tracks.seen.mean():.0%} of frame-hands")

    minute = np.tile(emg.samples, (int(np.ceil(60 * emg.rate / len(emg.samples))), 1))[: int(60 * emg.rate)]
    force = emg_force(minute, emg.rate, 30.0)
    _, emg_signal_s = timed(emg_force, minute, emg.rate, 30.0, repeats=5)
    _, emg_events_s = timed(detect_force_events, force, repeats=20)
    from scipy.io import wavfile

    rate, sound = wavfile.read(sorted(DRUMS.glob("*.wav"))[0])
    sound = np.tile(sound, int(np.ceil(60 * rate / len(sound))))[: 60 * rate]
    audio_force(sound, rate, 30.0)  # first call warms up the FFT plans
    loudness, audio_signal_s = timed(audio_force, sound, rate, 30.0, repeats=3)
    _, audio_events_s = timed(detect_force_events, loudness, repeats=5)
    print("per minute of recording (at 30 fps):")
    print(
        f"  EMG 200 Hz x 8 ch: force signal {1e3 * emg_signal_s:7.1f} ms, events {1e3 * emg_events_s:6.2f} ms"
    )
    print(
        f"  audio {rate} Hz:   force signal {1e3 * audio_signal_s:7.1f} ms, "
        f"events {1e3 * audio_events_s:6.2f} ms"
    )


if __name__ == "__main__":
    main()
