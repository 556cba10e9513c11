"""load_demo / validate_demo / save_demo on real demo folders written by the factory."""

import json
import os
import sys

import numpy as np
import pytest

import chain_of_modality.demo.folder as folder_module
from chain_of_modality.demo import DemoParts, MultimodalDemo, load_demo, save_demo, validate_demo
from chain_of_modality.demo.emg import EmgRecording
from chain_of_modality.demo.manifest import CameraIntrinsics
from chain_of_modality.errors import DemoFormatError
from chain_of_modality.hands.tracks import load_hands_json
from chain_of_modality.media.audio import AudioRecording
from chain_of_modality.plan.schema import TaskPlan, load_plan
from conftest import CORRUPTIONS, frame_image, frame_number, myo_like_emg


def one_line_error(path, **kwargs):
    with pytest.raises(DemoFormatError) as error:
        load_demo(path, **kwargs)
    message = str(error.value)
    assert "\n" not in message
    return message


def folder_bytes(path):
    return {p.relative_to(path).as_posix(): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def hidden_siblings(path):
    return sorted(p.name for p in path.parent.iterdir() if p.name.startswith("."))


def test_complete_demo_on_the_frame_clock(make_demo):
    spec = make_demo(n_frames=90, hands=True, masks=True)
    with load_demo(spec.path) as demo:
        assert isinstance(demo, MultimodalDemo)
        assert (demo.fps, demo.n_frames, demo.duration) == (30.0, 90, 3.0)
        np.testing.assert_allclose(demo.times, np.arange(90) / 30.0)
        assert demo.modalities == ("image", "force", "hand")
        assert demo.emg.samples.shape == (600, 8)  # the label column is not a channel
        np.testing.assert_array_equal(demo.emg.samples, spec.emg)
        assert demo.hands.n_frames == 90 and demo.masks.names == ("cap", "bottle")
        assert demo.masks_dir == spec.path / "masks"
        assert frame_number(demo.video.frame(77)) == 77
        force = demo.force()
        assert force.kind == "emg" and force.values.shape == (90,)
        assert force.values.min() >= 0.0 and force.values.max() <= 1.0
        # The EMG bursts at 20-40 % and 60-80 % of the recording; rest before the first.
        assert force.values[27:36].mean() > 3 * force.values[:15].mean()
        assert force.values[63:72].mean() > force.values[27:36].mean()


def test_force_from_the_videos_own_sound(make_demo):
    spec = make_demo(emg=False, audio="muxed", n_frames=90)
    with load_demo(spec.path) as demo:
        assert demo.emg is None and demo.audio.rate == 16000.0
        force = demo.force()
        assert force.kind == "audio" and force.values.shape == (90,)
        # The tone is loud while sin(2 pi t / 3 s) > 0.5, i.e. from 0.25 s to 1.25 s.
        assert force.values[12:33].mean() > force.values[50:85].mean() + 0.3


def test_demo_without_force_or_hands(make_demo):
    spec = make_demo(emg=False)
    with load_demo(spec.path) as demo:
        assert demo.modalities == ("image",) and demo.force() is None and demo.hands is None


def test_folder_without_manifest_is_inferred(make_demo):
    spec = make_demo(manifest=False, audio="wav", hands=True)
    with pytest.warns(UserWarning) as caught:
        demo = load_demo(spec.path)
    messages = " | ".join(str(w.message) for w in caught)
    assert (
        "demo/demo.json: missing; inferred from the files: 30 fps, 60 frames, modalities image, force, hand"
        in (messages)
    )
    assert "assuming 200 Hz" in messages  # nothing says the EMG rate: the Myo default
    with demo:
        assert demo.manifest.force_source == "emg" and demo.audio is not None
        assert demo.emg.n_channels == 8


def test_folder_with_only_a_video(make_demo):
    spec = make_demo(emg=False, manifest=False)
    with pytest.warns(UserWarning, match="inferred from the files"), load_demo(spec.path) as demo:
        assert demo.modalities == ("image",) and demo.manifest.audio is None


def test_not_a_demo_folder(tmp_path):
    assert one_line_error(tmp_path / "nowhere") == f"{tmp_path / 'nowhere'}: no such demo folder"
    assert "not a demo folder (neither demo.json nor video.mp4)" in one_line_error(tmp_path)


def test_manifest_fps_disagreeing_with_the_video(make_demo):
    spec = make_demo(manifest_overrides={"fps": 25.0})
    assert one_line_error(spec.path) == (
        "demo/demo.json: fps is 25 but video.mp4 runs at 30 fps; "
        "fix demo.json (or delete it to infer one from the files)"
    )


def test_manifest_frame_count_and_size_disagreeing(make_demo):
    spec = make_demo(manifest_overrides={"n_frames": 61})
    assert "n_frames is 61 but video.mp4 has 60 frames" in one_line_error(spec.path)
    spec = make_demo("sized", manifest_overrides={"width": 640, "height": 480})
    assert "size is 640x480 but video.mp4 is 64x48" in one_line_error(spec.path)


def test_task_key_in_manifest(make_demo):
    spec = make_demo(manifest_overrides={"task": "opening bottle"})
    assert one_line_error(spec.path).startswith(
        "demo/demo.json: has a 'task' key, but the task name must not"
    )


def test_emg_much_shorter_than_the_video(make_demo):
    spec = make_demo(n_frames=90, emg_duration_factor=0.7)
    assert one_line_error(spec.path) == (
        "demo/emg.csv: 2.1 s long but video.mp4 is 3.0 s (0.9 s shorter); "
        "check emg.rate in demo.json, trim the recording or re-record"
    )
    with load_demo(spec.path, check_duration=False) as demo:
        assert demo.emg.duration == pytest.approx(2.1)


def test_small_length_mismatch_is_tolerated(make_demo):
    spec = make_demo(n_frames=90, emg_duration_factor=1.1, audio="wav", audio_duration_factor=0.9)
    with load_demo(spec.path) as demo:
        assert demo.emg.duration == pytest.approx(3.3) and demo.audio.duration == pytest.approx(2.7)


def test_audio_much_longer_than_the_video(make_demo):
    spec = make_demo(emg=False, audio="wav", audio_duration_factor=1.5, n_frames=90)
    assert (
        one_line_error(spec.path)
        == "demo/audio.wav: 4.5 s long but video.mp4 is 3.0 s (1.5 s longer); trim it or re-record"
    )


def test_manifest_promising_files_that_are_not_there(make_demo):
    spec = make_demo()
    (spec.path / "emg.csv").unlink()
    assert one_line_error(spec.path).startswith("demo/emg.csv: no such file")
    spec = make_demo(
        "silent", emg=False, manifest_overrides={"audio": {"file": None}, "force_source": "audio"}
    )
    spec_manifest = json.loads((spec.path / "demo.json").read_text())
    (spec.path / "demo.json").write_text(json.dumps({**spec_manifest, "modalities": ["image", "force"]}))
    assert "silent/video.mp4: has no audio track, but demo.json says the sound is in it" in one_line_error(
        spec.path
    )


def test_manifest_rate_disagreeing_with_the_time_column(make_demo):
    spec = make_demo(
        emg_style="time-s", emg_rate=500.0, manifest_overrides={"emg": {"file": "emg.csv", "rate": 200.0}}
    )
    with pytest.warns(UserWarning):
        message = one_line_error(spec.path)
    assert message == (
        "demo/demo.json: emg.rate is 200 Hz but the time column of emg.csv gives 500.0 Hz; "
        "fix demo.json (or delete it to infer one from the files)"
    )


def test_hands_and_masks_must_match_the_video(make_demo):
    spec = make_demo(hands=True, masks=True)
    hands = json.loads((spec.path / "hands.json").read_text())
    (spec.path / "hands.json").write_text(json.dumps({**hands, "frames": hands["frames"][:-1]}))
    assert one_line_error(spec.path).startswith("demo/hands.json: 59 frames but video.mp4 has 60")
    spec = make_demo("masked", masks=True)
    index = json.loads((spec.path / "masks" / "index.json").read_text())
    (spec.path / "masks" / "index.json").write_text(json.dumps({**index, "fps": 25.0}))
    assert one_line_error(spec.path).startswith("masked/masks: 25 fps but video.mp4 runs at 30 fps")


@pytest.mark.parametrize("corruption", CORRUPTIONS)
def test_every_corruption_is_one_line_naming_the_file(make_demo, corruption):
    spec = make_demo(corrupt=corruption)
    file = {"video": "video.mp4", "emg": "emg.csv", "manifest": "demo.json"}[corruption.rsplit("-", 1)[-1]]
    assert one_line_error(spec.path).startswith(f"demo/{file}: ")
    problems = validate_demo(spec.path)
    assert len(problems) == 1 and problems[0].startswith(f"demo/{file}: ")


def test_validate_collects_every_problem(make_demo):
    assert validate_demo(make_demo("fine", hands=True, masks=True).path) == []
    spec = make_demo(n_frames=90, emg_duration_factor=0.5, hands=True, manifest_overrides={"fps": 29.0})
    hands = json.loads((spec.path / "hands.json").read_text())
    (spec.path / "hands.json").write_text(json.dumps({**hands, "width": 65}))
    problems = validate_demo(spec.path)
    assert [p.split(":")[0] for p in problems] == ["demo/demo.json", "demo/emg.csv", "demo/hands.json"]
    assert "1.5 s shorter" in problems[1] and "made for 65x48 images" in problems[2]


def test_cli_reports_one_line_and_exit_code_2(make_demo, monkeypatch, capsys, tmp_path):
    from chain_of_modality.cli import main

    spec = make_demo(emg_duration_factor=0.5, n_frames=90)
    monkeypatch.setattr(sys, "argv", ["com", "inspect", str(spec.path), "--plot", str(tmp_path / "t.png")])
    with pytest.raises(SystemExit) as done:
        main()
    assert done.value.code == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert errors == [
        "error: demo/emg.csv: 1.5 s long but video.mp4 is 3.0 s (1.5 s shorter); "
        "check emg.rate in demo.json, trim the recording or re-record"
    ]


# --- saving ---------------------------------------------------------------------------------


def demo_parts(n_frames=45, fps=15.0, rng=None, **changes):
    rng = rng or np.random.default_rng(7)
    duration = n_frames / fps
    emg = EmgRecording(myo_like_emg(int(duration * 200), 8, rng), 200.0, tuple(f"ch{i}" for i in range(1, 9)))
    t = np.arange(int(duration * 8000)) / 8000
    audio = AudioRecording(0.4 * np.sin(2 * np.pi * 300 * t), 8000.0)
    parts = {
        "frames": [frame_image(k, 64, 48) for k in range(n_frames)],
        "fps": fps,
        "emg": emg,
        "audio": audio,
        "camera": CameraIntrinsics(fx=50.0, fy=50.0, cx=32.0, cy=24.0),
        "armband": "left",
        "notes": "made by a test",
        "plan": TaskPlan.from_text("Grasp(arm='left', object='cap', force=80)\nRelease(arm='left')"),
        "synth": {"task": "opening_bottle", "seed": 7},
    }
    parts.update(changes)
    return DemoParts(**parts)


def test_save_parts_then_load(tmp_path):
    parts = demo_parts()
    path = save_demo(parts, tmp_path / "new")
    assert path == tmp_path / "new"
    assert sorted(os.listdir(path)) == [
        "audio.wav",
        "demo.json",
        "emg.csv",
        "plan.json",
        "synth.json",
        "video.mp4",
    ]
    assert hidden_siblings(path) == []
    (tmp_path / "plain").mkdir()
    assert path.stat().st_mode == (tmp_path / "plain").stat().st_mode  # the umask's mode, not 0700
    with load_demo(path) as demo:
        assert (demo.fps, demo.n_frames) == (15.0, 45)
        assert [frame_number(f) for f in demo.video.frames(range(45))] == list(range(45))
        np.testing.assert_array_equal(demo.emg.samples, parts.emg.samples)
        assert demo.emg.rate == pytest.approx(200.0, rel=1e-9)
        assert np.abs(demo.audio.samples - parts.audio.samples).max() <= 1 / 32767
        assert demo.manifest.camera == parts.camera and demo.manifest.armband == "left"
        assert demo.manifest.notes == "made by a test" and demo.manifest.force_source == "emg"
    assert load_plan(path / "plan.json") == parts.plan
    assert json.loads((path / "synth.json").read_text()) == {"task": "opening_bottle", "seed": 7}
    assert "opening" not in (path / "demo.json").read_text()  # the task stays out of the manifest


def test_save_parts_with_sound_in_the_video(tmp_path):
    path = save_demo(demo_parts(audio_in_video=True, force_source="audio", emg=None), tmp_path / "loud")
    assert not (path / "audio.wav").exists()
    with load_demo(path) as demo:
        assert demo.manifest.audio.file is None and demo.audio.duration == pytest.approx(3.0, abs=0.1)
        assert demo.force().kind == "audio"


def test_save_a_loaded_demo_round_trip(make_demo, tmp_path):
    spec = make_demo(hands=True, masks=True, audio="wav")
    (spec.path / "plan.json").write_text('{"format": "chain-of-modality-plan", "version": 1, "steps": []}')
    with load_demo(spec.path) as demo:
        copy = save_demo(demo, tmp_path / "copy")
        with load_demo(copy) as again:
            np.testing.assert_array_equal(again.emg.samples, demo.emg.samples)
            assert again.emg.rate == pytest.approx(demo.emg.rate)
            assert np.abs(again.audio.samples - demo.audio.samples).max() <= 1 / 32767
            np.testing.assert_array_equal(again.hands.points, demo.hands.points)
            np.testing.assert_array_equal(again.masks.labels(17), demo.masks.labels(17))
            assert again.manifest.model_copy(update={"emg": None}) == demo.manifest.model_copy(
                update={"emg": None}
            )
    assert (copy / "video.mp4").read_bytes() == (
        spec.path / "video.mp4"
    ).read_bytes()  # copied, not re-encoded
    assert (copy / "plan.json").read_bytes() == (spec.path / "plan.json").read_bytes()
    assert load_hands_json(copy / "hands.json").n_frames == 60


def test_save_replaces_an_existing_demo(tmp_path):
    path = save_demo(demo_parts(n_frames=30), tmp_path / "demo")
    save_demo(demo_parts(n_frames=45, notes="second"), path)
    with load_demo(path) as demo:
        assert demo.n_frames == 45 and demo.manifest.notes == "second"
    assert hidden_siblings(path) == []


def test_crash_while_writing_keeps_the_old_demo(tmp_path, monkeypatch):
    path = save_demo(demo_parts(n_frames=30), tmp_path / "demo")
    before = folder_bytes(path)

    def crash(recording, file):
        file.write_text("t,ch1\n0.0,1\n")  # half a file, then the process dies
        raise RuntimeError("disk unplugged")

    monkeypatch.setattr(folder_module, "write_emg_csv", crash)
    with pytest.raises(RuntimeError, match="disk unplugged"):
        save_demo(demo_parts(n_frames=45), path)
    assert folder_bytes(path) == before
    assert hidden_siblings(path) == []


def test_crash_while_swapping_restores_the_old_demo(tmp_path, monkeypatch):
    path = save_demo(demo_parts(n_frames=30), tmp_path / "demo")
    before = folder_bytes(path)
    real_rename = os.rename

    def rename(source, target):
        if os.path.basename(source).startswith(".saving-"):
            raise OSError("power cut")
        real_rename(source, target)

    monkeypatch.setattr(folder_module.os, "rename", rename)
    with pytest.raises(OSError, match="power cut"):
        save_demo(demo_parts(n_frames=45), path)
    assert folder_bytes(path) == before
    assert hidden_siblings(path) == []


def test_save_checks_the_demo_before_replacing(tmp_path):
    short = EmgRecording(np.ones((100, 2)), 200.0, ("a", "b"))  # 0.5 s of EMG for a 3 s video
    with pytest.raises(
        DemoFormatError, match=r"^bad/emg.csv: 0.5 s long but video.mp4 is 3.0 s \(2.5 s shorter\)"
    ):
        save_demo(demo_parts(emg=short), tmp_path / "bad")
    assert not (tmp_path / "bad").exists() and hidden_siblings(tmp_path / "bad") == []


def test_save_never_replaces_other_folders(tmp_path):
    precious = tmp_path / "photos"
    precious.mkdir()
    (precious / "holiday.jpg").write_bytes(b"\xff\xd8")
    with pytest.raises(DemoFormatError, match="photos: exists and is not a demo folder"):
        save_demo(demo_parts(), precious)
    assert (precious / "holiday.jpg").read_bytes() == b"\xff\xd8"
    (tmp_path / "file").write_text("x")
    with pytest.raises(DemoFormatError, match="file: exists and is a file"):
        save_demo(demo_parts(), tmp_path / "file")
