"""The compiled SCOUt kernel returns what the plain per-SAR formulas return."""

from __future__ import annotations

import numpy as np
import pytest

from scoutsim.agent.state import AgentState
from scoutsim.controllers.scout import PreparedMemory, ScoutController, ScoutWeights
from scoutsim.controllers.scout.memory import Memory
from tests.scout_reference import reference_decision

ELEMENTS = ["Elevation", "Water Depth", "Temperature", "Decibel"]
SENSOR_OF = {"Elevation": "elevation", "Water Depth": "water", "Temperature": "temperature", "Decibel": "decibel"}
MOVES = ["north", "south", "west", "east"]


def random_state(rng, elements, unknown_share=0.3):
    e = len(elements)

    def differentials():
        values = rng.normal(0.0, 5.0, size=(e, 4))
        values[rng.random((e, 4)) < unknown_share] = np.nan
        return values

    immediate = differentials()
    neighbour_values = np.where(np.isnan(immediate), np.nan, 1.0)
    return AgentState(
        int(rng.integers(0, 10)),
        int(rng.integers(0, 10)),
        float(rng.uniform(0, 100)),
        float(rng.uniform(0, 100)),
        tuple(elements),
        rng.random(e) < 0.5,
        rng.random(e) < 0.5,
        rng.random(e),
        rng.random((e, 4)),
        differentials(),
        immediate,
        neighbour_values,
    )


def random_memory(rng, size, sensor_sets):
    """A memory made of batches from agents with different sensor sets."""
    parts = []
    for i in range(size):
        elements = sensor_sets[i % len(sensor_sets)]
        state = random_state(rng, elements)
        v = len(elements)
        action = int(rng.integers(0, 4 + v))
        row = np.concatenate(
            [
                [state.health, state.energy, float(action), rng.random(), rng.random()],
                np.column_stack(
                    [
                        state.indicator,
                        state.hazard,
                        state.percent_known_in_range,
                        state.immediates_known,
                        state.percent_known,
                        state.average_differential,
                        state.immediate_differential,
                    ]
                ).ravel(),
            ]
        )
        parts.append(Memory.from_rows(list(elements), row[None, :]))
    return Memory.concatenate(parts)


def kernel_decision(memory, state, actions, weights):
    sensors = tuple(SENSOR_OF[e] for e in state.element_types)
    controller = ScoutController(prepared=PreparedMemory(memory), weights=weights, sensors=sensors)
    return controller.evaluate(actions, state)


CASES = [
    ("same sensors", [ELEMENTS], ELEMENTS),
    ("memory with fewer sensors", [ELEMENTS[:2], ELEMENTS[1:]], ELEMENTS),
    ("current with fewer sensors", [ELEMENTS], ["Elevation", "Decibel"]),
    ("element unseen by memory", [["Elevation", "Temperature"]], ["Elevation", "Water Depth"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("seed", range(6))
def test_kernel_matches_reference(case, seed):
    _, sensor_sets, current = case
    rng = np.random.default_rng(seed)
    memory = random_memory(rng, 150, sensor_sets)
    weights = ScoutWeights(
        similarity_threshold=float(rng.uniform(0.3, 0.9)), minimum_similar_states=float(rng.integers(0, 15))
    )
    actions = tuple(MOVES + [f"scan:{SENSOR_OF[e]}" for e in current])
    sensor_elements = {SENSOR_OF[e]: e for e in current}
    for _ in range(5):
        state = random_state(rng, current)
        comparison, prediction = kernel_decision(memory, state, actions, weights)
        expected, qualifying = reference_decision(memory, state, actions, sensor_elements, weights)
        assert sorted(qualifying) == comparison.index.tolist()
        for index, difference in zip(comparison.index, comparison.difference):
            assert difference == pytest.approx(qualifying[int(index)][0], abs=1e-9)
        for i, action in enumerate(actions):
            n, short, long, confidence, score = expected[action]
            assert prediction.count[i] == n
            assert prediction.short[i] == pytest.approx(short, abs=1e-9)
            assert prediction.long[i] == pytest.approx(long, abs=1e-9)
            assert prediction.confidence[i] == pytest.approx(confidence, abs=1e-9)
            assert prediction.score[i] == pytest.approx(score, abs=1e-9)


def test_reference_cases_are_not_trivial():
    """The randomized cases exercise qualifying SARs, rotations and unknown values."""
    rng = np.random.default_rng(1)
    memory = random_memory(rng, 300, [ELEMENTS])
    weights = ScoutWeights(similarity_threshold=0.8)
    state = random_state(rng, ELEMENTS)
    comparison, prediction = kernel_decision(memory, state, tuple(MOVES), weights)
    assert comparison.index.size > 10
    assert set(comparison.orientation[comparison.orientation >= 0].tolist()) >= {1, 2, 3}
    assert np.isnan(memory.average).any()
    assert (prediction.count > 0).any()


def test_moves_are_rotated_by_the_best_orientation():
    """Figure 4.4: a SAR whose quadrants match ours turned 180 degrees and that moved
    east votes for moving west."""
    rng = np.random.default_rng(3)
    state = random_state(rng, ["Decibel"], unknown_share=0.0)
    turned = AgentState(
        state.row,
        state.col,
        state.health,
        state.energy,
        state.element_types,
        state.indicator,
        state.hazard,
        state.percent_known_in_range,
        state.percent_known[:, [1, 0, 3, 2]],
        state.average_differential[:, [1, 0, 3, 2]],
        state.immediate_differential[:, [1, 0, 3, 2]],
        state.immediate_values[:, [1, 0, 3, 2]],
    )
    other = random_state(rng, ["Decibel"], unknown_share=0.0)
    rows = []
    for s, action in ((turned, 3), (other, 0)):
        rows.append(
            np.concatenate(
                [
                    [s.health, s.energy, float(action), 0.9, 0.8],
                    np.column_stack(
                        [
                            s.indicator,
                            s.hazard,
                            s.percent_known_in_range,
                            s.immediates_known,
                            s.percent_known,
                            s.average_differential,
                            s.immediate_differential,
                        ]
                    ).ravel(),
                ]
            )
        )
    memory = Memory.from_rows(["Decibel"], np.array(rows))
    comparison, prediction = kernel_decision(memory, state, tuple(MOVES), ScoutWeights(similarity_threshold=0.05))
    assert comparison.index.tolist() == [0]
    assert comparison.orientation.tolist() == [2]
    assert comparison.difference[0] == pytest.approx(0.0, abs=1e-12)
    assert prediction.count.tolist() == [0, 0, 1, 0]  # west


def test_repetition_penalty_compounds_per_earlier_choice_at_the_same_cell():
    rng = np.random.default_rng(11)
    memory = random_memory(rng, 200, [ELEMENTS])
    weights = ScoutWeights(similarity_threshold=0.9, repetition_penalty=0.25)
    state = random_state(rng, ELEMENTS)
    actions = tuple(MOVES + [f"scan:{SENSOR_OF[e]}" for e in ELEMENTS])
    controller = ScoutController(prepared=PreparedMemory(memory), weights=weights, sensors=tuple(SENSOR_OF.values()))
    controller.setup(10, 10, np.random.default_rng(0))
    _, prediction = controller.evaluate(actions, state)
    raw = prediction.score
    first = controller.select_action(actions, state)
    assert first == actions[int(np.argmax(raw))]
    controller.select_action(actions, state)
    penalized = controller.penalized(prediction, state)
    assert sum(controller._history.values()) == 2
    for i, action in enumerate(actions):
        times = controller._history.get((state.row, state.col, action), 0)
        assert penalized[i] == pytest.approx(raw[i] * 0.75**times)
    moved = AgentState(
        state.row + 1,
        state.col,
        state.health,
        state.energy,
        state.element_types,
        state.indicator,
        state.hazard,
        state.percent_known_in_range,
        state.percent_known,
        state.average_differential,
        state.immediate_differential,
        state.immediate_values,
    )
    assert np.array_equal(controller.penalized(prediction, moved), raw)  # another cell: no penalty
    controller.setup(10, 10, np.random.default_rng(0))
    assert np.array_equal(controller.penalized(prediction, state), raw)  # a new operation forgets


def _sonar_operation(seed=5):
    from scoutsim.agent import Sensor, default_agent, resolve_sensors
    from scoutsim.sim import Simulation, get_goal
    from scoutsim.world import build_world, load_builtin_template

    sonar = Sensor(name="sonar", element_type="Water Depth", range=2.0, energy_expense=1.0, hazard=True)
    sensors = [sonar if s.name == "water" else s for s in resolve_sensors("elevation,water,temperature,decibel")]
    world = build_world(load_builtin_template("EASY"), seed)
    return Simulation(world, default_agent(sensors), get_goal("map-water"), seed=seed), tuple(s.name for s in sensors)


def test_training_with_a_sensor_only_the_agent_spec_knows_stores_its_scans():
    from scoutsim.sim import run_operation

    sim, names = _sonar_operation()
    controller = ScoutController(Memory.empty(), sensors=names, training=True)
    result = run_operation(sim, controller)
    scans = [e.action for e in result.events if e.action == "scan:sonar"]
    assert scans
    memory = controller.memory
    water = 4 + memory.elements.index("Water Depth")
    assert memory.size > 0 and (memory.action >= 0).all() and water in memory.action.tolist()


def test_training_without_the_sensors_names_refuses_a_sensor_no_registry_knows():
    from scoutsim.errors import ScoutError
    from scoutsim.sim import run_operation

    sim, _ = _sonar_operation()
    with pytest.raises(ScoutError, match="build the scout controller with its sensors' names"):
        run_operation(sim, ScoutController(Memory.empty(), training=True))
