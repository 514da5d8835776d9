"""The learned reward network (thesis 6.1.2): training, the fixed-size encoding under a
changed sensor set, the numpy forward pass, saving and online learning."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scoutsim.agent import AgentState, default_agent, resolve_sensors
from scoutsim.controllers import make_controller
from scoutsim.controllers.scout.ann import FEATURE_NAMES, RewardNetwork, RewardNetworkConfig
from scoutsim.controllers.scout.memory import Memory, encode_sars
from scoutsim.errors import Invalid, ScoutError
from scoutsim.sim import Simulation, get_goal, run_operation
from scoutsim.world import build_world, load_builtin_template

FOUR = "elevation,water,temperature,decibel"
THREE = "elevation,water,temperature"
TRAIN_SEEDS = range(6)
HELD_OUT_SEEDS = range(100, 112)
TRAINING_LOSS_BOUND = 0.3
"""fit's loss (MSE on standardized targets, averaged over short and long) on the six
training operations; measured 0.158."""


def operations(seeds, sensors: str = FOUR, template: str = "EASY"):
    """(SARs, sensor names) of random-controller operations, goals alternating as in benchmarks/decision.py."""
    agent = default_agent(resolve_sensors(sensors))
    names = tuple(s.name for s in agent.sensors)
    world_template = load_builtin_template(template)
    out = []
    for seed in seeds:
        goal = get_goal("find-human" if seed % 2 == 0 else "map-water")
        sim = Simulation(build_world(world_template, seed), agent, goal, seed=seed)
        out.append((run_operation(sim, make_controller("random")).state_action_rewards(), names))
    return out


def memory_of(ops) -> Memory:
    return Memory.concatenate([encode_sars(sars, names) for sars, names in ops])


def targets(memory: Memory) -> np.ndarray:
    return np.column_stack([memory.short, memory.long])


@pytest.fixture(scope="module")
def train() -> Memory:
    return memory_of(operations(TRAIN_SEEDS))


@pytest.fixture(scope="module")
def held_out() -> Memory:
    return memory_of(operations(HELD_OUT_SEEDS))


@pytest.fixture(scope="module")
def trained(train) -> tuple[RewardNetwork, float]:
    network = RewardNetwork()
    return network, network.fit(train)


def test_training_fits_and_beats_the_mean_on_held_out_operations(train, held_out, trained):
    network, loss = trained
    assert network.fitted and network.config.seed == 0
    assert loss < TRAINING_LOSS_BOUND
    y = targets(train)
    train_mse = ((network.predict_features(network.encode_memory(train)) - y) ** 2).mean(axis=0)
    assert (train_mse <= 0.5 * y.var(axis=0)).all()  # measured 0.27 and 0.05 of the variance
    assert loss == pytest.approx(float((train_mse / network.y_sd**2).mean()))
    z = targets(held_out)
    held_out_mse = ((network.predict_features(network.encode_memory(held_out)) - z) ** 2).mean(axis=0)
    mean_mse = ((z - y.mean(axis=0)) ** 2).mean(axis=0)
    ratio = held_out_mse / mean_mse  # measured 0.90 (short) and 0.70 (long)
    assert (ratio < 1.0).all()
    assert ratio.mean() < 0.9


def test_encode_memory_equals_encode_state_row_by_row():
    four, three = operations([3], FOUR)[0], operations([4], THREE)[0]
    for sars, names in (four, three):
        rows = RewardNetwork.encode_memory(encode_sars(sars, names))
        states = np.vstack([RewardNetwork.encode_state(s.state, [s.action], names) for s in sars])
        assert rows.shape == (len(sars), len(FEATURE_NAMES))
        assert np.isfinite(rows).all()
        assert np.array_equal(rows, states)
    # a memory of both sensor sets (a wider vocabulary, absent elements) encodes each SAR the same
    mixed = RewardNetwork.encode_memory(memory_of([three, four]))
    alone = [RewardNetwork.encode_memory(encode_sars(sars, names)) for sars, names in (three, four)]
    assert np.array_equal(mixed, np.vstack(alone))


def reordered(state: AgentState, order: list[int]) -> AgentState:
    """`state` with its elements in `order` (a permutation, or fewer: a sensor removed)."""
    return AgentState(
        state.row,
        state.col,
        state.health,
        state.energy,
        tuple(state.element_types[i] for i in order),
        state.indicator[order],
        state.hazard[order],
        state.percent_known_in_range[order],
        state.percent_known[order],
        state.average_differential[order],
        state.immediate_differential[order],
        state.immediate_values[order],
    )


def test_a_changed_sensor_set_keeps_the_input_size_and_sensor_order_does_not_matter(trained, train):
    network, _ = trained
    sars, names = operations([7], THREE)[0]
    assert len(names) == 3
    for sar in sars[::10]:
        actions = ("north", "south", "west", "east") + tuple(f"scan:{n}" for n in names)
        short, long = network.predict(sar.state, actions, names)
        assert short.shape == long.shape == (len(actions),)
        assert np.isfinite(short).all() and np.isfinite(long).all()
    sars, names = operations([8], FOUR)[0]
    order = [2, 0, 3, 1]
    actions = ("north", "east", "scan:decibel", "scan:elevation", "scan:water")
    for sar in sars[::7]:
        state = sar.state
        assert state.immediate_values is not None
        before = network.encode_state(state, actions, names)
        after = network.encode_state(reordered(state, order), actions, [names[i] for i in order])
        assert np.array_equal(before, after)
        short, long = network.predict(
            reordered(state, [0, 1, 2]), ("north", "east", "scan:elevation", "scan:water"), names[:3]
        )
        assert short.shape == (4,) and np.isfinite(short).all() and np.isfinite(long).all()  # decibel removed
    # a network trained on both sensor sets at once
    both = RewardNetwork(RewardNetworkConfig(epochs=5)).fit(memory_of(operations([7], THREE) + operations([8])))
    assert np.isfinite(both)


def test_numpy_forward_equals_mlp_regressor_predict(trained, held_out):
    network, _ = trained
    X = network.encode_memory(held_out)
    Z = network.standardize(X)
    np.testing.assert_allclose(network.forward(Z), network.model.predict(Z), rtol=0, atol=1e-9)
    expected = np.clip(network.model.predict(Z) * network.y_sd + network.y_mean, network.y_min, network.y_max)
    np.testing.assert_allclose(network.predict_features(X), expected, rtol=0, atol=1e-9)


def test_saved_parameters_round_trip_exactly_and_training_is_deterministic(trained, train, held_out):
    network, loss = trained
    X = network.encode_memory(held_out)
    loaded = RewardNetwork.from_dict(json.loads(json.dumps(network.to_dict())))
    assert loaded.fitted and loaded.config == network.config
    assert np.array_equal(loaded.predict_features(X), network.predict_features(X))
    again = RewardNetwork()
    assert again.fit(train) == loss
    for (w, b), (w2, b2) in zip(network.layers, again.layers):
        assert np.array_equal(w, w2) and np.array_equal(b, b2)
    other = RewardNetwork(RewardNetworkConfig(seed=1, epochs=5))
    other.fit(train)
    assert not np.array_equal(other.layers[0][0], network.layers[0][0])
    assert RewardNetwork.from_dict(RewardNetwork().to_dict()).fitted is False
    with pytest.raises(Invalid):
        RewardNetwork.from_dict({**network.to_dict(), "coefs": network.to_dict()["coefs"][:-1]})
    with pytest.raises(Invalid):
        RewardNetwork.from_dict({"format": "something else"})


def test_an_empty_memory_or_untrained_network_is_refused():
    with pytest.raises(ScoutError, match="no SARs to train the network on"):
        RewardNetwork().fit(Memory.empty())
    sars, names = operations([1])[0]
    with pytest.raises(ScoutError, match="not trained"):
        RewardNetwork().predict(sars[0].state, ["north"], names)
    with pytest.raises(Invalid):
        RewardNetwork.encode_state(sars[0].state, ["scan:sonar"], names)


def test_partial_fit_lowers_the_loss_on_the_new_sars(trained, held_out):
    network, _ = trained
    config = network.config.model_copy(update={"online": True, "online_epochs": 5})
    online = RewardNetwork.from_dict({**network.to_dict(), "config": config.model_dump(mode="json")})
    before = online.loss(held_out)
    after = online.observe(held_out)
    assert after is not None and after < before
    assert online.loss(held_out) == after
    # the same update of another copy gives the same weights
    copy = RewardNetwork.from_dict({**network.to_dict(), "config": config.model_dump(mode="json")})
    copy.partial_fit(held_out)
    assert all(np.array_equal(w, w2) for (w, _), (w2, _) in zip(online.layers, copy.layers))
    assert RewardNetwork(network.config).observe(held_out) is None  # not online: nothing learned
    fresh = RewardNetwork(RewardNetworkConfig(online_epochs=3))
    assert np.isfinite(fresh.partial_fit(held_out)) and fresh.fitted  # an untrained network starts here
