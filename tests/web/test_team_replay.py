"""A team operation's replay (docs/server.md "Teams"): a 4-agent operation saved
through the API, opened in the browser and stepped; on the canvas each agent's disc
is drawn in its own colour at its cell at that step, and its path in that colour on
the cells it visited; the legend lists each agent's vitals at the step and the team's
map holds the team's merged knowledge. Colours are read back from the canvas's pixels
(tests/web/canvas.py mirrors static/grid.js's palette)."""

from __future__ import annotations

import httpx
import numpy as np
import pytest

pytest.importorskip("playwright")

from scoutsim.world import World
from tests.web.canvas import agent_colour, cell_pixels, close, human_cells, next_frame, wait_drawn
from tests.web.conftest import shot

pytestmark = [pytest.mark.browser, pytest.mark.filterwarnings("ignore::DeprecationWarning")]

AGENTS = 4
STEP = 6


def at_step(events: list[dict], start: list[int], step: int) -> tuple[list[tuple[int, int]], dict]:
    """An agent's path up to `step` (its start, then each event's cell) and its event then."""
    shown = events[: step + 1]
    return [tuple(start)] + [(e["row"], e["col"]) for e in shown], shown[-1]


def plan(log: dict, world: World, step: int) -> tuple[list[tuple[int, int]], list[list[tuple[int, int]]]]:
    """Each agent's cell at `step`, and the cells of its path no other agent's path or
    disc covers (nor the human's mark)."""
    paths, here = [], []
    for agent in log["agents"]:
        path, _ = at_step(agent["events"], agent["start"], step)
        paths.append(path)
        here.append(path[-1])
    taken = set(here) | human_cells(world)
    own = []
    for k, path in enumerate(paths):
        others = {cell for j, other in enumerate(paths) if j != k for cell in other}
        own.append(sorted(set(path) - others - taken))
    return here, own


def a_team_operation(server) -> tuple[dict, dict]:
    """The first seed whose 4 agents are apart at STEP and each has a cell of its own on its path."""
    for seed in range(30):
        body = {
            "template": "EASY",
            "seed": seed,
            "controller": "random",
            "max_actions": 40,
            "team": {"agents": AGENTS, "communication": "range:3"},
            "save": "team-replay",
            "force": True,
        }
        reply = httpx.post(server.url + "/api/operations/run", json=body, timeout=60)
        assert reply.status_code == 200, reply.text
        run = reply.json()
        log = run["log"]
        world = World.from_dict(log["world"])
        if min(len(a["events"]) for a in log["agents"]) <= STEP:
            continue
        _, own = plan(log, world, STEP)
        if all(own):
            return run, log
    raise AssertionError("no seed gives four agents each a cell of its own")


def test_a_team_replay_marks_each_agent_and_its_path_in_its_colour(server, page):
    run, log = a_team_operation(server)
    world = World.from_dict(log["world"])
    colours = [agent_colour(k) for k in range(AGENTS)]
    assert len(set(colours)) == AGENTS and len({agent_colour(k) for k in range(64)}) == 64

    page.goto(server.url + "/#/operation/team-replay")
    wait_drawn(page)
    wait_drawn(page, "internal-map")
    assert page.inner_text("#event-index") == f"0 of {run['summary']['steps'] - 1}"
    legend = page.eval_on_selector_all("#team-agents tbody tr", "rows => rows.map(r => r.dataset.colour)")
    assert [tuple(int(c[i : i + 2], 16) for i in (1, 3, 5)) for c in legend] == colours

    for _ in range(STEP):
        page.click("#event-forward-1")
    next_frame(page)
    assert page.inner_text("#event-index").startswith(f"{STEP} of")
    here, own = plan(log, world, STEP)

    # each agent's disc at its cell, in its colour, on the true world and on the team's map
    for view in ("display", "internal-map"):
        drawn = cell_pixels(page, here, view)
        assert [close(rgb, colour, 3) for rgb, colour in zip(drawn, colours)] == [True] * AGENTS, (view, drawn, colours)
    # its path in its colour on the cells only it visited
    for k, cells in enumerate(own):
        drawn = cell_pixels(page, cells)
        assert all(close(rgb, colours[k], 3) for rgb in drawn), (k, cells, drawn, colours[k])
    shot(page, "team-replay")

    # the legend: each agent's cell, health, energy and actions at this step
    rows = page.eval_on_selector_all(
        "#team-agents tbody tr",
        "rows => rows.map(r => Object.fromEntries([...r.querySelectorAll('td[data-field]')]"
        ".map(td => [td.dataset.field, td.textContent])))",
    )
    for k, (row, agent) in enumerate(zip(rows, log["agents"])):
        _, event = at_step(agent["events"], agent["start"], STEP)
        assert row["cell"] == f"({event['row']}, {event['col']})", (k, row)
        assert float(row["health"]) == pytest.approx(event["state"]["health"] + event["healthChange"], abs=0.01)
        assert float(row["energy"]) == pytest.approx(event["state"]["energyLevel"] + event["energyChange"], abs=0.01)
        assert row["actions"] == str(STEP + 1)

    # the team's map: the cells some agent knew by this step
    first = np.asarray(run["knowledge"]["first_known"]["Elevation"])
    known = int(((first >= 0) & (first <= STEP)).sum())
    assert page.get_attribute("#internal-map", "data-known-cells") == str(known)
    assert page.get_attribute("#internal-map", "data-element") == "Elevation"

    # a step back: the discs move back to the cells of the step before
    page.click("#event-back-1")
    next_frame(page)
    before, _ = plan(log, world, STEP - 1)
    drawn = cell_pixels(page, before)
    assert [close(rgb, colour, 3) for rgb, colour in zip(drawn, colours)] == [True] * AGENTS, drawn
    assert page.errors == []
