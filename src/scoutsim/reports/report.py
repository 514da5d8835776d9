"""`scout report`: a folder with the tables (the four averages per controller and
difficulty, as in the thesis), PNG plots matching the thesis's figures, and one
self-contained HTML page (images embedded) that shows them all.

- training experiments: iteration-test curves of SCOUt − Random (figures 5.3–5.6,
  5.19–5.20), and, when the original / variation 1 / variation 2 runs of one
  controller are all in the report, their overlay (figures 5.7–5.10);
- evaluations: grouped bars per difficulty (figures 5.11–5.14) and bars averaged
  over the difficulties (figures 5.15–5.18, 5.21–5.22);
- GA tuning: best and mean fitness per generation, and the best weights.
"""

from __future__ import annotations

import base64
import csv
import html
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scoutsim.errors import ScoutError
from scoutsim.experiments.batch import MEASURES, averages
from scoutsim.experiments.records import CurveRow, GAEntry, GAState, ResultRow, curve_dicts
from scoutsim.store.files import atomic_write_bytes, atomic_write_text
from scoutsim.store.workspace import Workspace

LABELS = {
    "goal_completion": "goal completion (%)",
    "actions": "actions",
    "remaining_health": "remaining health",
    "remaining_energy": "remaining energy",
}
TEMPLATE_ORDER = {"EASY": 0, "MEDIUM": 1, "HARD": 2}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _png(figure: Any) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    _plt().close(figure)
    return buffer.getvalue()


def difference_plot(series: Mapping[str, Sequence[CurveRow]], title: str) -> bytes:
    """SCOUt − Random per measure over training iterations; one line per series."""
    plt = _plt()
    figure, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for axis, measure in zip(axes.ravel(), MEASURES):
        for label, curves in series.items():
            axis.plot(
                [r.iteration for r in curves],
                [getattr(r.difference, measure) for r in curves],
                marker="o",
                ms=3,
                label=label,
            )
        axis.axhline(0.0, color="grey", lw=0.6)
        axis.set_title(f"{LABELS[measure]}: SCOUt − Random")
        axis.grid(alpha=0.3)
    for axis in axes[1]:
        axis.set_xlabel("training iterations completed")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle(title)
    figure.tight_layout()
    return _png(figure)


def grouped_bars(table: Sequence[dict[str, Any]], title: str, by_template: bool = True) -> bytes:
    """The four averages as bars: per difficulty (groups) and controller (bars), or
    one bar per controller averaged over the difficulties."""
    plt = _plt()
    controllers = list(dict.fromkeys(r["controller"] for r in table))
    groups = (
        sorted({r["template"] for r in table}, key=lambda t: (TEMPLATE_ORDER.get(t, 9), t)) if by_template else ["all"]
    )
    figure, axes = plt.subplots(2, 2, figsize=(11, 7))
    width = 0.8 / max(len(controllers), 1)
    for axis, measure in zip(axes.ravel(), MEASURES):
        for k, controller in enumerate(controllers):
            values = []
            for group in groups:
                rows = [
                    r for r in table if r["controller"] == controller and (group == "all" or r["template"] == group)
                ]
                if group == "all":
                    total = sum(r["operations"] for r in rows)
                    values.append(sum(r[measure] * r["operations"] for r in rows) / total if total else 0.0)
                else:
                    values.append(rows[0][measure] if rows else 0.0)
            positions = [g + (k - (len(controllers) - 1) / 2) * width for g in range(len(groups))]
            bars = axis.bar(positions, values, width=width * 0.95, label=controller)
            if len(controllers) * len(groups) <= 21:
                axis.bar_label(bars, fmt="%.0f", fontsize=6, padding=1)
        axis.set_xticks(range(len(groups)), groups)
        axis.set_title(LABELS[measure])
        axis.grid(axis="y", alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    figure.suptitle(title)
    figure.tight_layout()
    return _png(figure)


def ga_plot(history: Sequence[GAEntry], title: str) -> bytes:
    plt = _plt()
    figure, axis = plt.subplots(figsize=(8, 4.5))
    generations = [h.generation for h in history]
    axis.plot(generations, [h.best_fitness for h in history], marker="o", ms=3, label="best")
    axis.plot(generations, [h.mean_fitness for h in history], marker="s", ms=3, label="mean")
    axis.set_xlabel("generation")
    axis.set_ylabel("fitness")
    axis.grid(alpha=0.3)
    axis.legend()
    axis.set_title(title)
    figure.tight_layout()
    return _png(figure)


def overall(table: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Averages over all difficulties, weighted by operations."""
    out = []
    for controller in dict.fromkeys(r["controller"] for r in table):
        rows = [r for r in table if r["controller"] == controller]
        total = sum(r["operations"] for r in rows)
        entry: dict[str, Any] = {"controller": controller, "template": "all", "operations": total}
        for measure in MEASURES:
            entry[measure] = sum(r[measure] * r["operations"] for r in rows) / total
        out.append(entry)
    return out


def _markdown(table: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in table:
        lines.append("| " + " | ".join(_cell(row[c]) for c in columns) + " |")
    return "\n".join(lines) + "\n"


def _cell(value: Any) -> str:
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def _html_table(table: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_cell(r[c]))}</td>" for c in columns) + "</tr>" for r in table)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _csv(table: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), extrasaction="ignore")
    writer.writeheader()
    writer.writerows(table)
    return buffer.getvalue()


TABLE_COLUMNS = ("controller", "template", "operations", *MEASURES)


@dataclass
class _Report:
    """The report being written: its folder, the HTML sections, the Markdown and the
    training curves seen (for the training-variation overlays)."""

    out: Path
    sections: list[str] = field(default_factory=list)
    markdown: list[str] = field(default_factory=list)
    trainings: dict[str, list[CurveRow]] = field(default_factory=dict)

    def add(self, html_section: str, markdown: str) -> None:
        self.sections.append(html_section)
        self.markdown.append(markdown)

    def image(self, filename: str, data: bytes) -> str:
        atomic_write_bytes(self.out / filename, data)
        return _img(data)


def build_report(
    workspace: Workspace, names: Sequence[str], out: Path, title: str = "SCOUt report", suffix: str = ""
) -> Path:
    """Write the report of the experiments `names` into `out`; return the HTML page."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    report = _Report(out, markdown=[f"# {title}\n"])
    for name in names:
        entry = workspace.experiment(name)
        if entry is None:
            raise ScoutError(f"no experiment named {name!r} in the workspace {workspace.path}")
        if entry["status"] != "done":
            raise ScoutError(f"experiment {name!r} has not finished; run it first")
        spec = entry["spec"]
        heading = f"<h2>{html.escape(name)}</h2><p>{html.escape(spec.get('description', ''))}</p>"
        report.markdown.append(f"## {name}\n\n{spec.get('description', '')}\n")
        if entry["kind"] == "evaluate":
            rows = [ResultRow.from_dict(row) for row in workspace.experiment_rows(name)]
            _evaluation(report, name, heading, rows)
        elif entry["kind"] == "train":
            curves = [CurveRow.from_dict(row) for row in workspace.data(name).get("curves", [])]
            report.trainings[name] = curves
            _training(report, name, spec["name"], heading, curves)
        elif entry["kind"] == "tune":
            state = workspace.data(name).get("ga")
            _tuning(report, name, heading, GAState.from_dict(state).history if state else ())
    _variations(report, suffix)
    atomic_write_text(out / "tables.md", "\n".join(report.markdown))
    page = out / "index.html"
    atomic_write_text(page, _page(title, report.sections))
    return page


def _evaluation(report: _Report, name: str, heading: str, rows: Sequence[ResultRow]) -> None:
    table = averages(rows)
    table.sort(key=lambda r: (TEMPLATE_ORDER.get(r["template"], 9), r["template"]))
    both = table + overall(table)
    atomic_write_text(report.out / f"{name}.csv", _csv(both, TABLE_COLUMNS))
    per = report.image(f"{name}-by-difficulty.png", grouped_bars(table, f"{name}: per difficulty"))
    summed = report.image(
        f"{name}-overall.png", grouped_bars(table, f"{name}: averaged over difficulties", by_template=False)
    )
    report.add(heading + _html_table(both, TABLE_COLUMNS) + per + summed, _markdown(both, TABLE_COLUMNS))


def _training(report: _Report, name: str, label: str, heading: str, curves: Sequence[CurveRow]) -> None:
    if not curves:
        report.sections.append(heading + "<p>No iterations.</p>")
        return
    image = report.image(
        f"{name}-curves.png", difference_plot({label: curves}, f"{name}: iteration tests, SCOUt − Random")
    )
    rows = curve_dicts(curves)
    atomic_write_text(report.out / f"{name}-curves.csv", _csv(rows, tuple(rows[0])))
    last = curves[-1]
    summary = [
        {
            "measure": LABELS[m],
            "SCOUt": getattr(last.scout, m),
            "Random": getattr(last.random, m),
            "difference": getattr(last.difference, m),
        }
        for m in MEASURES
    ]
    columns = ("measure", "SCOUt", "Random", "difference")
    report.add(
        heading + _html_table(summary, columns) + image,
        f"Last iteration test (iteration {last.iteration}, memory {last.memory_sars} SARs):\n\n"
        + _markdown(summary, columns),
    )


def _tuning(report: _Report, name: str, heading: str, history: Sequence[GAEntry]) -> None:
    image = report.image(f"{name}-fitness.png", ga_plot(history, f"{name}: GA fitness"))
    table = [
        {"generation": h.generation, "best fitness": h.best_fitness, "mean fitness": h.mean_fitness} for h in history
    ]
    columns = ("generation", "best fitness", "mean fitness")
    report.add(heading + _html_table(table, columns) + image, _markdown(table, columns))


def _variations(report: _Report, suffix: str) -> None:
    """The original / variation 1 / variation 2 overlay of each controller whose three
    trainings are all in the report (figures 5.7–5.10)."""
    for short, label in (("fh", "SCOUt-FH"), ("mw", "SCOUt-MW"), ("h", "SCOUt-H")):
        keys = {
            "original": f"train-scout-{short}-original{suffix}",
            "variation 1": f"train-scout-{short}-v1{suffix}",
            "variation 2": f"train-scout-{short}{suffix}",
        }
        found = {variant: report.trainings[key] for variant, key in keys.items() if report.trainings.get(key)}
        if len(found) == 3:
            image = difference_plot(found, f"{label}: training variations (thesis 5.3.2)")
            report.add(
                f"<h2>{label}: training variations</h2>" + report.image(f"training-variations-{short}.png", image),
                f"## {label}: training variations\n\nSee training-variations-{short}.png.\n",
            )


def _img(data: bytes) -> str:
    return f'<img alt="plot" src="data:image/png;base64,{base64.b64encode(data).decode()}">'


def _page(title: str, sections: Sequence[str]) -> str:
    style = (
        "body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;"
        "text-align:right}th{background:#f2f2f2}td:first-child,td:nth-child(2){text-align:left}"
        "img{max-width:100%;display:block;margin:1em 0}h2{border-bottom:1px solid #ddd;padding-top:1em}"
    )
    body = "\n".join(f"<section>{s}</section>" for s in sections)
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{style}</style></head><body><h1>{html.escape(title)}</h1>{body}</body></html>\n"
    )
