"""`scout experiment`, `scout results`, `scout report`, `scout reproduce` and
`scout demo`: declarative experiment specs, the results store and the study."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import typer

from scoutsim.cli import common, options, present, running
from scoutsim.errors import EntryNotFound, Invalid
from scoutsim.experiments.batch import averages
from scoutsim.experiments.context import replicate_curves
from scoutsim.experiments.evaluation import rows_csv
from scoutsim.experiments.explain import explain
from scoutsim.experiments.runner import run_spec
from scoutsim.experiments.specs import EvaluateSpec, TrainSpec, builtin_specs, resolve_spec, spec_schema
from scoutsim.experiments.study import explain_budget, memories_folder, study_files, study_specs, suffix
from scoutsim.progress import ProgressReporter
from scoutsim.reports import build_report
from scoutsim.reports.study import build_study_report
from scoutsim.rules import Rules

experiment_group = typer.Typer(help="Declarative experiment specs (TOML): list, show, run.", no_args_is_help=True)
results_group = typer.Typer(help="The results store: experiments kept in the workspace.", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.command("report")(report_command)
    app.command("reproduce")(reproduce_command)
    app.command("demo")(demo_command)
    app.add_typer(experiment_group, name="experiment")
    app.add_typer(results_group, name="results")


# ---------------- experiment specs ----------------


@experiment_group.command("list")
def experiment_list() -> None:
    """List the shipped specs (the thesis's study)."""

    present.out.print(present.specs_table((name, resolve_spec(name)) for name in builtin_specs()))


@experiment_group.command("show")
def experiment_show(spec: str = typer.Argument(..., help="Shipped spec name or spec file.")) -> None:
    """Print a spec, validated, as JSON (every default filled in)."""

    present.echo_json(resolve_spec(spec).model_dump(mode="json"), indent=2)


@experiment_group.command("schema")
def experiment_schema(indent: int = typer.Option(2, help="JSON indentation.")) -> None:
    """Print the JSON Schema of the spec format (train, evaluate, tune, baseline; the
    `kind` field picks one)."""

    present.echo_json(spec_schema(), indent=indent)


@experiment_group.command("run")
def experiment_run(
    ctx: typer.Context,
    specs: list[str] = typer.Argument(..., help="Shipped spec names or spec files, run in order."),
    backend: str = options.backend(),
    workers: int | None = options.workers(),
    address: str | None = options.address(),
    memories: Path | None = typer.Option(None, "--memories", help=options.MEMORIES_HELP),
    force: bool = options.force("Run again even if the store has the results."),
) -> None:
    """Run experiment specs; results go to the workspace (served from it on a re-run)."""

    resolved = [resolve_spec(s) for s in specs]
    runner = running.backend(backend, workers, address)
    with common.interruptible(), ProgressReporter(present.err) as bar, runner as runner_backend:
        context = running.run_context(ctx, runner_backend, memories, force, bar)
        for spec in resolved:
            run_spec(spec, context)
            typer.echo(f"{spec.name}: done", err=True)


# ---------------- the results store ----------------


def _experiment(ctx: typer.Context, name: str) -> tuple[Any, dict[str, Any]]:
    """The workspace and its experiment `name`; a one-line error if there is none."""
    workspace = common.workspace(ctx)
    entry = workspace.experiment(name)
    if entry is None:
        raise EntryNotFound(f"no experiment named {name!r} in the workspace {workspace.path}")
    return workspace, entry


@results_group.command("ls")
def results_ls(ctx: typer.Context, as_json: bool = options.as_json("Print JSON.")) -> None:
    """List stored experiments."""
    entries = common.workspace(ctx).experiments()
    if as_json:
        keys = ("name", "kind", "status", "created", "finished", "resume", "problem")
        present.echo_json([{k: e[k] for k in keys if k in e} for e in entries])
        return
    present.out.print(present.experiments_table(entries))
    if not entries:
        present.out.print("(no experiments stored)")
    for e in entries:
        if e["status"] == "interrupted":
            how = e.get("resume") or "its spec again"
            present.out.print(f"{e['name']} was interrupted; carry it on with: {how}", highlight=False, markup=False)


@results_group.command("show")
def results_show(
    ctx: typer.Context,
    name: str = typer.Argument(..., help="Experiment name."),
    as_json: bool = options.as_json("Print JSON."),
) -> None:
    """Show an experiment's aggregates (evaluations), last curves row (training) or
    best fitness (tuning)."""

    workspace, entry = _experiment(ctx, name)
    if entry["kind"] == "evaluate":
        table = averages(workspace.experiment_rows(name))
        if as_json:
            present.echo_json(table)
        else:
            present.out.print(present.averages_table(table, f"{name} ({entry['status']})"))
        return
    if as_json:
        experiment = {k: entry[k] for k in ("name", "kind", "status", "summary")}
        present.echo_json({"experiment": experiment, "data": workspace.data(name)})
        return
    present.out.print(present.experiment_summary_table(name, entry))


@results_group.command("export")
def results_export(
    ctx: typer.Context,
    name: str = typer.Argument(..., help="Experiment name."),
    as_csv: bool = typer.Option(True, "--csv/--json", help="CSV of per-operation rows (default) or JSON."),
    output: Path | None = typer.Option(None, "--output", "-o", help="Write here instead of stdout."),
) -> None:
    """Export an experiment's per-operation rows (evaluations) or curves/generations."""

    workspace, entry = _experiment(ctx, name)
    if entry["kind"] == "evaluate":
        rows = workspace.experiment_rows(name)
        text = rows_csv(rows) if as_csv else json.dumps(rows) + "\n"
    else:
        data = workspace.data(name)
        records = data.get("curves") or data.get("ga", {}).get("history", [])
        curves = replicate_curves(workspace, name)
        if len(curves) > 1:  # a replicated training: every replicate's curves
            records = [{"replicate": k, **row} for k, rows in curves.items() for row in rows]
        text = present.records_csv(records) if as_csv and records else json.dumps(data) + "\n"
    common.emit(text, output)


# ---------------- reports and the study ----------------


def report_command(
    ctx: typer.Context,
    experiments: list[str] = typer.Argument(..., help="Stored experiment names."),
    out_dir: Path | None = typer.Option(None, "--out", help="Report folder (default: report-<first name>)."),
    title: str = typer.Option("SCOUt report", "--title", help="Title of the HTML page."),
) -> None:
    """Write tables, thesis-style plots (PNG) and one self-contained HTML page."""

    folder = out_dir or Path(f"report-{experiments[0]}")
    page = build_report(common.workspace(ctx), experiments, folder, title)
    typer.echo(f"report: {page}")


def study(
    ctx: typer.Context,
    scale: str,
    tune: bool,
    backend: str,
    workers: int | None,
    address: str | None,
    out_dir: Path,
    force: bool,
    rule_sets: str = "thesis,scout-2018",
    study_name: str = "thesis",
    split: str = "dev",
) -> Path:
    """Run the study's specs at `scale` under each rule set, the explain walk, and
    write the report with its findings; the report page."""

    chosen = [Rules.parse(name.strip()) for name in rule_sets.split(",") if name.strip()]
    if not chosen:
        raise Invalid("--rule-sets: name at least one rule set (thesis, scout-2018)")
    plans = [(rules, study_specs(scale, tune, rules, study_name, split)) for rules in chosen]
    total = sum(len(specs) for _, specs in plans)
    started = time.monotonic()
    worlds, per_world = explain_budget(scale)
    runner = running.backend(backend, workers, address)
    with common.interruptible(), ProgressReporter(present.err) as bar, runner as runner_backend:
        context = running.run_context(ctx, runner_backend, memories_folder(out_dir), force, bar)
        number = 0
        for rules, specs in plans:
            for spec in specs:
                number += 1
                bar.log(f"[{number}/{total}] {spec.name} ({rules.label()})")
                run_spec(spec, context)
        ablation = []
        if len(chosen) > 1 and study_name == "thesis":
            bar.log(f"explain: thesis → scout-2018, {worlds} worlds × {per_world} per template and step")
            ablation = explain(runner_backend, worlds=worlds, per_world=per_world, log=bar.log)
    first = plans[0][1]
    trainings = [(r, next((s for s in specs if isinstance(s, TrainSpec)), None)) for r, specs in plans]
    how: dict[str, Any] = {"scale": scale, "rule sets": ", ".join(r.label() for r in chosen)}
    if any(spec is not None for _, spec in trainings):  # a study that trains (the team study does not)
        how["training iterations"] = ", ".join(f"{r.label()} {s.iterations}" for r, s in trainings if s is not None)
        how["replicates"] = next(s.replicates for _, s in trainings if s is not None)
    how.update(
        {
            "operations per template": next(s.worlds * s.per_world for s in first if isinstance(s, EvaluateSpec)),
            "GA tuning": "yes" if tune else "no (--tune)",
            "evaluation split": split,
            "minutes": round((time.monotonic() - started) / 60, 1),
        }
    )
    title = study_files(study_name)[2] + ("" if scale == "full" else f" ({scale} scale)")
    names = [s.name for _, specs in plans for s in specs]
    suffixes = {r.label(): suffix(scale, r) for r in chosen}
    return build_study_report(
        common.workspace(ctx), names, suffixes, out_dir / "report", title, how, ablation, study_name, split
    )


def reproduce_command(
    ctx: typer.Context,
    quick: bool = typer.Option(
        False, "--quick", help="A scaled-down run (minutes) with every table, plot and finding."
    ),
    tune: bool | None = typer.Option(
        None, "--tune/--no-tune", help="Also run GA weight tuning (thesis 4.2); default: on with --quick, off in full."
    ),
    rule_sets: str | None = typer.Option(
        None,
        "--rule-sets",
        help="Comma-separated rule sets to run the study under (scout rules list); "
        "default: thesis,scout-2018 for the thesis's study, thesis for scout2, rl and teams.",
    ),
    study_name: str = typer.Option(
        "thesis",
        "--study",
        help="thesis (the thesis's study), scout2 (SCOUt-2 against every baseline, docs/scout2.md), "
        "rl (the compiled PPO against SCOUt and the heuristics, docs/gym.md) "
        "or teams (teams of 1-8 agents, coordination and communication, docs/teams.md).",
    ),
    backend: str = options.backend(),
    workers: int | None = options.workers(),
    address: str | None = options.address(),
    split: str = typer.Option(
        "dev",
        "--split",
        help="The evaluation worlds' seeds: dev (those designs were made on) or test (held out, disjoint: the final "
        "tables); the trainings are the same on either.",
    ),
    out_dir: Path = typer.Option(Path("scout-reproduction"), "--out", help="Folder for memories and the report."),
    force: bool = options.force("Run everything again instead of using stored results."),
) -> None:
    """Run the thesis's study under each rule set (training with replicates, tuning,
    Experiment 1, Experiment 2), explain the gap between the rule sets, and write the
    report: OUT/report/index.html with the findings first, findings.json, ablation.csv."""

    scale = "quick" if quick else "full"
    study_files(study_name)
    if rule_sets is None:
        rule_sets = "thesis,scout-2018" if study_name == "thesis" else "thesis"
    tuned = quick if tune is None else tune
    page = study(ctx, scale, tuned, backend, workers, address, out_dir, force, rule_sets, study_name, split)
    typer.echo(f"report: {page}")
    typer.echo(f"findings: {page.parent / 'findings.json'}")


def demo_command(
    ctx: typer.Context,
    backend: str = options.backend(),
    workers: int | None = options.workers(),
    out_dir: Path = typer.Option(Path("scout-demo"), "--out", help="Folder for memories and the report."),
    force: bool = options.force("Run again instead of using stored results."),
) -> None:
    """The study's headline in under a minute, under both rule sets: SCOUt-FH and
    SCOUt-MW trained (2 replicates each), Experiment 1 against Random and the
    heuristics, the gap explained, and the findings these decide (the others need
    `scout reproduce --quick`)."""
    page = study(ctx, "demo", False, backend, workers, None, out_dir, force)
    typer.echo(f"report: {page}")
    typer.echo(f"findings: {page.parent / 'findings.json'}")
