"""Reading the visualizer's canvas heatmaps (static/grid.js) back in browser tests.

A view (`display`, the true world, or `internal-map`) reports what it shows in data
attributes (the camera's centre `cx`, `cy` in cells and its `scale` in px per cell,
the visible rows and columns). From them a test finds where a cell is on screen and
reads the colour drawn there; the colour a cell should have is computed here from the
kernel's values with the page's colour scales (static/layers.js).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from scoutsim.world.world import World

# the overlay's colours and sizes (static/grid.js MARKS, pathSize, agentSize, humanSize)
AGENT = (16, 96, 255)
PATH = (255, 140, 0)
HUMAN = (230, 0, 126)
RING = (255, 255, 255)
OUTLINE = (29, 32, 36)
UNKNOWN = (200, 200, 200)
RED = (220, 0, 0)

Rgb = tuple[int, int, int]


def path_size(scale: float) -> dict[str, float]:
    """The path's line width, its outline on each side and its dots' radius, in px."""
    width = max(2.0, 0.16 * scale)
    return {"width": width, "edge": max(1.5, 0.25 * width), "dot": max(2.5, 0.6 * width) if scale >= 8 else 0.0}


def agent_size(scale: float) -> dict[str, float]:
    """The agent's disc, its white ring and its dark edge, in px."""
    return {"radius": max(5.0, 0.28 * scale), "ring": max(2.0, 0.05 * scale), "edge": max(1.0, 0.03 * scale)}


def human_size(scale: float) -> dict[str, float]:
    """The human's diamond (half its diagonal) and each of its rings (white, then dark), in px."""
    return {"radius": max(7.0, 0.34 * scale), "ring": max(1.5, 0.05 * scale)}


def human_cells(world: World) -> set[tuple[int, int]]:
    """The cells the true world marks with the human."""
    return {tuple(cell) for a in world.anomalies if a.kind == "Human" for cell in a.cells}  # type: ignore[misc]


def wait_drawn(page, view: str = "display", timeout: float = 60_000) -> None:
    """Until `view` holds its image and the frame it asked for is drawn."""
    page.wait_for_selector(f"#{view}[data-ready='true']", timeout=timeout)
    next_frame(page)


def next_frame(page) -> None:
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r())))")


def state(page, view: str = "display") -> dict:
    """The view's camera and visible range, as numbers."""
    data = page.evaluate(f"() => ({{...document.getElementById('{view}').dataset}})")
    out: dict = dict(data)
    for key in ("row0", "row1", "col0", "col1"):
        out[key] = int(data[key])
    for key in ("scale", "cx", "cy", "drawMs"):
        out[key] = float(data[key])
    return out


def canvas_box(page, view: str = "display") -> dict:
    return page.locator(f"#{view}-canvas").bounding_box()


def to_screen(page, x: float, y: float, view: str = "display") -> tuple[float, float]:
    """Canvas px (from its top left) of world point (x: columns, y: rows)."""
    s, box = state(page, view), canvas_box(page, view)
    return (x - s["cx"]) * s["scale"] + box["width"] / 2, (y - s["cy"]) * s["scale"] + box["height"] / 2


def to_world(page, px: float, py: float, view: str = "display") -> tuple[float, float]:
    s, box = state(page, view), canvas_box(page, view)
    return s["cx"] + (px - box["width"] / 2) / s["scale"], s["cy"] + (py - box["height"] / 2) / s["scale"]


def pixels(page, points: Sequence[tuple[float, float]], view: str = "display") -> list[Rgb]:
    """The colours drawn at canvas px `points`."""
    next_frame(page)
    values = page.evaluate(
        """([id, points]) => {
            const canvas = document.getElementById(id + '-canvas');
            const box = canvas.getBoundingClientRect(), ctx = canvas.getContext('2d');
            const rx = canvas.width / box.width, ry = canvas.height / box.height;
            const all = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
            return points.map(([x, y]) => {
                const i = 4 * (Math.floor(y * ry) * canvas.width + Math.floor(x * rx));
                return [all[i], all[i + 1], all[i + 2]];
            });
        }""",
        [view, [list(p) for p in points]],
    )
    return [tuple(v) for v in values]


def cell_pixels(page, cells: Iterable[tuple[int, int]], view: str = "display") -> list[Rgb]:
    """The colours drawn at the centres of grid cells (row, col)."""
    s, box = state(page, view), canvas_box(page, view)
    points = [
        ((c + 0.5 - s["cx"]) * s["scale"] + box["width"] / 2, (r + 0.5 - s["cy"]) * s["scale"] + box["height"] / 2)
        for r, c in cells
    ]
    return pixels(page, points, view)


def click_cell(page, row: int, col: int, view: str = "display") -> None:
    """A real mouse click on the centre of grid cell (row, col)."""
    x, y = to_screen(page, col + 0.5, row + 0.5, view)
    box = canvas_box(page, view)
    page.mouse.click(box["x"] + x, box["y"] + y)


def all_cells(world: World) -> list[tuple[int, int]]:
    return [(r, c) for r in range(world.height) for c in range(world.width)]


def assert_display(page, world: World, **options) -> None:
    """Every cell of the display but the human's (marked) has the colour of its values
    under `options` (`world_colour`); for a world small enough to check whole."""
    cells = [cell for cell in all_cells(world) if cell not in human_cells(world)]
    drawn = cell_pixels(page, cells)
    wrong = [(cell, rgb, world_colour(world, *cell, **options)) for cell, rgb in zip(cells, drawn)]
    wrong = [w for w in wrong if not close(w[1], w[2])]
    assert not wrong, wrong[:5]


def _t(layer: np.ndarray, value: float) -> float:
    span = float(layer.max() - layer.min())
    return (value - float(layer.min())) / span if span > 0 else 0.5


def grey(t: float) -> tuple[float, float, float]:
    g = 58 + 184 * t
    return g, g, g


# the page's colour scales (static/layers.js): viridis for a value layer, blues for water
VIRIDIS = [(68, 1, 84), (71, 44, 122), (59, 81, 139), (44, 113, 142), (33, 144, 141)]
VIRIDIS += [(39, 173, 129), (92, 200, 99), (170, 220, 50), (253, 231, 37)]
WATER = [(198, 219, 239), (107, 174, 214), (49, 130, 189), (8, 81, 156), (8, 48, 107)]
LAYER_ALPHA = 0.85


def ramp(stops: Sequence[Sequence[float]], t: float) -> tuple[float, ...]:
    x = min(max(t, 0.0), 1.0) * (len(stops) - 1)
    i = min(int(np.floor(x)), len(stops) - 2)
    f = x - i
    return tuple(stops[i][k] + f * (stops[i + 1][k] - stops[i][k]) for k in range(3))


def layer_colour(name: str, layer: np.ndarray, value: float, under: Sequence[float]) -> tuple[float, ...]:
    """A layer's colour at `value` over `under`: a dry cell of Water Depth is `under`."""
    if name == "Water Depth":
        if not value > 0:
            return tuple(under)
        top = float(layer.max())
        colour = ramp(WATER, value / top if top > 0 else 1.0)
    else:
        colour = ramp(VIRIDIS, _t(layer, value))
    return tuple(LAYER_ALPHA * c + (1 - LAYER_ALPHA) * u for c, u in zip(colour, under))


def world_colour(
    world: World, row: int, col: int, elevation: bool = True, layer: str | None = None, anomaly: str | None = None
) -> Rgb:
    """The colour of cell (row, col) of the true world with these display options."""
    rgb: Sequence[float] = (255.0, 255.0, 255.0)
    if elevation and "Elevation" in world.layers:
        rgb = grey(_t(world.layers["Elevation"], world.layers["Elevation"][row, col]))
    if layer:
        rgb = layer_colour(layer, world.layers[layer], float(world.layers[layer][row, col]), rgb)
    if anomaly and any((row, col) in a.cells for a in world.anomalies if a.kind == anomaly):
        rgb = [0.9 * red + 0.1 * under for red, under in zip(RED, rgb)]
    return tuple(int(np.clip(np.round(v), 0, 255)) for v in rgb)  # type: ignore[return-value]


def known_colour(world: World, element: str, row: int, col: int, as_elevation: bool) -> Rgb:
    """The colour of a known cell of the internal map."""
    t = _t(world.layers[element], world.layers[element][row, col])
    value = float(world.layers[element][row, col])
    rgb = grey(t) if as_elevation else layer_colour(element, world.layers[element], value, (255.0, 255.0, 255.0))
    return tuple(int(np.clip(np.round(v), 0, 255)) for v in rgb)  # type: ignore[return-value]


def close(a: Sequence[int], b: Sequence[int], tolerance: int = 2) -> bool:
    return all(abs(int(x) - int(y)) <= tolerance for x, y in zip(a, b))


def is_path(rgb: Sequence[int]) -> bool:
    """Orange, allowing for the line's anti-aliasing."""
    return rgb[0] > 200 and 90 < rgb[1] < 190 and rgb[2] < 80


AGENT_LIGHTNESS = (0.5, 0.38, 0.62)


def agent_colour(k: int) -> Rgb:
    """Agent k's colour in a team's replay (static/grid.js agentColour): hue k golden
    angles round the wheel, saturation 0.85, lightness by k mod 3, as HSL."""
    hue, s, lightness = (k * 137.508) % 360, 0.85, AGENT_LIGHTNESS[k % 3]
    a = s * min(lightness, 1 - lightness)

    def channel(n: int) -> int:
        t = (n + hue / 30) % 12
        return int(np.floor((lightness - a * max(-1.0, min(t - 3, 9 - t, 1.0))) * 255 + 0.5))

    return channel(0), channel(8), channel(4)
