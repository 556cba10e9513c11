"""read_audio / write_wav: wav files and the audio track of a video, through PyAV."""

import wave

import numpy as np
import pytest

from chain_of_modality.errors import DemoFormatError
from chain_of_modality.media.audio import AudioRecording, read_audio, write_wav
from chain_of_modality.media.video import write_video
from conftest import frame_image


def tone(seconds, rate, frequency=440.0, amplitude=0.5):
    t = np.arange(int(seconds * rate)) / rate
    return (amplitude * np.sin(2 * np.pi * frequency * t)).astype(np.float32)


def test_wav_round_trip(tmp_path):
    original = AudioRecording(tone(1.5, 22050), 22050.0)
    write_wav(original, tmp_path / "a.wav")
    sound = read_audio(tmp_path / "a.wav")
    assert sound.rate == 22050.0
    assert sound.samples.dtype == np.float32 and sound.samples.shape == original.samples.shape
    assert np.abs(sound.samples - original.samples).max() <= 1.0 / 32767
    assert sound.duration == pytest.approx(1.5)
    assert sound.source == str(tmp_path / "a.wav")


def test_stereo_is_averaged_to_mono(tmp_path):
    left = tone(0.5, 8000, amplitude=0.8)
    right = tone(0.5, 8000, frequency=1000.0, amplitude=0.4)
    pcm = np.round(np.column_stack([left, right]) * 32767).astype("<i2")
    with wave.open(str(tmp_path / "stereo.wav"), "wb") as file:
        file.setnchannels(2)
        file.setsampwidth(2)
        file.setframerate(8000)
        file.writeframes(pcm.tobytes())
    sound = read_audio(tmp_path / "stereo.wav")
    assert sound.samples.ndim == 1
    np.testing.assert_allclose(sound.samples, (left + right) / 2, atol=2e-4)


def test_wav_and_muxed_track_agree(make_demo):
    from_wav = make_demo("wav", emg=False, audio="wav", n_frames=90)
    muxed = make_demo("muxed", emg=False, audio="muxed", n_frames=90)
    a = read_audio(from_wav.path / "audio.wav")
    b = read_audio(muxed.path / "video.mp4")
    assert a.rate == b.rate == 16000.0
    assert a.duration == pytest.approx(3.0)
    assert b.duration == pytest.approx(a.duration, abs=0.1)  # AAC pads its last frame
    # Same sound, same clock: the track is not shifted against the video.
    n = len(a.samples)
    lags = range(-40, 41)
    correlation = [np.dot(a.samples[100 : n - 100], b.samples[100 + lag : n - 100 + lag]) for lag in lags]
    assert lags[int(np.argmax(correlation))] == 0
    assert np.corrcoef(a.samples, b.samples[:n])[0, 1] > 0.99


def test_rate_aac_cannot_carry_is_resampled(tmp_path):
    odd = AudioRecording(tone(1.0, 11111), 11111.0)
    write_video(tmp_path / "v.mp4", (frame_image(k, 32, 24) for k in range(10)), 10.0, audio=odd)
    sound = read_audio(tmp_path / "v.mp4")
    assert sound.rate == 48000.0
    assert sound.duration == pytest.approx(1.0, abs=0.05)


def test_video_without_sound(make_demo):
    spec = make_demo(emg=False)
    with pytest.raises(DemoFormatError, match="demo/video.mp4: has no audio track; re-export the sound"):
        read_audio(spec.path / "video.mp4")


def test_unusable_sound_files(tmp_path):
    (tmp_path / "empty.wav").write_bytes(b"")
    with pytest.raises(DemoFormatError, match="empty.wav: file is empty"):
        read_audio(tmp_path / "empty.wav")
    (tmp_path / "noise.wav").write_bytes(b"RIFF" + bytes(range(256)) * 8)
    with pytest.raises(DemoFormatError, match="noise.wav: PyAV cannot open it"):
        read_audio(tmp_path / "noise.wav")
    with pytest.raises(DemoFormatError, match="gone.wav: no such file"):
        read_audio(tmp_path / "gone.wav")
