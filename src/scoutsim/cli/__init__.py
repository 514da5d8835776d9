"""The `scout` command line (Typer). Every command has --help.

One module per command group; each parses its options, calls the composition layer
(`scoutsim.compose`) or the experiment runner, and hands what it gets to `present`.
Errors in user input end with a one-line message on stderr and exit status 2; no
traceback is shown for them.
"""

from __future__ import annotations

import sys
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


@app.callback()
def _main(
    ctx: typer.Context,
    workspace: Path | None = typer.Option(None, "--workspace", help=WORKSPACE_HELP, envvar="SCOUT_WORKSPACE"),
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
) -> None:
    if version:
        present.out.print(f"scoutsim {__version__}")
        raise typer.Exit()
    ctx.obj = {"workspace": workspace}


# The order of registration is the order `scout --help` lists commands and groups in.
for group in (templates, worlds, workspace_group, run, learning, tuning, experiments, baseline, serve, rules, explain):
    group.register(app)


def main() -> None:
    """The `scout` entry point: a user error is one `error: ...` line and status 2."""
    try:
        app()
    except ScoutError as exc:
        hint = " (use --force to replace it)" if isinstance(exc, AlreadyExists) else ""
        present.error(str(exc) + hint)
        sys.exit(2)
