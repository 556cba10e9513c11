"""The ``com`` app: its commands in the order ``com --help`` lists them, and :func:`main`.

Exit codes, the same for every command: 0 the job did what was asked, 1 it ran but the result is a
failure (a trial failed, an empty plan, a benchmark unit that errored), 2 bad input or usage (a
`ChainOfModalityError` or a bad option, as one line ``error: ...`` on stderr).
"""

from __future__ import annotations

import sys
import warnings
from typing import Annotated, Any

import typer
from typer._click.exceptions import NoArgsIsHelpError, UsageError  # typer vendors click since 0.2x

from chain_of_modality import __version__
from chain_of_modality.cli import bench_cmds, demo_cmds, plan_cmds, report_cmds, robot_cmds
from chain_of_modality.cli.options import stderr, stdout
from chain_of_modality.codegen.model import CodegenError
from chain_of_modality.errors import ChainOfModalityError
from chain_of_modality.vlm.errors import ModelReplyError, ModelReplyUnusable

# Errors of a job that ran and failed (a model's refused, cut-off or unusable reply; no valid program
# after the re-asks): exit 1, like a failed trial. Every other user error is bad input (exit 2).
_JOB_FAILURES = (ModelReplyError, ModelReplyUnusable, CodegenError)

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
    """Entry point of the ``com`` script: errors become one line, exit code 1 or 2 (see the module doc)."""
    warnings.simplefilter("default")
    warnings.showwarning = _show_warning
    command = typer.main.get_command(app)
    show_flags_as_flags(command)
    try:
        code = command.main(prog_name="com", standalone_mode=False)  # a typer.Exit(code) comes back as code
    except _JOB_FAILURES as error:
        stderr.print(f"failed: {error}", markup=False)
        sys.exit(1)
    except ChainOfModalityError as error:
        stderr.print(f"error: {error}", markup=False)
        sys.exit(2)
    except typer.Exit as done:
        sys.exit(done.exit_code)
    except typer.Abort:
        stderr.print("aborted")
        sys.exit(130)
    except NoArgsIsHelpError as error:  # ``com`` or ``com bench`` alone: the help
        error.show()
        sys.exit(2)
    except UsageError as error:  # bad options, missing arguments: one line like every other error
        where = error.ctx.command_path if error.ctx is not None else "com"
        stderr.print(f"error: {error.format_message()} (see {where} --help)", markup=False)
        sys.exit(2)
    except typer.TyperException as error:  # any other error of Typer's own (a file it cannot open)
        stderr.print(f"error: {error}", markup=False)
        sys.exit(2)
    sys.exit(code if isinstance(code, int) else 0)


def show_flags_as_flags(command: Any) -> None:
    """Typer's help shows ``<bool>`` beside a flag, as if it took a value: blank it, in every command."""
    help_option = command.get_help_option(typer.Context(command))
    for param in [*command.params, *([help_option] if help_option is not None else [])]:
        if getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""
    for sub in getattr(command, "commands", {}).values():
        show_flags_as_flags(sub)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings are one line on stderr, without the source location noise."""
    stderr.print(f"warning: {message}", markup=False)
