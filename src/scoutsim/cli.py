"""The `scout` command line (Typer). Every command has --help.

Errors in user input end with a one-line message on stderr and exit status 2; no
traceback is shown for them.
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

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
workspace_app = typer.Typer(
    help="The SQLite workspace of saved templates, worlds and operations.", no_args_is_help=True
)
app.add_typer(template_app, name="template")
app.add_typer(world_app, name="world")
app.add_typer(workspace_app, name="workspace")
memory_app = typer.Typer(help="SCOUt memory files.", no_args_is_help=True)
app.add_typer(memory_app, name="memory")

out = Console()
err = Console(stderr=True)

BACKEND_HELP = "Where operations run: local (process pool) or ray."
WORKERS_HELP = "Local worker processes (default: one per core; 1 runs in this process)."
ADDRESS_HELP = "Ray cluster address (default: start a local Ray instance for the run)."
WORKSPACE_HELP = "Workspace database (default: $SCOUT_WORKSPACE or ~/.local/share/scoutsim/workspace.sqlite)."


def _workspace(ctx: typer.Context):
    from scoutsim.store.workspace import Workspace

    return Workspace(ctx.obj.get("workspace") if ctx.obj else None)


@app.callback()
def _main(
    ctx: typer.Context,
    workspace: Path | None = typer.Option(None, "--workspace", help=WORKSPACE_HELP, envvar="SCOUT_WORKSPACE"),
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
) -> None:
    if version:
        out.print(f"scoutsim {__version__}")
        raise typer.Exit()
    ctx.obj = {"workspace": workspace}


def _resolve_template(ctx: typer.Context, name: str):
    """A built-in template, a template file, or a template saved in the workspace."""
    from scoutsim.store.workspace import NAME_PATTERN
    from scoutsim.world.template import BUILTIN_TEMPLATES, parse_template, resolve_template

    if name.upper() in BUILTIN_TEMPLATES or Path(name).is_file():
        return resolve_template(name)
    if NAME_PATTERN.match(name):
        workspace = _workspace(ctx)
        if workspace.exists("template", name):
            return parse_template(workspace.load("template", name))
    raise ScoutError(
        f"template {name!r} is not a built-in ({', '.join(BUILTIN_TEMPLATES)}), a file, or a saved template"
    )


def _load_world(
    ctx: typer.Context, file: Path | None, template: str | None, seed: int | None, saved: str | None = None
):
    from scoutsim.world import World, build_world

    given = sum(x is not None for x in (file, template, saved))
    if given != 1:
        raise ScoutError("give exactly one of a world FILE, --template (with --seed) or --saved NAME")
    if file is not None:
        return World.load(file)
    if saved is not None:
        return World.from_dict(_workspace(ctx).load("world", saved))
    return build_world(_resolve_template(ctx, template), seed if seed is not None else 0)


def _emit(text: str, output: Path | None) -> None:
    """Text to stdout, or atomically to `output`."""
    if output is None:
        typer.echo(text, nl=False)
    else:
        _write_json(output, text)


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
    typer.echo(
        f"{file}: valid template {template.name!r} ({template.height}x{template.width}, "
        f"{len(template.terrain_modifications)} modification(s), {len(template.anomalies)} anomaly(ies))"
    )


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
def template_show(
    ctx: typer.Context, name: str = typer.Argument(..., help="Built-in, file or saved template.")
) -> None:
    """Print a template as JSON (with every default filled in)."""
    typer.echo(json.dumps(_resolve_template(ctx, name).to_json_dict(), indent=2))


@template_app.command("random")
def template_random(
    name: str = typer.Option("Random", "--name", help="Name of the environment."),
    height: int = typer.Option(16, "--height", min=1, help="Rows of cells."),
    width: int = typer.Option(16, "--width", min=1, help="Columns of cells."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="The template is a pure function of (name, size, seed)."),
) -> None:
    """Print a random template of the given size (what the web UI's Random environment uses)."""
    from scoutsim.world.random_template import random_template

    typer.echo(json.dumps(random_template(name, height, width, seed).to_json_dict(), indent=2))


@template_app.command("save")
def template_save(
    ctx: typer.Context,
    file: Path = typer.Argument(..., help="Template JSON file."),
    name: str | None = typer.Option(None, "--name", help="Name in the workspace (default: the template's name)."),
    force: bool = typer.Option(False, "--force", help="Replace a saved template of the same name."),
) -> None:
    """Validate a template file and save it in the workspace."""
    from scoutsim.world.template import BUILTIN_TEMPLATES, load_template

    template = load_template(file)
    key = name or template.name
    if key.upper() in BUILTIN_TEMPLATES:
        raise ScoutError(f"{key!r} is the name of a built-in template; save it with --name OTHER")
    summary = {
        "size": f"{template.height}x{template.width}",
        "modifications": [m.kind for m in template.terrain_modifications],
    }
    _workspace(ctx).save("template", key, template.to_json_dict(), summary, overwrite=force)
    typer.echo(f"saved template {key!r}")


# ---------------- world ----------------


@world_app.command("build")
def world_build(
    ctx: typer.Context,
    template: str = typer.Option(
        ..., "--template", "-t", help="EASY, MEDIUM, HARD, a template file or a saved template."
    ),
    seed: int = typer.Option(
        0, "--seed", "-s", min=0, help="Random seed; the world is a pure function of (template, seed)."
    ),
    output: Path | None = typer.Option(None, "--output", "-o", help="Write the world JSON here."),
    save: str | None = typer.Option(None, "--save", help="Save the world in the workspace under this name."),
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
    file: Path | None = typer.Argument(None, help="World JSON file (or use --template/--seed or --saved)."),
    template: str | None = typer.Option(None, "--template", "-t", help="Build from this template instead."),
    seed: int | None = typer.Option(None, "--seed", "-s", min=0, help="Seed for --template (default 0)."),
    saved: str | None = typer.Option(None, "--saved", help="A world saved in the workspace."),
    layer: str = typer.Option(
        "Elevation", "--layer", "-l", help="Element layer to draw (name or key, e.g. water_depth)."
    ),
    log: Path | None = typer.Option(None, "--log", help="Operation log whose path to draw."),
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
            world.height,
            world.width,
            world.template,
            world.seed,
        ):
            raise ScoutError(
                f"log {log} was recorded in world {logged.get('template')!r} seed {logged.get('seed')}, "
                f"not in the world given ({world.template!r} seed {world.seed}); "
                "give only --log to draw its own world"
            )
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
        raise ScoutError(f'{path} is not an operation log (expected "format": "{LOG_FORMAT}")')
    return data


# ---------------- run ----------------


@app.command("run")
def run(
    ctx: typer.Context,
    template: str | None = typer.Option(
        None, "--template", "-t", help="EASY, MEDIUM, HARD, a template file or a saved template."
    ),
    world_file: Path | None = typer.Option(None, "--world", help="Run in this world file instead of building one."),
    saved_world: str | None = typer.Option(None, "--saved-world", help="Run in a world saved in the workspace."),
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human or map-water."),
    controller: str = typer.Option("random", "--controller", "-c", help="Controller: random."),
    seed: int = typer.Option(
        0, "--seed", "-s", min=0, help="Seed of the world (with --template) and of the operation."
    ),
    sensors: str = typer.Option(
        "elevation,water,temperature,decibel",
        "--sensors",
        help="Comma-separated sensors: elevation, water, temperature, decibel.",
    ),
    max_actions: int | None = typer.Option(
        None, "--max-actions", min=1, help="Stop after this many actions (off by default)."
    ),
    variation: int = typer.Option(
        2,
        "--variation",
        min=0,
        max=2,
        help="Long-term reward: 2 (goal weight 1.5, default), 1 (goal weight 1, none at "
        "health 0) or 0 (the thesis's original, goal weight 1).",
    ),
    log: Path | None = typer.Option(None, "--log", help="Write the full event log (JSON) here."),
    save: str | None = typer.Option(None, "--save", help="Save the operation log in the workspace under this name."),
    force: bool = typer.Option(False, "--force", help="Replace a saved operation of the same name."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of a table."),
) -> None:
    """Run one operation and print goal completion (%), actions, remaining health and energy."""
    from scoutsim.sim import record_operation

    if template is None and world_file is None and saved_world is None:
        template = "EASY"
    world = _load_world(ctx, world_file, template, seed, saved_world)
    result = record_operation(
        world, controller, goal=goal, sensors=sensors, seed=seed, variation=variation, max_actions=max_actions
    )
    if log is not None or save is not None:
        body = result.to_log(world)
        if log is not None:
            _write_json(log, json.dumps(body, separators=(",", ":")) + "\n")
        if save is not None:
            _workspace(ctx).save("operation", save, body, result.entry_summary, overwrite=force)
    metadata = result.metadata
    summary = {**result.summary, **{k: metadata[k] for k in ("template", "seed", "goal", "controller", "sensors")}}
    if as_json:
        typer.echo(json.dumps(summary))
        return
    table = Table(title=f"{metadata['goal']} on {world.name} (seed {seed}) with {controller}", show_header=False)
    table.add_row("goal completion", f"{summary['goal_completion']:.1f} %")
    table.add_row("actions", str(summary["actions"]))
    table.add_row("remaining health", f"{summary['remaining_health']:.2f}")
    table.add_row("remaining energy", f"{summary['remaining_energy']:.2f}")
    table.add_row("ended by", summary["end_reason"])
    table.add_row("long-term reward", f"{summary['long_term_reward']:.4f}")
    out.print(table)


# ---------------- training and evaluation ----------------


@contextmanager
def _interruptible():
    """Ctrl-C ends long work with status 130 and says that finished work is kept."""
    try:
        yield
    except KeyboardInterrupt:
        err.print("interrupted: finished work is kept; run the same command again to carry on", highlight=False)
        raise typer.Exit(130) from None


def _split(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())


@app.command("train")
def train_command(
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human, map-water or both (SCOUt-H)."),
    iterations: int = typer.Option(30, "--iterations", "-n", min=0, help="Training iterations (thesis: 30)."),
    memory: Path = typer.Option(..., "--memory", "-m", help="Memory file to create or to continue training."),
    templates: str = typer.Option(
        "EASY,MEDIUM,HARD", "--templates", help="Templates, one training operation each per iteration."
    ),
    sensors: str = typer.Option("elevation,water,temperature,decibel", "--sensors", help="Comma-separated sensors."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Seed of every world and operation of the run."),
    variation: int = typer.Option(
        2, "--variation", min=0, max=2, help="Long-term reward set-up (thesis 5.3.2): 2 (default), 1 or 0 (original)."
    ),
    test_operations: int = typer.Option(20, "--test-operations", min=1, help="Iteration-test operations per template."),
    weights: Path | None = typer.Option(None, "--weights", help="SCOUt weights JSON (default: table 4.1)."),
    curves: Path | None = typer.Option(
        None, "--curves", help="Curves base path (.csv and .png); default beside the memory."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the curves as JSON at the end."),
    backend: str = typer.Option("local", "--backend", help=BACKEND_HELP + " Iteration tests fan out over it."),
    workers: int | None = typer.Option(1, "--workers", min=1, help="Local worker processes for iteration tests."),
    address: str | None = typer.Option(None, "--address", help=ADDRESS_HELP),
) -> None:
    """Train a SCOUt memory; after each iteration, test it against Random (thesis 5.3).

    A memory file that already holds training is continued from where it stopped."""
    from scoutsim.controllers.scout.weights import ScoutWeights
    from scoutsim.experiments.training import Progress, TrainingSettings, train

    settings = TrainingSettings(
        goal=goal,
        iterations=iterations,
        templates=tuple(t.upper() for t in _split(templates)),
        sensors=sensors,
        seed=seed,
        variation=variation,
        test_operations=test_operations,
        weights=ScoutWeights.load(weights) if weights else ScoutWeights(),
    )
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
            f"health {row['difference_remaining_health']:+.1f} | energy {row['difference_remaining_energy']:+.1f}"
        )

    from scoutsim.experiments.runner import RunContext, batch_tester

    with _interruptible(), bar, _backend(backend, workers, address) as runner_backend:
        tester = batch_tester(RunContext(None, runner_backend, memory.parent), "iteration test")
        result = train(settings, memory, curves_path, Progress(start, operation, iteration), tester=tester)
    if as_json:
        typer.echo(json.dumps(result))
    elif result:
        typer.echo(f"memory {memory}; curves {curves_path.with_suffix('.csv')} and {curves_path.with_suffix('.png')}")


def _run_context(ctx: typer.Context, backend, memories: Path | None, force: bool, reporter):
    from scoutsim.experiments.runner import RunContext

    workspace = _workspace(ctx)
    folder = memories or workspace.path.parent / "memories"
    return RunContext(workspace, backend, Path(folder), reporter, force)


def _backend(name: str, workers: int | None, address: str | None):
    from scoutsim.experiments.backends import make_backend

    return make_backend(name, workers, address)


@app.command("evaluate")
def evaluate_command(
    ctx: typer.Context,
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human or map-water."),
    controllers: str = typer.Option(
        "random,heuristic",
        "--controllers",
        "-c",
        help="Comma-separated: random, heuristic, heuristic-fh, heuristic-mw, scout:MEMORY[@WEIGHTS].",
    ),
    templates: str = typer.Option("EASY,MEDIUM,HARD", "--templates", help="Comma-separated templates."),
    worlds: int = typer.Option(200, "--worlds", min=1, help="Worlds per template."),
    per_world: int = typer.Option(5, "--per-world", min=1, help="Operations per world (start cells)."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Fixes every world, start cell and random choice."),
    sensors: str = typer.Option("elevation,water,temperature,decibel", "--sensors", help="Comma-separated sensors."),
    max_actions: int | None = typer.Option(None, "--max-actions", min=1, help="Action cap (off by default)."),
    name: str | None = typer.Option(None, "--name", help="Name of the stored evaluation (default: generated)."),
    force: bool = typer.Option(False, "--force", help="Run again even if stored; replace stored results."),
    out_csv: Path | None = typer.Option(None, "--out", help="Write one CSV row per operation here."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON list of the averages instead of a table."),
    backend: str = typer.Option("local", "--backend", help=BACKEND_HELP),
    workers: int | None = typer.Option(None, "--workers", min=1, help=WORKERS_HELP),
    address: str | None = typer.Option(None, "--address", help=ADDRESS_HELP),
) -> None:
    """Run every controller on identical operations; print the four averages per
    controller and template; store the per-operation rows in the workspace."""
    import time

    from scoutsim.experiments.batch import averages
    from scoutsim.experiments.evaluation import rows_csv
    from scoutsim.experiments.runner import run_evaluate
    from scoutsim.experiments.specs import parse_spec
    from scoutsim.progress import ProgressReporter
    from scoutsim.store.workspace import check_name

    entries = []
    for item in _split(controllers):
        kind, _, argument = item.partition(":")
        entry = {"label": item, "spec": kind}
        if kind == "scout":
            if not argument:
                raise ScoutError("the scout controller needs a memory file: scout:MEMORY or scout:MEMORY@WEIGHTS")
            memory, _, weights = argument.partition("@")
            if not Path(memory).is_file():
                raise ScoutError(f"memory file {memory!r} does not exist")
            entry["memory"] = str(Path(memory).resolve())
            if weights:
                entry["weights"] = str(Path(weights).resolve())
        elif argument:
            entry["spec"] = item
        entries.append(entry)
    workspace = _workspace(ctx)
    if name:
        key = check_name(name)
    else:
        taken = {e["name"] for e in workspace.experiments()}
        stem = time.strftime("eval-%Y%m%d-%H%M%S")
        key = next(c for c in [stem] + [f"{stem}-{i}" for i in range(2, 10_000)] if c not in taken)
    spec = parse_spec(
        {
            "kind": "evaluate",
            "name": key,
            "goal": goal,
            "templates": list(_split(templates)),
            "worlds": worlds,
            "per_world": per_world,
            "seed": seed,
            "sensors": sensors,
            "max_actions": max_actions,
            "controllers": entries,
        }
    )
    with _interruptible(), ProgressReporter(err) as bar, _backend(backend, workers, address) as runner_backend:
        rows = run_evaluate(spec, _run_context(ctx, runner_backend, None, force, bar))
    table_rows = averages(rows)
    if out_csv is not None:
        _write_json(out_csv, rows_csv(rows))
    if as_json:
        typer.echo(
            json.dumps(
                [
                    {
                        k: r[k]
                        for k in (
                            "controller",
                            "template",
                            "operations",
                            "goal_completion",
                            "actions",
                            "remaining_health",
                            "remaining_energy",
                        )
                    }
                    for r in table_rows
                ]
            )
        )
        return
    out.print(_averages_table(table_rows, f"{goal}: evaluation {key!r} (seed {seed})"))


def _averages_table(rows, title: str) -> Table:
    table = Table(
        "controller",
        "template",
        "operations",
        "goal completion (%)",
        "actions",
        "remaining health",
        "remaining energy",
        title=title,
    )
    for r in rows:
        table.add_row(
            r["controller"],
            r["template"],
            str(r["operations"]),
            f"{r['goal_completion']:.1f}",
            f"{r['actions']:.1f}",
            f"{r['remaining_health']:.1f}",
            f"{r['remaining_energy']:.1f}",
        )
    return table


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
    for label, key in (
        ("goals", "goals"),
        ("templates", "templates"),
        ("sensor sets", "sensor_sets"),
        ("actions", "actions"),
    ):
        table.add_row(label, ", ".join(f"{k}: {v}" for k, v in info[key].items()) or "-")
    training = info["progress"].get("training")
    if training:
        settings = training["settings"]
        table.add_row(
            "training",
            f"goal {settings['goal']}, {training['iterations_done']} iteration(s) done, "
            f"seed {settings['seed']}, variation {settings['variation']}",
        )
        if training["curves"]:
            last = training["curves"][-1]
            table.add_row(
                "last iteration test",
                f"goal completion SCOUt {last['scout_goal_completion']:.1f} % vs Random "
                f"{last['random_goal_completion']:.1f} %",
            )
    out.print(table)


# ---------------- experiments ----------------

experiment_app = typer.Typer(help="Declarative experiment specs (TOML): list, show, run.", no_args_is_help=True)
results_app = typer.Typer(help="The results store: experiments kept in the workspace.", no_args_is_help=True)
app.add_typer(experiment_app, name="experiment")
app.add_typer(results_app, name="results")
MEMORIES_HELP = "Folder of named memories and weights (default: 'memories' beside the workspace)."


@experiment_app.command("list")
def experiment_list() -> None:
    """List the shipped specs (the thesis's study)."""
    from scoutsim.experiments.specs import builtin_specs, resolve_spec

    table = Table("spec", "kind", "description")
    for name in builtin_specs():
        spec = resolve_spec(name)
        table.add_row(name, spec.kind, spec.description)
    out.print(table)


@experiment_app.command("show")
def experiment_show(spec: str = typer.Argument(..., help="Shipped spec name or spec file.")) -> None:
    """Print a spec, validated, as JSON (every default filled in)."""
    from scoutsim.experiments.specs import resolve_spec

    typer.echo(json.dumps(resolve_spec(spec).model_dump(mode="json"), indent=2))


@experiment_app.command("run")
def experiment_run(
    ctx: typer.Context,
    specs: list[str] = typer.Argument(..., help="Shipped spec names or spec files, run in order."),
    backend: str = typer.Option("local", "--backend", help=BACKEND_HELP),
    workers: int | None = typer.Option(None, "--workers", min=1, help=WORKERS_HELP),
    address: str | None = typer.Option(None, "--address", help=ADDRESS_HELP),
    memories: Path | None = typer.Option(None, "--memories", help=MEMORIES_HELP),
    force: bool = typer.Option(False, "--force", help="Run again even if the store has the results."),
) -> None:
    """Run experiment specs; results go to the workspace (served from it on a re-run)."""
    from scoutsim.experiments.runner import run_spec
    from scoutsim.experiments.specs import resolve_spec
    from scoutsim.progress import ProgressReporter

    resolved = [resolve_spec(s) for s in specs]
    with _interruptible(), ProgressReporter(err) as bar, _backend(backend, workers, address) as runner_backend:
        context = _run_context(ctx, runner_backend, memories, force, bar)
        for spec in resolved:
            run_spec(spec, context)
            typer.echo(f"{spec.name}: done", err=True)


@app.command("tune")
def tune_command(
    ctx: typer.Context,
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human or map-water."),
    memory: Path = typer.Option(..., "--memory", "-m", help="The SCOUt memory file whose weights are tuned."),
    output: Path | None = typer.Option(
        None, "--output", "-o", help="Weights file to write (default: beside the memory)."
    ),
    population: int = typer.Option(10, "--population", min=2, help="Population size (thesis: 10)."),
    generations: int = typer.Option(50, "--generations", min=0, help="Generations (thesis: 50)."),
    mutants: int = typer.Option(5, "--mutants", min=0, help="Mutated children per generation (thesis: 5)."),
    crossovers: int = typer.Option(5, "--crossovers", min=0, help="Crossover children per generation (thesis: 5)."),
    elite: int = typer.Option(2, "--elite", min=0, help="Fittest individuals that always survive (thesis: 2)."),
    mutation_probability: float = typer.Option(
        0.4, "--mutation-probability", min=0, max=1, help="Per gene (SPEC: 0.4)."
    ),
    max_actions: int = typer.Option(75, "--max-actions", min=1, help="Action cap of fitness operations (SPEC: 75)."),
    operations: str = typer.Option(
        "EASY=25,MEDIUM=15,HARD=10", "--operations", help="Fitness operations per template."
    ),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Seed of the GA and of every fitness operation."),
    name: str | None = typer.Option(None, "--name", help="Name in the results store (default: tune-<memory>-<goal>)."),
    force: bool = typer.Option(False, "--force", help="Start again instead of resuming or serving stored results."),
    backend: str = typer.Option("local", "--backend", help=BACKEND_HELP),
    workers: int | None = typer.Option(None, "--workers", min=1, help=WORKERS_HELP),
    address: str | None = typer.Option(None, "--address", help=ADDRESS_HELP),
) -> None:
    """GA weight tuning (thesis 4.2): evolve SCOUt's 22 weights; write the best as a
    weights file (use it as scout:MEMORY@WEIGHTS). Each generation is checkpointed in
    the workspace; a killed run resumes from its last finished generation."""
    from scoutsim.experiments.runner import run_tune
    from scoutsim.experiments.specs import parse_spec
    from scoutsim.progress import ProgressReporter

    counts = {}
    for item in _split(operations):
        template, _, count = item.partition("=")
        if not count.strip().isdigit():
            raise ScoutError(f"--operations: {item!r} is not TEMPLATE=COUNT")
        counts[template.strip()] = int(count)
    if not memory.is_file():
        raise ScoutError(f"memory file {str(memory)!r} does not exist")
    target = output or memory.with_name(memory.name.removesuffix(".scoutmem") + f"-{goal}.weights.json")
    key = name or f"tune-{memory.name.removesuffix('.scoutmem')}-{goal}"
    spec = parse_spec(
        {
            "kind": "tune",
            "name": key,
            "goal": goal,
            "memory": str(memory.resolve()),
            "output": str(target.resolve()),
            "population": population,
            "generations": generations,
            "mutants": mutants,
            "crossovers": crossovers,
            "elite": elite,
            "mutation_probability": mutation_probability,
            "max_actions": max_actions,
            "operations": counts,
            "seed": seed,
            "templates": list(counts),
        }
    )
    with _interruptible(), ProgressReporter(err) as bar, _backend(backend, workers, address) as runner_backend:
        state = run_tune(spec, _run_context(ctx, runner_backend, None, force, bar))
    typer.echo(f"best fitness {max(state['fitness']):.4f} after {state['generation']} generation(s); weights {target}")


@results_app.command("ls")
def results_ls(ctx: typer.Context, as_json: bool = typer.Option(False, "--json", help="Print JSON.")) -> None:
    """List stored experiments."""
    entries = _workspace(ctx).experiments()
    if as_json:
        typer.echo(json.dumps([{k: e[k] for k in ("name", "kind", "status", "created", "finished")} for e in entries]))
        return
    table = Table("name", "kind", "status", "description")
    for e in entries:
        table.add_row(e["name"], e["kind"], e["status"], e["spec"].get("description", ""))
    out.print(table)
    if not entries:
        out.print("(no experiments stored)")


@results_app.command("show")
def results_show(
    ctx: typer.Context,
    name: str = typer.Argument(..., help="Experiment name."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """Show an experiment's aggregates (evaluations), last curves row (training) or
    best fitness (tuning)."""
    from scoutsim.experiments.batch import averages
    from scoutsim.store.workspace import WorkspaceError

    workspace = _workspace(ctx)
    entry = workspace.experiment(name)
    if entry is None:
        raise WorkspaceError(f"no experiment named {name!r} in the workspace {workspace.path}")
    if entry["kind"] == "evaluate":
        table = averages(workspace.experiment_rows(name))
        if as_json:
            typer.echo(json.dumps(table))
        else:
            out.print(_averages_table(table, f"{name} ({entry['status']})"))
        return
    data = workspace.data(name)
    if as_json:
        typer.echo(
            json.dumps({"experiment": {k: entry[k] for k in ("name", "kind", "status", "summary")}, "data": data})
        )
        return
    table = Table("key", "value", title=f"{name} ({entry['kind']}, {entry['status']})")
    for key, value in entry["summary"].items():
        table.add_row(key, value if isinstance(value, str) else json.dumps(value))
    out.print(table)


@results_app.command("export")
def results_export(
    ctx: typer.Context,
    name: str = typer.Argument(..., help="Experiment name."),
    as_csv: bool = typer.Option(True, "--csv/--json", help="CSV of per-operation rows (default) or JSON."),
    output: Path | None = typer.Option(None, "--output", "-o", help="Write here instead of stdout."),
) -> None:
    """Export an experiment's per-operation rows (evaluations) or curves/generations."""
    from scoutsim.experiments.evaluation import rows_csv

    workspace = _workspace(ctx)
    entry = workspace.experiment(name)
    if entry is None:
        from scoutsim.store.workspace import WorkspaceError

        raise WorkspaceError(f"no experiment named {name!r} in the workspace {workspace.path}")
    if entry["kind"] == "evaluate":
        rows = workspace.experiment_rows(name)
        text = rows_csv(rows) if as_csv else json.dumps(rows) + "\n"
    else:
        data = workspace.data(name)
        records = data.get("curves") or data.get("ga", {}).get("history", [])
        if as_csv and records:
            import csv
            import io

            buffer = io.StringIO()
            writer = csv.DictWriter(
                buffer, fieldnames=[k for k in records[0] if not isinstance(records[0][k], list)], extrasaction="ignore"
            )
            writer.writeheader()
            writer.writerows(records)
            text = buffer.getvalue()
        else:
            text = json.dumps(data) + "\n"
    _emit(text, output)


@app.command("report")
def report_command(
    ctx: typer.Context,
    experiments: list[str] = typer.Argument(..., help="Stored experiment names."),
    out_dir: Path | None = typer.Option(None, "--out", help="Report folder (default: report-<first name>)."),
    title: str = typer.Option("SCOUt report", "--title", help="Title of the HTML page."),
) -> None:
    """Write tables, thesis-style plots (PNG) and one self-contained HTML page."""
    from scoutsim.reports import build_report

    folder = out_dir or Path(f"report-{experiments[0]}")
    page = build_report(_workspace(ctx), experiments, folder, title)
    typer.echo(f"report: {page}")


def _study(ctx, scale: str, tune: bool, backend: str, workers, address, out_dir: Path, force: bool) -> Path:
    from scoutsim.experiments.runner import run_spec
    from scoutsim.experiments.study import memories_folder, study_specs, suffix
    from scoutsim.progress import ProgressReporter
    from scoutsim.reports import build_report

    specs = study_specs(scale, tune)
    with _interruptible(), ProgressReporter(err) as bar, _backend(backend, workers, address) as runner_backend:
        context = _run_context(ctx, runner_backend, memories_folder(out_dir), force, bar)
        for number, spec in enumerate(specs, start=1):
            bar.log(f"[{number}/{len(specs)}] {spec.name}")
            run_spec(spec, context)
    title = "SCOUt: the thesis's study" + ("" if scale == "full" else f" ({scale} scale)")
    return build_report(_workspace(ctx), [s.name for s in specs], out_dir / "report", title, suffix(scale))


@app.command("reproduce")
def reproduce_command(
    ctx: typer.Context,
    quick: bool = typer.Option(False, "--quick", help="A scaled-down run (a few minutes) with every table and plot."),
    tune: bool = typer.Option(False, "--tune", help="Also run GA weight tuning (thesis 4.2)."),
    backend: str = typer.Option("local", "--backend", help=BACKEND_HELP),
    workers: int | None = typer.Option(None, "--workers", min=1, help=WORKERS_HELP),
    address: str | None = typer.Option(None, "--address", help=ADDRESS_HELP),
    out_dir: Path = typer.Option(Path("scout-reproduction"), "--out", help="Folder for memories and the report."),
    force: bool = typer.Option(False, "--force", help="Run everything again instead of using stored results."),
) -> None:
    """Run the thesis's study: training, (tuning), Experiment 1, Experiment 2, report."""
    page = _study(ctx, "quick" if quick else "full", tune, backend, workers, address, out_dir, force)
    typer.echo(f"report: {page}")


@app.command("demo")
def demo_command(
    ctx: typer.Context,
    backend: str = typer.Option("local", "--backend", help=BACKEND_HELP),
    workers: int | None = typer.Option(None, "--workers", min=1, help=WORKERS_HELP),
    out_dir: Path = typer.Option(Path("scout-demo"), "--out", help="Folder for memories and the report."),
    force: bool = typer.Option(False, "--force", help="Run again instead of using stored results."),
) -> None:
    """A small end-to-end run of the study (train, Experiment 1 and 2, report)."""
    page = _study(ctx, "demo", True, backend, workers, None, out_dir, force)
    typer.echo(f"report: {page}")


# ---------------- deep-RL baselines ----------------

baseline_app = typer.Typer(help="Deep-RL baselines (Stable-Baselines3, the rl extra).", no_args_is_help=True)
app.add_typer(baseline_app, name="baseline")


@baseline_app.command("train")
def baseline_train(
    algo: str = typer.Option("ppo", "--algo", help="ppo or dqn."),
    goal: str = typer.Option("find-human", "--goal", "-g", help="find-human or map-water."),
    template: str = typer.Option("EASY", "--template", "-t", help="Template of the training worlds."),
    sensors: str = typer.Option("elevation,water,temperature,decibel", "--sensors", help="Comma-separated sensors."),
    timesteps: int = typer.Option(200_000, "--timesteps", min=1, help="Environment steps to train for."),
    seed: int = typer.Option(0, "--seed", "-s", min=0, help="Seed of the envs and the learner."),
    max_steps: int = typer.Option(300, "--max-steps", min=1, help="Episode step cap (truncation)."),
    envs: int = typer.Option(4, "--envs", min=1, help="Parallel envs for PPO."),
    step_offset: float = typer.Option(
        0.0, "--step-offset", help="Subtracted from each step's reward (0: the thesis's)."
    ),
    long_term_weight: float = typer.Option(
        1.0, "--long-term-weight", min=0, help="Weight of the final long-term reward."
    ),
    output: Path = typer.Option(Path("policy.zip"), "--output", "-o", help="Where to save the policy."),
) -> None:
    """Train a PPO or DQN policy on ScoutEnv; evaluate it with --controllers sb3:PATH."""
    from scoutsim.baselines import BaselineSettings, train_baseline
    from scoutsim.progress import ProgressReporter
    from scoutsim.sim.goals import get_goal

    get_goal(goal)
    from scoutsim.agent.sensors import resolve_sensors

    resolve_sensors(sensors)
    settings = BaselineSettings(
        algo=algo.lower(),
        goal=goal,
        template=template,
        sensors=sensors,
        timesteps=timesteps,
        seed=seed,
        max_steps=max_steps,
        envs=envs,
        step_reward_offset=step_offset,
        long_term_weight=long_term_weight,
    )
    with _interruptible(), ProgressReporter(err, unit="step") as bar:
        bar.start(timesteps, 0, f"{algo} on {template} {goal}")
        last = [0]

        def progress(done: int, total: int) -> None:
            if done - last[0] >= max(1, total // 200) or done >= total:
                bar.advance(done - last[0])
                last[0] = done

        saved = train_baseline(settings, output, progress)
    typer.echo(f"policy {saved}; evaluate it with: scout evaluate --controllers random,heuristic,sb3:{saved}")


# ---------------- workspace ----------------


@workspace_app.command("ls")
def workspace_ls(
    ctx: typer.Context,
    kind: str | None = typer.Option(None, "--kind", help="Only this kind: template, world or operation."),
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
    output: Path | None = typer.Option(None, "--output", "-o", help="Write here instead of stdout."),
) -> None:
    """Write a saved template, world or operation log out as JSON."""
    _emit(json.dumps(_workspace(ctx).load(kind, name), separators=(",", ":")) + "\n", output)


@workspace_app.command("rm")
def workspace_rm(
    ctx: typer.Context,
    kind: str = typer.Argument(..., help="template, world or operation."),
    name: str = typer.Argument(..., help="Saved name."),
) -> None:
    """Delete one saved entry."""
    _workspace(ctx).delete(kind, name)
    typer.echo(f"deleted {kind} {name!r}")


# ---------------- web platform ----------------


@app.command("serve")
def serve_command(
    ctx: typer.Context,
    host: str = typer.Option(
        "127.0.0.1",
        "--host",
        help="Address to listen on (loopback by default; the API has no authentication, so think before widening it).",
    ),
    port: int = typer.Option(8080, "--port", min=1, max=65535, help="TCP port."),
    memories: Path | None = typer.Option(
        None,
        "--memories",
        help="Folder of NAME.scoutmem memories and "
        "NAME.weights.json files the scout controller may use "
        "(default: memories/ beside the workspace).",
    ),
    max_actions: int = typer.Option(5000, "--max-actions", min=1, help="Most actions one operation may take."),
    log_level: str = typer.Option(
        "info", "--log-level", help="uvicorn log level: critical, error, warning, info, debug."
    ),
) -> None:
    """Serve the web platform: the browser UI at http://HOST:PORT/ and the JSON API under /api
    (OpenAPI document at /openapi.json)."""
    import uvicorn

    from scoutsim.server import ServerSettings, create_app

    workspace = _workspace(ctx)
    settings = ServerSettings(workspace=workspace.path, memories=memories, max_operation_actions=max_actions)
    application = create_app(settings)
    if host not in ("127.0.0.1", "localhost", "::1"):
        err.print(f"[yellow]warning:[/] listening on {host}: anyone who can reach it can use this workspace")
    err.print(
        f"SCOUt at http://{'[' + host + ']' if ':' in host else host}:{port}/  (workspace {workspace.path}; "
        "Ctrl-C stops)",
        highlight=False,
    )
    try:
        uvicorn.run(application, host=host, port=port, log_level=log_level.lower())
    except OSError as exc:
        raise ScoutError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None


def main() -> None:
    try:
        app()
    except ScoutError as exc:
        from scoutsim.errors import AlreadyExists

        text = str(exc) + (" (use --force to replace it)" if isinstance(exc, AlreadyExists) else "")
        err.print(f"[bold red]error:[/] {escape(text)}", highlight=False, soft_wrap=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
