"""Every JSON file the project reads: a malformed one gives one line naming the file and the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from chain_of_modality.bench.store import BenchError, BenchRun, ResultStore
from chain_of_modality.demo.manifest import load_manifest
from chain_of_modality.errors import DemoFormatError, PlanParseError, VariationError
from chain_of_modality.hands.tracks import HandTracks, load_hands_json, save_hands_json
from chain_of_modality.jsonfile import field_path
from chain_of_modality.plan import Step, TaskPlan, load_plan, save_plan
from chain_of_modality.synth.generate import load_synth
from chain_of_modality.synth.look import Look, default_look
from chain_of_modality.tasks import get_task

MANIFEST = {
    "format": "chain-of-modality-demo",
    "version": 1,
    "fps": 30.0,
    "n_frames": 30,
    "width": 640,
    "height": 480,
    "modalities": ["image"],
}


def synth_record() -> dict:
    task = get_task("open_bottle")
    return {
        "task": task.name,
        "seed": 7,
        "generator_version": "3",
        "fps": 30.0,
        "noise": "medium",
        "force_modality": "emg",
        "duration_scale": 1.0,
        "overrides": {"twists": 2},
        "variation": task.variation(np.random.default_rng(0), twists=2).to_json(),
        "look": default_look().to_json(),
    }


def write_hands(path: Path, edit) -> None:
    n = 5
    tracks = HandTracks(
        fps=30.0,
        width=640,
        height=480,
        source="test",
        times=np.arange(n) / 30.0,
        points=np.full((n, 2, 2, 2), 100.0),
        confidence=np.full((n, 2), 0.9),
        interpolated=np.zeros((n, 2), dtype=bool),
        hand_size=np.full((n, 2), 50.0),
    )
    save_hands_json(tracks, path)
    document = json.loads(path.read_text())
    edit(document)
    path.write_text(json.dumps(document))


def write_plan(path: Path, edit) -> None:
    save_plan(TaskPlan(steps=(Step(skill="Grasp", arm="right", object="cap", force=80),) * 2), path)
    document = json.loads(path.read_text())
    edit(document)
    path.write_text(json.dumps(document))


def write_json(path: Path, document) -> None:
    path.write_text(json.dumps(document))


def one_line(raises, match: str):
    """Like pytest.raises, also checking that the message is one line."""

    class Check:
        def __enter__(self):
            self.context = pytest.raises(raises, match=match)
            self.info = self.context.__enter__()
            return self.info

        def __exit__(self, *exc):
            handled = self.context.__exit__(*exc)
            assert "\n" not in str(self.info.value)
            return handled

    return Check()


def test_a_malformed_hands_json_names_the_file_and_the_frame_field(tmp_path):
    path = tmp_path / "demo" / "hands.json"
    path.parent.mkdir()
    write_hands(path, lambda d: d["frames"][3]["hands"]["right"]["thumb_tip"].append(1.0))
    with one_line(
        DemoFormatError, r"demo/hands.json: frames\[3\].hands.right.thumb_tip: List should have at most 2"
    ):
        load_hands_json(path)
    write_hands(path, lambda d: d["frames"][1]["hands"]["left"].__setitem__("hand_size", None))
    with one_line(DemoFormatError, r"hands.json: frames\[1\].hands.left.hand_size: .* \(got null\)"):
        load_hands_json(path)
    write_hands(path, lambda d: d.__setitem__("format_version", 2))
    with one_line(
        DemoFormatError,
        r"hands.json: format_version: 2 is newer than this chain-of-modality reads \(1\)",
    ):
        load_hands_json(path)


def test_a_malformed_demo_json_names_the_file_and_the_field(tmp_path):
    path = tmp_path / "walk" / "demo.json"
    path.parent.mkdir()
    write_json(path, {**MANIFEST, "camera": {"fx": 600.0, "fy": "600", "cx": 320.0, "cy": 240.0}})
    with one_line(
        DemoFormatError, r'^walk/demo.json: camera.fy: Input should be a valid number \(got "600"\); fix'
    ):
        load_manifest(path)
    write_json(path, {**MANIFEST, "modalities": ["image", 3]})
    with one_line(
        DemoFormatError, r"^walk/demo.json: modalities\[1\]: Input should be 'image', 'force' or 'hand'"
    ):
        load_manifest(path)


def test_a_malformed_plan_json_names_the_file_and_the_step_field(tmp_path):
    path = tmp_path / "plan.json"
    write_plan(path, lambda d: d["steps"][1].__setitem__("force", "hard"))
    with one_line(PlanParseError, rf"^{path}: steps\[1\].force: Input should be a valid number"):
        load_plan(path)
    write_plan(path, lambda d: d["steps"][0].pop("force"))
    with one_line(PlanParseError, rf"^{path}: steps\[0\]: Grasp needs 'force'"):
        load_plan(path)
    write_plan(path, lambda d: d.__setitem__("version", 2))
    with one_line(PlanParseError, rf"^{path}: version: 2 is newer than this chain-of-modality reads \(1\)"):
        load_plan(path)
    write_plan(path, lambda d: d.__setitem__("step", []))
    with one_line(PlanParseError, rf"^{path}: unknown key 'step'"):
        load_plan(path)


def test_a_synth_json_round_trips_and_a_malformed_one_names_the_file_and_the_field(tmp_path):
    path = tmp_path / "demo" / "synth.json"
    path.parent.mkdir()
    write_json(path, synth_record())
    record = load_synth(path)
    assert record.task == "open_bottle" and record.look == default_look()
    assert get_task(record.task).variation_from_json(record.variation).twists == 2
    write_json(path, {**synth_record(), "seed": "7"})
    with one_line(DemoFormatError, r'^demo/synth.json: seed: Input should be a valid integer \(got "7"\)'):
        load_synth(path)
    broken = synth_record()
    broken["look"]["camera"]["position"] = [0.0, 0.1]
    write_json(path, broken)
    with one_line(DemoFormatError, r"^demo/synth.json: look.camera.position: lacks the item \[2\]"):
        load_synth(path)
    with one_line(DemoFormatError, r"^demo/gone.json: no such file; regenerate the demo"):
        load_synth(path.parent / "gone.json")


def test_a_malformed_variation_or_look_names_the_field():
    task = get_task("open_bottle")
    document = task.variation(np.random.default_rng(0)).to_json()
    with one_line(VariationError, r"^OpenBottleVariation: unknown key 'colour'"):
        task.variation_from_json({**document, "colour": "red"})
    look = default_look().to_json()
    look["person"]["hand_scale"] = "big"
    with one_line(VariationError, r'^look: person.hand_scale: Input should be a valid number \(got "big"\)'):
        Look.from_json(look)


def test_malformed_bench_records_name_the_file_the_line_and_the_field(tmp_path):
    results = tmp_path / "results.jsonl"
    results.write_text(
        '{"key": {"x": 1}, "result": 1}\n{"key": 3, "result": 2}\n{"key": {"x": 2}, "result": 2}\n'
    )
    with one_line(
        BenchError, r"results\.jsonl:2 is not a result line: key: Input should be an object \(got 3\)"
    ):
        ResultStore(results)
    results.write_text('{"key": {"x": 1}}\n{"key": {"x": 2}, "result": 2}\n')
    with one_line(
        BenchError, r"results\.jsonl:1 is not a result line: lacks the key 'result'; delete that line"
    ):
        ResultStore(results)
    write_json(tmp_path / "run.json", {"command": "analysis", "fixed": [], "grows": {}})
    with one_line(BenchError, r"run\.json: fixed: Input should be an object \(got \[\]\); delete it only if"):
        BenchRun(tmp_path, "analysis", {}, {}).__enter__()
    (tmp_path / "run.json").write_text("{")
    with one_line(BenchError, r"run\.json: not valid JSON \(.* at line 1, column 2\); delete it only if"):
        BenchRun(tmp_path, "analysis", {}, {}).__enter__()


def test_field_paths_index_lists_and_name_keys():
    assert field_path(("frames", 3, "hands", "right", "thumb_tip", 0)) == "frames[3].hands.right.thumb_tip[0]"
    assert field_path((2, "skill")) == "[2].skill"
    assert field_path(("steps", 0, "function-after[_fits_skill(), Step]")) == "steps[0]"
