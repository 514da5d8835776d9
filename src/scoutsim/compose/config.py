"""The composition layer: one typed description of an operation and of a batch, and
the one function that turns it into a Simulation and a controller.

Every face builds operations through here: `scout run` and the server
(`run_operation_config`), replay (`OperationConfig.from_log`), the experiments
(`BatchConfig`, `operation_parts`) and the Gymnasium env (`agent_for`,
`rewards_for`). Field defaults come from `scoutsim.defaults`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Self

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator, model_validator

from scoutsim import defaults
from scoutsim.agent.body import default_agent
from scoutsim.agent.sensors import resolve_sensors
from scoutsim.compose.resolve import Resolver, TemplateRef
from scoutsim.controllers.base import CONTROLLERS, ControllerContext, make_controller
from scoutsim.controllers.behaviour import parse_behaviours
from scoutsim.errors import Invalid, ScoutError, validation_message
from scoutsim.rules import THESIS_RULES, Rules
from scoutsim.sim.goals import GOALS, get_goal
from scoutsim.sim.operation import run_operation
from scoutsim.sim.rewards import ORIGINAL_GOAL_WEIGHT
from scoutsim.sim.rewards import variation as reward_variation
from scoutsim.sim.simulation import Simulation
from scoutsim.sim.team import MAX_AGENTS, Communication
from scoutsim.world.builder import build_world as build

if TYPE_CHECKING:
    import numpy as np

    from scoutsim.agent.body import AgentSpec
    from scoutsim.controllers.base import Controller, ControllerContext
    from scoutsim.sim.operation import OperationResult
    from scoutsim.sim.rewards import RewardConfig
    from scoutsim.sim.simulation import Simulation
    from scoutsim.world.world import World

MAX_SEED = 2**63 - 1
H3_SENSORS = ("elevation", "water")
"""H3: the two sensors of the 2018 Map Water agent."""


def _sensor_names(value: object) -> tuple[str, ...]:

    names = defaults.parse_sensors(value)
    try:
        return tuple(s.name for s in resolve_sensors(list(names)))
    except ScoutError as exc:
        raise ValueError(str(exc)) from None


def _rules(value: object) -> Rules:
    try:
        return Rules.coerce(value)
    except ScoutError as exc:
        raise ValueError(str(exc)) from None


def _goal_name(value: object) -> str:

    if not isinstance(value, str):
        raise ValueError("give a goal name")
    try:
        return GOALS.key(value)
    except ScoutError as exc:
        raise ValueError(str(exc)) from None


Sensors = Annotated[tuple[str, ...], BeforeValidator(_sensor_names)]
"""Sensor names, validated against the sensor registry; a comma-separated string is accepted."""
GoalName = Annotated[str, BeforeValidator(_goal_name)]
"""A registered goal's name; other spellings ("Find Human") are normalised."""
RuleSet = Annotated[Rules, BeforeValidator(_rules)]
"""A rule set: a `Rules`, a profile name, or a table {"profile": ..., "W6": "off"}."""


def _behaviours(value: object) -> tuple[str, ...]:

    if value is not None and not isinstance(value, str | list | tuple):
        raise ValueError("give behaviour rules as a comma-separated string or a list of names")
    try:
        return parse_behaviours(value)
    except ScoutError as exc:
        raise ValueError(str(exc)) from None


Behaviours = Annotated[tuple[str, ...], BeforeValidator(_behaviours)]
"""Behaviour rule names (thesis 6.1.1); "all", "thesis" and "none" are accepted."""


MAX_RESERVE = 1_000_000.0
"""Largest starting energy or health an agent may be given (long missions in big worlds)."""


def agent_for(
    sensors: tuple[str, ...] | str, energy: float = defaults.ENERGY, health: float = defaults.HEALTH
) -> AgentSpec:
    """The thesis's agent (appendix E-1) with these sensors, starting energy and health."""

    agent = default_agent(resolve_sensors(list(defaults.parse_sensors(sensors))))
    if (energy, health) != (defaults.ENERGY, defaults.HEALTH):
        agent = agent.model_copy(update={"energy": float(energy), "health": float(health)})
    return agent


def rewards_for(variation: int, rules: Rules | None = None) -> RewardConfig:
    """The long-term reward set-up (thesis 5.3.2) of `variation` 0, 1 or 2; under C7
    (scout-2018) goal weight 1.0 with the goal term zeroed on death, under C1 the
    long-term reward undiscounted (every action gets all of it)."""

    try:
        config = reward_variation(variation)
    except ValueError as exc:
        raise Invalid(str(exc)) from None
    if rules is not None and rules.on("C7"):
        config = config.model_copy(update={"goal_weight": ORIGINAL_GOAL_WEIGHT, "goal_reward_requires_health": True})
    if rules is not None and rules.on("C1"):
        config = config.model_copy(update={"discount": 1.0})
    return config


class _Config(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    @classmethod
    def of(cls, **fields: Any) -> Self:
        """Validate `fields` into a config; a bad one raises `Invalid` naming it."""
        try:
            return cls(**fields)
        except ValidationError as exc:
            raise Invalid(validation_message(exc)) from None


class AgentConfig(_Config):
    """What every operation of a run shares: the goal, the agent's sensors, the
    reward set-up and the action cap."""

    goal: GoalName = Field(defaults.GOAL, description="A registered goal (find-human, map-water, ...)")
    sensors: Sensors = Field(defaults.SENSORS, description="The agent's sensors, by registered name")
    variation: int = Field(defaults.VARIATION, ge=0, le=2, description="Long-term reward set-up (thesis 5.3.2)")
    max_actions: int | None = Field(defaults.MAX_ACTIONS, ge=1, description="Stop after this many actions")
    energy: float = Field(
        defaults.ENERGY, gt=0, le=MAX_RESERVE, description="The agent's starting (and maximum) energy"
    )
    health: float = Field(
        defaults.HEALTH, gt=0, le=MAX_RESERVE, description="The agent's starting (and maximum) health"
    )
    rules: RuleSet = Field(
        default_factory=lambda: THESIS_RULES, description="Rule set: thesis (default) or scout-2018, with overrides"
    )
    behaviour: Behaviours = Field(
        (), description="Behaviour rules every controller runs behind (thesis 6.1.1): names, all, thesis or none"
    )

    @model_validator(mode="after")
    def _map_water_agent(self) -> AgentConfig:
        """H3 (scout-2018): the Map Water agent carries elevation and water only, in
        place of the default four sensors (a sensor set given explicitly is kept)."""
        if self.rules.on("H3") and self.goal == "map-water" and self.sensors == defaults.SENSORS:
            object.__setattr__(self, "sensors", H3_SENSORS)
        return self

    def agent(self) -> AgentSpec:
        return agent_for(self.sensors, self.energy, self.health)

    def rewards(self) -> RewardConfig:
        """The reward set-up of `variation`, under C1 (undiscounted long-term reward)
        and C7 (goal weight 1.0, goal term zeroed on death) when they are on; the
        rewards count the agent's own starting energy and health as 1.0."""
        config = rewards_for(self.variation, self.rules)
        if (self.energy, self.health) != (defaults.ENERGY, defaults.HEALTH):
            config = config.model_copy(update={"max_energy": self.energy, "max_health": self.health})
        return config


def _known(spec: str) -> str:
    name = spec.partition(":")[0].strip().lower()
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {spec!r}; known: {', '.join(CONTROLLERS.names())}")
    return spec


class MemberConfig(_Config):
    """One agent of a heterogeneous team: what differs from the operation's agent."""

    controller: str | None = Field(None, min_length=1, description="This agent's controller spec")
    sensors: Sensors | None = Field(None, description="This agent's sensors (default: the operation's)")
    energy: float | None = Field(None, gt=0, le=MAX_RESERVE, description="This agent's starting energy")
    health: float | None = Field(None, gt=0, le=MAX_RESERVE, description="This agent's starting health")
    start: tuple[int, int] | None = Field(None, description="This agent's start cell (default: drawn)")

    @field_validator("controller")
    @classmethod
    def _controller(cls, value: str | None) -> str | None:
        return None if value is None else _known(value)


class TeamConfig(_Config):
    """A team: how many agents, how they communicate, and per agent (optionally) its
    controller, sensors, reserves and start."""

    agents: int = Field(1, ge=1, le=MAX_AGENTS, description=f"Agents in the operation (1-{MAX_AGENTS})")
    communication: str = Field("none", description="none, full (one shared map) or range:R (R cells, at least 1)")
    budget: int | None = Field(None, ge=1, description="Cells each agent may pass each teammate a step (no limit)")
    controllers: tuple[str, ...] = Field((), description="One controller spec for every agent, or one per agent")
    members: tuple[MemberConfig, ...] = Field((), description="Per agent: controller, sensors, energy, health, start")

    @field_validator("communication")
    @classmethod
    def _communication(cls, value: str) -> str:
        try:
            return Communication.parse(value).label()
        except ScoutError as exc:
            raise ValueError(str(exc)) from None

    @field_validator("controllers", mode="before")
    @classmethod
    def _split(cls, value: Any) -> Any:
        if isinstance(value, str):
            return tuple(part.strip() for part in value.split(",") if part.strip())
        return value

    @field_validator("controllers")
    @classmethod
    def _controllers(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(_known(spec) for spec in value)

    @model_validator(mode="after")
    def _pairs(self) -> TeamConfig:
        if len(self.controllers) not in (0, 1, self.agents):
            raise ValueError(
                f"controllers: {len(self.controllers)} controllers for {self.agents} agents; "
                "give one for every agent or one per agent"
            )
        if self.members and len(self.members) != self.agents:
            raise ValueError(f"members: {len(self.members)} members for {self.agents} agents; give one per agent")
        return self

    def model(self) -> Communication:
        return Communication.parse(self.communication, self.budget)

    def controller_for(self, k: int, default: str) -> str:
        if self.members and self.members[k].controller:
            return str(self.members[k].controller)
        if self.controllers:
            return self.controllers[k if len(self.controllers) > 1 else 0]
        return default

    def describe(self) -> dict[str, Any]:
        """What a log and a summary record of the team."""
        return {"agents": self.agents, "communication": self.communication, "budget": self.budget}


class OperationConfig(AgentConfig):
    """One operation: where (a template and a world seed, or a saved world), with
    what agent and goal, from which seed, and under which controller."""

    template: TemplateRef | None = Field(None, description="Template name, file, saved name or object")
    world: str | None = Field(None, description="Or a world file or saved world instead of a template")
    world_seed: int | None = Field(None, ge=0, le=MAX_SEED, description="World seed (default: the seed)")
    seed: int = Field(defaults.SEED, ge=0, le=MAX_SEED, description="Seed of the operation (and of the world)")
    controller: str = Field(defaults.CONTROLLER, min_length=1, description="Controller spec: name or name:argument")
    label: str | None = Field(None, description="How logs and results name the controller (default: its spec)")
    start: tuple[int, int] | None = Field(None, description="Start cell (default: drawn from the seed)")
    any_memory_rules: bool = Field(False, description="Run a SCOUt memory trained under other rules")
    team: TeamConfig | None = Field(None, description="A team of agents (docs/teams.md); none: one agent")

    @field_validator("controller")
    @classmethod
    def _known_controller(cls, value: str) -> str:

        name = value.partition(":")[0]
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {value!r}; known: {', '.join(CONTROLLERS.names())}")
        return value

    @model_validator(mode="after")
    def _one_place(self) -> OperationConfig:
        if self.template is not None and self.world is not None:
            raise ValueError("give a template (with a seed) or a world, not both")
        return self

    @classmethod
    def from_log(cls, log: dict[str, Any]) -> OperationConfig:
        """The operation an operation log records (its world is the log's own)."""
        try:
            return cls(
                template=log.get("template"),
                world_seed=log.get("world_seed"),
                seed=log["seed"],
                goal=log["goal"],
                sensors=log["sensors"],
                variation=log.get("variation", defaults.VARIATION),
                rules=log.get("rules"),
                start=tuple(log["start"]),
                energy=log.get("energy", defaults.ENERGY),
                health=log.get("health", defaults.HEALTH),
            )
        except KeyError as exc:
            raise Invalid(f"operation log has no {exc.args[0]!r}; it cannot be replayed") from None
        except (TypeError, ValidationError) as exc:
            text = validation_message(exc) if isinstance(exc, ValidationError) else str(exc)
            raise Invalid(f"operation log: {text}") from None

    @property
    def effective_world_seed(self) -> int:
        return self.seed if self.world_seed is None else self.world_seed


class BatchConfig(AgentConfig):
    """A batch: `worlds` worlds per template and `per_world` operations in each, every
    controller on the identical operations; every seed derives from `seed`."""

    templates: tuple[str, ...] = Field(defaults.TEMPLATES, min_length=1, description="Templates of the batch")
    worlds: int = Field(defaults.WORLDS, ge=1, description="Worlds per template")
    per_world: int = Field(defaults.PER_WORLD, ge=1, description="Operations (start cells) per world")
    seed: int = Field(defaults.SEED, ge=0, le=MAX_SEED, description="Seed of every world and operation")


@dataclass
class Operation:
    """A configured operation, ready to run: the world, the Simulation, the
    controller and the metadata its log records."""

    config: OperationConfig
    world: World
    sim: Simulation
    controller: Controller

    @property
    def metadata(self) -> dict[str, Any]:
        c = self.config
        return {
            "template": self.world.template,
            "world_seed": self.world.seed,
            "seed": c.seed,
            "goal": c.goal,
            "controller": c.label or c.controller,
            "sensors": list(c.sensors),
            "variation": c.variation,
            "rules": c.rules.to_dict(),
            "start": list(self.sim.start),
            # only a raised reserve is recorded, so the thesis's logs are unchanged
            **({"energy": c.energy} if c.energy != defaults.ENERGY else {}),
            **({"health": c.health} if c.health != defaults.HEALTH else {}),
        }

    def run(self) -> OperationResult:

        return run_operation(self.sim, self.controller, self.metadata)


def build_world(config: OperationConfig, resolver: Resolver | None = None) -> World:
    """The world `config` runs in: its saved world, or its template built from the world seed."""

    resolver = resolver or Resolver()
    if config.world is not None:
        return resolver.world(config.world)
    return build(resolver.template(config.template or defaults.TEMPLATE), config.effective_world_seed, config.rules)


def check_world_rules(world: World, rules: Rules) -> None:
    """Refuse to run an operation under one rule set in a world built under another's
    world switches (W1–W7): its numbers would mix the two."""
    ours = sorted(c for c in rules.enabled if c.startswith("W"))
    theirs = sorted(c for c in world.rules.enabled if c.startswith("W"))
    if ours != theirs:
        raise Invalid(
            f"world {world.name!r} was built under the rules {world.rules.label()!r} and the operation runs under "
            f"{rules.label()!r}; their world switches differ ({', '.join(theirs) or 'none'} against "
            f"{', '.join(ours) or 'none'}): build the world under the operation's rules"
        )


def simulation(
    config: AgentConfig,
    world: World,
    seed: int | np.random.SeedSequence,
    start: tuple[int, int] | None = None,
    rewards: RewardConfig | None = None,
) -> Simulation:
    """The Simulation of one operation of `config` in `world` from `seed`; `rewards`
    replaces the set-up of `config.variation` (the Gymnasium env takes any)."""

    return Simulation(
        world,
        config.agent(),
        get_goal(config.goal),
        seed=seed,
        rewards=rewards if rewards is not None else config.rewards(),
        max_actions=config.max_actions,
        start=start,
        rules=config.rules,
    )


def controller_context(config: AgentConfig, world: World | None = None) -> ControllerContext:
    """What a controller factory may know of `config`: the goal, the sensor names, the
    rules, the behaviour rules and the agent's body, and `world`'s scale."""

    return ControllerContext(
        config.goal,
        tuple(config.sensors),
        config.rules,
        bool(getattr(config, "any_memory_rules", False)),
        behaviour=tuple(config.behaviour),
        agent=config.agent(),
        scale=None if world is None else float(world.scale),
    )


def build_operation(config: OperationConfig, resolver: Resolver | None = None, world: World | None = None) -> Operation:
    """`config` as a ready Simulation and controller (the world built or loaded
    unless given)."""

    world = world if world is not None else build_world(config, resolver)
    check_world_rules(world, config.rules)
    sim = simulation(config, world, config.seed, config.start)
    controller = make_controller(
        resolve_controller_spec(config.controller, resolver), controller_context(config, world)
    )
    return Operation(config, world, sim, controller)


def resolve_controller_spec(spec: str, resolver: Resolver | None) -> str:
    """A scout spec's memory and weights names as file paths; other specs as given."""
    name, _, argument = spec.partition(":")
    if name.strip().lower() != "scout" or not argument or resolver is None:
        return spec
    memory, _, weights = argument.partition("@")
    resolved = f"scout:{resolver.memory(memory)}"
    return resolved + (f"@{resolver.weights(weights)}" if weights else "")


def record_operation(
    world: World,
    controller_spec: str,
    *,
    goal: str = defaults.GOAL,
    sensors: str | list[str] | tuple[str, ...] = defaults.SENSORS,
    seed: int = defaults.SEED,
    variation: int = defaults.VARIATION,
    max_actions: int | None = None,
    label: str | None = None,
) -> OperationResult:
    """One operation in `world` as `scout run` and the web server run it, through the
    composition layer (`build_operation`)."""
    config = OperationConfig.of(
        goal=goal,
        sensors=sensors,
        seed=seed,
        variation=variation,
        max_actions=max_actions,
        controller=controller_spec,
        label=label,
    )
    return build_operation(config, world=world).run()
