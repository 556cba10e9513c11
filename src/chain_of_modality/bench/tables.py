"""Benchmark tables in the paper's layout: as Markdown, as terminal tables, and as grouped-bar plots.

A table is a list of :class:`Section` s (Table I: the strategy comparison, then the modality
ablation), each with one row per method and one column per task. A cell carries its text
(``0.40/0.84``, ``12/20``) and the numbers behind it, which the plots draw as bars.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from rich.table import Table


@dataclass(frozen=True)
class Cell:
    """One table cell: its text and the metrics behind it (``{"accuracy": 0.4, "similarity": 0.84}``)."""

    text: str
    values: Mapping[str, float]


@dataclass(frozen=True)
class Section:
    """One block of a table.

    Attributes:
        title: what the block compares (``Strategies (all modalities)``).
        corner: the header of the row labels (``strategy``).
        columns: the column headers (tasks, then ``average``).
        rows: (label, one cell per column).
    """

    title: str
    corner: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, tuple[Cell, ...]], ...]


def markdown(sections: Sequence[Section], caption: str) -> str:
    """The table as Markdown: the caption, then each section under its own heading."""
    lines = [caption, ""]
    for section in sections:
        lines += [f"### {section.title}", ""]
        lines.append("| " + " | ".join((section.corner, *section.columns)) + " |")
        lines.append("|" + "---|" + "---:|" * len(section.columns))
        for label, cells in section.rows:
            lines.append("| " + " | ".join((label, *(cell.text for cell in cells))) + " |")
        lines.append("")
    return "\n".join(lines)


def terminal_tables(sections: Sequence[Section]) -> list[Table]:
    """One rich table a section, to print on a console."""
    tables = []
    for section in sections:
        table = Table(title=section.title, title_justify="left")
        table.add_column(section.corner, overflow="fold")  # a narrow console folds, never cuts, a cell
        for column in section.columns:
            table.add_column(column, justify="right", overflow="fold")
        for label, cells in section.rows:
            table.add_row(label, *(cell.text for cell in cells))
        tables.append(table)
    return tables


def plot_sections(sections: Sequence[Section], folder: str | Path) -> list[Path]:
    """Grouped bars, one PNG a section and metric: a group a column, a bar a row.

    Returns:
        The files written, ``FOLDER/SECTION-METRIC.png``.
    """
    from matplotlib.figure import Figure  # no pyplot: no global backend state, nothing to show

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for section in sections:
        metrics = list(
            dict.fromkeys(name for _, cells in section.rows for cell in cells for name in cell.values)
        )
        for metric in metrics:
            figure = Figure(figsize=(3.5 + 1.1 * len(section.columns), 3.6), layout="constrained")
            axes = figure.subplots()
            width = 0.8 / max(len(section.rows), 1)
            for number, (label, cells) in enumerate(section.rows):
                offset = (number - (len(section.rows) - 1) / 2) * width
                values = [cell.values.get(metric, 0.0) for cell in cells]
                axes.bar([column + offset for column in range(len(cells))], values, width, label=label)
            axes.set_xticks(range(len(section.columns)), section.columns)
            axes.set_ylim(0, 1)
            axes.set_ylabel(metric)
            axes.set_title(section.title)
            figure.legend(loc="outside right upper", fontsize="small")
            path = folder / f"{_slug(section.title)}-{_slug(metric)}.png"
            figure.savefig(path, dpi=120)
            written.append(path)
    return written


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
