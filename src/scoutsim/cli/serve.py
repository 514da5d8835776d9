"""`scout serve`: the web platform (browser UI and JSON API)."""

from __future__ import annotations

from pathlib import Path

import typer

from scoutsim.cli import common, present
from scoutsim.errors import ScoutError

MAX_OPERATION_ACTIONS = 5000
"""The server's own default (`scoutsim.server.app.DEFAULT_MAX_OPERATION_ACTIONS`),
written here too so that starting the CLI does not import the web stack."""


def register(app: typer.Typer) -> None:
    app.command("serve")(serve_command)


def serve_command(
    ctx: typer.Context,
    host: str = typer.Option(
        "127.0.0.1",
        "--host",
        help="Address to listen on (loopback by default; the API has no authentication, so think before widening it).",
    ),
    port: int = typer.Option(8080, "--port", min=1, max=65535, help="TCP port."),
    memories: Path | None = typer.Option(
        None,
        "--memories",
        help="Folder of NAME.scoutmem memories and "
        "NAME.weights.json files the scout controller may use "
        "(default: memories/ beside the workspace).",
    ),
    max_actions: int = typer.Option(
        MAX_OPERATION_ACTIONS, "--max-actions", min=1, help="Most actions one operation may take."
    ),
    log_level: str = typer.Option(
        "info", "--log-level", help="uvicorn log level: critical, error, warning, info, debug."
    ),
) -> None:
    """Serve the web platform: the browser UI at http://HOST:PORT/ and the JSON API under /api
    (OpenAPI document at /openapi.json)."""
    import uvicorn

    from scoutsim.server import ServerSettings, create_app

    workspace = common.workspace(ctx)
    settings = ServerSettings(workspace=workspace.path, memories=memories, max_operation_actions=max_actions)
    application = create_app(settings)
    present.serve_banner(host, port, workspace.path)
    try:
        uvicorn.run(application, host=host, port=port, log_level=log_level.lower())
    except OSError as exc:
        raise ScoutError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
