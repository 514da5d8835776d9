"""One resolver for templates, worlds, memories and weights by name.

A template reference is a built-in name (EASY, MEDIUM, HARD), a template file, a
template saved in the workspace, or an inline template object; a world reference is
a world file or a saved world. Memories and weights are named files in the memories
folder (`NAME.scoutmem`, `NAME.weights.json`) or, where files are allowed, paths.

`files=False` (the server) never turns a user-supplied string into a filesystem path:
names are then only workspace keys or, checked by `check_name`, stems of files in the
memories folder.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scoutsim.errors import EntryNotFound, Invalid, NotFound
from scoutsim.store.workspace import NAME_PATTERN, check_name
from scoutsim.world.template import (
    BUILTIN_TEMPLATES,
    SHIPPED_TEMPLATES,
    load_builtin_template,
    load_template,
    parse_template,
)
from scoutsim.world.world import World

if TYPE_CHECKING:
    from scoutsim.store.workspace import Workspace
    from scoutsim.world.template import TemplateBase
    from scoutsim.world.world import World

MEMORY_SUFFIX = ".scoutmem"
WEIGHTS_SUFFIX = ".weights.json"

TemplateRef = str | dict[str, Any]


@dataclass
class Resolver:
    """Where names are looked up: an optional workspace, the memories folder (default
    `memories/` beside the workspace), and whether paths to files are accepted."""

    workspace: Workspace | None = None
    memories: Path | None = None
    files: bool = True
    _templates: dict[str, TemplateBase] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.memories is None and self.workspace is not None:
            self.memories = self.workspace.path.parent / "memories"

    # ----- templates -----

    def template(self, ref: TemplateRef) -> TemplateBase:
        """The validated template `ref` names (or is)."""

        if isinstance(ref, dict):
            return parse_template(ref)
        if not isinstance(ref, str) or not ref.strip():
            raise Invalid("template: give a template name or a template object")
        if ref.upper() in SHIPPED_TEMPLATES:
            cached = self._templates.get(ref.upper())
            if cached is None:
                cached = self._templates[ref.upper()] = load_builtin_template(ref)
            return cached
        if self.files and Path(ref).is_file():
            return load_template(ref)
        saved = self._saved("template", ref)
        if saved is not None:
            return parse_template(saved)
        where = ", a file" if self.files else ""
        raise NotFound(
            f"template {ref!r} is not a built-in ({', '.join(BUILTIN_TEMPLATES)}){where} or a saved template"
        )

    def template_json(self, ref: TemplateRef) -> dict[str, Any] | None:
        """The JSON of a template that a worker elsewhere cannot resolve by name (a
        file, a saved or inline template); None for a built-in."""

        if isinstance(ref, str) and ref.upper() in SHIPPED_TEMPLATES:
            return None
        return self.template(ref).to_json_dict()

    # ----- worlds -----

    def world(self, ref: str) -> World:
        """A world file (where files are allowed) or a world saved in the workspace."""

        if self.files and Path(ref).is_file():
            return World.load(ref)
        saved = self._saved("world", ref)
        if saved is None:
            where = "a world file or " if self.files else ""
            raise NotFound(f"world {ref!r} is not {where}a saved world")
        return World.from_dict(saved)

    # ----- memories and weights -----

    def memory(self, ref: str) -> Path:
        return self._named_file(ref, MEMORY_SUFFIX, "memory")

    def weights(self, ref: str) -> Path:
        return self._named_file(ref, WEIGHTS_SUFFIX, "weights file")

    def _named_file(self, ref: str, suffix: str, what: str) -> Path:

        if self.files and ("/" in ref or ref.endswith(suffix) or Path(ref).suffix):
            path = Path(ref)
            if not path.is_file():
                raise NotFound(f"{what} file {ref!r} does not exist")
            return path.resolve()
        if self.memories is None:
            raise NotFound(f"no {what} named {ref!r}: no memories folder is set")
        path = self.memories / f"{check_name(ref)}{suffix}"
        if not path.is_file():
            raise NotFound(f"no {what} named {ref!r} in {self.memories}")
        return path

    def _saved(self, kind: str, name: str) -> dict[str, Any] | None:

        if self.workspace is None or not NAME_PATTERN.match(name):
            return None
        try:
            return self.workspace.load(kind, name)
        except EntryNotFound:
            return None
