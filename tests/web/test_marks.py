"""The human, the path and the agent at high zoom (cells about 100 px across): each
mark is drawn at its cell in its colour, with its rings, at a size that follows the
cell's (tests/web/canvas.py mirrors static/grid.js's sizes). Read back from the
canvas's pixels; expected cells come from the kernel's world and the saved log."""

from __future__ import annotations

import itertools

import httpx
import pytest

pytest.importorskip("playwright")

from scoutsim.world import build_world, load_builtin_template
from tests.web.canvas import (
    AGENT,
    HUMAN,
    OUTLINE,
    PATH,
    RING,
    agent_size,
    canvas_box,
    close,
    human_cells,
    human_size,
    is_path,
    next_frame,
    path_size,
    pixels,
    state,
    to_screen,
    wait_drawn,
)
from tests.web.conftest import shot

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore::DeprecationWarning")]


def centre(page, cell: tuple[int, int]) -> tuple[float, float]:
    return to_screen(page, cell[1] + 0.5, cell[0] + 0.5)


def zoom_at(page, cell: tuple[int, int], wheels: int) -> None:
    """The wheel over `cell`, which stays where it is."""
    box = canvas_box(page)
    x, y = centre(page, cell)
    page.mouse.move(box["x"] + round(x), box["y"] + round(y))
    for _ in range(wheels):
        page.mouse.wheel(0, -250)
    next_frame(page)


def a_segment(log: dict, human: set) -> tuple[int, tuple[int, int], tuple[int, int]]:
    """An event and a step of the path before it, (a, b) next to each other, that starts
    beside the agent's cell at that event and lies off the agent's and the human's cells."""
    path = [tuple(log["start"])] + [(e["row"], e["col"]) for e in log["events"]]
    for index in range(2, len(log["events"])):
        here = path[index + 1]
        for a, b in itertools.pairwise(path[: index + 1]):
            steps = abs(a[0] - b[0]) + abs(a[1] - b[1])
            near = max(abs(a[0] - here[0]), abs(a[1] - here[1])) == 1
            if steps == 1 and near and {a, b}.isdisjoint({here} | human):
                return index, a, b
    raise AssertionError("no step of the path beside the agent")


def profile(page, at: tuple[float, float], across: tuple[float, float], reach: int) -> list[tuple]:
    """The colours from `at` - reach to `at` + reach px along the unit vector `across`."""
    points = [(at[0] + d * across[0], at[1] + d * across[1]) for d in range(-reach, reach + 1)]
    return list(zip(range(-reach, reach + 1), pixels(page, points)))


def test_the_human_path_and_agent_are_marked_at_high_zoom(server, page):
    reply = httpx.post(
        server.url + "/api/operations/run",
        json={"template": "EASY", "seed": 0, "controller": "random", "save": "marks-op"},
        timeout=60,
    )
    assert reply.status_code == 200, reply.text
    log = reply.json()["log"]
    world = build_world(load_builtin_template("EASY"), 0)
    human = human_cells(world)
    page.goto(server.url + "/#/operation/marks-op")
    wait_drawn(page)
    assert page.is_visible("#legend-marks .mark.human") and page.is_visible("#legend-marks .mark.path")

    # the human: a magenta diamond in a white and a dark ring, about a third of a cell across
    (cell,) = human
    zoom_at(page, cell, 6)
    scale = state(page)["scale"]
    assert scale >= 90, scale
    x, y = centre(page, cell)
    size = human_size(scale)
    r, ring = size["radius"], size["ring"]
    drawn = pixels(page, [(x, y), (x - 0.5 * r, y), (x, y - r + 2), (x, y - r - 0.5 * ring), (x, y - r - 1.5 * ring)])
    assert [close(c, want, 10) for c, want in zip(drawn, [HUMAN, HUMAN, HUMAN, RING, OUTLINE])] == [True] * 5, drawn
    corner = pixels(page, [(x + 0.7 * r, y + 0.7 * r)])[0]  # a diamond, not a disc
    assert not any(close(corner, c, 30) for c in (HUMAN, RING, OUTLINE)), corner
    shot(page, "marks-human")

    index, a, b = a_segment(log, human)
    for _ in range(index):
        page.click("#event-forward-1")
    assert page.inner_text("#event-index").startswith(f"{index} of")
    page.click("#display-agent")
    next_frame(page)
    event = log["events"][index]
    here = (event["row"], event["col"])
    for wide in (True, False):
        if not wide:
            page.click("#display-zoom-out")
            page.click("#display-zoom-out")
            page.click("#display-agent")
            next_frame(page)
        scale = state(page)["scale"]
        assert_agent(page, here, scale)
        assert_path(page, a, b, scale)
    shot(page, "marks-path")
    assert page.errors == []


def assert_agent(page, here: tuple[int, int], scale: float) -> None:
    """A blue disc in a white ring and a dark edge, its radius a share of the cell."""
    x, y = centre(page, here)
    size = agent_size(scale)
    r = size["radius"]
    points = [(x, y), (x + 0.9 * r, y), (x, y + r + 0.5 * size["ring"]), (x, y - r - size["ring"] - 0.5 * size["edge"])]
    drawn = pixels(page, points)
    assert close(drawn[0], AGENT, 8) and close(drawn[1], AGENT, 20), (scale, drawn)
    assert close(drawn[2], RING, 20) and close(drawn[3], OUTLINE, 60), (scale, drawn)
    assert not is_path(drawn[0])


def assert_path(page, a: tuple[int, int], b: tuple[int, int], scale: float) -> None:
    """Across the step a -> b (a quarter of the way along): the orange line as wide as
    pathSize says, a dark outline on each side, then the cells beneath."""
    (ax, ay), (bx, by) = centre(page, a), centre(page, b)
    at = (ax + 0.25 * (bx - ax), ay + 0.25 * (by - ay))
    length = ((bx - ax) ** 2 + (by - ay) ** 2) ** 0.5
    across = (-(by - ay) / length, (bx - ax) / length)
    size = path_size(scale)
    half, edge = size["width"] / 2, size["edge"]
    line = profile(page, at, across, round(half + edge + 4))
    orange = [d for d, rgb in line if is_path(rgb)]
    assert orange and abs(len(orange) - size["width"]) <= 2.5, (scale, size, line)
    assert abs(orange[0] + orange[-1]) <= 1.5, (scale, orange)  # centred on the step
    for side in (-1, 1):
        d = side * round(half + edge / 2)
        assert close(dict(line)[d], OUTLINE, 60), (scale, d, line)
        outside = dict(line)[side * round(half + edge + 4)]
        assert not is_path(outside) and not close(outside, OUTLINE, 20), (scale, outside)
    assert close(dict(line)[0], PATH, 8), line
