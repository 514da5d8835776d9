"""Batches of operations: every controller runs the identical operations (same world,
start cell, agent and seed), and each operation yields one result row."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

from scoutsim.agent.body import AgentSpec, default_agent
from scoutsim.agent.sensors import resolve_sensors
from scoutsim.controllers.base import Controller, ControllerContext, make_controller
from scoutsim.experiments.seeds import derive_seed
from scoutsim.sim.goals import get_goal
from scoutsim.sim.operation import run_operation
from scoutsim.sim.rewards import RewardConfig
from scoutsim.sim.simulation import Simulation
from scoutsim.world.builder import build_world
from scoutsim.world.template import TemplateBase, resolve_template

MEASURES = ("goal_completion", "actions", "remaining_health", "remaining_energy")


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


@dataclass
class BatchSettings:
    sensors: str = "elevation,water,temperature,decibel"
    rewards: RewardConfig = field(default_factory=RewardConfig)
    max_actions: int | None = None

    def agent(self) -> AgentSpec:
        return default_agent(resolve_sensors(self.sensors))


ControllerSource = str | Callable[[ControllerContext], Controller]


def run_batch(
    plan: Iterable[OperationSpec],
    controllers: Sequence[ControllerSource],
    settings: BatchSettings,
    labels: Sequence[str] | None = None,
    templates: dict[str, TemplateBase] | None = None,
    on_operation: Callable[[], None] | None = None,
) -> list[dict]:
    """Run every controller on every planned operation; one row per (controller,
    operation) with the four measures. A controller is a spec ('random',
    'scout:FILE') or a factory taking the ControllerContext."""
    agent = settings.agent()
    sensors = tuple(s.name for s in agent.sensors)
    labels = (
        list(labels)
        if labels is not None
        else [c if isinstance(c, str) else f"controller-{i}" for i, c in enumerate(controllers)]
    )
    templates = dict(templates or {})
    worlds: dict[tuple[str, int], object] = {}
    rows = []
    for spec in plan:
        template = templates.get(spec.template)
        if template is None:
            template = templates[spec.template] = resolve_template(spec.template)
        key = (spec.template, spec.world_seed)
        world = worlds.get(key)
        if world is None:
            worlds.clear()  # operations of one world are consecutive; keep memory flat
            world = worlds[key] = build_world(template, spec.world_seed)
        context = ControllerContext(spec.goal, sensors)
        for label, source in zip(labels, controllers):
            controller = make_controller(source, context) if isinstance(source, str) else source(context)
            sim = Simulation(
                world,
                agent,
                get_goal(spec.goal),
                seed=spec.seed,
                rewards=settings.rewards,
                max_actions=settings.max_actions,
            )
            summary = run_operation(sim, controller).summary
            rows.append(
                {
                    "controller": label,
                    "goal": spec.goal,
                    "template": spec.template,
                    "world_index": spec.world_index,
                    "operation_index": spec.operation_index,
                    "world_seed": spec.world_seed,
                    "seed": spec.seed,
                    **{m: summary[m] for m in MEASURES},
                    "end_reason": summary["end_reason"],
                }
            )
            if on_operation is not None:
                on_operation()
    return rows


def averages(rows: Iterable[dict], keys: Sequence[str] = ("controller", "template")) -> list[dict]:
    """The thesis's four averages per group of rows, groups in first-seen order."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in keys), []).append(row)
    out = []
    for group, members in groups.items():
        entry = dict(zip(keys, group))
        entry["operations"] = len(members)
        for measure in MEASURES:
            entry[measure] = sum(float(r[measure]) for r in members) / len(members)
        out.append(entry)
    return out
