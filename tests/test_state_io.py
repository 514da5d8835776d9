"""Agent states and whole operations survive the log format and repeat exactly."""

from __future__ import annotations

import json

from scoutsim.agent import AgentState, default_agent
from scoutsim.controllers import make_controller
from scoutsim.sim import Simulation, get_goal, run_operation
from scoutsim.world import build_world, load_builtin_template


def test_state_dict_round_trips_through_json():
    world = build_world(load_builtin_template("HARD"), 4)
    sim = Simulation(world, default_agent(), get_goal("find-human"), seed=4)
    result = run_operation(sim, make_controller("random"))
    for event in result.events[:: max(1, len(result.events) // 10)]:
        original = event.state.to_dict()
        restored = AgentState.from_dict(json.loads(json.dumps(original))).to_dict()
        assert restored == original


def test_rerunning_one_simulation_repeats_its_log():
    world = build_world(load_builtin_template("MEDIUM"), 2)
    sim = Simulation(world, default_agent(), get_goal("map-water"), seed=9)
    first = json.dumps(run_operation(sim, make_controller("random")).to_log())
    second = json.dumps(run_operation(sim, make_controller("random")).to_log())
    assert first == second


def test_different_operation_seeds_give_different_operations():
    world = build_world(load_builtin_template("MEDIUM"), 2)
    logs = {
        json.dumps(
            run_operation(
                Simulation(world, default_agent(), get_goal("map-water"), seed=s), make_controller("random")
            ).to_log()
        )
        for s in range(5)
    }
    assert len(logs) == 5
