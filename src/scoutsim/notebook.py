"""SCOUt in a notebook: what a World, a Template, an operation result and an
evaluation table show of themselves (`_repr_html_`, which Jupyter calls), an
evaluation in one call, and results as pandas DataFrames.

    from scoutsim.notebook import evaluate
    table = evaluate(["random", "heuristic-fh"], goal="find-human", templates=["EASY"], worlds=20)
    table                    # the averages with their 95 % intervals, as a table
    table.to_dataframe()     # per controller and template (pandas, imported when asked)
    table.rows_dataframe()   # one row per operation

The HTML is self-contained (inline PNG pictures from `scoutsim.plot`, no scripts).
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from scoutsim.errors import ScoutError

if TYPE_CHECKING:
    from scoutsim.experiments.records import ResultRow
    from scoutsim.sim.operation import OperationResult
    from scoutsim.world.template import TemplateBase
    from scoutsim.world.world import World

MEASURES = ("goal_completion", "actions", "remaining_health", "remaining_energy")
LABELS = {
    "goal_completion": "goal completion (%)",
    "actions": "actions",
    "remaining_health": "remaining health",
    "remaining_energy": "remaining energy",
}
STYLE = "border-collapse:collapse;font-size:0.9em"
CELL = "border:1px solid #ccc;padding:2px 8px;text-align:left"


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]], caption: str = "") -> str:
    cap = f"<caption style='text-align:left;font-weight:bold'>{html.escape(caption)}</caption>" if caption else ""
    top = "".join(f"<th style='{CELL};background:#f2f2f2'>{html.escape(str(h))}</th>" for h in head)
    body = "".join(
        "<tr>" + "".join(f"<td style='{CELL}'>{html.escape(_text(v))}</td>" for v in row) + "</tr>" for row in rows
    )
    return f"<table style='{STYLE}'>{cap}<thead><tr>{top}</tr></thead><tbody>{body}</tbody></table>"


def _text(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.2f}".replace("-0.00", "0.00")
    return str(value)


def world_html(world: World, layer: str | None = None) -> str:
    """The world's size, elements (with their ranges) and anomalies, beside a picture
    of one layer (`layer`, or Elevation, or its first)."""
    from scoutsim.plot import png_base64

    shown = layer or ("Elevation" if "Elevation" in world.layers else next(iter(world.layers), None))
    about = [
        ("size", f"{world.height} × {world.width} cells, {world.scale:g} ft a cell"),
        ("template, seed", f"{world.template}, {world.seed}"),
        ("rules", world.rules.label()),
    ]
    elements = [(name, f"{float(a.min()):.2f}", f"{float(a.max()):.2f}") for name, a in world.layers.items()]
    anomalies = [(a.kind, len(a.cells), ", ".join(f"({r}, {c})" for r, c in a.cells[:6])) for a in world.anomalies]
    tables = (
        _table(("", ""), about, f"World {world.name}")
        + _table(("element", "min", "max"), elements)
        + _table(("anomaly", "cells", "where (row, col)"), anomalies)
    )
    picture = ""
    if shown is not None:
        alt = html.escape(f"{world.name}: {shown}")
        picture = f"<img alt='{alt}' src='data:image/png;base64,{png_base64(world, shown)}'>"
    return f"<div style='display:flex;gap:1em;flex-wrap:wrap'><div>{tables}</div><div>{picture}</div></div>"


def template_html(template: TemplateBase) -> str:
    """The template's name, size, elements, modifications and anomalies."""
    data = template.model_dump(by_alias=True, mode="json")
    about = [(k, v) for k, v in data.items() if not isinstance(v, list | dict)]
    parts = [_table(("field", "value"), about, f"Template {data.get('name', '')}")]
    for key, value in data.items():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            fields = list(dict.fromkeys(k for item in value for k in item))
            parts.append(_table(fields, [[item.get(f, "") for f in fields] for item in value], key))
        elif isinstance(value, list):
            parts.append(_table((key,), [[v] for v in value]))
    return "".join(parts)


def result_html(result: OperationResult) -> str:
    """The operation's four measures, how it ended, and what it ran."""
    summary = result.summary
    rows = [(LABELS[m], summary[m]) for m in MEASURES]
    rows += [("ended by", summary["end_reason"]), ("long-term reward", summary["long_term_reward"])]
    rows += [
        (k, v) for k, v in result.metadata.items() if k in ("template", "world_seed", "seed", "goal", "controller")
    ]
    return _table(("", ""), rows, f"Operation: {len(result.events)} events")


@dataclass
class EvaluationTable:
    """An evaluation: every controller on identical operations. `rows`: one per
    (controller, operation); `averages`: the four measures per controller and
    template with their 95 % intervals (`scoutsim.experiments.batch.averages`)."""

    rows: list[ResultRow]
    averages: list[dict[str, Any]]

    def _repr_html_(self) -> str:
        head = ["controller", "template", "operations", *(LABELS[m] for m in MEASURES)]
        body = []
        for row in self.averages:
            cells = [row["controller"], row["template"], row["operations"]]
            for m in MEASURES:
                low, high = row[f"{m}_ci95"]
                cells.append(f"{row[m]:.1f} [{low:.1f}, {high:.1f}]")
            body.append(cells)
        return _table(head, body, "Evaluation: mean [95 % interval]")

    def to_dataframe(self) -> Any:
        """The averages as a pandas DataFrame (interval ends as `<measure>_low`/`_high`)."""
        flat = []
        for row in self.averages:
            out = {k: v for k, v in row.items() if not k.endswith("_ci95")}
            for m in MEASURES:
                out[f"{m}_low"], out[f"{m}_high"] = row[f"{m}_ci95"]
            flat.append(out)
        return _pandas().DataFrame(flat)

    def rows_dataframe(self) -> Any:
        """One row per (controller, operation) as a pandas DataFrame."""
        return _pandas().DataFrame([row.to_dict() for row in self.rows])


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        raise ScoutError("results as DataFrames need pandas: pip install pandas") from None
    return pandas


def evaluate(
    controllers: Sequence[str],
    goal: str = "find-human",
    templates: Sequence[str] = ("EASY", "MEDIUM", "HARD"),
    worlds: int = 200,
    per_world: int = 5,
    seed: int = 0,
    **agent: Any,
) -> EvaluationTable:
    """Run `controllers` (registry specs: "random", "heuristic-fh", "scout:NAME", ...)
    on identical operations, as `scout evaluate` plans them (the same worlds and
    starts for the same seed); `agent`: more `BatchConfig` fields (sensors, rules, ...)."""
    from scoutsim.compose import BatchConfig
    from scoutsim.experiments.batch import averages, configured, plan_operations, run_batch

    config = configured(
        BatchConfig, goal=goal, templates=tuple(templates), worlds=worlds, per_world=per_world, seed=seed, **agent
    )
    plan = plan_operations(config.seed, "evaluate", config.goal, config.templates, config.worlds, config.per_world)
    rows = run_batch(plan, list(controllers), config)
    return EvaluationTable(rows, averages(rows))
