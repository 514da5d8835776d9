"""One call to draw a world layer and, optionally, an operation's path on it
(matplotlib, for notebooks and scripts):

    from scoutsim.plot import plot
    plot(world, "Water Depth", result)   # the layer, the Human, the path, start and end

The colours are the web UI's: Water Depth in blues, every other layer in viridis (a
perceptually uniform map), a colour bar with the layer's unit; the Human a magenta
diamond, the path an orange line with a dot per cell, the start and the end marked.
"""

from __future__ import annotations

import base64
import io
from typing import TYPE_CHECKING, Any

from scoutsim.errors import ScoutError

if TYPE_CHECKING:
    from scoutsim.sim.operation import OperationResult
    from scoutsim.world.world import World

HUMAN, PATH, AGENT = "#d6249f", "#f28c28", "#1f6fd1"
"""The marks' colours (the web UI's, docs/server.md "Marks")."""


def _cmap(layer: str) -> str:
    return "Blues" if layer == "Water Depth" else "viridis"


def _label(layer: str) -> str:
    from scoutsim.world.elements import get_element

    try:
        unit = get_element(layer).unit
    except (KeyError, ScoutError):
        return layer
    return f"{layer} ({unit})" if unit else layer


def path_cells(result: OperationResult) -> list[tuple[int, int]]:
    """The cells an operation's agent stood on, in order: its start (when the result's
    metadata records it, as a composed operation's does), then its cell after each
    action; a scan or a refused move adds no new cell."""
    cells: list[tuple[int, int]] = []
    start = result.metadata.get("start")
    if start is not None:
        cells.append((int(start[0]), int(start[1])))
    for event in result.events:
        cell = (event.row, event.col)
        if not cells or cells[-1] != cell:
            cells.append(cell)
    return cells


def plot(world: World, layer: str = "Elevation", result: OperationResult | None = None, ax: Any = None) -> Any:
    """Draw `layer` of `world` (and `result`'s path, if given) on `ax` (a new figure
    if None); returns the axes."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(5, 5 * world.height / max(world.width, 1) + 0.4))
    if layer not in world.layers:
        raise ScoutError(f"world {world.name!r} has no layer {layer!r}; it has {', '.join(world.layers)}")
    image = ax.imshow(world.layers[layer], cmap=_cmap(layer), origin="upper", interpolation="nearest")
    ax.figure.colorbar(image, ax=ax, fraction=0.046, pad=0.04, label=_label(layer))
    for anomaly in world.anomalies:
        if anomaly.kind == "Human":
            rows, cols = zip(*anomaly.cells, strict=True) if anomaly.cells else ((), ())
            ax.scatter(cols, rows, marker="D", s=90, c=HUMAN, edgecolors="white", linewidths=1.5, label="Human")
    if result is not None:
        cells = path_cells(result)
        if cells:
            rows, cols = zip(*cells, strict=True)
            ax.plot(cols, rows, color="#222", linewidth=4, solid_capstyle="round")
            ax.plot(cols, rows, color=PATH, linewidth=2.4, marker="o", markersize=3, label="path")
            ax.scatter([cols[0]], [rows[0]], marker="s", s=60, c="white", edgecolors="#222", label="start", zorder=3)
            ax.scatter([cols[-1]], [rows[-1]], s=80, c=AGENT, edgecolors="white", linewidths=1.5, label="end", zorder=3)
    ax.set_title(f"{world.name}: {layer}")
    ax.set_xlabel("column")
    ax.set_ylabel("row")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    return ax


def png_base64(world: World, layer: str = "Elevation", result: OperationResult | None = None) -> str:
    """`plot`'s picture as base64 PNG text (for an HTML `<img>`)."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(3.6, 3.6 * world.height / max(world.width, 1) + 0.3))
    ax = figure.subplots()
    plot(world, layer, result, ax)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=80, bbox_inches="tight")
    return base64.b64encode(buffer.getvalue()).decode("ascii")
