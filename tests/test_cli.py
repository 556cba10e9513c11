"""The ``com`` command as a user runs it: a real subprocess, exit codes, one-line errors."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import CORRUPTIONS, DATA

FIST = DATA / "myo-emg" / "12345-1" / "7.txt"
PHOTO = DATA / "hand-photos" / "two-hands-gestures.jpg"
COMMANDS = ("inspect", "force", "hands", "score", "analyze", "synth", "codegen", "oracle", "execute", "run")


def com(*args: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "chain_of_modality.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
    )


def assert_user_error(result: subprocess.CompletedProcess, *fragments: str) -> None:
    """Exit 2, one line on stderr that starts with ``error:``, no traceback."""
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip() and not line.startswith("warning:")]
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


@pytest.mark.parametrize(
    ("command", "usage", "fragments"),
    [
        ([], "[OPTIONS] COMMAND [ARGS]...", ["--version", *COMMANDS]),
        (["inspect"], "inspect [OPTIONS] {demo}", ["Show what a demo holds", "--plot", "--json"]),
        (
            ["force"],
            "force [OPTIONS] {files}...",
            [
                "force events",
                "--kind",
                "<auto|emg|audio>",
                "--channels",
                "--rate",
                "[default: 30.0]",
                "--plot",
            ],
        ),
        (["hands"], "hands [OPTIONS] {path}", ["MediaPipe Hands", "--out", "--mirrored", "--stride"]),
    ],
)
def test_every_command_explains_itself(command, usage, fragments):
    result = com(*command, "--help")
    assert result.returncode == 0, result.stderr
    assert "Usage: " in result.stdout and usage in result.stdout
    for fragment in fragments:
        assert fragment in result.stdout, fragment


def test_synth_help_lists_every_option_the_tasks_declare():
    from chain_of_modality.tasks import TASKS

    help_text = com("synth", "--help").stdout
    declared = {override.name for task in TASKS.values() for override in task.overrides}
    assert declared >= {"twists", "bottle", "unseen", "holding_arm", "beat", "hands", "cubes", "arm"}
    for name in declared:
        assert "--" + name.replace("_", "-") in help_text, name
    assert "[default: medium]" in help_text and "--force-modality" in help_text


class _Sampled(Exception):
    """Stops ``com synth`` in the variation, before rendering anything."""


def test_a_new_task_override_is_a_synth_option_without_a_line_in_the_cli(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    from chain_of_modality.cli import app
    from chain_of_modality.tasks import TASKS, Override

    base = TASKS["example_apple_can"]
    sampled = []

    def sample_variation(rng, **overrides):
        sampled.append(overrides)
        raise _Sampled

    task = dataclasses.replace(
        base,
        name="ripen_apple",
        overrides=(Override("ripeness", int, "how ripe the apple is, 1-3"),),
        sample_variation=sample_variation,
    )
    monkeypatch.setitem(TASKS, task.name, task)
    runner = CliRunner()
    shown = runner.invoke(app, ["synth", "--help"], env={"COLUMNS": "160"})
    assert shown.exit_code == 0, shown.output
    assert "--ripeness" in shown.output and "ripen_apple: how ripe the apple is, 1-3." in shown.output
    listed = runner.invoke(app, ["synth", "--list"], env={"COLUMNS": "160"})
    assert f"  {'--ripeness':<16}how ripe the apple is, 1-3\n" in listed.output
    given = runner.invoke(app, ["synth", "ripen_apple", str(tmp_path / "out"), "--ripeness", "2"])
    assert isinstance(given.exception, _Sampled), given.output
    assert sampled == [{"ripeness": 2}]
    wrong = runner.invoke(app, ["synth", "ripen_apple", str(tmp_path / "out"), "--twists", "2"])
    assert "--twists does not apply to ripen_apple; its options: --ripeness" in str(wrong.exception)
    refused = runner.invoke(app, ["synth", "open_bottle", str(tmp_path / "out"), "--ripeness", "2"])
    assert "--ripeness does not apply to open_bottle" in str(refused.exception)


def test_force_json_gives_one_object_a_file_with_the_six_fists(tmp_path):
    other = DATA / "myo-emg" / "44444-1" / "7.txt"
    result = com("force", FIST, other, "--rate", "200", "--channels", "8", "--json", "--fps", "25")
    assert result.returncode == 0, result.stderr
    objects = [json.loads(line) for line in result.stdout.splitlines()]
    assert [o["file"] for o in objects] == [str(FIST), str(other)]
    for o in objects:
        assert o["fps"] == 25.0
        assert 59 * 25 < o["n_frames"] < 61 * 25
        assert len(o["events"]) == 6
        assert o["calibrated"] is False and o["scale"].startswith("uncalibrated: ")
        for event in o["events"]:
            assert set(event) == {"start", "end", "peak", "tier"}
            assert 0.0 <= event["peak"] <= 1.0 and event["start"] <= event["end"]
        starts = [e["start"] for e in o["events"]]
        assert starts == sorted(starts)


def test_force_plot_and_text_output(tmp_path):
    plot = tmp_path / "out" / "force.png"
    drums = sorted((DATA / "drums").glob("*.wav"))[0]
    result = com("force", FIST, drums, "--rate", "200", "--channels", "8", "--plot", plot)
    assert result.returncode == 0, result.stderr
    assert f"{FIST}: emg" in result.stdout and f"{drums}: audio" in result.stdout
    assert "force scale: uncalibrated: 1 is " in result.stdout and "; tiers are estimates" in result.stdout
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_force_on_a_real_rest_recording_finds_no_event():
    rest = DATA / "myo-emg" / "12345-1" / "0.txt"
    result = com("force", rest, "--rate", "200", "--channels", "8")
    assert result.returncode == 0, result.stderr
    assert f"{rest}: emg, 59.6 s, 0 force events" in result.stdout


@pytest.mark.parametrize(
    ("content", "fragment"),
    [(None, "no such file"), (b"", "empty"), (b"a,b,c\nx,y,z\nu,v,w\n", "numeric")],
)
def test_force_on_a_bad_file_is_one_line_and_exit_2(tmp_path, content, fragment):
    path = tmp_path / "bad.csv"
    if content is not None:
        path.write_bytes(content)
    assert_user_error(com("force", path), "bad.csv")
    assert fragment in com("force", path).stderr.lower()


def test_force_on_a_video_without_sound_says_so(make_demo):
    spec = make_demo(emg=False)
    assert_user_error(com("force", spec.path / "video.mp4"), "video.mp4")


def test_inspect_describes_a_demo_and_draws_its_timeline(make_demo, tmp_path):
    spec = make_demo(fps=30.0, n_frames=90, size=(96, 64), hands=True, audio="wav")
    plot = tmp_path / "timeline.png"
    result = com("inspect", spec.path, "--plot", plot)
    assert result.returncode == 0, result.stderr
    assert "3.00 s" in result.stdout and "30 fps" in result.stdout
    assert "emg" in result.stdout and "200 Hz" in result.stdout
    assert "force (emg): 2 force events" in result.stdout
    assert "force scale: uncalibrated: " in result.stdout  # the demo has no calibration (emg.scale)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads(com("inspect", spec.path, "--json").stdout.splitlines()[-1])
    assert summary["n_frames"] == 90 and summary["fps"] == 30.0
    assert set(summary["modalities"]) >= {"image", "force", "hand"}
    assert summary["problems"] == []


@pytest.mark.parametrize("corruption", CORRUPTIONS)
def test_inspect_of_a_broken_demo_is_one_line_and_exit_2(make_demo, corruption):
    spec = make_demo(corrupt=corruption)
    result = com("inspect", spec.path)
    assert_user_error(result)


def test_hands_of_a_photo_finds_both_hands(tmp_path):
    result = com("hands", PHOTO, "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert (document["width"], document["height"]) == (848, 565)
    (frame,) = document["frames"]
    for side in ("left", "right"):
        hand = frame["hands"][side]
        assert hand is not None, side
        for tip in ("thumb_tip", "middle_tip"):
            x, y = hand[tip]
            assert 0 <= x < 848 and 0 <= y < 565
    out = tmp_path / "photo-hands.json"
    assert com("hands", PHOTO, "-o", out).returncode == 0
    assert json.loads(out.read_text())["frames"] == document["frames"]


def test_hands_of_a_loose_video_writes_beside_it(make_demo, tmp_path):
    spec = make_demo(n_frames=15, size=(96, 64))
    clip = tmp_path / "clip.mp4"
    shutil.copy(spec.path / "video.mp4", clip)
    result = com("hands", clip)
    assert result.returncode in (0, 1), result.stderr  # 1: the test video shows no hand
    assert f"wrote {tmp_path / 'clip.hands.json'}" in result.stdout
    assert len(json.loads((tmp_path / "clip.hands.json").read_text())["frames"]) == 15


def test_hands_writes_into_a_demo_folder(make_demo):
    spec = make_demo(n_frames=15, size=(96, 64))
    result = com("hands", spec.path)
    assert result.returncode in (0, 1), result.stderr  # 1: the test video shows no hand
    document = json.loads((spec.path / "hands.json").read_text())
    assert len(document["frames"]) == 15
    assert document["fps"] == 30.0


def test_score_prints_accuracy_similarity_and_the_diff(tmp_path):
    truth = tmp_path / "demo" / "plan.json"
    truth.parent.mkdir()
    truth.write_text(
        json.dumps(
            {
                "format": "chain-of-modality-plan",
                "version": 1,
                "steps": [
                    {"skill": "Grasp", "arm": "right", "object": "cap", "force": 60},
                    {"skill": "Twist", "arm": "right", "direction": "counterclockwise", "angle": 180},
                ],
            }
        )
    )
    (truth.parent / "synth.json").write_text(json.dumps({"task": "open_bottle"}))
    reply = tmp_path / "reply.md"
    reply.write_text(
        "Final plan:\n1. Grasp('right', 'bottle cap', 55)\n2. Twist(arm='right', direction='cw', angle=180)\n"
    )
    result = com("score", reply, truth)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("accuracy 0, similarity 0.5")
    assert "direction" in result.stdout  # the substituted step says which field differs
    report = json.loads(com("score", truth, truth, "--json").stdout)
    assert (report["accuracy"], report["similarity"]) == (1.0, 1.0)
    assert_user_error(com("score", tmp_path / "missing.json", truth), "missing.json")


GOLDEN_DEMO = Path(__file__).parent / "golden" / "prompts" / "demo"


def test_analyze_with_the_builtin_reasoner_prints_stages_and_writes_the_plan(tmp_path):
    out = tmp_path / "plan.json"
    result = com("analyze", GOLDEN_DEMO, "-o", out)
    assert result.returncode == 0, result.stderr
    for heading in ("== force ==", "== hand ==", "== image ==", "== plan =="):
        assert heading in result.stdout
    assert "Twist(arm='right', direction='counterclockwise'" in result.stdout
    assert json.loads(out.read_text())["steps"]
    summary = json.loads(com("analyze", GOLDEN_DEMO, "--json").stdout.splitlines()[-1])
    assert summary["calls"] == 0 and summary["plan"] and set(summary["stages"]) >= {"force", "hand", "image"}


def test_analyze_with_an_openai_compatible_server_and_its_cache(tmp_path, monkeypatch):
    from fakes.openai_server import FakeOpenAI
    from fakes.server import Answer, Refuse

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setenv("NO_PROXY", "127.0.0.1,localhost")
    plan = "Final plan:\nGrasp(arm='right', object='cap', force=60)\nTwist('right', 'ccw', 180)\n"
    args = ("analyze", GOLDEN_DEMO, "--vlm", "openai:local-vlm", "--json", "--max-retries", "0")
    with FakeOpenAI() as server:
        server.script(
            Answer("force: two events"), Answer("hands: twist"), Answer("images: cap"), Answer(plan)
        )
        first = com(*args, "--base-url", server.base_url)
        assert first.returncode == 0, first.stderr
        result = json.loads(first.stdout.splitlines()[-1])
        assert result["calls"] == 4 and result["cache_hits"] == 0 and result["tokens_in"] > 0
        assert [s["skill"] for s in result["plan"]] == ["Grasp", "Twist"]
        assert len(server.requests) == 4
        again = json.loads(com(*args, "--base-url", server.base_url).stdout.splitlines()[-1])
        assert again["cache_hits"] == 4 and len(server.requests) == 4  # nothing paid twice
        server.script(Refuse())
        refused = com(*args, "--base-url", server.base_url, "--no-cache")
    assert refused.returncode == 1 and refused.stderr.startswith("failed:") and "refus" in refused.stderr


def test_analyze_names_the_fix_for_a_missing_api_key(monkeypatch):
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    assert_user_error(com("analyze", GOLDEN_DEMO, "--vlm", "openai:gpt-4o"), "OPENAI_API_KEY")
