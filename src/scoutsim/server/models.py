"""The API's request models: every body is validated into one of these (unknown
fields refused); operation defaults come from `scoutsim.compose.defaults`."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from scoutsim.compose import TemplateRef, defaults
from scoutsim.compose.config import MAX_SEED
from scoutsim.world.template import MAX_SIDE


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RandomWorldRequest(_Request):
    name: str = Field("Random", min_length=1, max_length=64, description="Name of the environment")
    height: int = Field(16, ge=1, le=MAX_SIDE, description="Rows of cells")
    width: int = Field(16, ge=1, le=MAX_SIDE, description="Columns of cells")
    seed: int = Field(defaults.SEED, ge=0, le=MAX_SEED, description="Seed of the random template and of the world")


RulesRef = str | dict[str, str | bool]
"""A rule set: a profile name, or a table {"profile": "scout-2018", "W6": "off"}."""
RULES_DESCRIPTION = (
    'Rule set: "thesis" (the default) or "scout-2018", or a table {"profile": ..., "W6": "off"} '
    "(GET /api/components lists them)"
)


class BuildWorldRequest(_Request):
    template: TemplateRef = Field(description="A built-in or saved template's name, or a template object")
    seed: int = Field(
        defaults.SEED, ge=0, le=MAX_SEED, description="World seed: the world is a pure function of (template, seed)"
    )
    rules: RulesRef = Field("thesis", description=RULES_DESCRIPTION)


class ValidateTemplateRequest(_Request):
    template: dict[str, Any]


class SaveTemplateRequest(_Request):
    name: str | None = Field(None, description="Name in the workspace (default: the template's name)")
    template: dict[str, Any]
    force: bool = Field(False, description="Replace a saved template of the same name")


class SaveWorldRequest(_Request):
    name: str = Field(description="Name in the workspace")
    world: dict[str, Any] = Field(description="A world object (format scoutsim.world)")
    force: bool = Field(False, description="Replace a saved world of the same name")


class RunOperationRequest(_Request):
    template: TemplateRef | None = Field(None, description="Build the world from this template (with seed)")
    world: str | None = Field(None, description="Or run in this saved world")
    seed: int = Field(
        defaults.SEED, ge=0, le=MAX_SEED, description="Seed of the world (from a template) and of the operation"
    )
    goal: str = Field(defaults.GOAL, description="find-human or map-water")
    controller: str = Field(defaults.CONTROLLER, description="A served controller (GET /api/components lists them)")
    memory: str | None = Field(None, description="scout only: name of a memory file in the memories folder")
    weights: str | None = Field(None, description="scout only: name of a weights file in the memories folder")
    sensors: list[str] = Field(list(defaults.SENSORS), min_length=1, max_length=16)
    variation: int = Field(defaults.VARIATION, ge=0, le=2, description="Long-term reward set-up (thesis 5.3.2)")
    max_actions: int | None = Field(None, ge=1, description="Stop after this many actions (the server caps it)")
    rules: RulesRef = Field("thesis", description=RULES_DESCRIPTION)
    save: str | None = Field(None, description="Save the operation log in the workspace under this name")
    force: bool = Field(False, description="Replace a saved operation of the same name")
