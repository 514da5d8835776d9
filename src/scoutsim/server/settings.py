"""What a server is started with: the workspace, the memories folder and the limits."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from scoutsim.world.template import MAX_CELLS

DEFAULT_MAX_OPERATION_ACTIONS = 5000
"""Most actions one API operation may take; the thesis's operations end long before."""
TEAM_WORK_FACTOR = 8
"""A team operation may take this many times the actions of one operation in all:
each agent is held to `max_operation_actions` steps, and agents × steps to
`TEAM_WORK_FACTOR × max_operation_actions` (docs/server.md "Teams")."""
DEFAULT_MAX_BODY_BYTES = 32 * 1024 * 1024
"""Largest request body, but for saving a world; a 256 × 256 world with six layers is
about 9 MB of JSON, and a template or an operation request far less."""
DEFAULT_MAX_WORLD_BODY_BYTES = 320 * 1024 * 1024
"""Largest body of `POST /api/worlds` (saving a world). A world over 65,536 cells holds
its layers as compressed binary: a built 2048 × 2048 world with four layers is about
85 MB, and six layers that do not compress at all about 270 MB."""
WORLD_BODY_ROUTES = ("/api/worlds",)
"""The routes whose bodies are held to `max_world_body_bytes` instead of `max_body_bytes`."""


@dataclass(frozen=True)
class ServerSettings:
    workspace: Path | None = None
    memories: Path | None = None
    """Folder of memory (NAME.scoutmem) and weights (NAME.weights.json) files; default:
    `memories/` beside the workspace, where `scout train` and the experiments put them."""
    max_operation_actions: int = DEFAULT_MAX_OPERATION_ACTIONS
    max_body_bytes: int = DEFAULT_MAX_BODY_BYTES
    max_world_body_bytes: int = DEFAULT_MAX_WORLD_BODY_BYTES
    max_world_cells: int = MAX_CELLS
    """Largest world (height × width) the server builds, runs in or saves for one
    request; the default is every world a template may ask for. A 2048 × 2048 world
    takes seconds to build and hundreds of MB while it is answered, so a server shared
    by many users may lower it."""
    token: str | None = None
    """When set, every request must carry `Authorization: Bearer TOKEN` (`auth`)."""
    read_only: bool = False
    """Refuse (403) every request that would write to the workspace."""

    @property
    def max_team_actions(self) -> int:
        """Most agent actions (agents × steps) one team operation may take."""
        return TEAM_WORK_FACTOR * self.max_operation_actions

    warm: bool = False
    """Compile the simulation kernels in a background thread at start (`warming`);
    `scout serve` turns it on, so its first operation is served at full speed."""
