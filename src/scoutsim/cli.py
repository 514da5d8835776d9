"""The `scout` command line (Typer). Every command has --help.

Errors in user input end with a one-line message on stderr and exit status 2; no
traceback is shown for them.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from scoutsim import __version__
from scoutsim.errors import ScoutError

app = typer.Typer(
    name="scout",
    help="SCOUt: build worlds, run exploration operations and compare controllers.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
template_app = typer.Typer(help="Inspect and validate environment templates.", no_args_is_help=True)
world_app = typer.Typer(help="Build and draw worlds.", no_args_is_help=True)
workspace_app = typer.Typer(help="The SQLite workspace of saved templates, worlds and operations.",
                            no_args_is_help=True)
app.add_typer(template_app, name="template")
app.add_typer(world_app, name="world")
app.add_typer(workspace_app, name="workspace")
memory_app = typer.Typer(help="SCOUt memory files.", no_args_is_help=True)
app.add_typer(memory_app, name="memory")

out = Console()
err = Console(stderr=True)

WORKSPACE_HELP = "Workspace database (default: $SCOUT_WORKSPACE or ~/.local/share/scoutsim/workspace.sqlite)."


def _workspace(ctx: typer.Context):
    from scoutsim.store.workspace import Workspace

    return Workspace(ctx.obj.get("workspace") if ctx.obj else None)


@app.callback()
def _main(
    ctx: typer.Context,
    workspace: Optional[Path] = typer.Option(None, "--workspace", help=WORKSPACE_HELP, envvar="SCOUT_WORKSPACE"),
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
) -> None:
    if version:
        out.print(f"scoutsim {__version__}")
        raise typer.Exit()
    ctx.obj = {"workspace": workspace}


def _resolve_template(ctx: typer.Context, name: str):
    """A built-in template, a template file, or a template saved in the workspace."""
    from scoutsim.world.template import BUILTIN_TEMPLATES, parse_template, resolve_template
    from scoutsim.store.workspace import NAME_PATTERN

    if name.upper() in BUILTIN_TEMPLATES or Path(name).is_file():
        return resolve_template(name)
    if NAME_PATTERN.match(name):
        workspace = _workspace(ctx)
        if workspace.exists("template", name):
            return parse_template(workspace.load("template", name))
    raise ScoutError(
        f"template {name!r} is not a built-in ({', '.join(BUILTIN_TEMPLATES)}), a file, or a saved template"
    )


def _load_world(ctx: typer.Context, file: Optional[Path], template: Optional[str], seed: Optional[int],
                saved: Optional[str] = None):
    from scoutsim.world import World, build_world

    given = sum(x is not None for x in (file, template, saved))
    if given != 1:
        raise ScoutError("give exactly one of a world FILE, --template (with --seed) or --saved NAME")
    if file is not None:
        return World.load(file)
    if saved is not None:
        return World.from_dict(_workspace(ctx).load("world", saved))
    return build_world(_resolve_template(ctx, template), seed if seed is not None else 0)


def _write_json(path: Path, text: str) -> None:
    from scoutsim.store.files import atomic_write_text

    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise ScoutError(f"cannot write {str(path)!r}: {exc.strerror}") from None


# ---------------- template ----------------


@template_app.command("schema")
def template_schema(indent: int = typer.Option(2, help="JSON indentation.")) -> None:
    """Print the JSON Schema of the template format (all registered components)."""
    from scoutsim.world.template import template_schema as schema

    typer.echo(json.dumps(schema(), indent=indent))


@template_app.command("check")
def template_check(file: Path = typer.Argument(..., help="Template JSON file to validate.")) -> None:
    """Validate a template file; name every bad field, exit 2 if any."""
    from scoutsim.world.template import load_template

    template = load_template(file)
    typer.echo(f"{file}: valid template {template.name!r} ({template.height}x{template.width}, "
              f"{len(template.terrain_modifications)} modification(s), {len(template.anomalies)} anomaly(ies))")


@template_app.command("list")
def template_list(ctx: typer.Context) -> None:
    """List the built-in templates and those saved in the workspace."""
    from scoutsim.world.template import BUILTIN_TEMPLATES, load_builtin_template

    table = Table("name", "source", "size", "modifications")
    for name in BUILTIN_TEMPLATES:
        t = load_builtin_template(name)
        table.add_row(name, "built-in", f"{t.height}x{t.width}", ", ".join(m.kind for m in t.terrain_modifications))
    for entry in _workspace(ctx).list("template"):
        s = entry["summary"]
        table.add_row(entry["name"], "workspace", s.get("size", "?"), ", ".join(s.get("modifications", [])))
    out.print(table)


@template_app.command("show")
def template_show(ctx: typer.Context, name: str = typer.Argument(..., help="Built-in, file or saved template.")) -> None:
    """Print a template as JSON (with every default filled in)."""
    typer.echo(json.dumps(_resolve_template(ctx, name).to_json_dict(), indent=2))


@template_app.command("save")
def template_save(
    ctx: typer.Context,
    file: Path = typer.Argument(..., help="Template JSON file."),
    name: Optional[str] = typer.Option(None, "--name", help="Name in the workspace (default: the template's name)."),
    force: bool = typer.Option(False, "--force", help="Replace a saved template of the same name."),
) -> None:
    """Validate a template file and save it in the workspace."""
    from scoutsim.world.template import load_template

    template = load_template(file)
    key = name or template.name
    summary = {"size": f"{template.height}x{template.width}",
               "modifications": [m.kind for m in template.terrain_modifications]}
    _workspace(ctx).save("template", key, template.to_json_dict(), summary, overwrite=force)
    typer.echo(f"saved template {key!r}")


# ---------------- world ----------------


@world_app.command("build")
def world_build(
    ctx: typer.Context,
    template: str = typer.Option(..., "--template", "-t", help="EASY, MEDIUM, HARD, a template file or a saved template."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Random seed; the world is a pure function of (template, seed)."),
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="Write the world JSON here."),
    save: Optional[str] = typer.Option(None, "--save", help="Save the world in the workspace under this name."),
    force: bool = typer.Option(False, "--force", help="Replace a saved world of the same name."),
) -> None:
    """Build a world from a template and a seed."""
    from scoutsim.world import build_world

    world = build_world(_resolve_template(ctx, template), seed)
    if output is None and save is None:
        typer.echo(world.to_json(), nl=False)
        return
    if output is not None:
        _write_json(output, world.to_json())
        typer.echo(f"wrote {output}", err=True)
    if save is not None:
        summary = {"template": world.template, "seed": world.seed, "size": f"{world.height}x{world.width}"}
        _workspace(ctx).save("world", save, world.to_dict(), summary, overwrite=force)
        typer.echo(f"saved world {save!r}", err=True)


@world_app.command("show")
def world_show(
    ctx: typer.Context,
    file: Optional[Path] = typer.Argument(None, help="World JSON file (or use --template/--seed or --saved)."),
    template: Optional[str] = typer.Option(None, "--template", "-t", help="Build from this template instead."),
    seed: Optional[int] = typer.Option(None, "--seed", "-s", min=0, help="Seed for --template (default 0)."),
    saved: Optional[str] = typer.Option(None, "--saved", help="A world saved in the workspace."),
    layer: str = typer.Option("Elevation", "--layer", "-l", help="Element layer to draw (name or key, e.g. water_depth)."),
    log: Optional[Path] = typer.Option(None, "--log", help="Operation log whose path to draw."),
) -> None:
    """Draw one layer of a world as a coloured grid, with the anomaly (and a path)."""
    from scoutsim.render import draw_layer

    if file is None and template is None and saved is None and log is not None:
        from scoutsim.world import World

        world = World.from_dict(_read_log(log)["world"])
    else:
        world = _load_world(ctx, file, template, seed, saved)
    element = _layer_name(layer)
    if element not in world.layers:
        raise ScoutError(f"world {world.name!r} has no {element!r} layer; layers: {', '.join(world.layers)}")
    path: list[tuple[int, int]] = []
    if log is not None:
        data = _read_log(log)
        logged = data.get("world", {})
        if logged and (logged.get("height"), logged.get("width"), logged.get("template"), logged.get("seed")) != (
                world.height, world.width, world.template, world.seed):
            raise ScoutError(f"log {log} was recorded in world {logged.get('template')!r} seed {logged.get('seed')}, "
                             f"not in the world given ({world.template!r} seed {world.seed}); "
                             "give only --log to draw its own world")
        path = [tuple(data["start"])] + [(e["row"], e["col"]) for e in data["events"]]
    out.print(draw_layer(world, element, path, digits=out.no_color or not out.is_terminal))


def _layer_name(layer: str) -> str:
    """An element type from its name, key or the name of the sensor that measures it."""
    from scoutsim.agent.sensors import SENSORS
    from scoutsim.world.elements import get_element

    if layer.lower() in SENSORS:
        return SENSORS[layer.lower()].element_type
    try:
        return get_element(layer).name
    except KeyError as exc:
        raise ScoutError(str(exc.args[0])) from None


def _read_log(path: Path) -> dict[str, Any]:
    from scoutsim.sim.operation import LOG_FORMAT

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScoutError(f"cannot read log {str(path)!r}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ScoutError(f"malformed JSON in log {str(path)!r}: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != LOG_FORMAT:
        raise ScoutError(f"{path} is not an operation log (expected \"format\": \"{LOG_FORMAT}\")")
    return data


# ---------------- run ----------------


@app.command("run")
def run(
    ctx: typer.Context,
    template: Optional[str] = typer.Option(None, "--template", "-t", help="EASY, MEDIUM, HARD, a template file or a saved template."),
    world_file: Optional[Path] = typer.Option(None, "--world", help="Run in this world file instead of building one."),
    saved_world: Optional[str] = typer.Option(None, "--saved-world", help="Run in a world saved in the workspace."),
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human or map-water."),
    controller: str = typer.Option("random", "--controller", "-c", help="Controller: random."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Seed of the world (with --template) and of the operation."),
    sensors: str = typer.Option("elevation,water,temperature,decibel", "--sensors",
                                help="Comma-separated sensors: elevation, water, temperature, decibel."),
    max_actions: Optional[int] = typer.Option(None, "--max-actions", min=1, help="Stop after this many actions (off by default)."),
    variation: int = typer.Option(2, "--variation", min=0, max=2,
                                  help="Long-term reward: 2 (goal weight 1.5, default), 1 (goal weight 1, none at "
                                       "health 0) or 0 (the thesis's original, goal weight 1)."),
    log: Optional[Path] = typer.Option(None, "--log", help="Write the full event log (JSON) here."),
    save: Optional[str] = typer.Option(None, "--save", help="Save the operation log in the workspace under this name."),
    force: bool = typer.Option(False, "--force", help="Replace a saved operation of the same name."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of a table."),
) -> None:
    """Run one operation and print goal completion (%), actions, remaining health and energy."""
    from scoutsim.agent import default_agent, resolve_sensors
    from scoutsim.controllers import make_controller
    from scoutsim.sim import Simulation, get_goal, run_operation
    from scoutsim.sim.rewards import variation as reward_variation

    if template is None and world_file is None and saved_world is None:
        template = "EASY"
    world = _load_world(ctx, world_file, template, seed, saved_world)
    agent = default_agent(resolve_sensors(sensors))
    the_goal = get_goal(goal)
    from scoutsim.controllers import ControllerContext

    the_controller = make_controller(controller, ControllerContext(the_goal.name, tuple(s.name for s in agent.sensors)))
    sim = Simulation(world, agent, the_goal, seed=seed, rewards=reward_variation(variation), max_actions=max_actions)
    metadata = {
        "template": world.template,
        "world_seed": world.seed,
        "seed": seed,
        "goal": the_goal.name,
        "controller": controller,
        "sensors": [s.name for s in agent.sensors],
        "variation": variation,
        "start": list(sim.start),
    }
    result = run_operation(sim, the_controller, metadata)
    if log is not None or save is not None:
        body = result.to_log()
        body["world"] = world.to_dict()
        if log is not None:
            _write_json(log, json.dumps(body, separators=(",", ":")) + "\n")
        if save is not None:
            summary = {**{k: metadata[k] for k in ("template", "seed", "goal", "controller")}, **result.summary}
            _workspace(ctx).save("operation", save, body, summary, overwrite=force)
    summary = {**result.summary, **{k: metadata[k] for k in ("template", "seed", "goal", "controller", "sensors")}}
    if as_json:
        typer.echo(json.dumps(summary))
        return
    table = Table(title=f"{the_goal.name} on {world.name} (seed {seed}) with {controller}", show_header=False)
    table.add_row("goal completion", f"{summary['goal_completion']:.1f} %")
    table.add_row("actions", str(summary["actions"]))
    table.add_row("remaining health", f"{summary['remaining_health']:.2f}")
    table.add_row("remaining energy", f"{summary['remaining_energy']:.2f}")
    table.add_row("ended by", summary["end_reason"])
    table.add_row("long-term reward", f"{summary['long_term_reward']:.4f}")
    out.print(table)


# ---------------- training and evaluation ----------------


def _split(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())


@app.command("train")
def train_command(
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human, map-water or both (SCOUt-H)."),
    iterations: int = typer.Option(30, "--iterations", "-n", min=0, help="Training iterations (thesis: 30)."),
    memory: Path = typer.Option(..., "--memory", "-m", help="Memory file to create or to continue training."),
    templates: str = typer.Option("EASY,MEDIUM,HARD", "--templates", help="Templates, one training operation each per iteration."),
    sensors: str = typer.Option("elevation,water,temperature,decibel", "--sensors", help="Comma-separated sensors."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Seed of every world and operation of the run."),
    variation: int = typer.Option(2, "--variation", min=0, max=2,
                                  help="Long-term reward set-up (thesis 5.3.2): 2 (default), 1 or 0 (original)."),
    test_operations: int = typer.Option(20, "--test-operations", min=1, help="Iteration-test operations per template."),
    weights: Optional[Path] = typer.Option(None, "--weights", help="SCOUt weights JSON (default: table 4.1)."),
    curves: Optional[Path] = typer.Option(None, "--curves", help="Curves base path (.csv and .png); default beside the memory."),
    as_json: bool = typer.Option(False, "--json", help="Print the curves as JSON at the end."),
) -> None:
    """Train a SCOUt memory; after each iteration, test it against Random (thesis 5.3).

    A memory file that already holds training is continued from where it stopped."""
    from scoutsim.controllers.scout.weights import ScoutWeights
    from scoutsim.experiments.training import Progress, TrainingSettings, train

    settings = TrainingSettings(goal=goal, iterations=iterations, templates=tuple(t.upper() for t in _split(templates)),
                                sensors=sensors, seed=seed, variation=variation, test_operations=test_operations,
                                weights=ScoutWeights.load(weights) if weights else ScoutWeights())
    settings.goals()
    curves_path = curves or memory.with_name(memory.stem + "-curves.csv")
    from scoutsim.progress import ProgressReporter

    bar = ProgressReporter(err)

    def start(done: int, total: int) -> None:
        bar.start(total, done, "training")

    def operation(text: str) -> None:
        bar.advance(1, text)

    def iteration(row: dict) -> None:
        bar.log(
            f"iteration {row['iteration']:>3}: memory {row['memory_sars']:>6} SARs | goal completion "
            f"SCOUt {row['scout_goal_completion']:6.1f} % vs Random {row['random_goal_completion']:6.1f} % "
            f"({row['difference_goal_completion']:+.1f}) | actions {row['difference_actions']:+.1f} | "
            f"health {row['difference_remaining_health']:+.1f} | energy {row['difference_remaining_energy']:+.1f}")

    with bar:
        result = train(settings, memory, curves_path, Progress(start, operation, iteration))
    if as_json:
        typer.echo(json.dumps(result))
    elif result:
        typer.echo(f"memory {memory}; curves {curves_path.with_suffix('.csv')} and {curves_path.with_suffix('.png')}")


@app.command("evaluate")
def evaluate_command(
    ctx: typer.Context,
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human or map-water."),
    controllers: str = typer.Option("random,heuristic", "--controllers", "-c",
                                    help="Comma-separated: random, heuristic, heuristic-fh, heuristic-mw, scout:MEMORY[@WEIGHTS]."),
    templates: str = typer.Option("EASY,MEDIUM,HARD", "--templates", help="Comma-separated templates."),
    worlds: int = typer.Option(200, "--worlds", min=1, help="Worlds per template."),
    per_world: int = typer.Option(5, "--per-world", min=1, help="Operations per world (start cells)."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Fixes every world, start cell and random choice."),
    sensors: str = typer.Option("elevation,water,temperature,decibel", "--sensors", help="Comma-separated sensors."),
    max_actions: Optional[int] = typer.Option(None, "--max-actions", min=1, help="Action cap (off by default)."),
    name: Optional[str] = typer.Option(None, "--name", help="Name of the stored evaluation (default: generated)."),
    force: bool = typer.Option(False, "--force", help="Replace a stored evaluation of the same name."),
    out_csv: Optional[Path] = typer.Option(None, "--out", help="Write one CSV row per operation here."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON list of the averages instead of a table."),
) -> None:
    """Run every controller on identical operations; print the four averages per
    controller and template; store the per-operation rows in the workspace."""
    import time

    from scoutsim.agent.sensors import resolve_sensors
    from scoutsim.experiments.evaluation import EvaluationSettings, evaluate, operation_count, rows_csv, summary_table
    from scoutsim.store.workspace import check_name

    resolve_sensors(sensors)
    settings = EvaluationSettings(goal=goal, controllers=_split(controllers), templates=tuple(t for t in _split(templates)),
                                  worlds=worlds, per_world=per_world, seed=seed, sensors=sensors, max_actions=max_actions)
    workspace = _workspace(ctx)
    taken = {e["name"] for e in workspace.evaluations()}
    if name:
        key = check_name(name)
        if key in taken and not force:
            raise ScoutError(f"an evaluation named {key!r} already exists (use --force to replace it)")
    else:
        stem = time.strftime("eval-%Y%m%d-%H%M%S")
        key = next(candidate for candidate in [stem] + [f"{stem}-{i}" for i in range(2, 10_000)]
                   if candidate not in taken)
    from scoutsim.progress import ProgressReporter

    with ProgressReporter(err) as bar:
        bar.start(operation_count(settings), 0, "evaluating")
        rows = evaluate(settings, on_operation=bar.advance)
    table_rows = summary_table(rows)
    workspace.save_evaluation(key, settings.spec(), table_rows, rows, overwrite=force)
    if out_csv is not None:
        _write_json(out_csv, rows_csv(rows))
    if as_json:
        typer.echo(json.dumps([{k: r[k] for k in ("controller", "template", "operations", "goal_completion", "actions",
                                                  "remaining_health", "remaining_energy")} for r in table_rows]))
        return
    table = Table("controller", "template", "operations", "goal completion (%)", "actions", "remaining health",
                  "remaining energy", title=f"{goal}: evaluation {key!r} (seed {seed})")
    for r in table_rows:
        table.add_row(r["controller"], r["template"], str(r["operations"]), f"{r['goal_completion']:.1f}",
                      f"{r['actions']:.1f}", f"{r['remaining_health']:.1f}", f"{r['remaining_energy']:.1f}")
    out.print(table)


@memory_app.command("info")
def memory_info(
    file: Path = typer.Argument(..., help="SCOUt memory file."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """Summarise a memory file: SARs, elements, goals, templates, sensors, training."""
    from scoutsim.store.memory_file import MemoryFile

    info = MemoryFile(file, create=False).info()
    if as_json:
        typer.echo(json.dumps(info))
        return
    table = Table(show_header=False, title=str(file))
    table.add_row("format", f"{info['format']} version {info['version']}")
    table.add_row("SARs", f"{info['sars']} in {info['batches']} operation(s)")
    table.add_row("elements", ", ".join(info["elements"]) or "-")
    for label, key in (("goals", "goals"), ("templates", "templates"), ("sensor sets", "sensor_sets"),
                       ("actions", "actions")):
        table.add_row(label, ", ".join(f"{k}: {v}" for k, v in info[key].items()) or "-")
    training = info["progress"].get("training")
    if training:
        settings = training["settings"]
        table.add_row("training", f"goal {settings['goal']}, {training['iterations_done']} iteration(s) done, "
                                  f"seed {settings['seed']}, variation {settings['variation']}")
        if training["curves"]:
            last = training["curves"][-1]
            table.add_row("last iteration test",
                          f"goal completion SCOUt {last['scout_goal_completion']:.1f} % vs Random "
                          f"{last['random_goal_completion']:.1f} %")
    out.print(table)


# ---------------- workspace ----------------


@workspace_app.command("ls")
def workspace_ls(
    ctx: typer.Context,
    kind: Optional[str] = typer.Option(None, "--kind", help="Only this kind: template, world or operation."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
) -> None:
    """List what the workspace holds."""
    workspace = _workspace(ctx)
    entries = workspace.list(kind)
    if as_json:
        typer.echo(json.dumps(entries))
        return
    table = Table("kind", "name", "summary", title=str(workspace.path))
    for entry in entries:
        summary = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in entry["summary"].items())
        table.add_row(entry["kind"], entry["name"], summary)
    out.print(table)
    if not entries:
        out.print("(empty)")


@workspace_app.command("path")
def workspace_path(ctx: typer.Context) -> None:
    """Print where the workspace database is."""
    typer.echo(str(_workspace(ctx).path))


@workspace_app.command("export")
def workspace_export(
    ctx: typer.Context,
    kind: str = typer.Argument(..., help="template, world or operation."),
    name: str = typer.Argument(..., help="Saved name."),
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="Write here instead of stdout."),
) -> None:
    """Write a saved template, world or operation log out as JSON."""
    text = json.dumps(_workspace(ctx).load(kind, name), separators=(",", ":")) + "\n"
    if output is None:
        typer.echo(text, nl=False)
    else:
        _write_json(output, text)


@workspace_app.command("rm")
def workspace_rm(
    ctx: typer.Context,
    kind: str = typer.Argument(..., help="template, world or operation."),
    name: str = typer.Argument(..., help="Saved name."),
) -> None:
    """Delete one saved entry."""
    _workspace(ctx).delete(kind, name)
    typer.echo(f"deleted {kind} {name!r}")


def main() -> None:
    try:
        app()
    except ScoutError as exc:
        err.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
