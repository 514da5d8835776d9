"""Per-replicate figures of the SCOUt-2 study's report: how far the training
replicates of a SCOUt memory spread (each replicate's mean over the worlds it ran),
and the sensor-removal check replicate by replicate (removing the decibel sensor
costs SCOUt-2 more than removing any other, and it stays above Random, on every
replicate; Random is compared on the same worlds)."""

from __future__ import annotations

import html
import statistics
from collections.abc import Mapping, Sequence
from typing import Any

from scoutsim.store.workspace import Workspace

Row = Mapping[str, Any]


def replicate_means(
    rows: Sequence[Row], label: str, template: str, measure: str = "goal_completion"
) -> dict[int, float]:
    """Replicate -> mean `measure` of `label`'s rows on `template`."""
    groups: dict[int, list[float]] = {}
    for row in rows:
        if row["controller"] == label and row["template"] == template:
            groups.setdefault(int(row.get("replicate", 0)), []).append(float(row[measure]))
    return {k: sum(v) / len(v) for k, v in sorted(groups.items())}


def on_worlds_of(rows: Sequence[Row], label: str, other: str, template: str | None = None) -> dict[int, float]:
    """Replicate of `label` -> mean goal completion of `other` (an unreplicated
    controller) on the operations that replicate ran."""
    ran: dict[int, set[tuple[str, int, int]]] = {}
    for row in rows:
        if row["controller"] == label and (template is None or row["template"] == template):
            key = (row["template"], int(row["world_index"]), int(row["operation_index"]))
            ran.setdefault(int(row.get("replicate", 0)), set()).add(key)
    values = {
        (r["template"], int(r["world_index"]), int(r["operation_index"])): r for r in rows if r["controller"] == other
    }
    out = {}
    for replicate, keys in sorted(ran.items()):
        chosen = [float(values[k]["goal_completion"]) for k in keys if k in values]
        out[replicate] = sum(chosen) / len(chosen) if chosen else float("nan")
    return out


def spread(means: Mapping[int, float]) -> tuple[float, float]:
    """(standard deviation, max − min) of replicate means."""
    values = list(means.values())
    if len(values) < 2:
        return 0.0, 0.0
    return statistics.stdev(values), max(values) - min(values)


def spread_rows(workspace: Workspace, experiment: str, labels: Sequence[str]) -> list[dict[str, Any]]:
    """Per template and label: each replicate's mean goal completion and their spread."""
    rows = workspace.experiment_rows(experiment)
    out = []
    for template in dict.fromkeys(r["template"] for r in rows):
        for label in labels:
            means = replicate_means(rows, label, template)
            if means:
                sd, width = spread(means)
                out.append({"template": template, "controller": label, "means": means, "sd": sd, "range": width})
    return out


def sensor_rows(workspace: Workspace, experiment: str, prefix: str, removed: Sequence[str]) -> list[dict[str, Any]]:
    """Per replicate: the goal completion of `prefix` + each removed sensor, the
    sensor whose removal costs most, and whether the decibel-less one beats Random."""
    rows = workspace.experiment_rows(experiment)
    by_sensor = {name: _overall(rows, f"{prefix}-No{name}") for name in removed}
    random = on_worlds_of(rows, f"{prefix}-NoDecibel", "Random")
    out = []
    for replicate in sorted(next(iter(by_sensor.values()), {})):
        values = {name: means.get(replicate, float("nan")) for name, means in by_sensor.items()}
        worst = min(values, key=lambda name: values[name])
        out.append(
            {
                "replicate": replicate,
                "completion": values,
                "costliest": worst,
                "random": random.get(replicate, float("nan")),
                "no_decibel_above_random": values.get("Decibel", float("nan")) > random.get(replicate, float("inf")),
            }
        )
    return out


def _overall(rows: Sequence[Row], label: str) -> dict[int, float]:
    groups: dict[int, list[float]] = {}
    for row in rows:
        if row["controller"] == label:
            groups.setdefault(int(row.get("replicate", 0)), []).append(float(row["goal_completion"]))
    return {k: sum(v) / len(v) for k, v in sorted(groups.items())}


SCOUT2_TABLES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("scout2-experiment-1-find-human", ("SCOUt-FH", "SCOUt2-FH")),
    ("scout2-experiment-1-map-water", ("SCOUt-MW", "SCOUt2-MW")),
)
"""The scout2 study's spread tables: (experiment, its replicated controllers)."""
RL_TABLES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("rl-experiment-find-human", ("SCOUt-FH", "SCOUt2-FH", "PPO-thesis-reward", "PPO-step-cost")),
)
"""The rl study's."""


def replicates_section(
    workspace: Workspace, suffix: str, tables: tuple[tuple[str, tuple[str, ...]], ...] = SCOUT2_TABLES
) -> tuple[str, str]:
    """The report section: the replicate spread of each table's learners (SCOUt-2 and
    the thesis's SCOUt on Experiment 1, by default), and the per-replicate sensor check."""
    html_parts = ["<h2 id='replicates'>Training replicates, one by one</h2>"]
    md = ["## Training replicates, one by one\n"]
    for experiment, learners in tables:
        name = f"{experiment}{suffix}"
        if name not in {e["name"] for e in workspace.experiments()}:
            continue
        table = spread_rows(workspace, name, list(learners))
        head = "<tr><th>template</th><th>controller</th><th>replicate means (goal completion %)</th><th>sd</th><th>range</th></tr>"
        body = "".join(
            f"<tr><td>{r['template']}</td><td>{html.escape(r['controller'])}</td>"
            f"<td>{', '.join(f'{v:.1f}' for v in r['means'].values())}</td><td>{r['sd']:.1f}</td><td>{r['range']:.1f}</td></tr>"
            for r in table
        )
        html_parts.append(f"<h3>{html.escape(name)}</h3><table><thead>{head}</thead><tbody>{body}</tbody></table>")
        md += [f"### {name}\n", "| template | controller | replicate means | sd | range |", "|---|---|---|---|---|"]
        md += [
            f"| {r['template']} | {r['controller']} | {', '.join(f'{v:.1f}' for v in r['means'].values())} | "
            f"{r['sd']:.1f} | {r['range']:.1f} |"
            for r in table
        ] + [""]
    name = f"scout2-experiment-2-sensors-find-human{suffix}"
    if name in {e["name"] for e in workspace.experiments()}:
        checks = sensor_rows(workspace, name, "SCOUt2-FH", ("Elevation", "Water", "Temp", "Decibel"))
        lines = [
            f"replicate {c['replicate']}: "
            + ", ".join(f"no {k.lower()} {v:.1f}" for k, v in c["completion"].items())
            + f"; costliest removal: {c['costliest'].lower()}; Random on its worlds {c['random']:.1f}"
            + f"; without decibel above Random: {'yes' if c['no_decibel_above_random'] else 'no'}"
            for c in checks
        ]
        html_parts.append(
            f"<h3>{html.escape(name)}: each sensor removed, per replicate</h3><pre>{html.escape(chr(10).join(lines))}</pre>"
        )
        md += [f"### {name}: each sensor removed, per replicate\n", *lines, ""]
    return "".join(html_parts), "\n".join(md) + "\n"
