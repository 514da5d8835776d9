"""What the commands print: rich tables and lines of text, and nothing else.

Commands gather their data through the composition layer and hand it here; nothing
in this module runs, loads or saves anything.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import typer
from rich.console import Console, ConsoleDimensions
from rich.markup import escape
from rich.table import Table

from scoutsim.cli.messages import error as error
from scoutsim.cli.messages import interrupted as interrupted
from scoutsim.cli.messages import note as note
from scoutsim.rules import SWITCHES

PIPE_WIDTH = 10_000
"""Columns a table may take when the output is not a terminal (a pipe or a file): a
table piped on is printed whole, never cut to 80 columns."""


class _Console(Console):
    """A console as wide as the terminal, or `PIPE_WIDTH` when its stream is not one
    (unless COLUMNS says otherwise), decided when it prints."""

    @property
    def size(self) -> ConsoleDimensions:
        size = Console.size.fget(self)  # type: ignore[attr-defined]
        if not self.is_terminal and "COLUMNS" not in os.environ:
            return ConsoleDimensions(PIPE_WIDTH, size.height)
        return size

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        Console.size.fset(self, new_size)  # type: ignore[attr-defined]


def _console(stderr: bool = False) -> Console:
    """Lines of text are never broken by the console (`soft_wrap`): a message or a
    path stays one line for grep and logs, and a terminal wraps what it shows."""
    return _Console(stderr=stderr, soft_wrap=True)


out = _console()
err = _console(stderr=True)


def echo_json(value: Any, **kwargs: Any) -> None:
    """One JSON document on stdout."""
    typer.echo(json.dumps(value, **kwargs))


# ---------------- templates and worlds ----------------


def template_table(builtins: Iterable[tuple[str, Any]], saved: Iterable[Mapping[str, Any]]) -> Table:
    table = Table("name", "source", "size", "modifications")
    for name, t in builtins:
        table.add_row(name, "built-in", f"{t.height}x{t.width}", ", ".join(m.kind for m in t.terrain_modifications))
    for entry in saved:
        s = entry["summary"]
        if entry.get("problem"):
            table.add_row(entry["name"], "workspace", "?", f"[red]unreadable:[/] {escape(entry['problem'])}")
            continue
        table.add_row(entry["name"], "workspace", s.get("size", "?"), ", ".join(s.get("modifications", [])))
    return table


def template_check_line(file: object, template: Any) -> str:
    return (
        f"{file}: valid template {template.name!r} ({template.height}x{template.width}, "
        f"{len(template.terrain_modifications)} modification(s), {len(template.anomalies)} anomaly(ies))"
    )


# ---------------- operations ----------------


def operation_table(summary: Mapping[str, Any], world_name: str, seed: int, controller: str) -> Table:
    table = Table(title=f"{summary['goal']} on {world_name} (seed {seed}) with {controller}", show_header=False)
    table.add_row("goal completion", f"{summary['goal_completion']:.1f} %")
    table.add_row("actions", str(summary["actions"]))
    table.add_row("remaining health", f"{summary['remaining_health']:.2f}")
    table.add_row("remaining energy", f"{summary['remaining_energy']:.2f}")
    table.add_row("ended by", summary["end_reason"])
    table.add_row("long-term reward", f"{summary['long_term_reward']:.4f}")
    if summary.get("rules", "thesis") != "thesis":
        table.add_row("rules", str(summary["rules"]))
    return table


def team_table(summary: Mapping[str, Any], world_name: str, seed: int, controller: str) -> Table:
    """A team operation: the team's measures, then one row per agent."""
    team = summary["team"]
    title = f"{summary['goal']} on {world_name} (seed {seed}): {team['agents']} agents, {team['communication']}"
    table = Table("agent", "actions", "health", "energy", "ended by", "cells explored first", title=title)
    for agent in summary["agents"]:
        table.add_row(
            str(agent["agent"]),
            str(agent["actions"]),
            f"{agent['remaining_health']:.2f}",
            f"{agent['remaining_energy']:.2f}",
            str(agent["end_reason"]),
            str(agent["explored_cells"]),
        )
    found = "" if summary.get("found_by") is None else f", found by agent {summary['found_by']}"
    table.caption = (
        f"team ({controller}): goal completion {summary['goal_completion']:.1f} %{found}, {summary['steps']} steps, "
        f"{summary['actions']} actions, coverage {summary['coverage']:.1f} %, ended by {summary['end_reason']}"
    )
    return table


# ---------------- rule sets ----------------


def rules_table(profiles: Mapping[str, str], switches: Sequence[Mapping[str, Any]]) -> Table:
    table = Table("switch", "title", "what it does", *profiles, title="rule switches (docs/rules.md)")
    for s in switches:
        table.add_row(s["code"], s["title"], s["description"], *("on" if p in s["profiles"] else "" for p in profiles))
    return table


def rule_set_table(rules: Any) -> Table:

    table = Table("switch", "title", "state", title=f"rule set {rules.label()}")
    for switch in SWITCHES.values():
        table.add_row(switch.code, switch.title, "on" if rules.on(switch.code) else "off")
    return table


def ablation_table(rows: Sequence[Any]) -> Table:
    """Goal completion per step and cell: the value and the step's change [interval]."""
    table = Table(
        "goal",
        "controller",
        "template",
        "step",
        "goal completion (%)",
        "change [95 % interval]",
        "published",
        title="from the thesis rules to scout-2018, one switch group at a time",
    )
    for r in rows:
        if r.measure != "goal_completion":
            continue
        change = "" if r.step == "thesis" else f"{r.change:+.1f} [{r.change_low:+.1f}, {r.change_high:+.1f}]"
        published = "" if r.published is None else f"{r.published:.1f}"
        table.add_row(r.goal, r.controller, r.template, r.step, f"{r.value:.1f}", change, published)
    return table


def key_value_table(data: Mapping[str, Any], title: str) -> Table:
    table = Table(show_header=False, title=title)
    for key, value in data.items():
        table.add_row(key, str(value))
    return table


# ---------------- training, evaluation and memories ----------------

AVERAGE_KEYS = (
    "controller",
    "template",
    "operations",
    "goal_completion",
    "actions",
    "remaining_health",
    "remaining_energy",
)


def averages_json(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The averages with each measure's 95 % interval (`<measure>_ci95`)."""
    keys = [*AVERAGE_KEYS, *(f"{k}_ci95" for k in AVERAGE_KEYS[3:])]
    return [{k: r[k] for k in keys if k in r} for r in rows]


def _with_interval(row: Mapping[str, Any], measure: str) -> str:
    interval = row.get(f"{measure}_ci95")
    if interval is None:
        return f"{row[measure]:.1f}"
    return f"{row[measure]:.1f} [{interval[0]:.1f}, {interval[1]:.1f}]"


def averages_table(rows: Iterable[Mapping[str, Any]], title: str) -> Table:
    table = Table(
        "controller",
        "template",
        "operations",
        "goal completion (%)",
        "actions",
        "remaining health",
        "remaining energy",
        title=title,
        caption="each measure: mean [95 % interval, bootstrap over worlds]",
    )
    for r in rows:
        table.add_row(
            r["controller"],
            r["template"],
            str(r["operations"]),
            *(_with_interval(r, m) for m in ("goal_completion", "actions", "remaining_health", "remaining_energy")),
        )
    return table


def iteration_line(row: Mapping[str, Any]) -> str:
    """One training iteration's test against Random."""
    return (
        f"iteration {row['iteration']:>3}: memory {row['memory_sars']:>6} SARs | goal completion "
        f"SCOUt {row['scout_goal_completion']:6.1f} % vs Random {row['random_goal_completion']:6.1f} % "
        f"({row['difference_goal_completion']:+.1f}) | actions {row['difference_actions']:+.1f} | "
        f"health {row['difference_remaining_health']:+.1f} | energy {row['difference_remaining_energy']:+.1f}"
    )


def memories_table(rows: list[dict[str, Any]], folder: str) -> Table | str:
    if not rows:
        return f"no memories in {folder}: train one with scout train --goal find-human --memory NAME"
    table = Table(title=f"memories in {folder}")
    for column in ("name", "SARs", "goals"):
        table.add_column(column)
    for row in rows:
        if "error" in row:
            table.add_row(row["name"], "-", f"unreadable: {row['error']}")
        else:
            table.add_row(row["name"], str(row["sars"]), row["goals"])
    return table


def memory_table(info: Mapping[str, Any], title: str) -> Table:
    table = Table(show_header=False, title=title)
    table.add_row("format", f"{info['format']} version {info['version']}")
    table.add_row("SARs", f"{info['sars']} in {info['batches']} operation(s)")
    table.add_row("elements", ", ".join(info["elements"]) or "-")
    table.add_row("rules", info.get("rules", {}).get("label", "thesis"))
    variant = info.get("variant") or {}
    if variant.get("features"):
        rules = f"; behaviour rules {', '.join(variant['behaviour'])}" if "rules" in variant["features"] else ""
        table.add_row("variant", f"{variant['label']}: {', '.join(variant['features'])}{rules}")
    if info.get("network_sars"):
        table.add_row("reward network", f"fitted on {info['network_sars']} SARs")
    for label, key in (
        ("goals", "goals"),
        ("templates", "templates"),
        ("sensor sets", "sensor_sets"),
        ("actions", "actions"),
    ):
        table.add_row(label, ", ".join(f"{k}: {v}" for k, v in info[key].items()) or "-")
    clusterings = info.get("clusterings") or []
    if clusterings:
        table.add_row(
            "clusterings",
            "; ".join(
                f"{c['key']}: {c['centroids']} centroids of {c['members']} SARs{'' if c['current'] else ' (stale)'}"
                for c in clusterings
            ),
        )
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
    return table


# ---------------- experiments and the workspace ----------------


def specs_table(specs: Iterable[tuple[str, Any]]) -> Table:
    table = Table("spec", "kind", "description")
    for name, spec in specs:
        table.add_row(name, spec.kind, spec.description)
    return table


def experiments_table(entries: Sequence[Mapping[str, Any]]) -> Table:
    table = Table("name", "kind", "status", "description")
    for e in entries:
        description = (
            f"[red]unreadable:[/] {escape(e['problem'])}"
            if e.get("problem")
            else escape(str(e["spec"].get("description", "")))
        )
        table.add_row(e["name"], e["kind"], e["status"], description)
    return table


def experiment_summary_table(name: str, entry: Mapping[str, Any]) -> Table:
    table = Table("key", "value", title=f"{name} ({entry['kind']}, {entry['status']})")
    for key, value in entry["summary"].items():
        table.add_row(key, value if isinstance(value, str) else json.dumps(value))
    return table


def records_csv(records: Sequence[Mapping[str, Any]]) -> str:
    """Curves or GA generations as CSV (list-valued columns left out)."""

    buffer = io.StringIO()
    writer = csv.DictWriter(
        buffer, fieldnames=[k for k in records[0] if not isinstance(records[0][k], list)], extrasaction="ignore"
    )
    writer.writeheader()
    writer.writerows(records)
    return buffer.getvalue()


def workspace_table(entries: Iterable[Mapping[str, Any]], title: str) -> Table:
    table = Table("kind", "name", "summary", title=title)
    for entry in entries:
        summary = escape(
            ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in entry["summary"].items())
        )
        if entry.get("problem"):
            summary = f"[red]unreadable:[/] {escape(entry['problem'])}"
        table.add_row(entry["kind"], entry["name"], summary)
    return table


def serve_banner(host: str, port: int, workspace: object) -> None:
    if host not in ("127.0.0.1", "localhost", "::1"):
        err.print(f"[yellow]warning:[/] listening on {host}: anyone who can reach it can use this workspace")
    err.print(
        f"SCOUt at http://{'[' + host + ']' if ':' in host else host}:{port}/  (workspace {workspace}; Ctrl-C stops)",
        highlight=False,
    )
