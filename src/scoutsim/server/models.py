"""The API's request models: every body is validated into one of these (unknown
fields refused); operation defaults come from `scoutsim.defaults`."""

from __future__ import annotations

import re
from typing import Annotated, Any

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    StrictStr,
    WithJsonSchema,
)
from pydantic_core import PydanticCustomError

from scoutsim import defaults
from scoutsim.compose.config import MAX_SEED
from scoutsim.server.errors import INVALID_NAME
from scoutsim.server.schemas import (
    COMMUNICATION_PATTERN,
    NAME_MAX,
    NAME_PATTERN,
    NAME_SCHEMA,
    TEMPLATE_MARK,
    TemplateDocument,
    World,
)
from scoutsim.sim.team import MAX_AGENTS
from scoutsim.world.template import MAX_CELLS, MAX_SIDE


def _name(value: str) -> str:
    """`value` if it is a workspace name (the whole of it: no trailing newline)."""
    if len(value) > NAME_MAX or re.fullmatch(NAME_PATTERN, value) is None:
        raise PydanticCustomError(
            INVALID_NAME,
            "invalid name {name}: use 1-64 letters, digits, '_', '-' or '.', starting with a letter or digit",
            {"name": ascii(value if len(value) <= 40 else value[:40] + "...")},
        )
    return value


def _not_a_bool(value: Any) -> Any:
    """JSON's true, false and "5" are no integers (pydantic's lax mode takes them); an
    integral number such as 3.0 is one, as JSON Schema says."""
    if isinstance(value, bool | str):
        raise PydanticCustomError("int_type", "Input should be a valid integer")
    return value


Integer = Annotated[int, BeforeValidator(_not_a_bool)]
"""An integer field: whole numbers, never a boolean."""
Name = Annotated[str, AfterValidator(_name), WithJsonSchema(NAME_SCHEMA)]
"""A name in the workspace or the memories folder."""
TemplateObject = TemplateDocument
"""A template, checked by the template rules (`parse_template`), not by the request model."""


def _template_ref(value: str | dict[str, Any]) -> str | dict[str, Any]:
    return _name(value) if isinstance(value, str) else value


TemplateRef = Annotated[
    str | dict[str, Any],
    AfterValidator(_template_ref),
    WithJsonSchema({"anyOf": [NAME_SCHEMA, {TEMPLATE_MARK: True}]}),
]
"""A built-in or saved template's name, or a template object."""


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RandomWorldRequest(_Request):
    name: str = Field("Random", min_length=1, max_length=64, description="Name of the environment")
    height: Integer = Field(16, ge=1, le=MAX_SIDE, description="Rows of cells")
    width: Integer = Field(16, ge=1, le=MAX_SIDE, description="Columns of cells")
    seed: Integer = Field(defaults.SEED, ge=0, le=MAX_SEED, description="Seed of the random template and of the world")


RulesRef = StrictStr | dict[StrictStr, StrictStr | StrictBool]
"""A rule set: a profile name, or a table {"profile": "scout-2018", "W6": "off"}."""
RULES_DESCRIPTION = (
    'Rule set: "thesis" (the default) or "scout-2018", or a table {"profile": ..., "W6": "off"} '
    "(GET /api/components lists them)"
)


class BuildWorldRequest(_Request):
    template: TemplateRef = Field(description="A built-in or saved template's name, or a template object")
    seed: Integer = Field(
        defaults.SEED, ge=0, le=MAX_SEED, description="World seed: the world is a pure function of (template, seed)"
    )
    rules: RulesRef = Field("thesis", description=RULES_DESCRIPTION)


class ValidateTemplateRequest(_Request):
    template: TemplateObject


class SaveTemplateRequest(_Request):
    name: Name | None = Field(None, description="Name in the workspace (default: the template's name)")
    template: TemplateObject
    force: StrictBool = Field(False, description="Replace a saved template of the same name")


class SaveWorldRequest(_Request):
    name: Name = Field(description="Name in the workspace")
    world: World = Field(description="A world (format scoutsim.world, docs/worlds.md)")
    force: StrictBool = Field(False, description="Replace a saved world of the same name")


COMMUNICATION = re.compile(r"none|full|range:([1-9][0-9]{0,5}(?:\.[0-9]{1,6})?)")
"""The communication models a team request takes (`COMMUNICATION_PATTERN`, exactly:
lower case, no spaces): none, full, or range:R with R a number of cells, at least 1."""


def _communication(value: str) -> str:
    if COMMUNICATION.fullmatch(value) is None:
        shown = ascii(value if len(value) <= 40 else value[:40] + "...")
        reach = re.fullmatch(r"range:([0-9]*\.?[0-9]*)", value)
        if reach is not None and reach.group(1) not in ("", ".") and float(reach.group(1)) < 1:
            reason = f"the range of {shown} is below 1 cell: give range:R with R at least 1 (range:5)"
        elif reach is not None and reach.group(1) not in ("", "."):
            reason = f"{shown}: write R without leading zeros, at most 6 digits and 6 decimals (range:5, range:2.5)"
        else:
            reason = f"unknown communication {shown}; known: none, full, range:R (R cells, at least 1; range:5)"
        raise PydanticCustomError("communication", reason)
    return value


Communication = Annotated[
    StrictStr, AfterValidator(_communication), WithJsonSchema({"type": "string", "pattern": COMMUNICATION_PATTERN})
]
"""A team's communication model, as `COMMUNICATION` spells it."""


class TeamRequest(_Request):
    """A team of agents for one operation (docs/server.md "Teams")."""

    agents: Integer = Field(1, ge=1, le=MAX_AGENTS, description=f"Agents in the world (1-{MAX_AGENTS})")
    communication: Communication = Field(
        "none", description="none (each its own map), full (one shared map) or range:R (R cells, at least 1)"
    )
    budget: Integer | None = Field(
        None, ge=1, le=MAX_CELLS, description="Cells each agent may pass each teammate a step (null: no limit)"
    )
    controllers: list[StrictStr] | None = Field(
        None,
        min_length=1,
        max_length=MAX_AGENTS,
        description="One served controller for every agent, or one per agent (default: the body's controller)",
    )


class RunOperationRequest(_Request):
    template: TemplateRef | None = Field(None, description="Build the world from this template (with seed)")
    world: Name | None = Field(None, description="Or run in this saved world")
    seed: Integer = Field(
        defaults.SEED, ge=0, le=MAX_SEED, description="Seed of the world (from a template) and of the operation"
    )
    goal: str = Field(defaults.GOAL, description="find-human or map-water")
    controller: str = Field(defaults.CONTROLLER, description="A served controller (GET /api/components lists them)")
    memory: Name | None = Field(None, description="scout only: name of a memory file in the memories folder")
    weights: Name | None = Field(None, description="scout only: name of a weights file in the memories folder")
    sensors: list[str] = Field(
        list(defaults.SENSORS),
        min_length=1,
        max_length=16,
        description="The agent's sensors (default: those of the four the world has an element for)",
    )
    variation: Integer = Field(defaults.VARIATION, ge=0, le=2, description="Long-term reward set-up (thesis 5.3.2)")
    max_actions: Integer | None = Field(None, ge=1, description="Stop after this many actions (the server caps it)")
    rules: RulesRef = Field("thesis", description=RULES_DESCRIPTION)
    save: Name | None = Field(None, description="Save the operation log in the workspace under this name")
    force: StrictBool = Field(False, description="Replace a saved operation of the same name")
    team: TeamRequest | None = Field(None, description='Run a team of agents instead of one (docs/server.md "Teams")')
