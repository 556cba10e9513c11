"""What the command groups share: the consoles, the option types several commands take, the model backend.

Every user error (a `ChainOfModalityError`) a command raises becomes one line on stderr and exit
code 2 in :func:`chain_of_modality.cli.app.main`; a job that ran but failed ends in :func:`fail`
(exit 1); an option the chosen backend ignores is said by :func:`note_no_effect`.
"""

from __future__ import annotations

import os
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console

from chain_of_modality.reasoning import BUILTIN

stdout = Console(highlight=False, soft_wrap=True)
stderr = Console(stderr=True, highlight=False, soft_wrap=True)

VlmOption = Annotated[
    str, typer.Option("--vlm", help="builtin, openai:MODEL, gemini:MODEL, anthropic:MODEL or replay:FILE.")
]
BaseUrlOption = Annotated[
    str | None, typer.Option("--base-url", help="OpenAI-compatible server, e.g. http://127.0.0.1:8000/v1.")
]
NoCacheOption = Annotated[bool, typer.Option("--no-cache", help="Do not read or write the reply cache.")]
TimeoutOption = Annotated[
    float, typer.Option("--timeout", min=1.0, help="Time limit of one model call, in seconds.")
]
JsonLastOption = Annotated[bool, typer.Option("--json", help="Print one JSON object as the last line.")]
WorkersOption = Annotated[int, typer.Option("--workers", min=1, help="Processes running units.")]
ExecutorOption = Annotated[str, typer.Option("--executor", help="local (processes) or ray.")]
FindVlmOption = Annotated[
    str | None,
    typer.Option(
        "--find-vlm", help="A model gives Find its boxes (openai:M, ...); default: the segmentation."
    ),
]


class Noise(StrEnum):
    """Sensor noise level of synthetic demos."""

    low = "low"
    medium = "medium"
    high = "high"


def fail(message: str) -> NoReturn:
    """Exit 1: the command ran, but what it produced is a failure (``message`` says which)."""
    stderr.print(f"failed: {message}", markup=False)
    raise typer.Exit(1)


def note_no_effect(options: dict[str, bool], why: str) -> None:
    """One line on stderr naming the options given (the True ones) that do nothing here, and ``why``."""
    given = [name for name, is_given in options.items() if is_given]
    if given:
        verb = "has" if len(given) == 1 else "have"
        stderr.print(f"note: {', '.join(given)} {verb} no effect {why}", markup=False)


def note_builtin_model_options(vlm: str, **given: bool) -> None:
    """The note for model options (``--base-url``, ``--no-cache``, ...) given with ``--vlm builtin``."""
    if vlm == BUILTIN:
        options = {"--" + name.replace("_", "-"): is_given for name, is_given in given.items()}
        note_no_effect(options, "with --vlm builtin (no model is called)")


class Tracks(StrEnum):
    """What tracks the hands of synthetic demos."""

    mediapipe = "mediapipe"
    simulated = "simulated"


TracksOption = Annotated[
    Tracks,
    typer.Option(
        "--tracks",
        help="Hand tracks of the demos: mediapipe (default; MediaPipe Hands on the rendered video, "
        "as `com hands` tracks a recording) or simulated (the renderer's fingertips with "
        "tracker-like noise; fast, for tests).",
    ),
]


def default_cache() -> Path:
    """Where model replies are cached: ``$XDG_CACHE_HOME/chain-of-modality/vlm.sqlite``."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "chain-of-modality" / "vlm.sqlite"


def reply_cache(vlm: str) -> str | None:
    """The reply cache a benchmark's workers share, or None for the built-in reasoner (no replies)."""
    return None if vlm == BUILTIN else str(default_cache())


def backend_for(
    vlm: str,
    base_url: str | None,
    no_cache: bool,
    timeout: float,
    *,
    record: Path | None = None,
    retries: int = 4,
) -> Any:
    """``BUILTIN``, or the model backend named by ``--vlm`` with the shared reply cache."""
    if vlm == BUILTIN:
        return BUILTIN
    from chain_of_modality.vlm import make_backend

    return make_backend(
        vlm,
        base_url=base_url,
        cache_path=None if no_cache else default_cache(),
        record=record,
        timeout_s=timeout,
        max_retries=retries,
        env=os.environ,
    )


def unit_progress(*, auto_refresh: bool = True):
    """A transient progress bar on stderr that counts what is done of how many, and the time left.

    ``auto_refresh=False``: redrawn only by updates that ask for it (no refresh thread), for a bar
    that is up while MediaPipe starts and holds stderr (see ``hands.mediapipe_tracker``).
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    return Progress(*columns, console=stderr, transient=True, auto_refresh=auto_refresh)


def print_analysis(stages: dict[str, str], plan_text: str) -> None:
    """The stage analyses under their headings, then the plan (``com analyze`` and ``com run``)."""
    for stage, text in stages.items():
        stdout.print(f"[bold]== {stage} ==[/bold]")
        stdout.print(text, markup=False)
    stdout.print("[bold]== plan ==[/bold]")
    stdout.print(plan_text, markup=False)
