"""The heuristic switches of scout-2018 (H1–H3): the 2018 Find Human scores, one
heuristic for both goals, and the two-sensor Map Water agent."""

from __future__ import annotations

import numpy as np
import pytest

from scoutsim.agent.state import AgentState
from scoutsim.compose import OperationConfig, build_operation
from scoutsim.controllers import ControllerContext, HeuristicFH, HeuristicMW, make_controller
from scoutsim.controllers.heuristic2018 import FindHuman2018
from scoutsim.rules import Rules

SENSORS = ("elevation", "water", "temperature", "decibel")
ELEMENTS = ("Elevation", "Water Depth", "Temperature", "Decibel")


def rules(*codes: str) -> Rules:
    return Rules.parse("thesis", [f"{code}=on" for code in codes])


def state(**arrays: np.ndarray) -> AgentState:
    n = len(ELEMENTS)
    nan = np.full((n, 4), np.nan)
    return AgentState(
        3,
        3,
        100.0,
        100.0,
        ELEMENTS,
        np.array([False, False, True, True]),
        np.array([True, True, True, False]),
        arrays.get("in_range", np.zeros(n)),
        arrays.get("known", np.zeros((n, 4))),
        arrays.get("average", nan),
        arrays.get("immediate", nan),
        arrays.get("values", nan),
    )


def test_h1_at_the_start_scans_score_about_1_and_moves_about_0_27():
    controller = FindHuman2018(SENSORS)
    actions = ["north", "south", "west", "east"] + [f"scan:{s}" for s in SENSORS]
    scores = controller.scores(actions, state())
    for move in ("north", "south", "west", "east"):
        assert scores[move] == pytest.approx((0.5 / 2.5 + 2 / 4.5 + 2 / 4.5 + 0.0) / 4)  # 0.272
    assert scores["scan:temperature"] == pytest.approx(1.0)  # indicator and hazard
    assert scores["scan:decibel"] == pytest.approx(5.5 / 6) and scores["scan:water"] == pytest.approx(5.5 / 6)
    assert controller.select_action(actions, state()) == "scan:temperature"


def test_h1_sub_scores_add_their_0_1_terms_unweighted():
    immediate = np.full((4, 4), np.nan)
    average = np.full((4, 4), np.nan)
    known = np.zeros((4, 4))
    immediate[0] = [3.0, 20.0, np.nan, -5.0]  # elevation steps: ok, too steep, unknown, ok
    immediate[1] = [-1.0, 2.0, np.nan, 0.0]  # water, here − there: there deeper, shallower, ?, same
    average[1] = [-1.0, 2.0, np.nan, 0.0]
    immediate[2] = [1.0, -1.0, np.nan, 0.0]  # temperature differentials
    average[2] = [1.0, -1.0, np.nan, 0.0]
    immediate[3] = average[3] = [0.0, 0.0, 0.0, 0.0]
    known[:] = 0.5
    scores = FindHuman2018(SENSORS).scores(
        ["north", "south", "west", "east"], state(immediate=immediate, average=average, known=known)
    )

    def expected(step_ok, water_cone, water_near, temp):
        elevation = (0.5 * 0.5 + step_ok) / 2.5
        temperature = (0.5 + temp + temp) / 4.5
        decibel = (0.5 + 1 + 1) / 4.5
        water = (water_cone + water_near) / 2
        return (elevation + temperature + decibel + water) / 4

    assert scores["north"] == pytest.approx(expected(1, 1, 1, 1))
    assert scores["south"] == pytest.approx(expected(0, 0.25, 0, 0))
    assert scores["west"] == pytest.approx(expected(0, 0, 0, 0.5))
    assert scores["east"] == pytest.approx(expected(1, 1, 1, 1))


def test_h1_ties_go_to_the_last_action_of_the_2018_order_and_repeats_are_halved():
    controller = FindHuman2018(SENSORS)
    controller.setup(9, 9, np.random.default_rng(0))
    moves = ["north", "south", "west", "east"]
    assert controller.select_action(moves, state()) == "east"
    assert controller.select_action(moves, state()) == "south"  # east halved at this cell now
    assert controller.scores(["east"], state())["east"] == pytest.approx(0.5 * 0.27222, abs=1e-4)


def test_h1_and_h2_choose_the_heuristic_by_the_rules():
    fh = ControllerContext("find-human", SENSORS, rules("H1"))
    mw = ControllerContext("map-water", SENSORS, rules("H1", "H2"))
    assert isinstance(make_controller("heuristic-fh", fh), FindHuman2018)
    assert isinstance(make_controller("heuristic", fh), FindHuman2018)
    assert isinstance(make_controller("heuristic", mw), FindHuman2018)
    assert isinstance(make_controller("heuristic-mw", mw), HeuristicMW)  # still there by its own name
    assert isinstance(make_controller("heuristic", ControllerContext("map-water", SENSORS, rules("H2"))), HeuristicFH)
    assert isinstance(make_controller("heuristic", ControllerContext("map-water", SENSORS)), HeuristicMW)


def test_h3_the_map_water_agent_carries_elevation_and_water():
    assert OperationConfig.of(goal="map-water", rules={"H3": "on"}).sensors == ("elevation", "water")
    assert OperationConfig.of(goal="find-human", rules={"H3": "on"}).sensors == SENSORS
    assert OperationConfig.of(goal="map-water", rules={"H3": "on"}, sensors="water,decibel").sensors == (
        "water",
        "decibel",
    )
    op = build_operation(OperationConfig.of(goal="map-water", template="EASY", rules={"H3": "on"}))
    assert op.sim.sensor_names == ("elevation", "water")


def test_a_batch_switching_to_map_water_gives_the_2018_agent_its_two_sensors():
    from scoutsim.compose import AgentConfig
    from scoutsim.compose.config import H3_SENSORS
    from scoutsim.experiments.batch import with_goal
    from scoutsim.rules import Rules

    hybrid = AgentConfig.of(goal="find-human", rules=Rules.parse("scout-2018"))
    assert with_goal(hybrid, "map-water").sensors == H3_SENSORS  # SCOUt-H's Map Water tests
    thesis = AgentConfig.of(goal="find-human")
    assert with_goal(thesis, "map-water").sensors == thesis.sensors
