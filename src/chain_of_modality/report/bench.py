"""The report of a benchmark run folder (``com bench analysis`` or ``com bench robot``).

The tables as the run wrote them (``table.md``), its plots, and for a robot run every trial with
what the physics measured and the programs that ran.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from chain_of_modality._atomic import write_text_atomic
from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.report import html

BENCH_FILES = ("run.json", "table.md", "results.json")
"""What a finished benchmark run folder holds (and ``plots/``)."""


class NotABenchFolderError(ChainOfModalityError):
    """The folder is not a finished benchmark run; the message names the missing file."""


def write_bench_report(run_dir: Path, out: Path | None = None) -> Path:
    """Write ``report.html`` (or ``out``) for a benchmark run folder; returns its path.

    Raises:
        NotABenchFolderError: a file of ``BENCH_FILES`` is missing (the run has not finished).
    """
    for name in BENCH_FILES:
        if not (run_dir / name).is_file():
            raise NotABenchFolderError(
                f"{run_dir} is not a finished benchmark run: it has no {name} "
                "(rerun the benchmark to finish it)"
            )
    options = json.loads((run_dir / "run.json").read_text(encoding="utf-8"))
    results = json.loads((run_dir / "results.json").read_text(encoding="utf-8"))
    sections = [_tables(run_dir / "table.md"), _plots(run_dir / "plots")]
    if options.get("command") == "robot":
        sections.append(_robot_trials(results))
    sections.append(f"<h2>Options</h2>{html.pre(json.dumps(options, indent=2))}")
    target = out or run_dir / "report.html"
    write_text_atomic(
        target, html.page(f"Benchmark: {options.get('command', '?')} ({run_dir.name})", sections)
    )
    return target


def _tables(table_md: Path) -> str:
    """``table.md`` (a caption, then ``### title`` and a pipe table per section) as HTML."""
    parts: list[str] = []
    rows: list[list[str]] = []

    def flush() -> None:
        if rows:
            parts.append(html.table(rows[0], [(cells, "") for cells in rows[1:]]))
            rows.clear()

    for line in table_md.read_text(encoding="utf-8").splitlines():
        if line.startswith("|"):
            cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
            if not all(set(cell) <= set("-:") for cell in cells):  # not the alignment row
                rows.append(cells)
            continue
        flush()
        if line.startswith("### "):
            parts.append(f"<h2>{html.text(line[4:])}</h2>")
        elif line.strip():
            parts.append(f"<p>{html.text(line)}</p>")
    flush()
    return "".join(parts)


def _plots(folder: Path) -> str:
    if not folder.is_dir():
        return ""
    images = [html.image(path.read_bytes(), path.stem) for path in sorted(folder.glob("*.png"))]
    return "<h2>Plots</h2>" + "".join(images) if images else ""


def _robot_trials(results: dict[str, Any]) -> str:
    rows = [
        (
            [trial.get(k, "") for k in ("kind", "task", "robot", "trial")]
            + ["success" if trial.get("success") else "failure", trial.get("detail", "")],
            "matched" if trial.get("success") else "missing",
        )
        for trial in results.get("trials", [])
    ]
    programs = "".join(
        f"<h3>{html.text(task)}</h3>{html.pre(made.get('program', ''))}"
        for task, made in results.get("programs", {}).items()
    )
    header = ["program", "task", "robot", "trial", "outcome", "what the physics measured"]
    return f"<h2>Trials</h2>{html.table(header, rows)}<h2>Learned programs</h2>{programs}"
