"""Behaviour rules (thesis 6.1.1): each removes exactly the actions it names, never
empties the set, and works in front of every controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scoutsim.agent.body import AgentSpec, Mobility, default_agent
from scoutsim.agent.state import AgentState
from scoutsim.compose import AgentConfig, controller_context, simulation
from scoutsim.controllers.base import make_controller
from scoutsim.controllers.behaviour import BEHAVIOURS, BehaviourLayer, Body, allowed, parse_behaviours
from scoutsim.errors import Invalid
from scoutsim.sim.operation import run_operation
from scoutsim.world import build_world, load_builtin_template

ELEMENTS = ("Elevation", "Water Depth", "Temperature", "Decibel")
MOVES = ("north", "south", "west", "east")
SCANS = ("scan:elevation", "scan:water", "scan:temperature", "scan:decibel")
ALL = MOVES + SCANS
NAN = math.nan
SCALE = 10.0


def state(
    *,
    health: float = 100.0,
    neighbours: dict[str, list[float]] | None = None,
    rise: list[float] | None = None,
    in_range: list[float] | None = None,
    known: np.ndarray | None = None,
) -> AgentState:
    """A state of the four default sensors; `neighbours` maps an element to the known
    values of the N, S, W, E side neighbours (NaN unknown); `rise` the elevation
    differentials to them."""
    values = np.full((4, 4), NAN)
    for element, row in (neighbours or {}).items():
        values[ELEMENTS.index(element)] = row
    differential = np.full((4, 4), NAN)
    if rise is not None:
        differential[0] = rise
    return AgentState(
        3,
        3,
        health,
        100.0,
        ELEMENTS,
        np.array([False, False, True, True]),
        np.array([True, True, False, False]),
        np.array(in_range if in_range is not None else [0.5] * 4),
        known if known is not None else np.full((4, 4), 0.5),
        np.full((4, 4), NAN),
        differential,
        values,
    )


BODY = Body(default_agent(), SCALE)


def removed(name: str, s: AgentState, actions=ALL, body: Body = BODY) -> set[str]:
    return set(actions) - set(allowed(actions, s, body, [name]))


def test_no_lethal_water_removes_moves_into_water_deep_enough_to_kill():
    # durability: 200 health per foot beyond 0.25 ft; 0.75 ft takes 100, 0.5 ft takes 50
    s = state(neighbours={"Water Depth": [0.75, 0.5, 0.2, NAN]})
    assert removed("no-lethal-water", s) == {"north"}
    assert removed("no-lethal-water", state(health=40.0, neighbours={"Water Depth": [0.75, 0.5, 0.2, NAN]})) == {
        "north",
        "south",
    }


def test_no_harmful_cell_removes_every_damaging_known_neighbour():
    s = state(neighbours={"Water Depth": [0.75, 0.5, 0.2, 0.0], "Temperature": [70.0, 70.0, 70.0, 200.0]})
    assert removed("no-harmful-cell", s) == {"north", "south", "east"}  # east: 200 °F is beyond 150 °F


def test_no_deep_drop_removes_drops_beyond_the_fall_threshold():
    s = state(rise=[-15.0, -5.0, 15.0, NAN])  # slopes -1.5, -0.5, +1.5 at 10 ft a cell
    assert removed("no-deep-drop", s) == {"north"}
    immune = Body(AgentSpec(mobility=Mobility(movement_damage_resistance=1.0)), SCALE)
    assert removed("no-deep-drop", s, body=immune) == set()  # a fall that cannot hurt is allowed


def test_no_steep_climb_removes_rises_the_agent_cannot_climb():
    assert removed("no-steep-climb", state(rise=[-15.0, -5.0, 15.0, NAN])) == {"west"}


def test_no_known_scan_removes_scans_whose_disc_is_known():
    s = state(in_range=[1.0, 0.5, 1.0, 0.0])
    assert removed("no-known-scan", s) == {"scan:elevation", "scan:temperature"}


def test_no_mapped_quadrant_removes_moves_into_fully_known_quadrants():
    known = np.full((4, 4), 0.5)
    known[:, 0] = 1.0  # north known by every sensor
    known[:3, 3] = 1.0  # east known by three of four
    assert removed("no-mapped-quadrant", state(known=known)) == {"north"}


def test_a_rule_never_takes_the_last_action():
    s = state(neighbours={"Water Depth": [1.0, 1.0, 1.0, 1.0]})
    assert allowed(MOVES, s, BODY, ["no-lethal-water"]) == MOVES  # nothing else to do: the rule is skipped
    assert allowed(ALL, s, BODY, ["no-lethal-water"]) == SCANS


def test_rules_apply_in_order_to_what_the_earlier_left():
    s = state(neighbours={"Water Depth": [0.75, 0.5, NAN, NAN]}, rise=[NAN, NAN, 15.0, -15.0])
    kept = allowed(MOVES, s, BODY, ["no-harmful-cell", "no-steep-climb", "no-deep-drop"])
    assert kept == ("east",)  # the last rule would remove east, the only move left, so it is skipped
    assert allowed(ALL, s, BODY, ["no-harmful-cell", "no-steep-climb", "no-deep-drop"]) == SCANS


def test_names_are_checked_and_groups_expand():
    assert parse_behaviours("all") == tuple(BEHAVIOURS)
    assert parse_behaviours("thesis") == ("no-lethal-water", "no-deep-drop", "no-known-scan", "no-mapped-quadrant")
    assert parse_behaviours("none, ") == ()
    with pytest.raises(Invalid, match="unknown behaviour rule 'no-fun'"):
        parse_behaviours("no-known-scan,no-fun")
    with pytest.raises(ValueError, match="unknown behaviour rule"):
        AgentConfig(behaviour="no-fun")


class Spy:
    """A controller that records what it is offered and picks the first action."""

    name = "spy"

    def __init__(self) -> None:
        self.offered: list[tuple[tuple[str, ...], AgentState]] = []

    def setup(self, map_height, map_width, rng) -> None: ...

    def select_action(self, actions, state):
        self.offered.append((tuple(actions), state))
        return actions[-1]

    def shutdown(self, state_action_rewards) -> None: ...


def test_the_layer_offers_only_what_the_rules_allow_over_a_whole_operation():
    config = AgentConfig(goal="find-human")
    world = build_world(load_builtin_template("HARD"), 3)
    sim = simulation(config, world, 5)
    spy = Spy()
    names = parse_behaviours("all")
    layer = BehaviourLayer(spy, names, Body(sim.agent, world.scale))
    result = run_operation(sim, layer)
    assert spy.offered and len(spy.offered) == len(result.events)
    for (offered, s), event in zip(spy.offered, result.events):
        assert offered == allowed(event_actions(sim, event), s, layer.body, names)
    assert layer.removed > 0  # the rules acted in this operation


def event_actions(sim, event) -> tuple[str, ...]:
    """The valid actions at an event's cell with full energy (the test's operations
    never run short of energy for a scan)."""
    index = event.state.row * sim.world.width + event.state.col
    names, options, _ = sim._at(index)[5:]
    return tuple(a for a, cost in options if cost <= event.state.energy)


def known_scans(spec: str, config: AgentConfig, world) -> tuple[int, bool]:
    """Scans of an already known disc over four operations, and whether the
    controller ran behind a behaviour layer."""
    count, layered = 0, False
    for seed in range(4):
        sim = simulation(config, world, seed)
        controller = make_controller(spec, controller_context(config, world))
        layered = isinstance(controller, BehaviourLayer)
        for event in run_operation(sim, controller).events:
            if event.action.startswith("scan:"):
                row = sim.sensor_names.index(event.action[5:])
                count += bool(event.state.percent_known_in_range[row] >= 1.0)
    return count, layered


@pytest.mark.parametrize("spec", ["random", "heuristic-fh", "heuristic-mw"])
def test_every_controller_runs_behind_the_rules_of_its_context(spec):
    """Random and the heuristics behind `no-known-scan` never scan a disc they know."""
    world = build_world(load_builtin_template("EASY"), 11)
    count, layered = known_scans(spec, AgentConfig(goal="find-human", behaviour="no-known-scan"), world)
    assert layered and count == 0
    count, layered = known_scans(spec, AgentConfig(goal="find-human"), world)
    assert not layered
    if spec == "random":
        assert count > 0  # without the rule, Random does scan known discs
