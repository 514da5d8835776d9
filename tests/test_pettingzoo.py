"""The PettingZoo ParallelEnv over the kernel's TeamSimulation (docs/pettingzoo.md)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from pettingzoo.test import parallel_api_test, parallel_seed_test

from scoutsim.compose import AgentConfig
from scoutsim.errors import Invalid, ScoutError
from scoutsim.gym import ScoutEnv
from scoutsim.pettingzoo import ScoutParallelEnv, parallel_env
from scoutsim.sim.goals import get_goal
from scoutsim.sim.observation import OBSERVATION_SIZE, action_mask, encode
from scoutsim.sim.team import Communication, TeamSimulation
from scoutsim.world import build_world, load_builtin_template


def _masked(rng: np.random.Generator, mask: np.ndarray) -> int:
    return int(rng.choice(np.flatnonzero(mask)))


@pytest.mark.parametrize(
    ("agents", "communication", "options"),
    [
        (2, "none", {}),
        (2, "full", {"goal": "map-water"}),
        (4, "range:3", {}),
        (4, "full", {"budget": 5, "energy": 30.0}),
    ],
)
def test_the_parallel_api_test_passes(agents, communication, options):
    env = parallel_env("EASY", agents, communication=communication, **options)
    parallel_api_test(env, num_cycles=120)
    assert env.possible_agents == [f"agent_{k}" for k in range(agents)]
    for agent in env.possible_agents:
        assert env.observation_space(agent).shape == (OBSERVATION_SIZE,)
        assert env.action_space(agent).n == 8


@pytest.mark.parametrize(("agents", "communication"), [(2, "full"), (4, "range:3")])
def test_the_parallel_seed_test_passes(agents, communication):
    parallel_seed_test(lambda: parallel_env("EASY", agents, communication=communication), num_cycles=60)


def test_a_seeded_reset_repeats_and_another_seed_differs():
    env = parallel_env("MEDIUM", 3, communication="full")
    first = env.reset(seed=11)
    again = env.reset(seed=11)
    other = env.reset(seed=12)
    positions = [[result[1][a]["position"] for a in env.possible_agents] for result in (first, again, other)]
    assert first[1]["agent_0"]["world_seed"] == again[1]["agent_0"]["world_seed"]
    assert positions[0] == positions[1]
    assert first[1]["agent_0"]["world_seed"] != other[1]["agent_0"]["world_seed"]
    for agent in env.possible_agents:
        assert np.array_equal(first[0][agent], again[0][agent])
    fixed = env.reset(options={"world_seed": 5, "seed": 9})[1]["agent_0"]
    assert (fixed["world_seed"], fixed["seed"]) == (5, 9)


def _reference(env: ScoutParallelEnv, info: dict, goal: str, communication: str, budget: int | None):
    """A TeamSimulation built as the env's is, on a world built apart from the env's."""
    config = AgentConfig.of(goal=goal)
    world = build_world(load_builtin_template("EASY"), info["world_seed"], config.rules)
    return TeamSimulation(
        world,
        [config.agent()] * len(env.possible_agents),
        get_goal(goal),
        seed=info["seed"],
        rewards=config.rewards(),
        rules=config.rules,
        communication=Communication.parse(communication, budget),
    )


@pytest.mark.parametrize(
    ("agents", "goal", "communication", "budget", "seed"),
    [
        (2, "find-human", "none", None, 3),
        (2, "map-water", "full", None, 4),
        (4, "find-human", "range:3", None, 5),
        (4, "map-water", "range:3", 4, 6),
    ],
)
def test_the_env_is_the_kernel_step_for_step(agents, goal, communication, budget, seed):
    offset, weight = 0.5, 2.0
    env = parallel_env(
        "EASY",
        agents,
        goal,
        communication,
        budget=budget,
        step_reward_offset=offset,
        long_term_weight=weight,
        max_steps=10_000,
    )
    observations, infos = env.reset(seed=seed)
    team = _reference(env, infos["agent_0"], goal, communication, budget)
    rng = np.random.default_rng(seed)
    steps = 0
    while env.agents:
        for agent in env.agents:
            k = env.possible_agents.index(agent)
            sim = team.sims[k]
            assert infos[agent]["position"] == sim.row_col
            assert infos[agent]["health"] == sim.health and infos[agent]["energy"] == sim.energy
            assert infos[agent]["goal_completion"] == team.goal_completion() * 100.0
            assert np.array_equal(infos[agent]["action_mask"], action_mask(sim.valid_actions(), env.actions))
            assert np.array_equal(observations[agent], encode(sim.state()))
        assert env.agents == [f"agent_{k}" for k in team.active()]
        actions = {agent: _masked(rng, infos[agent]["action_mask"]) for agent in env.agents}
        events = team.step(
            [None if k not in team.active() else env.actions[actions[f"agent_{k}"]] for k in range(agents)]
        )
        observations, rewards, terminations, truncations, infos = env.step(actions)
        steps += 1
        assert set(rewards) == set(actions) and not any(truncations.values())
        for agent in actions:
            k = env.possible_agents.index(agent)
            sim, event = team.sims[k], events[k]
            assert event is not None and event.action == env.actions[actions[agent]]
            end = team.end.agents[k] if team.end is not None else sim.end
            expected = event.short_term_reward - offset + (weight * end.long_term_reward if end is not None else 0.0)
            assert rewards[agent] == pytest.approx(expected, abs=1e-12)
            assert terminations[agent] == (sim.end is not None)
            assert infos[agent]["position"] == sim.row_col
            assert infos[agent]["health"] == sim.health and infos[agent]["energy"] == sim.energy
            assert np.array_equal(infos[agent]["action_mask"], action_mask(sim.valid_actions(), env.actions))
        assert env.team.steps == team.steps
        assert env.team.goal_completion() == team.goal_completion()
    assert team.end is not None and env.team.end is not None
    assert env.team.end.reason == team.end.reason and env.team.end.steps == team.end.steps == steps
    assert [e.long_term_reward for e in env.team.end.agents] == [e.long_term_reward for e in team.end.agents]
    assert steps > 5


def test_a_team_of_one_is_scout_env_step_for_step():
    kwargs = {"step_reward_offset": 1.0, "long_term_weight": 3.0, "max_steps": 60}
    team = parallel_env("MEDIUM", 1, "find-human", **kwargs)
    single = ScoutEnv("MEDIUM", "find-human", **kwargs)
    observations, infos = team.reset(seed=21)
    observation, info = single.reset(seed=21)
    rng = np.random.default_rng(0)
    steps = invalid = 0
    while team.agents:
        assert np.array_equal(observations["agent_0"], observation)
        assert np.array_equal(infos["agent_0"]["action_mask"], info["action_mask"])
        action = _masked(rng, info["action_mask"]) if steps % 7 else int(rng.integers(8))  # some invalid ones too
        observations, rewards, terminations, truncations, infos = team.step({"agent_0": action})
        observation, reward, terminated, truncated, info = single.step(action)
        steps += 1
        assert rewards["agent_0"] == reward
        assert (terminations["agent_0"], truncations["agent_0"]) == (terminated, truncated)
        assert infos["agent_0"]["invalid_action"] == info["invalid_action"]
        invalid += int(info["invalid_action"])
        assert (infos["agent_0"]["health"], infos["agent_0"]["energy"]) == (info["health"], info["energy"])
    assert np.array_equal(observations["agent_0"], observation)
    assert steps > 10 and invalid > 0


def _edge_agent(env: ScoutParallelEnv, infos: dict) -> tuple[str, int]:
    """An agent with an off-grid move (an invalid action) and that action."""
    for agent in env.agents:
        invalid = np.flatnonzero(infos[agent]["action_mask"] == 0)
        if invalid.size:
            return agent, int(invalid[0])
    raise AssertionError("no agent stands on the grid's edge")


def test_an_invalid_action_changes_nothing_and_earns_its_reward():
    env = parallel_env("EASY", 3, communication="full", invalid_action_reward=-2.0)
    for seed in range(50):
        observations, infos = env.reset(seed=seed)
        if any((infos[a]["action_mask"] == 0).any() for a in env.agents):
            break
    bad, action = _edge_agent(env, infos)
    before = [(s.row_col, s.health, s.energy, len(s.events)) for s in env.team.sims]
    actions = {agent: (action if agent == bad else 4) for agent in env.agents}  # 4: scan elevation, valid
    observations2, rewards, terminations, truncations, infos2 = env.step(actions)
    assert [(s.row_col, s.health, s.energy, len(s.events)) for s in env.team.sims] == before
    assert env.team.steps == 0
    assert rewards[bad] == -2.0 and infos2[bad]["invalid_action"]
    assert all(rewards[a] == 0.0 and not infos2[a]["invalid_action"] for a in env.agents if a != bad)
    assert not any(terminations.values()) and not any(truncations.values())
    for agent in env.agents:
        assert np.array_equal(observations2[agent], observations[agent])
        assert not infos2[agent]["step_applied"]
    env.step(dict.fromkeys(env.agents, 4))
    assert env.team.steps == 1 and all(len(s.events) == 1 for s in env.team.sims)


def test_an_agent_that_is_out_is_terminated_leaves_and_takes_no_more_actions():
    env = parallel_env("EASY", 3, energy=4.0, long_term_weight=1.0, max_steps=500)
    observations, infos = env.reset(seed=2)
    rng = np.random.default_rng(2)
    left: dict[str, float] = {}
    while env.agents:
        live = list(env.agents)
        actions = {agent: _masked(rng, infos[agent]["action_mask"]) for agent in live}
        observations, rewards, terminations, truncations, infos = env.step(actions)
        for agent in live:
            k = env.possible_agents.index(agent)
            sim = env.team.sims[k]
            if terminations[agent]:
                assert agent not in env.agents
                assert not infos[agent]["action_mask"].any()
                assert infos[agent]["end_reason"] == sim.end.reason
                left[agent] = infos[agent]["long_term_reward"]
                if env.team.end is None:  # out before its team: stays on its cell, acts no more
                    with pytest.raises(Invalid, match="has left"):
                        env.step({**dict.fromkeys(env.agents, 4), agent: 4})
            else:
                assert agent in env.agents and infos[agent]["action_mask"].any()
    assert set(left) == set(env.possible_agents)
    assert env.team.end is not None and env.team.end.reason == "out"
    with pytest.raises(ScoutError, match="reset"):
        env.step({})


def test_every_live_agent_is_truncated_at_max_steps():
    env = parallel_env("EASY", 2, max_steps=3)
    _, infos = env.reset(seed=1)
    for step in range(3):
        assert env.agents == ["agent_0", "agent_1"]
        _, _, terminations, truncations, infos = env.step(dict.fromkeys(env.agents, 4))
        assert not any(terminations.values())
        assert all(truncations.values()) == (step == 2)
    assert env.agents == [] and env.team.end is None


def test_render_shows_one_panel_per_agent():
    env = parallel_env("EASY", 2, render_mode="ansi")
    assert env.render() is None
    env.reset(seed=0)
    text = env.render()
    assert text is not None and text.startswith("agent_0\n") and "\nagent_1\n" in text
    assert text.count("A") == 2 and parallel_env("EASY", 2).render() is None


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"agents": 0}, "1 to 64 agents"),
        ({"agents": 65}, "1 to 64 agents"),
        ({"agents": True}, "whole number"),
        ({"agents": 2.0}, "whole number"),
        ({"communication": "radio"}, "unknown communication"),
        ({"communication": "range:0"}, "at least 1"),
        ({"communication": "range:far"}, "range:R"),
        ({"communication": "full", "budget": 0}, "budget"),
        ({"communication": 3}, "communication must be"),
        ({"max_steps": 0}, "max_steps"),
        ({"render_mode": "human"}, "render_mode"),
        ({"world_cache": -1}, "world_cache"),
        ({"goal": "find-treasure"}, "goal"),
    ],
)
def test_bad_arguments_are_refused_clearly(kwargs, message):
    with pytest.raises(Invalid, match=message):
        parallel_env(**kwargs)


def test_bad_actions_and_names_are_refused_clearly():
    env = parallel_env("EASY", 2)
    with pytest.raises(ScoutError, match="reset"):
        env.step({"agent_0": 0, "agent_1": 0})
    env.reset(seed=0)
    with pytest.raises(Invalid, match="missing: agent_1"):
        env.step({"agent_0": 4})
    with pytest.raises(Invalid, match="unknown agent 'agent_7'"):
        env.step({"agent_0": 4, "agent_1": 4, "agent_7": 4})
    with pytest.raises(Invalid, match="outside Discrete"):
        env.step({"agent_0": 8, "agent_1": 4})
    with pytest.raises(Invalid, match="not an action index"):
        env.step({"agent_0": "north", "agent_1": 4})
    with pytest.raises(Invalid, match="unknown agent"):
        env.observation_space("agent_2")
    assert env.team.steps == 0


def test_a_team_bigger_than_the_worlds_free_start_cells_is_refused_at_reset():
    env = parallel_env("EASY", 64)
    with pytest.raises(Invalid, match="free start cells"):
        env.reset(seed=0)
    assert len(parallel_env("HARD", 64).reset(seed=0)[0]) == 64
