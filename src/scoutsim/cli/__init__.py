"""The `scout` command line (Typer). Every command has --help.

One module per command group; each parses its options, calls the composition layer
(`scoutsim.compose`) or the experiment runner, and hands what it gets to `present`.
Errors in user input end with a one-line message on stderr and exit status 2; no
traceback is shown for them.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import typer

from scoutsim import __version__
from scoutsim.cli import (
    baseline,
    experiments,
    explain,
    learning,
    present,
    rules,
    run,
    serve,
    templates,
    tuning,
    worlds,
)
from scoutsim.cli import workspace as workspace_group
from scoutsim.cli.options import WORKSPACE_HELP
from scoutsim.errors import AlreadyExists, ScoutError

app = typer.Typer(
    name="scout",
    help="SCOUt: build worlds, run exploration operations and compare controllers.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _print_version(value: bool) -> None:
    """--version: runs while the options are parsed, so no command is needed."""
    if value:
        present.out.print(f"scoutsim {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    ctx: typer.Context,
    workspace: Path | None = typer.Option(None, "--workspace", help=WORKSPACE_HELP, envvar="SCOUT_WORKSPACE"),
    version: bool = typer.Option(
        False, "--version", help="Print the version and exit.", is_eager=True, callback=_print_version
    ),
) -> None:
    ctx.obj = {"workspace": workspace}


# The order of registration is the order `scout --help` lists commands and groups in.
for group in (templates, worlds, workspace_group, run, learning, tuning, experiments, baseline, serve, rules, explain):
    group.register(app)


def main(argv: list[str] | None = None) -> None:
    """The `scout` entry point: a user error — in a file, a value or the command line
    itself — is one `error: ...` line on stderr and status 2."""
    warnings.showwarning = _show_note
    try:
        code = app(args=argv, prog_name="scout", standalone_mode=False)
    except ScoutError as exc:
        hint = " (use --force to replace it)" if isinstance(exc, AlreadyExists) else ""
        present.error(str(exc) + hint)
        sys.exit(2)
    except typer.Abort:
        present.error("aborted")
        sys.exit(1)
    except typer.TyperException as exc:  # the command line's own errors (click's, as vendored by typer)
        sys.exit(_usage_error(exc))
    sys.exit(code if isinstance(code, int) else 0)


_show_warning = warnings.showwarning


def _show_note(message, category, filename, lineno, file=None, line=None) -> None:
    """A template note (a GUI template converted) as a `note:` line; other warnings as Python shows them."""
    from scoutsim.world.template import TemplateNote

    if issubclass(category, TemplateNote):
        present.note(str(message))
    else:
        _show_warning(message, category, filename, lineno, file, line)


def _usage_error(exc: typer.TyperException) -> int:
    """Print a command-line error as one line naming the command's --help; the help
    itself (typer has printed it) for a group given no command. Returns the exit status."""
    ctx = getattr(exc, "ctx", None)
    if type(exc).__name__ == "NoArgsIsHelpError":
        return 2
    message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
    message = " ".join(message.split())
    where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
    present.error(message + where)
    return int(getattr(exc, "exit_code", 2))
