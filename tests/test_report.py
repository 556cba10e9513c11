"""The HTML report of a run: escaped model text, the plan against the truth, and a real browser loading it."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from chain_of_modality.media.video import write_video
from chain_of_modality.report import write_bench_report, write_run_report
from chain_of_modality.report.bench import NotABenchFolderError
from chain_of_modality.report.run import NotARunFolderError

DEMO = Path(__file__).parent / "golden" / "prompts" / "demo"
HOSTILE = "<script>document.title='owned'</script><img src=x onerror=alert(1)>"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("run")
    demo = root / "demo"
    shutil.copytree(DEMO, demo)
    truth = {"steps": [{"skill": "Grasp", "arm": "right", "object": "cap", "force": 80}]}
    (demo / "plan.json").write_text(json.dumps(truth))
    out = root / "out"
    out.mkdir()
    plan = {"steps": [{"skill": "Grasp", "arm": "right", "object": "cap", "force": 20}]}
    (out / "plan.json").write_text(json.dumps(plan))
    (out / "analysis.json").write_text(json.dumps({"force": f"one firm event {HOSTILE}", "final": "done"}))
    program = f"from skills import Grasp\n# {HOSTILE}\nGrasp('right', 'cap', force=20)\n"
    (out / "program.py").write_text(program)
    outcome = {
        "demo": str(demo),
        "task": "open_bottle",
        "trials": 1,
        "successes": 0,
        "per_trial": [{"trial": 0, "success": False, "detail": f"cap turned 0 of 360 deg {HOSTILE}"}],
    }
    (out / "outcome.json").write_text(json.dumps(outcome))
    frames = [np.full((64, 96, 3), 40 * k, dtype=np.uint8) for k in range(6)]
    write_video(out / "robot.mp4", frames, 15.0)
    return out


def test_report_marks_the_plan_against_the_truth_and_escapes_model_text(run_dir):
    page = write_run_report(run_dir).read_text()
    assert HOSTILE not in page  # every model text is escaped
    assert "&lt;script&gt;" in page
    assert re.search(r'<tr class="substituted"><td>substituted</td><td>Grasp\(arm=&#x27;right&#x27;', page)
    assert "force tier: light (20) vs firm (80)" in page
    assert page.count("<img") >= 7  # the timeline and the robot's frames
    assert "0 of 1 trials succeeded" in page


def test_a_folder_that_is_not_a_run_is_refused(tmp_path):
    with pytest.raises(NotARunFolderError, match="has no plan.json"):
        write_run_report(tmp_path)


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)")
def test_the_page_loads_in_a_headless_browser_without_console_errors(run_dir):
    path = write_run_report(run_dir)
    result = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-logging=stderr",
            "--v=0",
            "--dump-dom",
            path.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    dom = result.stdout
    assert "Grasp(arm='right', object='cap', force=20)" in dom.replace("&#x27;", "'").replace("&#39;", "'")
    assert "<title>owned</title>" not in dom  # the hostile script never ran
    console = [line for line in result.stderr.splitlines() if "CONSOLE" in line or "Uncaught" in line]
    assert not console, console


@pytest.fixture
def bench_dir(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({"command": "robot", "fixed": {}, "grows": {}}))
    (tmp_path / "table.md").write_text(
        "Robot success (caption)\n\n### Robot success\n\n| program | press_cube (aloha) | overall |\n"
        "|---|---:|---:|\n| Ours | 1/2 | 1/2 |\n| Oracle | 2/2 | 2/2 |\n"
    )
    trial = {"kind": "ours", "task": "press_cube", "robot": "aloha", "trial": 0, "success": False}
    results = {
        "programs": {"press_cube": {"program": f"from skills import Press\n# {HOSTILE}\n"}},
        "trials": [{**trial, "detail": f"pressed red_cube firm {HOSTILE}"}],
    }
    (tmp_path / "results.json").write_text(json.dumps(results))
    (tmp_path / "plots").mkdir()
    plot = tmp_path / "plots" / "robot-success-success.png"
    Image.fromarray(np.zeros((8, 8, 3), dtype=np.uint8)).save(plot)
    return tmp_path


def test_bench_report_shows_the_tables_plots_and_trials(bench_dir):
    page = write_bench_report(bench_dir).read_text()
    assert "<h2>Robot success</h2>" in page
    assert "<td>Oracle</td><td>2/2</td><td>2/2</td>" in page
    assert "<th>program</th><th>press_cube (aloha)</th>" in page
    assert HOSTILE not in page
    assert page.count("<img") == 1


def test_an_unfinished_bench_folder_is_refused(bench_dir):
    (bench_dir / "table.md").unlink()
    with pytest.raises(NotABenchFolderError, match="has no table.md"):
        write_bench_report(bench_dir)
