"""`scout run`: one operation, described as an `OperationConfig` and built by the
composition layer."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from pydantic import ValidationError

from scoutsim import defaults
from scoutsim.cli import common, options, present
from scoutsim.compose import OperationConfig, TeamConfig, build_operation, build_team_operation
from scoutsim.errors import Invalid
from scoutsim.sim.team import MAX_AGENTS

if TYPE_CHECKING:
    from scoutsim.world.world import World


def register(app: typer.Typer) -> None:
    app.command("run", cls=options.RegistryHelp)(run)


def run(
    ctx: typer.Context,
    template: str | None = typer.Option(None, "--template", "-t", help=options.TEMPLATE_HELP),
    world_file: Path | None = typer.Option(None, "--world", help="Run in this world file instead of building one."),
    saved_world: str | None = typer.Option(None, "--saved-world", help="Run in a world saved in the workspace."),
    goal: str = options.field(OperationConfig, "goal", "--goal", "-g", help=f"{options.GOALS}."),
    controller: str = options.field(
        OperationConfig, "controller", "--controller", "-c", help=f"Controller: {options.CONTROLLERS}."
    ),
    seed: int = options.field(
        OperationConfig, "seed", "--seed", "-s", min=0, help="Seed of the world (with --template) and of the operation."
    ),
    sensors: str = options.field(
        OperationConfig, "sensors", "--sensors", help=f"Comma-separated sensors: {options.SENSORS}."
    ),
    max_actions: int | None = options.field(
        OperationConfig, "max_actions", "--max-actions", min=1, help="Stop after this many actions (off by default)."
    ),
    variation: int = options.field(
        OperationConfig,
        "variation",
        "--variation",
        min=0,
        max=2,
        help="Long-term reward: 2 (goal weight 1.5, default), 1 (goal weight 1, none at "
        "health 0) or 0 (the thesis's original, goal weight 1).",
    ),
    energy: float = options.field(
        OperationConfig,
        "energy",
        "--energy",
        help="The agent's starting energy (100, appendix E-1); raise it for a long mission in a big world.",
    ),
    health: float = options.field(OperationConfig, "health", "--health", help="The agent's starting health (100)."),
    rules: str = options.rules(),
    rule: list[str] = options.rule(),
    any_memory_rules: bool = options.any_memory_rules(),
    behaviour: str = options.behaviour(),
    log: Path | None = typer.Option(None, "--log", help="Write the full event log (JSON) here."),
    save: str | None = typer.Option(None, "--save", help="Save the operation log in the workspace under this name."),
    force: bool = options.force("Replace a saved operation of the same name."),
    as_json: bool = options.as_json("Print one JSON object instead of a table."),
    agents: int | None = typer.Option(
        None,
        "--agents",
        "-n",
        min=1,
        max=MAX_AGENTS,
        help=f"Run a team of this many agents (1-{MAX_AGENTS}, docs/teams.md); the JSON gains a per-agent list.",
    ),
    communication: str | None = typer.Option(
        None, "--communication", help="How a team shares its maps: none (default), full, or range:R (R cells)."
    ),
    message_budget: int | None = typer.Option(
        None, "--message-budget", min=1, help="Cells each agent may pass each teammate a step (default: no limit)."
    ),
) -> None:
    """Run one operation and print goal completion (%), actions, remaining health and energy.

    With --agents (or --communication), a team operation: one controller for every
    agent, or a comma-separated one per agent in --controller."""
    rule_set = common.parse_rules(rules, rule)
    team = None
    if agents is not None or communication is not None or message_budget is not None:
        team = _team(agents or 1, communication or "none", message_budget, controller)
        controller = team.controllers[0]
    config = OperationConfig.of(
        goal=goal,
        sensors=sensors,
        seed=seed,
        variation=variation,
        max_actions=max_actions,
        energy=energy,
        health=health,
        controller=controller,
        rules=rule_set,
        any_memory_rules=any_memory_rules,
        behaviour=behaviour,
        team=team,
    )
    if template is None and world_file is None and saved_world is None:
        template = defaults.TEMPLATE
    world = common.load_world(ctx, world_file, template, seed, saved_world, rule_set)
    if team is not None:
        _run_team(ctx, config, world, seed, rule_set.label(), log, save, force, as_json)
        return
    result = build_operation(config, common.resolver(ctx), world=world).run()
    if log is not None or save is not None:
        body = result.to_log(world)
        if log is not None:
            common.write_file(log, json.dumps(body, separators=(",", ":")) + "\n")
        if save is not None:
            common.workspace(ctx).save("operation", save, body, result.entry_summary, overwrite=force)
    metadata = result.metadata
    summary = {**result.summary, **{k: metadata[k] for k in ("template", "seed", "goal", "controller", "sensors")}}
    summary["rules"] = rule_set.label()
    if as_json:
        present.echo_json(summary)
        return
    present.out.print(present.operation_table(summary, world.name, seed, controller))


TEAM_OPTIONS = {"agents": "--agents", "communication": "--communication", "budget": "--message-budget"}


def _team(agents: int, communication: str, budget: int | None, controllers: str) -> TeamConfig:
    """The team the options describe; a bad one is refused naming its option."""
    try:
        return TeamConfig(agents=agents, communication=communication, budget=budget, controllers=controllers)
    except ValidationError as exc:
        error = exc.errors()[0]
        field = str(error["loc"][0]) if error["loc"] else "controllers"
        message = str(error["msg"]).removeprefix("Value error, ").removeprefix("controllers: ")
        raise Invalid(f"{TEAM_OPTIONS.get(field, '--controller')}: {message}") from None


def _run_team(
    ctx: typer.Context,
    config: OperationConfig,
    world: World,
    seed: int,
    rules: str,
    log: Path | None,
    save: str | None,
    force: bool,
    as_json: bool,
) -> None:
    """`scout run` of a team: the team's summary with its per-agent list."""
    operation = build_team_operation(config, common.resolver(ctx), world=world)
    result = operation.run()
    metadata = result.metadata
    if log is not None or save is not None:
        body = result.to_log(world)
        if log is not None:
            common.write_file(log, json.dumps(body, separators=(",", ":")) + "\n")
        if save is not None:
            entry = {k: metadata[k] for k in ("template", "seed", "goal", "controller")}
            summary = {k: v for k, v in result.summary.items() if k != "agents"}
            common.workspace(ctx).save("operation", save, body, {**entry, **summary}, overwrite=force)
    summary = {**result.summary, **{k: metadata[k] for k in ("template", "seed", "goal", "controller", "sensors")}}
    summary["controllers"] = metadata["controllers"]
    summary["team"] = metadata["team"]
    summary["rules"] = rules
    if as_json:
        present.echo_json(summary)
        return
    present.out.print(present.team_table(summary, world.name, seed, metadata["controller"]))
