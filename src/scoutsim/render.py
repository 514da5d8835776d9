"""Terminal drawing of a world layer: a coloured grid with anomalies and a path."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from rich.console import Group
from rich.table import Table
from rich.text import Text

from scoutsim.world.elements import ELEMENTS
from scoutsim.world.world import World

LOW = (235, 245, 225)
HIGH = (20, 90, 40)
WATER_HIGH = (20, 60, 160)
ANOMALY = "bold white on rgb(200,30,30)"


def _ramp(element: str) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    return (LOW, WATER_HIGH) if element == "Water Depth" else (LOW, HIGH)


def _colour(value: float, low: float, high: float, element: str) -> str:
    if math.isnan(value):
        return "rgb(90,90,90)"
    start, end = _ramp(element)
    share = 0.0 if high <= low else (value - low) / (high - low)
    rgb = [round(a + (b - a) * share) for a, b in zip(start, end)]
    return "rgb({},{},{})".format(*rgb)


def _text_colour(value: float, low: float, high: float) -> str:
    share = 0.0 if high <= low or math.isnan(value) else (value - low) / (high - low)
    return "white" if share > 0.55 else "black"


def _digit(value: float, low: float, high: float) -> str:
    if math.isnan(value):
        return " ?"
    share = 0.0 if high <= low else (value - low) / (high - low)
    return f" {min(9, int(share * 10))}"


def downsample(layer: np.ndarray, factor: int) -> np.ndarray:
    """The mean of each `factor` × `factor` block of `layer` (a block at the edge
    holds what is left; NaN cells are left out, an all-NaN block is NaN)."""
    if factor <= 1:
        return layer
    height, width = layer.shape
    rows, cols = -(-height // factor), -(-width // factor)
    padded = np.full((rows * factor, cols * factor), np.nan)
    padded[:height, :width] = layer
    blocks = padded.reshape(rows, factor, cols, factor)
    finite = np.isfinite(blocks)
    counts = finite.sum(axis=(1, 3))
    sums = np.where(finite, blocks, 0.0).sum(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def draw_layer(
    world: World,
    element: str,
    path: Iterable[tuple[int, int]] = (),
    values: np.ndarray | None = None,
    digits: bool = False,
    max_side: int | None = None,
) -> Group:
    """The layer as a grid of two-character cells, darker = higher. Anomaly cells are
    red ('H' for a Human); a path is marked '··', its first cell 'S' and last 'E'.
    With `digits` (for output without colour) each other cell shows its value's
    tenth of the layer's range, 0 (lowest) to 9 (highest). With `max_side`, a world
    wider or taller than that is drawn downsampled: each drawn cell is the mean of
    a block of cells, and shows an anomaly or the path if any cell of it does."""
    layer = world.layer(element) if values is None else values
    factor = 1 if not max_side else max(1, -(-max(world.height, world.width) // max_side))
    finite = layer[np.isfinite(layer)]
    low = float(finite.min()) if finite.size else 0.0
    high = float(finite.max()) if finite.size else 0.0
    shown = downsample(layer, factor)
    path = [(r // factor, c // factor) for r, c in path]
    marks: dict[tuple[int, int], str] = {cell: "··" for cell in path}
    if path:
        marks[path[0]] = "S "
        marks[path[-1]] = "E " if path[-1] != path[0] else "SE"
    anomaly_cells = {(r // factor, c // factor): a.kind[0].upper() for a in world.anomalies for r, c in a.cells}
    grid = Text()
    for r in range(shown.shape[0]):
        for c in range(shown.shape[1]):
            value = float(shown[r, c])
            if (r, c) in anomaly_cells:
                label = marks.get((r, c), anomaly_cells[(r, c)] + " ")
                grid.append(label[:2].ljust(2), style=ANOMALY)
            else:
                label = marks.get((r, c), _digit(value, low, high) if digits else "  ")
                style = f"bold {_text_colour(value, low, high)} on {_colour(value, low, high, element)}"
                grid.append(label, style=style)
        grid.append("\n")
    unit = ELEMENTS[element].unit if element in ELEMENTS else ""
    legend = Table.grid(padding=(0, 2))
    legend.add_row(Text(f"{world.name}  {world.height}x{world.width}  ({world.scale:g} ft per cell)", style="bold"))
    legend.add_row(f"layer {element}: min {low:.2f} {unit}, max {high:.2f} {unit}")
    if factor > 1:
        legend.add_row(
            f"downsampled: each drawn cell is the mean of {factor}x{factor} cells "
            f"({shown.shape[0]}x{shown.shape[1]} drawn; --max-side changes it)"
        )
    ramp = Text("low ")
    for step in range(8):
        value = low + (high - low) * step / 7
        ramp.append("  ", style=f"on {_colour(value, low, high, element)}")
    ramp.append(" high")
    legend.add_row(ramp)
    extras = []
    if anomaly_cells:
        extras.append(Text.assemble(("H ", ANOMALY), " human (anomaly)"))
    if path:
        extras.append(Text("S start, E end, ·· path"))
    if digits:
        extras.append(Text("digits: 0 = lowest tenth of the range ... 9 = highest"))
    for extra in extras:
        legend.add_row(extra)
    return Group(grid, legend)


def _known_any(sim) -> np.ndarray:
    maps = sim.internal_map
    shape = (sim.world.height, sim.world.width)
    known = np.zeros(shape, dtype=bool)
    for values in maps.values():
        known |= ~np.isnan(values)
    return known


def draw_ansi(world: World, sim) -> str:
    """Text view of an operation: 'A' the agent, 'H' a human, '~' water ('≈' once
    known), '.' dry land (':' once known), then a status line."""
    known = _known_any(sim)
    water = world.layers.get("Water Depth", np.zeros((world.height, world.width))) > 0
    humans = world.anomaly_mask()
    agent = sim.row_col
    lines = []
    for r in range(world.height):
        row = []
        for c in range(world.width):
            if (r, c) == agent:
                row.append("A")
            elif humans[r, c]:
                row.append("H")
            elif water[r, c]:
                row.append("≈" if known[r, c] else "~")
            else:
                row.append(":" if known[r, c] else ".")
        lines.append(" ".join(row))
    lines.append(
        f"health {sim.health:.1f}  energy {sim.energy:.1f}  actions {len(sim.events)}  "
        f"goal {sim.goal_completion() * 100:.0f} %"
    )
    return "\n".join(lines) + "\n"


def draw_rgb(world: World, sim, cell: int = 12) -> np.ndarray:
    """(height·cell, width·cell, 3) uint8 image: elevation as a green heatmap, water
    blue, cells the agent has not scanned darkened, humans orange, the agent red."""
    elevation = world.layers.get("Elevation", np.zeros((world.height, world.width)))
    low, high = float(elevation.min()), float(elevation.max())
    share = (elevation - low) / (high - low) if high > low else np.zeros_like(elevation)
    image = np.empty((world.height, world.width, 3))
    image[..., 0] = 200 - 150 * share
    image[..., 1] = 230 - 110 * share
    image[..., 2] = 180 - 140 * share
    water = world.layers.get("Water Depth", np.zeros_like(elevation)) > 0
    image[water] = (40, 90, 200)
    image[~_known_any(sim)] *= 0.45
    image[world.anomaly_mask()] = (245, 150, 30)
    r, c = sim.row_col
    image[r, c] = (220, 20, 20)
    pixels = np.repeat(np.repeat(image.astype(np.uint8), cell, axis=0), cell, axis=1)
    return np.ascontiguousarray(pixels)
