"""The report of one ``com run`` result folder.

The demonstration (frames with fingertips, force with events), the chain of analyses, the plan
against the ground truth with the differences marked, the program and what the robot did.
"""

from __future__ import annotations

import io
import json
import tempfile
import warnings
from pathlib import Path
from typing import Any

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.plan import load_plan
from chain_of_modality.plan.metrics import score_plans
from chain_of_modality.report import html

RUN_FILES = ("plan.json", "analysis.json", "program.py", "outcome.json")
"""What ``com run --out`` writes (and ``robot.mp4`` when it filmed a trial)."""

_ROBOT_FRAMES = 6


class NotARunFolderError(ChainOfModalityError):
    """The folder is not a ``com run`` result; the message names the missing file."""


def write_run_report(run_dir: Path, out: Path | None = None) -> Path:
    """Write ``report.html`` (or ``out``) for a ``com run`` result folder; returns its path.

    Raises:
        NotARunFolderError: a file of ``RUN_FILES`` is missing.
    """
    for name in RUN_FILES:
        if not (run_dir / name).is_file():
            raise NotARunFolderError(f"{run_dir} is not a com run result folder: it has no {name}")
    outcome = json.loads((run_dir / "outcome.json").read_text(encoding="utf-8"))
    stages = json.loads((run_dir / "analysis.json").read_text(encoding="utf-8"))
    plan = load_plan(run_dir / "plan.json")
    program = (run_dir / "program.py").read_text(encoding="utf-8")
    demo = Path(outcome["demo"]) if outcome.get("demo") else None
    sections = [_demo_section(demo), _stages_section(stages), _plan_section(plan, demo, outcome.get("task"))]
    sections.append(f"<h2>Program</h2>{html.pre(program)}")
    sections.append(_robot_section(run_dir, outcome))
    title = f"Chain-of-Modality run: {demo.name if demo else run_dir.name}"
    target = out or run_dir / "report.html"
    write_text_atomic(target, html.page(title, sections))
    return target


def _demo_section(demo: Path | None) -> str:
    if demo is None or not demo.is_dir():
        return "<h2>Demonstration</h2><p>The demonstration folder is not available.</p>"
    from chain_of_modality.demo.folder import load_demo
    from chain_of_modality.viz.timeline import plot_demo_timeline

    with tempfile.TemporaryDirectory() as scratch, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with load_demo(demo) as loaded:
            png = plot_demo_timeline(loaded, Path(scratch) / "timeline.png").read_bytes()
    caption = (
        "Frames with the fingertips (circle: thumb tip, triangle: middle tip; blue: left hand, red: right), "
        "the force signal with its events shaded by tier, the grip aperture and the fingertip tracks."
    )
    return f"<h2>Demonstration</h2><p>{html.text(demo)}</p>{html.image(png, 'timeline')}<p>{caption}</p>"


def _stages_section(stages: dict[str, Any]) -> str:
    parts = ["<h2>Chain of analyses</h2>"]
    for stage, analysis in stages.items():
        parts.append(f"<h3>{html.text(stage)}</h3>{html.pre(analysis)}")
    return "".join(parts)


def _plan_section(plan, demo: Path | None, task: str | None) -> str:
    truth_path = demo / "plan.json" if demo is not None else None
    if truth_path is None or not truth_path.is_file():
        return f"<h2>Plan</h2>{html.pre(plan.to_text())}<p>No ground truth to compare with.</p>"
    from chain_of_modality.tasks import get_task

    aliases = get_task(task).aliases if task else None
    report = score_plans(plan, load_plan(truth_path), aliases)
    rows = [
        (
            [
                item.status,
                item.plan_step.to_text() if item.plan_step else "",
                item.truth_step.to_text() if item.truth_step else "",
                ", ".join(f"{d.field}: {d.plan} vs {d.truth}" for d in item.differences),
            ],
            item.status,
        )
        for item in report.comparisons
    ]
    table = html.table(["", "plan", "ground truth", "differences"], rows)
    return f'<h2>Plan</h2><p class="plan-score">{html.text(report.summary())}</p>{table}'


def _robot_section(run_dir: Path, outcome: dict[str, Any]) -> str:
    trials = outcome.get("per_trial", [])
    rows = [
        (
            [trial.get("trial"), "success" if trial.get("success") else "failure", trial.get("detail", "")],
            "matched" if trial.get("success") else "missing",
        )
        for trial in trials
    ]
    parts = [
        "<h2>Robot execution</h2>",
        f"<p>{outcome.get('successes', 0)} of {outcome.get('trials', 0)} trials succeeded.</p>",
        html.table(["trial", "outcome", "what the physics measured"], rows),
    ]
    for trial in trials:  # what the program printed: escaped and bounded by the sandbox, escaped again here
        if trial.get("log"):
            parts.append(f"<h3>Trial {html.text(trial.get('trial'))}: what the program printed</h3>")
            parts.append(html.pre(trial["log"]))
    film = run_dir / "robot.mp4"
    if film.is_file():
        parts.append(f'<div class="strip">{"".join(_frames(film))}</div>{html.video(film.read_bytes())}')
    return "".join(parts)


def _frames(film: Path) -> list[str]:
    """A few evenly spaced frames of the robot's video as inline PNGs."""
    import numpy as np
    from PIL import Image

    from chain_of_modality.media.video import VideoReader

    with VideoReader(film) as reader:
        indices = np.linspace(0, reader.n_frames - 1, _ROBOT_FRAMES).round().astype(int)
        frames = reader.frames(indices)
    images = []
    for index, frame in zip(indices, frames, strict=True):
        buffer = io.BytesIO()
        Image.fromarray(frame).save(buffer, format="PNG")
        images.append(html.image(buffer.getvalue(), f"robot frame {index}"))
    return images
