"""Replaying an operation log: what the agent knew at every event.

A log keeps the actions and positions, not the internal map at each event (it would
multiply the log's size by the grid's). Because a simulation is pure given its
inputs, re-applying the logged actions in the logged world rebuilds the internal
map exactly. `knowledge` returns, per sensed element, the index of the event whose
scan first revealed each cell (-1: never known), so a viewer can draw the map as it
stood at any event with one comparison. Replaying also checks the log: a log whose
positions the world and actions do not reproduce is refused.

`team_knowledge` does the same for a team log (format version 1 with `"team"`,
`sim/team.py`): it replays every agent's logged actions through a `TeamSimulation`
from the logged starts, step by step, checks each agent's logged positions, and
returns each agent's first-known step per cell and element (its own scans and what
its teammates told it) and the team's merged knowledge, the earliest step at which
any agent knew each cell.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import ValidationError

from scoutsim import defaults
from scoutsim.compose import OperationConfig, TeamConfig, simulation
from scoutsim.compose.team import team_simulation
from scoutsim.errors import Invalid, ScoutError, validation_message
from scoutsim.world.world import World


def _field(log: dict[str, Any], key: str) -> Any:
    if key not in log:
        raise ScoutError(f"operation log has no {key!r}; it cannot be replayed")
    return log[key]


def knowledge(log: dict[str, Any], world: World | None = None) -> dict[str, Any]:
    """First-known event index per cell for every sensed element of `log`.

    The world is `world`, else the log's own `"world"`. Returns
    `{"elements": [...], "first_known": {element: [[int, ...], ...]}, "events": n}`.
    """
    if world is None:
        world = World.from_dict(_field(log, "world"))
    sensors = _field(log, "sensors")
    if not isinstance(sensors, list) or not all(isinstance(s, str) for s in sensors):
        raise ScoutError("operation log: 'sensors' must be a list of sensor names")
    start = _field(log, "start")
    if not (isinstance(start, list) and len(start) == 2 and all(isinstance(v, int) for v in start)):
        raise ScoutError("operation log: 'start' must be [row, col]")
    events = _field(log, "events")
    if not isinstance(events, list):
        raise ScoutError("operation log: 'events' must be a list")
    for key in ("seed", "goal"):
        _field(log, key)
    config = OperationConfig.from_log(log)
    sim = simulation(config, world, config.seed, config.start)
    first = np.full((len(sim.element_types), world.height * world.width), -1, dtype=np.int64)
    first[sim.known_mask().reshape(len(sim.element_types), -1)] = 0
    seen = 0  # the cells each scan revealed, as the simulation recorded them: O(disc) per event
    for number, logged in enumerate(events):
        if sim.done:
            raise ScoutError(f"operation log has events after the operation ended (event {number})")
        if not isinstance(logged, dict) or not isinstance(logged.get("action"), str):
            raise ScoutError(f"operation log: event {number} has no action")
        event = sim.step(logged["action"])
        if (event.row, event.col) != (logged.get("row"), logged.get("col")):
            raise ScoutError(
                f"operation log does not replay in its world: event {number} ends at "
                f"{(event.row, event.col)}, the log says {(logged.get('row'), logged.get('col'))}"
            )
        revealed = sim.revealed()
        for element, cells in revealed[seen:]:
            first[element, cells] = number
        seen = len(revealed)
    grids = first.reshape(len(sim.element_types), world.height, world.width)
    return {
        "elements": list(sim.element_types),
        "first_known": {element: grids[e].tolist() for e, element in enumerate(sim.element_types)},
        "events": len(events),
    }


def is_team_log(log: Any) -> bool:
    """Whether `log` is a team operation's log (`TeamResult.to_log`)."""
    return isinstance(log, dict) and isinstance(log.get("team"), dict) and isinstance(log.get("agents"), list)


def _team_config(log: dict[str, Any]) -> OperationConfig:
    """The team operation a team log records (its world is the log's own)."""
    team = _field(log, "team")
    try:
        return OperationConfig(
            template=log.get("template"),
            world_seed=log.get("world_seed"),
            seed=_field(log, "seed"),
            goal=_field(log, "goal"),
            sensors=_field(log, "sensors"),
            variation=log.get("variation", defaults.VARIATION),
            rules=log.get("rules"),
            energy=log.get("energy", defaults.ENERGY),
            health=log.get("health", defaults.HEALTH),
            team=TeamConfig(
                agents=team.get("agents", 1),
                communication=team.get("communication") or "none",
                budget=team.get("budget"),
            ),
        )
    except (TypeError, ValidationError) as exc:
        text = validation_message(exc) if isinstance(exc, ValidationError) else str(exc)
        raise Invalid(f"team operation log: {text}") from None


def _team_parts(log: dict[str, Any], count: int) -> tuple[list[tuple[int, int]], list[list[dict[str, Any]]]]:
    """The logged starts and each agent's events, checked for shape."""
    starts = _field(log, "starts")
    if not (
        isinstance(starts, list)
        and len(starts) == count
        and all(isinstance(s, list) and len(s) == 2 and all(type(v) is int for v in s) for s in starts)
    ):
        raise ScoutError(f"team operation log: 'starts' must be {count} cells [row, col], one per agent")
    agents = _field(log, "agents")
    if len(agents) != count:
        raise ScoutError(f"team operation log: {len(agents)} agents listed for a team of {count}")
    events = []
    for k, agent in enumerate(agents):
        logged = agent.get("events") if isinstance(agent, dict) else None
        if not isinstance(logged, list):
            raise ScoutError(f"team operation log: agent {k} has no 'events' list")
        events.append(logged)
    return [(s[0], s[1]) for s in starts], events


def team_knowledge(log: dict[str, Any], world: World | None = None) -> dict[str, Any]:
    """Per agent and for the team, the first-known step per cell of every sensed element.

    Replays the team log's actions through a `TeamSimulation` (the logged starts,
    communication and seed) and refuses a log whose positions do not replay. Returns
    `{"elements", "first_known", "events": steps, "agents": [{"agent", "elements",
    "first_known", "events"}, ...]}`: the top level is the team's merged knowledge
    (the earliest step any agent knew a cell), each of `agents` one agent's, where a
    cell a teammate passed on counts from the step it was passed. An agent's event k
    is taken at step k, so its step and event indices are one."""
    if world is None:
        world = World.from_dict(_field(log, "world"))
    config = _team_config(log)
    team = config.team
    assert team is not None
    starts, logged = _team_parts(log, team.agents)
    sim = team_simulation(config.model_copy(update={"max_actions": None}), world, starts)
    cells = world.height * world.width
    firsts = []
    for member in sim.sims:
        first = np.full((len(member.element_types), cells), -1, dtype=np.int64)
        first[member.known_mask().reshape(len(member.element_types), -1)] = 0
        firsts.append(first)
    seen = [len(member.revealed()) for member in sim.sims]
    steps = max((len(events) for events in logged), default=0)
    for step in range(steps):
        if sim.end is not None:
            raise ScoutError(f"team operation log has steps after the operation ended (step {step})")
        actions: list[str | None] = []
        for k, member in enumerate(sim.sims):
            events = logged[k]
            if member.end is not None:
                if len(events) > step:
                    raise ScoutError(f"team operation log: agent {k} acts at step {step} after it was out")
                actions.append(None)
                continue
            if step >= len(events):
                raise ScoutError(f"team operation log: agent {k} is active at step {step} but has no event for it")
            event = events[step]
            if not isinstance(event, dict) or not isinstance(event.get("action"), str):
                raise ScoutError(f"team operation log: agent {k}'s event {step} has no action")
            actions.append(event["action"])
        done = sim.step(actions)
        for k, taken in enumerate(done):
            if taken is None:
                continue
            want = (logged[k][step].get("row"), logged[k][step].get("col"))
            if (taken.row, taken.col) != want:
                raise ScoutError(
                    f"team operation log does not replay in its world: agent {k}'s event {step} ends at "
                    f"{(taken.row, taken.col)}, the log says {want}"
                )
        for k, member in enumerate(sim.sims):
            revealed = member.revealed()
            first = firsts[k]
            for element, flat in revealed[seen[k] :]:
                row = first[element]
                fresh = flat[row[flat] < 0]
                row[fresh] = step
            seen[k] = len(revealed)
    names = list(dict.fromkeys(e for member in sim.sims for e in member.element_types))
    merged = {name: np.full(cells, -1, dtype=np.int64) for name in names}
    per_agent = []
    for k, member in enumerate(sim.sims):
        grids = firsts[k].reshape(len(member.element_types), world.height, world.width)
        for e, name in enumerate(member.element_types):
            known = firsts[k][e]
            target = merged[name]
            better = (known >= 0) & ((target < 0) | (known < target))
            target[better] = known[better]
        per_agent.append(
            {
                "agent": k,
                "elements": list(member.element_types),
                "first_known": {name: grids[e].tolist() for e, name in enumerate(member.element_types)},
                "events": len(logged[k]),
            }
        )
    return {
        "elements": names,
        "first_known": {name: merged[name].reshape(world.height, world.width).tolist() for name in names},
        "events": steps,
        "agents": per_agent,
    }
