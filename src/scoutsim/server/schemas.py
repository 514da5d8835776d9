"""The API's answers as models, for the OpenAPI document: the routes answer with
`json_response` (no per-element encoding of big worlds), and FastAPI documents a
route's `response_model` without checking a `Response` against it. One error model,
`ErrorBody`, is every 4xx answer's."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, WithJsonSchema

NAME_PATTERN = r"^[A-Za-z0-9](\.?[A-Za-z0-9_-])*\.?$"
"""A workspace name (`scoutsim.store.workspace.check_name`): letters, digits, `_`, `-`
and `.`, starting with a letter or digit, never `..`; written without look-ahead so
that JSON Schema, pydantic and schemathesis read it alike. With `NAME_MAX` characters
at most."""
NAME_MAX = 64
NAME_SCHEMA: dict[str, Any] = {"type": "string", "pattern": NAME_PATTERN, "minLength": 1, "maxLength": NAME_MAX}
"""The schema of a name, in a path or a body."""
COMMUNICATION_PATTERN = r"^(?:none|full|range:[1-9][0-9]{0,5}(?:\.[0-9]{1,6})?)(?![\s\S])"
"""A team's communication in a request: none, full or range:R (R at least 1 cell, up
to six digits and six decimals), ending with a look-ahead for nothing, not `$`, so
that no final newline matches."""
TEMPLATE_REF = "#/components/schemas/Template"
"""Where the template format's schema is in the document."""
TEMPLATE_MARK = "x-scout-template"
"""Marks a schema that is the template format; the document makes it a reference to
`TEMPLATE_REF` (a model cannot name a component pydantic does not know)."""
TemplateDocument = Annotated[dict[str, Any], WithJsonSchema({TEMPLATE_MARK: True})]
"""A template, in the format GET /api/templates/schema gives."""


class _Open(BaseModel):
    """A reply that may carry more keys than it lists (a file format, a registry entry)."""

    model_config = ConfigDict(extra="allow")


class FieldError(BaseModel):
    field: str = Field(description="Where: body.seed, template.terrain-modifications.0.Coverage, name, ...")
    message: str


class ErrorBody(BaseModel):
    """Every error answer."""

    detail: str = Field(description="What was refused and why")
    errors: list[FieldError] = Field(description="The fields at fault; empty when no one field is")


class Health(BaseModel):
    status: Literal["ok", "warming"] = Field(
        description='"warming" while the server compiles the simulation kernels at start, then "ok"'
    )
    version: str
    workspace: str


class Component(_Open):
    kind: str
    name: str


class Limits(BaseModel):
    max_side: int
    max_cells: int
    max_world_cells: int
    max_operation_actions: int
    max_agents: int = Field(description="Most agents of a team operation")
    max_team_actions: int = Field(
        description='Most agent actions a team operation may take: agents × max_actions (docs/server.md "Teams")'
    )


class RuleSets(BaseModel):
    profiles: list[dict[str, str]]
    switches: list[dict[str, Any]]


class Components(BaseModel):
    elements: list[Component]
    seeds: list[Component]
    modifications: list[Component]
    anomalies: list[Component]
    sensors: list[Component]
    goals: list[Component]
    controllers: list[Component]
    limits: Limits
    builtin_templates: list[str]
    rule_sets: RuleSets


class TemplateItem(BaseModel):
    name: str
    source: Literal["built-in", "workspace"]
    created: float | None = Field(None, description="Unix time it was saved (saved templates)")
    summary: dict[str, Any]
    problem: str | None = Field(None, description="Why this saved template cannot be read, when it cannot")


class ValidTemplate(BaseModel):
    valid: Literal[True]
    template: TemplateDocument


class Saved(BaseModel):
    saved: str
    kind: Literal["template", "world"]


WORLD_REF = "#/components/schemas/WorldFile"
"""Where the world file format's schema is in the document (`world_schema`)."""
WORLD_MARK = "x-scout-world"
"""Marks a schema that is the world file format; the document makes it a reference
to `WORLD_REF`."""
World = Annotated[dict[str, Any], WithJsonSchema({WORLD_MARK: True})]
"""A world file (format scoutsim.world, docs/worlds.md), in the `WorldFile` schema."""


class BuiltWorld(BaseModel):
    template: TemplateDocument
    world: World


class Entry(BaseModel):
    """A saved entry as the workspace lists it."""

    kind: str
    name: str
    created: float = Field(description="Unix time it was saved")
    summary: dict[str, Any]
    problem: str | None = Field(
        None, description="Why this entry cannot be read, when it cannot (the list still holds the others)"
    )


class OperationSummary(BaseModel):
    """The thesis's four measures of an operation, and how it ended."""

    goal_completion: float = Field(description="Goal completion (%)")
    actions: int
    remaining_health: float
    remaining_energy: float
    end_reason: str
    long_term_reward: float


class LogEvent(_Open):
    """One action of an operation (thesis 3.4), with the agent's state after it."""

    index: int
    action: str
    success: bool
    healthChange: float
    energyChange: float
    shortTermReward: float
    longTermReward: float | None
    row: int
    col: int
    state: dict[str, Any] = Field(description="The agent's state (sensor readings, health, energy)")


class OperationEnd(BaseModel):
    """How an operation ended, and the long-term rewards of its actions."""

    reason: str
    actions: int
    goalCompletion: float
    remainingHealth: float
    remainingEnergy: float
    longTermReward: float
    actionLongTermRewards: list[float]


class OperationLog(_Open):
    """An operation log (format scoutsim.operation, docs/operations.md), with its world."""

    format: Literal["scoutsim.operation"]
    summary: OperationSummary
    events: list[LogEvent]
    end: OperationEnd
    world: World


class TeamAgentSummary(BaseModel):
    """One agent of a team, as the team's summary lists it."""

    agent: int
    actions: int
    remaining_health: float
    remaining_energy: float
    end_reason: str | None
    explored_cells: int = Field(description="Cells this agent was the first of the team to know")


class TeamSummary(OperationSummary):
    """A team operation's measures: the team's goal completion, the actions of all its
    agents, their mean remaining health and energy and long-term reward, and per agent."""

    steps: int = Field(description="Steps the team took (each active agent acts once a step)")
    coverage: float = Field(description="Share of the map's cells some agent knew (%)")
    found_by: int | None = Field(description="Find Human: the agent that reached the human")
    agents: list[TeamAgentSummary]


class TeamAgentLog(_Open):
    """One agent of a team log: its start, its events (the single-agent format) and its end."""

    agent: int
    start: list[int]
    position: list[int]
    actions: int
    events: list[LogEvent]
    end: OperationEnd


class TeamEnd(BaseModel):
    reason: str
    steps: int
    goalCompletion: float
    agents: list[OperationEnd]


class TeamLog(_Open):
    """A team operation log (format scoutsim.operation with `team`, docs/server.md "Teams"), with its world."""

    format: Literal["scoutsim.operation"]
    team: dict[str, Any] = Field(description="agents, communication, budget")
    starts: list[list[int]]
    summary: TeamSummary
    agents: list[TeamAgentLog]
    end: TeamEnd
    world: World


class AgentKnowledge(_Open):
    """One agent's knowledge: per element, the step that first made each cell known to it."""

    agent: int
    elements: list[str]
    events: int
    first_known: dict[str, Any]


class Knowledge(_Open):
    """Per element, the event that first revealed each cell (grids, or sparse); for a
    team, the team's merged knowledge by step, and each agent's in `agents`."""

    elements: list[str]
    events: int
    first_known: dict[str, Any]
    agents: list[AgentKnowledge] | None = Field(None, description="A team's: each agent's own knowledge")


class OperationRun(BaseModel):
    name: str | None
    summary: OperationSummary | TeamSummary
    log: OperationLog | TeamLog
    knowledge: Knowledge


class MemoryFile(BaseModel):
    name: str
    kind: Literal["memory", "weights"]
    bytes: int


class ExperimentItem(BaseModel):
    name: str
    kind: str
    status: str
    created: float
    finished: float | None
    description: str
    problem: str | None = Field(None, description="Why its stored spec or summary cannot be read, when it cannot")
    resume: str | None = Field(
        None, description="When interrupted (its process stopped before it finished): the command that carries it on"
    )


class Experiment(_Open):
    name: str
    kind: str
    status: str
    created: float
    finished: float | None
    spec: dict[str, Any]
    summary: dict[str, Any] | None
    curves: list[dict[str, Any]] | None = Field(
        None,
        description="A training's iteration tests: per iteration the mean over its training replicates, each "
        "difference with `<column>_ci95` (a t interval over the replicates), as the report draws them",
    )
    replicates: int | None = Field(None, description="A training's replicates with stored iteration tests")
    replicate_curves: dict[str, list[dict[str, Any]]] | None = Field(
        None, description="Each replicate's own iteration tests (replicate number → rows)"
    )
