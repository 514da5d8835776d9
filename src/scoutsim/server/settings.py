"""What a server is started with: the workspace, the memories folder and the limits."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

DEFAULT_MAX_OPERATION_ACTIONS = 5000
"""Most actions one API operation may take; the thesis's operations end long before."""
DEFAULT_MAX_BODY_BYTES = 32 * 1024 * 1024
"""Largest request body; a 256 × 256 world with six layers is about 9 MB of JSON."""


@dataclass(frozen=True)
class ServerSettings:
    workspace: Path | None = None
    memories: Path | None = None
    """Folder of memory (NAME.scoutmem) and weights (NAME.weights.json) files; default:
    `memories/` beside the workspace, where `scout train` and the experiments put them."""
    max_operation_actions: int = DEFAULT_MAX_OPERATION_ACTIONS
    max_body_bytes: int = DEFAULT_MAX_BODY_BYTES
