"""``com report``: one self-contained HTML page of a run or a benchmark."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from chain_of_modality.cli.options import stderr, stdout


def report(
    run_dir: Annotated[Path, typer.Argument(help="A com run --out folder, or a com bench run folder.")],
    out: Annotated[
        Path | None, typer.Option("-o", "--out", help="Where to write (default: RUN_DIR/report.html).")
    ] = None,
) -> None:
    """Write one self-contained HTML page of a run (demo, analyses, plan, program, robot) or a benchmark."""
    from chain_of_modality.report import write_bench_report, write_run_report

    write = write_bench_report if (run_dir / "run.json").is_file() else write_run_report
    with stderr.status(f"writing the report of {run_dir}"):
        path = write(run_dir, out)
    stdout.print(f"wrote {path}")
