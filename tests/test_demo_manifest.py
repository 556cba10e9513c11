"""demo.json: parsing, validation and the exact one-line messages."""

import json

import pytest

from chain_of_modality.demo.manifest import (
    AudioInfo,
    CameraIntrinsics,
    DemoManifest,
    EmgInfo,
    load_manifest,
    parse_manifest,
)
from chain_of_modality.errors import DemoFormatError

VALID = {
    "format": "chain-of-modality-demo",
    "version": 1,
    "fps": 30.0,
    "n_frames": 600,
    "width": 640,
    "height": 480,
    "modalities": ["image", "force", "hand"],
    "force_source": "emg",
    "emg": {"file": "emg.csv", "rate": 200.0, "channels": 8, "scale": None},
    "audio": None,
    "camera": {"fx": 600.0, "fy": 600.0, "cx": 320.0, "cy": 240.0},
    "armband": "right",
    "mirrored": False,
    "notes": "kitchen table",
}


def parse(**changes):
    document = {**VALID, **changes}
    return parse_manifest(json.dumps({k: v for k, v in document.items() if v is not ...}))


def problem(**changes):
    with pytest.raises(DemoFormatError) as error:
        parse(**changes)
    message = str(error.value)
    assert "\n" not in message and message.startswith("demo.json: ")
    return message


def test_valid_manifest_round_trips():
    manifest = parse()
    assert manifest.fps == 30.0 and manifest.n_frames == 600 and manifest.duration == 20.0
    assert manifest.modalities == ("image", "force", "hand")
    assert manifest.emg == EmgInfo(file="emg.csv", rate=200.0, channels=8)
    assert manifest.camera == CameraIntrinsics(fx=600.0, fy=600.0, cx=320.0, cy=240.0)
    assert manifest.to_json() == VALID
    assert parse_manifest(json.dumps(manifest.to_json())) == manifest


def test_optional_keys_have_defaults():
    minimal = {key: VALID[key] for key in ("format", "version", "fps", "n_frames", "width", "height")}
    manifest = parse_manifest(json.dumps({**minimal, "modalities": ["image"]}))
    assert manifest.force_source is None and manifest.emg is None and manifest.audio is None
    assert manifest.mirrored is False and manifest.notes == "" and manifest.armband is None


def test_task_name_is_refused():
    assert problem(task="opening bottle") == (
        "demo.json: has a 'task' key, but the task name must not be in a demo "
        "(reasoning has to work it out from the recordings); remove it"
    )


def test_unknown_keys_are_named_with_a_suggestion():
    message = problem(fsp=30)
    assert message.startswith(
        "demo.json: unknown key 'fsp' (did you mean 'fps'?); allowed: format, version, fps"
    )
    nested = problem(emg={"file": "emg.csv", "rat": 200})
    assert nested.startswith("demo.json: unknown key 'emg.rat' (did you mean 'rate'?); allowed: file, rate")


def test_format_and_version_are_required_and_checked():
    assert "lacks version" in problem(version=...)
    assert "version: 2 is newer than this chain-of-modality reads (1)" in problem(version=2)
    assert "format: Input should be 'chain-of-modality-demo'" in problem(format="something-else")


def test_types_are_not_coerced():
    assert 'fps: Input should be a valid number (got "30")' in problem(fps="30")
    assert "n_frames: Input should be a valid integer (got 600.5)" in problem(n_frames=600.5)
    assert 'mirrored: Input should be a valid boolean (got "yes")' in problem(mirrored="yes")
    assert "fps: Input should be greater than 0 (got -1)" in problem(fps=-1)
    assert "modalities[1]: Input should be 'image', 'force' or 'hand' (got \"smell\")" in problem(
        modalities=["image", "smell"]
    )


def test_fields_must_agree_with_each_other():
    assert "modalities has 'force' but force_source is null" in problem(force_source=None)
    assert "force_source is 'audio' but audio is null" in problem(force_source="audio")
    assert "force_source is 'emg' but modalities lacks 'force'" in problem(modalities=["image"])
    assert "modalities repeat a name" in problem(modalities=["image", "force", "image"])
    assert "camera principal point (900, 240) lies outside the 640x480 image" in problem(
        camera={"fx": 600.0, "fy": 600.0, "cx": 900.0, "cy": 240.0}
    )


def test_file_names_stay_inside_the_folder():
    assert "emg.file: file must be a plain file name inside the demo folder, got '../emg.csv'" in problem(
        emg={"file": "../emg.csv"}
    )
    assert "audio.file: file must be a plain file name" in problem(audio={"file": "/tmp/a.wav"})
    assert parse(audio={"file": None}, force_source="audio").audio == AudioInfo(file=None)


def test_broken_json_names_line_and_column():
    with pytest.raises(
        DemoFormatError, match=r"demo.json: not valid JSON \(Expecting ',' delimiter at line 2"
    ):
        parse_manifest('{"fps": 30\n "n_frames": 3}')
    with pytest.raises(DemoFormatError, match="demo.json: must hold a JSON object, got list"):
        parse_manifest("[1, 2]")


def test_load_manifest_checks_the_file(tmp_path):
    folder = tmp_path / "walk"
    folder.mkdir()
    with pytest.raises(DemoFormatError, match="walk/demo.json: no such file"):
        load_manifest(folder / "demo.json")
    (folder / "demo.json").write_text("")
    with pytest.raises(DemoFormatError, match="walk/demo.json: file is empty"):
        load_manifest(folder / "demo.json")
    (folder / "demo.json").write_text(json.dumps(VALID))
    assert load_manifest(folder / "demo.json").notes == "kitchen table"


def test_manifest_is_frozen():
    manifest = DemoManifest(fps=30.0, n_frames=10, width=64, height=48, modalities=("image",))
    with pytest.raises(ValueError, match="frozen"):
        manifest.fps = 25.0
