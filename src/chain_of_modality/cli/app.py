"""The ``com`` app: its commands in the order ``com --help`` lists them, and :func:`main`.

Every user error (a `ChainOfModalityError`) becomes one line on stderr and exit code 2.
"""

from __future__ import annotations

import sys
import warnings
from typing import Annotated

import typer

from chain_of_modality import __version__
from chain_of_modality.cli import bench_cmds, demo_cmds, plan_cmds, report_cmds, robot_cmds
from chain_of_modality.cli.options import stderr, stdout
from chain_of_modality.errors import ChainOfModalityError

app = typer.Typer(
    name="com",
    help="Chain-of-Modality: learn robot manipulation programs from ONE multimodal human demonstration.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

for _command in (
    demo_cmds.inspect,
    demo_cmds.force,
    demo_cmds.hands,
    plan_cmds.score,
    plan_cmds.analyze,
    demo_cmds.synth,
    plan_cmds.codegen,
    robot_cmds.oracle,
    robot_cmds.execute,
    robot_cmds.run,
    report_cmds.report,
):
    app.command()(_command)
app.add_typer(bench_cmds.bench, name="bench")


def _version(value: bool) -> None:
    if value:
        stdout.print(f"chain-of-modality {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Chain-of-Modality: learn robot manipulation programs from ONE multimodal human demonstration."""


def main() -> None:
    """Entry point of the ``com`` script: user errors become one line and exit code 2."""
    warnings.simplefilter("default")
    warnings.showwarning = _show_warning
    try:
        code = app(standalone_mode=False)  # a typer.Exit(code) inside a command comes back as its code
    except ChainOfModalityError as error:
        stderr.print(f"error: {error}", markup=False)
        sys.exit(2)
    except typer.Exit as done:
        sys.exit(done.exit_code)
    except typer.Abort:
        stderr.print("aborted")
        sys.exit(130)
    except typer.TyperException as error:  # usage errors: bad options, missing arguments
        error.show()
        sys.exit(getattr(error, "exit_code", 2))
    sys.exit(code if isinstance(code, int) else 0)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings are one line on stderr, without the source location noise."""
    stderr.print(f"warning: {message}", markup=False)
