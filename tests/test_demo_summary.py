"""summarize_demo: what ``com inspect`` reports, for usable and broken demos."""

import json

import pytest

from chain_of_modality.demo.summary import summarize_demo


def test_usable_demo_summary(make_demo):
    spec = make_demo(n_frames=90, hands=True, masks=True, emg_malformed_fraction=0.1)
    (spec.path / "plan.json").write_text('{"steps": []}')
    summary = summarize_demo(spec.path)
    assert summary.problems == ()
    assert (summary.fps, summary.n_frames, summary.duration) == (30.0, 90, 3.0)
    assert summary.modalities == ("image", "force", "hand")
    assert summary.emg.rate == 200.0 and len(summary.emg.channels) == 8 and summary.emg.skipped_lines == 60
    assert summary.hands.seen_fraction == pytest.approx((87 / 90, 1.0))
    assert summary.hands.longest_gap == pytest.approx((0.1, 0.0))  # the left hand is unseen in frames 0-2
    assert summary.mask_names == ("cap", "bottle") and summary.has_plan and not summary.has_synth
    assert any("skipped 60 malformed of 600 lines" in note for note in summary.notes)
    text = "\n".join(summary.lines())
    assert "video: 3.00 s, 90 frames at 30 fps, 64x48" in text
    assert "emg: 3.00 s at 200 Hz (given), 8 channels, 60 malformed lines skipped" in text
    assert "left hand: seen in 97% of frames, longest gap 0.10 s" in text
    assert "also: plan.json (never read by reasoning)" in text
    assert text.endswith("usable")
    document = json.loads(json.dumps(summary.to_json()))
    assert document["duration"] == 3.0 and document["emg"]["rate_origin"] == "given"


def test_broken_demo_summary_lists_problems(make_demo):
    spec = make_demo(n_frames=90, emg_duration_factor=0.5, manifest_overrides={"fps": 25.0})
    summary = summarize_demo(spec.path)
    assert len(summary.problems) == 2 and summary.emg is None
    assert summary.fps == 25.0  # what the manifest says; the problem line says what the video says
    lines = summary.lines()
    assert lines[-1] == "  NOT usable: 2 problem(s)"
    assert any(line.startswith("  problem: demo/emg.csv: 1.5 s long") for line in lines)


def test_unreadable_demo_summary(make_demo):
    summary = summarize_demo(make_demo(corrupt="garbage-video").path)
    assert summary.fps is None and summary.problems[0].startswith("demo/video.mp4: PyAV cannot open it")
    assert summary.lines()[-1] == "  NOT usable: 1 problem(s)"
