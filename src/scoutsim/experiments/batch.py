"""Batches of operations: every controller runs the identical operations (same world,
start cell, agent and seed), and each operation yields one result row.

Operations are built through the composition layer: an `AgentConfig` (sensors,
reward variation, action cap) with each operation's goal, `compose.simulation` and
`compose.controller_context`."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, TypeVar

from pydantic import TypeAdapter, ValidationError

from scoutsim.compose import AgentConfig, Resolver, TeamConfig, controller_context, simulation
from scoutsim.compose.config import GoalName, Sensors
from scoutsim.controllers.base import Controller, ControllerContext, make_controller
from scoutsim.errors import Invalid, validation_message
from scoutsim.experiments.records import MEASURES, Measures, ResultRow, Row, value
from scoutsim.experiments.seeds import derive_seed
from scoutsim.rules import Rules
from scoutsim.sim.goals import get_goal
from scoutsim.sim.operation import run_operation
from scoutsim.sim.team import TeamSimulation, run_team_operation
from scoutsim.stats import mean_interval
from scoutsim.world.builder import build_world
from scoutsim.world.template import TemplateBase
from scoutsim.world.world import World

__all__ = [
    "MEASURES",
    "OperationSpec",
    "TeamSource",
    "averages",
    "configured",
    "plan_operations",
    "run_batch",
    "with_goal",
    "with_sensors",
]


@dataclass(frozen=True)
class OperationSpec:
    """One operation of a batch, identified by its place in the run."""

    goal: str
    template: str
    world_index: int
    operation_index: int
    world_seed: int
    seed: int


def plan_operations(
    seed: int, purpose: str, goal: str, templates: Sequence[str], worlds: int, per_world: int
) -> list[OperationSpec]:
    """`worlds` worlds per template and `per_world` operations in each."""
    plan = []
    for template in templates:
        for w in range(worlds):
            world_seed = derive_seed(seed, purpose, "world", template.upper(), w)
            for o in range(per_world):
                plan.append(
                    OperationSpec(
                        goal,
                        template,
                        w,
                        o,
                        world_seed,
                        derive_seed(seed, purpose, "operation", goal, template.upper(), w, o),
                    )
                )
    return plan


Config = TypeVar("Config", bound=AgentConfig)


def configured(model: type[Config], **fields: Any) -> Config:
    """A compose config (`AgentConfig`, `BatchConfig`) of `fields`; a bad one raises
    `Invalid` naming the field."""
    try:
        return model(**fields)
    except ValidationError as exc:
        raise Invalid(validation_message(exc)) from None


_GOAL: TypeAdapter[str] = TypeAdapter(GoalName)
_SENSORS: TypeAdapter[tuple[str, ...]] = TypeAdapter(Sensors)


def with_goal(config: Config, goal: str) -> Config:
    """`config` for an operation of `goal` (a batch may hold operations of two goals),
    validated again so the goal's own rules apply (H3: the 2018 Map Water agent)."""
    if config.goal == goal:
        return config
    return type(config).model_validate({**dict(config), "goal": _GOAL.validate_python(goal)})


def with_sensors(config: Config, sensors: str | None) -> Config:
    """`config` with a controller's own sensors (a sensor-set change), if it has them."""
    if sensors is None:
        return config
    return config.model_copy(update={"sensors": _SENSORS.validate_python(sensors)})


@dataclass(frozen=True)
class TeamSource:
    """A team column of a batch: `agents` agents, each with a controller from
    `factory`, sharing their maps by `communication` (docs/teams.md)."""

    factory: Callable[[ControllerContext], Controller]
    team: TeamConfig


ControllerSource = str | Callable[[ControllerContext], Controller] | TeamSource


def run_batch(
    plan: Iterable[OperationSpec],
    controllers: Sequence[ControllerSource],
    config: AgentConfig,
    labels: Sequence[str] | None = None,
    templates: dict[str, TemplateBase] | None = None,
    on_operation: Callable[[], None] | None = None,
    worlds: WorldCache | None = None,
) -> list[ResultRow]:
    """Run every controller on every planned operation; one row per (controller,
    operation) with the four measures. A controller is a spec ('random',
    'scout:FILE') or a factory taking the ControllerContext. `worlds` keeps the
    current world across calls that run one world's operations piece by piece."""
    labels = (
        list(labels)
        if labels is not None
        else [c if isinstance(c, str) else f"controller-{i}" for i, c in enumerate(controllers)]
    )
    worlds = worlds or WorldCache(templates, config.rules)
    configs: dict[str, AgentConfig] = {}
    contexts: dict[tuple[str, float], ControllerContext] = {}
    rows = []
    for spec in plan:
        world = worlds.get(spec)
        operation = configs.get(spec.goal)
        if operation is None:
            operation = configs[spec.goal] = with_goal(config, spec.goal)
        context = contexts.get((spec.goal, world.scale))
        if context is None:
            context = contexts[(spec.goal, world.scale)] = controller_context(operation, world)
        for label, source in zip(labels, controllers):
            if isinstance(source, TeamSource):
                rows.append(_team_row(label, spec, source, operation, world, context))
            else:
                controller = make_controller(source, context) if isinstance(source, str) else source(context)
                summary = run_operation(simulation(operation, world, spec.seed), controller).summary
                rows.append(_row(label, spec, summary, operation.rules.label()))
            if on_operation is not None:
                on_operation()
    return rows


class WorldCache:
    """The world of each planned operation, built once: the operations of one world
    are consecutive, so only the current world is kept (memory stays flat)."""

    def __init__(self, templates: dict[str, TemplateBase] | None, rules: Rules) -> None:
        self._templates = dict(templates or {})
        self._rules = rules
        self._resolver = Resolver()
        self._key: tuple[str, int] | None = None
        self._world: World | None = None

    def get(self, spec: OperationSpec) -> World:
        key = (spec.template, spec.world_seed)
        if self._world is None or self._key != key:
            template = self._templates.get(spec.template)
            if template is None:
                template = self._templates[spec.template] = self._resolver.template(spec.template)
            self._key, self._world = key, build_world(template, spec.world_seed, self._rules)
        return self._world


def _row(label: str, spec: OperationSpec, summary: dict[str, Any], rules: str) -> ResultRow:
    return ResultRow(
        controller=label,
        goal=spec.goal,
        template=spec.template,
        world_index=spec.world_index,
        operation_index=spec.operation_index,
        world_seed=spec.world_seed,
        seed=spec.seed,
        goal_completion=summary["goal_completion"],
        actions=summary["actions"],
        remaining_health=summary["remaining_health"],
        remaining_energy=summary["remaining_energy"],
        end_reason=summary["end_reason"],
        rules=rules,
    )


def _team_row(
    label: str, spec: OperationSpec, source: TeamSource, config: AgentConfig, world: World, context: ControllerContext
) -> ResultRow:
    """One team operation: the team's goal completion, total actions, the agents'
    mean health and energy, its steps and coverage. Agent 0 starts where the
    single-agent operation of the same seed starts."""
    agents = source.team.agents
    team = TeamSimulation(
        world,
        [config.agent()] * agents,
        get_goal(spec.goal),
        seed=spec.seed,
        rewards=config.rewards(),
        max_actions=config.max_actions,
        rules=config.rules,
        communication=source.team.model(),
    )
    summary = run_team_operation(team, [source.factory(context) for _ in range(agents)]).summary
    row = _row(label, spec, summary, config.rules.label())
    return replace(row, agents=agents, steps=int(summary["steps"]), coverage=float(summary["coverage"]))


def _replicate(row: ResultRow | Row) -> int:
    return int(row.get("replicate", 0)) if isinstance(row, Mapping) else row.replicate


def averages(rows: Iterable[ResultRow | Row], keys: Sequence[str] = ("controller", "template")) -> list[dict[str, Any]]:
    """The thesis's four averages per group of rows, groups in first-seen order, each
    with its 95 % interval (`<measure>_ci95`: [low, high], a bootstrap over the
    group's worlds, `scoutsim.stats`; for a replicated SCOUt over its training
    replicates and the worlds within each, and the group gets `replicates`, their
    number). Rows are records or stored dicts; the table is dicts (it is shown and
    stored)."""

    groups: dict[tuple[Any, ...], list[ResultRow | Row]] = {}
    for row in rows:
        groups.setdefault(tuple(value(row, k) for k in keys), []).append(row)
    out = []
    for group, members in groups.items():
        means = Measures.mean(members)
        entry: dict[str, Any] = dict(zip(keys, group))
        entry["operations"] = len(members)
        entry.update({measure: getattr(means, measure) for measure in MEASURES})
        worlds = [(value(r, "template"), value(r, "world_index")) for r in members]
        replicates = [_replicate(r) for r in members]
        replicated = any(replicates)
        if replicated:
            entry["replicates"] = len(set(replicates))
        for measure in MEASURES:
            values = [float(value(r, measure)) for r in members]
            interval = mean_interval(values, worlds, replicates if replicated else None)
            entry[f"{measure}_ci95"] = interval.as_list()
        out.append(entry)
    return out
