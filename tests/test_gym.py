"""The Gymnasium environment over the Simulation, and the policy adapters."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env

import scoutsim.gym  # noqa: F401  (registers the ids)
from scoutsim.agent import default_agent, resolve_sensors
from scoutsim.controllers import ControllerContext, make_controller
from scoutsim.controllers.policy import ControllerAgent, ObservationPolicyController
from scoutsim.gym import ENV_IDS, ActionMaskObservation, ScoutEnv
from scoutsim.sim import Simulation, get_goal, run_operation
from scoutsim.sim.observation import ACTIONS, OBSERVATION_SIZE, SLOT_SIZE, action_mask, encode
from scoutsim.world import build_world, load_builtin_template


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_passes_for_every_registered_id(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=False)
    assert env.observation_space.shape == (OBSERVATION_SIZE,)
    assert env.action_space.n == 8


def test_mask_wrapper_passes_check_env_and_carries_the_mask():
    env = ActionMaskObservation(ScoutEnv("MEDIUM", "map-water"))
    check_env(env)
    observation, info = env.reset(seed=3)
    assert (observation["action_mask"] == info["action_mask"]).all()


def test_reset_with_a_seed_is_reproducible():
    def episode(seed):
        env = ScoutEnv("HARD", "find-human")
        observations, rewards = [], []
        observation, _ = env.reset(seed=seed)
        observations.append(observation)
        rng = np.random.default_rng(0)
        for _ in range(40):
            mask = env.action_masks()
            observation, reward, terminated, truncated, _ = env.step(int(rng.choice(np.flatnonzero(mask))))
            observations.append(observation)
            rewards.append(reward)
            if terminated or truncated:
                break
        return np.array(observations), rewards

    a, b, c = episode(5), episode(5), episode(6)
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    assert not np.array_equal(a[0][0], c[0][0]) or a[1] != c[1]


def test_observation_layout_matches_the_state_and_missing_sensors_are_zero():
    env = ScoutEnv("EASY", "find-human", sensors="elevation,decibel")
    observation, _ = env.reset(seed=1)
    env.step(ACTIONS.index("scan:decibel"))
    observation, *_ = env.step(ACTIONS.index("scan:elevation"))
    state = env.sim.state()
    assert observation[0] == pytest.approx(state.health / 100) and observation[1] == pytest.approx(state.energy / 100)
    water = observation[2 + SLOT_SIZE : 2 + 2 * SLOT_SIZE]
    assert not water.any()
    decibel = observation[2 + 3 * SLOT_SIZE : 2 + 4 * SLOT_SIZE]
    e = state.element_types.index("Decibel")
    assert decibel[0] == 1 and decibel[1] == 1 and decibel[2] == 0  # present, indicator for FH, not a hazard
    assert decibel[3] == pytest.approx(state.percent_known_in_range[e])
    north = decibel[5:10]
    assert north[0] == pytest.approx(state.percent_known[e, 0])
    average = state.average_differential[e, 0]
    assert north[1] == (0 if np.isnan(average) else 1)
    if not np.isnan(average):
        assert north[2] == pytest.approx(average / 10.0)


def test_mask_and_invalid_actions():
    env = ScoutEnv("EASY", "find-human", sensors="elevation", invalid_action_reward=-0.5)
    _, info = env.reset(seed=2)
    assert info["action_mask"][ACTIONS.index("scan:water")] == 0
    assert info["action_mask"][ACTIONS.index("scan:elevation")] == 1
    assert (info["action_mask"] == action_mask(env.sim.valid_actions())).all()
    before = env.sim.state().energy
    observation, reward, terminated, truncated, info = env.step(ACTIONS.index("scan:water"))
    assert reward == -0.5 and info["invalid_action"] and env.sim.state().energy == before
    assert len(env.sim.events) == 0


def test_rewards_are_short_term_plus_long_term_at_the_end():
    template = load_builtin_template("MEDIUM")
    env = ScoutEnv("MEDIUM", "find-human", max_steps=10_000)
    _, info = env.reset(options={"world_seed": 9, "seed": 4})
    agent = ControllerAgent(make_controller("heuristic-fh"))
    total, terminated = 0.0, False
    while not terminated:
        _, reward, terminated, truncated, info = env.step(agent.act(env))
        total += reward
    sim = Simulation(build_world(template, 9), default_agent(), get_goal("find-human"), seed=4)
    result = run_operation(sim, make_controller("heuristic-fh"))
    expected = sum(e.short_term_reward for e in result.events) + result.end.long_term_reward
    assert total == pytest.approx(expected)
    assert [e.action for e in env.sim.events] == [e.action for e in result.events]
    assert info["end_reason"] == result.end.reason


def test_truncation_at_the_step_cap():
    env = ScoutEnv("HARD", "map-water", max_steps=3)
    env.reset(seed=0)
    results = [env.step(ACTIONS.index("scan:decibel")) for _ in range(3)]
    assert [r[3] for r in results] == [False, False, True]
    assert not any(r[2] for r in results)


@pytest.mark.parametrize("vector", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
def test_vector_envs_run_with_autoreset(vector):
    envs = vector([lambda: gym.make("SCOUt/FindHuman-EASY-v0", max_steps=30) for _ in range(3)])
    try:
        observations, infos = envs.reset(seed=[1, 2, 3])
        assert observations.shape == (3, OBSERVATION_SIZE)
        rng = np.random.default_rng(0)
        finished = 0
        for _ in range(80):
            masks = infos["action_mask"]
            # a finished sub-env reports an empty mask; its next action is ignored by the autoreset
            actions = [int(rng.choice(np.flatnonzero(m))) if m.any() else 0 for m in masks]
            observations, rewards, terminated, truncated, infos = envs.step(actions)
            finished += int(np.sum(terminated | truncated))
        assert finished >= 3
        assert np.isfinite(observations).all()
    finally:
        envs.close()


def test_render_modes():
    env = ScoutEnv("EASY", "find-human", render_mode="ansi")
    env.reset(seed=1)
    text = env.render()
    assert "A" in text and "H" in text and "health 100.0" in text
    env = ScoutEnv("HARD", "find-human", render_mode="rgb_array")
    env.reset(seed=1)
    image = env.render()
    assert image.shape == (12 * 12, 12 * 12, 3) and image.dtype == np.uint8
    r, c = env.sim.row_col
    assert tuple(image[r * 12 + 6, c * 12 + 6]) == (220, 20, 20)
    with pytest.raises(Exception, match="render_mode"):
        ScoutEnv(render_mode="human")


def test_observation_policies_run_as_controllers_on_identical_operations():
    world = build_world(load_builtin_template("EASY"), 3)
    scan_only = make_controller("policy:tests.policies:always_scan_decibel")
    result = run_operation(Simulation(world, default_agent(), get_goal("find-human"), seed=3), scan_only)
    assert {e.action for e in result.events} == {"scan:decibel"}
    fallback = make_controller("policy:tests.policies:always_scan_decibel")
    agent = default_agent(resolve_sensors("elevation,water"))
    sim = Simulation(world, agent, get_goal("find-human"), seed=3)
    sim.reset()
    first_valid = next(a for a in ACTIONS if a in sim.valid_actions())
    result = run_operation(sim, fallback)
    # without a decibel sensor every choice is invalid and replaced by the first valid action
    assert result.events[0].action == first_valid
    assert "scan:decibel" not in {e.action for e in result.events}
    assert fallback.invalid_choices == len(result.events)


def test_encoding_is_the_same_in_env_and_adapter():
    seen = []

    def spy(observation, mask):
        seen.append(observation)
        return int(np.flatnonzero(mask)[0])

    env = ScoutEnv("MEDIUM", "find-human")
    first, _ = env.reset(options={"world_seed": 4, "seed": 8})
    controller = ObservationPolicyController(spy)
    controller.select_action(env.sim.valid_actions(), env.sim.state())
    assert np.array_equal(seen[0], first)
    assert np.array_equal(encode(env.sim.state()), first)


def test_bad_policy_specs_are_clear_errors():
    from scoutsim.errors import ScoutError

    with pytest.raises(ScoutError, match="policy:MODULE:NAME"):
        make_controller("policy", ControllerContext())
    with pytest.raises(ScoutError, match="cannot load policy"):
        make_controller("policy:no.such.module:thing")
    with pytest.raises(ScoutError, match="does not exist"):
        make_controller("sb3:/no/such/policy.zip")


def test_step_reward_offset_and_long_term_weight_shape_the_reward():
    plain = ScoutEnv("EASY", "find-human")
    shaped = ScoutEnv("EASY", "find-human", step_reward_offset=1.0, long_term_weight=10.0)
    for env in (plain, shaped):
        env.reset(options={"world_seed": 2, "seed": 2})
    _, r_plain, *_ = plain.step(ACTIONS.index("scan:decibel"))
    _, r_shaped, *_ = shaped.step(ACTIONS.index("scan:decibel"))
    assert r_shaped == pytest.approx(r_plain - 1.0)


def test_make_with_the_module_prefix_needs_no_import_first():
    """Gymnasium 1.x reads no plugin entry points; `module:id` imports the module."""
    script = (
        "import json, sys, gymnasium as gym\n"
        "assert 'scoutsim' not in sys.modules\n"
        "env = gym.make('scoutsim.gym:SCOUt/FindHuman-EASY-v0')\n"
        "observation, _ = env.reset(seed=7)\n"
        "print(json.dumps([env.spec.id, observation.tolist()]))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    env_id, observation = json.loads(done.stdout)
    expected, _ = gym.make("SCOUt/FindHuman-EASY-v0").reset(seed=7)
    assert env_id == "SCOUt/FindHuman-EASY-v0"
    assert np.array_equal(np.asarray(observation, dtype=expected.dtype), expected)
