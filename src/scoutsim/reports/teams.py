"""The team study's section of its report (docs/teams.md): per experiment, every team
column's goal completion, steps, energy per agent and coverage (mean [95 % interval]
over worlds, on identical operations), and the speed-up plot — team size against
the single agent's steps over the team's (Find Human) and the team's coverage over
the single agent's (the 256 x 256 world), with the ideal line y = n."""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from scoutsim.files import atomic_write_bytes
from scoutsim.reports.plots import LINE_STYLES, MARKERS, _plt, png
from scoutsim.stats import estimate
from scoutsim.store.workspace import Workspace

TEAM_EXPERIMENTS = ("teams-find-human", "teams-map-water", "teams-coverage-wide")
"""The team study's evaluations, in the report's order."""
TEAM_MEASURES = (
    ("goal_completion", "goal completion (%)"),
    ("steps", "steps"),
    ("remaining_energy", "energy per agent"),
    ("coverage", "coverage (%)"),
)
FAMILIES = (
    ("independent heuristics", "Heuristic x{n}", "Heuristic x1"),
    ("frontier, no communication", "Frontier x{n}", "Frontier x1"),
    ("frontier, full communication", "Frontier x{n} full", "Frontier x1"),
)
"""Speed-up series: (name, label of the n-agent column, label of the single agent)."""
SIZE = re.compile(r" x(\d+)")

Row = Mapping[str, Any]


def _size(label: str) -> int:
    found = SIZE.search(label)
    return int(found.group(1)) if found else 1


def _cell(rows: Sequence[Row], measure: str) -> str:
    values = [float(r[measure]) for r in rows if r.get(measure) is not None]
    if not values:
        return "–"
    kept = [r for r in rows if r.get(measure) is not None]
    worlds = [(str(r["template"]), int(r["world_index"])) for r in kept]
    interval = estimate(values, worlds, [int(r.get("replicate", 0)) for r in kept]).interval()
    return f"{interval.mean:.1f} [{interval.low:.1f}, {interval.high:.1f}]"


def team_table(rows: Sequence[Row]) -> list[dict[str, str]]:
    """One line per (column, template): the operations and each measure's mean [95 % interval]."""
    groups: dict[tuple[str, str], list[Row]] = {}
    for row in rows:
        groups.setdefault((str(row["controller"]), str(row["template"])), []).append(row)
    table = []
    for (label, template), cell_rows in groups.items():
        line = {"column": label, "agents": str(_size(label)), "template": template, "operations": str(len(cell_rows))}
        for measure, name in TEAM_MEASURES:
            line[name] = _cell(cell_rows, measure)
        table.append(line)
    return table


def _mean(rows: Sequence[Row], label: str, measure: str) -> float | None:
    values = [float(r[measure]) for r in rows if r["controller"] == label and r.get(measure) is not None]
    return sum(values) / len(values) if values else None


def speedups(rows: Sequence[Row], measure: str, gain: bool) -> dict[str, dict[int, float]]:
    """Per family, team size -> the single agent's mean over the team's (`gain`
    False: steps, fewer is faster) or the team's over the single agent's (`gain`
    True: coverage, more is better)."""
    sizes = sorted({_size(str(r["controller"])) for r in rows})
    series: dict[str, dict[int, float]] = {}
    for name, pattern, single in FAMILIES:
        base = _mean(rows, single, measure)
        if not base:
            continue
        points = {}
        for n in sizes:
            value = _mean(rows, pattern.format(n=n) if n > 1 else single, measure)
            if value:
                points[n] = value / base if gain else base / value
        if len(points) > 1:
            series[name] = points
    return series


def speedup_plot(panels: Sequence[tuple[str, dict[str, dict[int, float]]]], how: str) -> bytes:
    plt = _plt()
    figure, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.2), squeeze=False)
    for axis, (title, series) in zip(axes[0], panels):
        largest = max((n for points in series.values() for n in points), default=8)
        axis.plot([1, largest], [1, largest], color="grey", linestyle=":", label="ideal (n)")
        for i, (name, points) in enumerate(series.items()):
            sizes = sorted(points)
            axis.plot(
                sizes,
                [points[n] for n in sizes],
                marker=MARKERS[i % len(MARKERS)],
                linestyle=LINE_STYLES[i % len(LINE_STYLES)],
                label=name,
            )
        axis.set_xticks(sorted({n for points in series.values() for n in points}))
        axis.set_xlabel("agents")
        axis.set_title(title, fontsize=10)
        axis.legend(fontsize=8)
    axes[0][0].set_ylabel("speed-up against one agent")
    figure.suptitle(f"Team speed-up\n{how}", fontsize=11)
    figure.tight_layout()
    return bytes(png(figure))


def teams_section(workspace: Workspace, suffix: str, out: Path) -> tuple[str, str]:
    """The team study's tables and speed-up plot for the runs ending in `suffix`."""
    html_parts = ["<h2 id='teams'>Teams: every column on identical operations</h2>"]
    markdown = ["## Teams: every column on identical operations\n"]
    rows_of: dict[str, Sequence[Row]] = {}
    for base in TEAM_EXPERIMENTS:
        name = base + suffix
        if workspace.experiment(name) is None:
            continue
        rows = workspace.experiment_rows(name)
        rows_of[base] = rows
        table = team_table(rows)
        columns = ["column", "agents", "template", "operations", *(n for _, n in TEAM_MEASURES)]
        html_parts.append(f"<h3>{html.escape(name)}</h3>")
        html_parts.append(
            "<table><tr>"
            + "".join(f"<th>{html.escape(c)}</th>" for c in columns)
            + "</tr>"
            + "".join("<tr>" + "".join(f"<td>{html.escape(line[c])}</td>" for c in columns) + "</tr>" for line in table)
            + "</table>"
        )
        markdown.append(f"### {name}\n\n| " + " | ".join(columns) + " |\n|" + "---|" * len(columns))
        markdown += ["| " + " | ".join(line[c] for c in columns) + " |" for line in table]
        markdown.append("")
    note = (
        "each cell: mean [95 % interval: bootstrap over worlds; for a learned column, t over its training "
        "replicates]; steps: every agent acts once a step (a team's "
        "actions to the goal, or to its end); energy per agent: the agents' mean remaining energy"
    )
    html_parts.append(f"<p class='how'>{html.escape(note)}</p>")
    markdown.append(note + "\n")
    panels = []
    if "teams-find-human" in rows_of:
        panels.append(("Find Human: steps of 1 / steps of n", speedups(rows_of["teams-find-human"], "steps", False)))
    if "teams-coverage-wide" in rows_of:
        panels.append(
            (
                "256 x 256 world: coverage of n / coverage of 1",
                speedups(rows_of["teams-coverage-wide"], "coverage", True),
            )
        )
    panels = [(title, series) for title, series in panels if series]
    if panels:
        how = "ratios of the columns' means on identical operations; the dotted line is the ideal n"
        data = speedup_plot(panels, how)
        filename = f"teams-speedup{suffix}.png"
        atomic_write_bytes(out / filename, data)
        image = f'<img alt="{filename}" src="data:image/png;base64,{base64.b64encode(data).decode()}">'
        html_parts.append(f"<figure>{image}<figcaption>{html.escape(how)} — {filename}</figcaption></figure>")
        markdown.append(f"![team speed-up]({filename})\n")
    return "".join(html_parts), "\n".join(markdown)
