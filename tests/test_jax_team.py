"""The JAX team env (`scoutsim.jax.team`) against the numpy kernel's `TeamSimulation`:
the same worlds, starts and actions give the same positions, health, energy, out agents,
observations, action masks, team completion and end at every step, for teams of 1, 2
and 4 under each communication model; and the parameter-shared PPO over it learns."""

from __future__ import annotations

import numpy as np
import pytest

jax = pytest.importorskip("jax")
pytest.importorskip("optax")

import jax.numpy as jnp

from scoutsim.compose import AgentConfig
from scoutsim.errors import ScoutError
from scoutsim.jax import Environment, make_params, make_params_for
from scoutsim.jax import team as jteam
from scoutsim.jax.team_ppo import TeamPPOSettings, random_returns, team_returns, train
from scoutsim.sim import get_goal
from scoutsim.sim.observation import ACTIONS, encode
from scoutsim.sim.team import Communication, TeamSimulation
from scoutsim.world import build_world, load_builtin_template

CAP = 60
"""The team's action cap (so operations also end by the cap)."""
FIELDS = ("position", "health", "energy", "out", "completion", "terminated", "reason", "observation", "mask")


def numpy_operations(agents: int, template: str, goal: str, communication: str, count: int, seed: int) -> dict:
    """Run `count` team operations of the numpy kernel (a new world each), every active
    agent taking a random valid action from a fixed seed; record every step, padded into
    (steps, operations, agents, ...) arrays with `live` marking each operation's steps."""
    config = AgentConfig.of(goal=goal)
    agent, rewards = config.agent(), config.rewards()
    rng = np.random.default_rng(seed)
    worlds, starts, actions, runs, first = [], [], [], [], []
    blocked = 0
    for i in range(count):
        world = build_world(load_builtin_template(template), seed * 10_000 + i)
        team = TeamSimulation(
            world, [agent] * agents, get_goal(goal), seed=seed * 10_000 + i + 1, rewards=rewards,
            max_actions=CAP, communication=communication,
        )  # fmt: skip
        worlds.append(world)
        starts.append([sim.position for sim in team.sims])
        first.append(_observe(team))
        chosen, run = [], {key: [] for key in FIELDS}
        while team.end is None:
            names = [None if sim.end is not None else str(rng.choice(list(sim.valid_actions()))) for sim in team.sims]
            chosen.append([0 if name is None else ACTIONS.index(name) for name in names])
            before = [sim.position for sim in team.sims]
            events = team.step(names)
            for k, event in enumerate(events):  # a failed move whose slope is climbable: a teammate's cell
                if event is not None and not event.success and ACTIONS.index(event.action) < 4:
                    sim = team.sims[k]
                    side = ACTIONS.index(event.action)
                    if not (sim._moves.get(before[k]) or sim._at(before[k]))[2][side]:
                        blocked += 1
            ended = team.end is not None
            observation, mask = _observe(team)
            own = [END_REASONS_TEAM.index(sim.end.reason) if sim.end is not None else 0 for sim in team.sims]
            for key, value in zip(
                FIELDS,
                (
                    [sim.position for sim in team.sims],
                    [sim.health for sim in team.sims],
                    [sim.energy for sim in team.sims],
                    [bool(o) for o in own],
                    team.goal_completion(),
                    ended,
                    END_REASONS_TEAM.index(team.end.reason) if ended else 0,
                    observation,
                    mask,
                ),
            ):
                run[key].append(value)
        actions.append(chosen)
        runs.append(run)
    record = {key: _padded([run[key] for run in runs]) for key in FIELDS}
    record["live"] = _padded([[True] * len(run["terminated"]) for run in runs])
    record["action"] = _padded(actions)
    record["first_observation"] = np.array([o for o, _ in first])
    record["first_mask"] = np.array([m for _, m in first])
    record.update(worlds=worlds, starts=np.array(starts), agent=agent, rewards=rewards, blocked=blocked)
    return record


END_REASONS_TEAM = jteam.TEAM_END_REASONS


def _observe(team: TeamSimulation) -> tuple[np.ndarray, np.ndarray]:
    """Every agent's observation and action mask (zeros and all-False for an out agent)."""
    observations, masks = [], []
    for sim in team.sims:
        out = sim.end is not None
        observations.append(np.zeros(102, dtype=np.float32) if out else encode(sim.state()))
        masks.append([False] * 8 if out else [name in sim.valid_actions() for name in ACTIONS])
    return np.array(observations), np.array(masks)


def _padded(runs: list[list]) -> np.ndarray:
    """(CAP, operations, ...) of the runs' values, zeros past each run's end."""
    values = [np.asarray(run) for run in runs]
    out = np.zeros((CAP, len(runs), *values[0].shape[1:]), dtype=values[0].dtype)
    for i, run in enumerate(values):
        out[: len(run), i] = run
    return out


@jax.jit
def _rollout(tp, starts, actions):
    state, first = jax.vmap(jteam.reset_at, in_axes=(None, 0, 0))(tp, jnp.arange(starts.shape[0]), starts)
    _, steps = jax.lax.scan(lambda s, a: jax.vmap(jteam.step, in_axes=(0, 0, None))(s, a, tp), state, actions)
    return first, steps


def _mismatch(name: str, ours: np.ndarray, kernel: np.ndarray, live: np.ndarray, atol: float | None) -> None:
    bad = ours != kernel if atol is None else ~np.isclose(ours, kernel, rtol=0.0 if atol < 1e-6 else 1e-5, atol=atol)
    bad = bad.reshape(*live.shape, -1).any(axis=2) & live
    if bad.any():
        operation = int(np.flatnonzero(bad.any(axis=0))[0])
        at = int(np.flatnonzero(bad[:, operation])[0])
        pytest.fail(
            f"{name} differs at step {at + 1} of operation {operation}: "
            f"JAX {ours[at, operation]!r}, numpy {kernel[at, operation]!r}"
        )


def cross_check(agents: int, template: str, goal: str, communication: str, count: int, seed: int, x64: bool) -> int:
    """Run the numpy and the JAX team operations and assert every step equal; returns
    the number of operations compared."""
    record = numpy_operations(agents, template, goal, communication, count, seed)
    with jax.enable_x64(x64):
        params = make_params(record["worlds"], record["agent"], goal, record["rewards"], max_actions=CAP)
        tp = jteam.make_team(params, agents, communication)
        first, steps = jax.tree.map(
            np.asarray, _rollout(tp, jnp.asarray(record["starts"]), jnp.asarray(record["action"]))
        )
    live = record["live"]
    once = np.ones((1, count), dtype=bool)
    _mismatch("first observation", first.observation[None], record["first_observation"][None], once, 1e-5)
    _mismatch("first mask", first.action_mask[None], record["first_mask"][None], once, None)
    vitals = 1e-9 if x64 else 2e-3
    for name, ours, atol in (
        ("position", steps.position, None),
        ("health", steps.health, vitals),
        ("energy", steps.energy, vitals),
        ("completion", steps.goal_completion, 1e-12 if x64 else 1e-6),
        ("terminated", steps.terminated, None),
        ("reason", steps.end_reason, None),
    ):
        _mismatch(name, ours, record[name], live, atol)
    running = live & ~record["terminated"]  # the kernel settles every agent at the team's end
    _mismatch("out", steps.out, record["out"], running, None)
    _mismatch(
        "observation", np.where(steps.out[..., None], 0.0, steps.observation), record["observation"], running, 1e-5
    )
    _mismatch("mask", steps.action_mask, record["mask"], running, None)
    assert record["terminated"][live.sum(axis=0) - 1, np.arange(count)].all()  # every operation ran to its end
    if agents > 1:
        assert record["blocked"] > 0, "no move was blocked by a teammate: the check did not cross that rule"
    return count


QUICK = [(1, "EASY", "find-human", "none"), (2, "EASY", "map-water", "full"), (4, "MEDIUM", "find-human", "range:3")]


@pytest.mark.parametrize(("agents", "template", "goal", "communication"), QUICK, ids=[f"{c[0]}-{c[3]}" for c in QUICK])
def test_the_jax_team_env_matches_the_numpy_team_step_by_step(agents, template, goal, communication):
    cross_check(agents, template, goal, communication, count=12, seed=3, x64=False)


FULL = [
    ("EASY", "find-human", "none"),
    ("MEDIUM", "map-water", "full"),
    ("HARD", "find-human", "range:3"),
    ("EASY", "map-water", "range:1.5"),
]


@pytest.mark.slow
@pytest.mark.parametrize("agents", [1, 2, 4])
def test_200_team_operations_per_team_size_match_the_numpy_team_exactly(agents):
    compared = sum(
        cross_check(agents, template, goal, communication, count=50, seed=7 + i, x64=True)
        for i, (template, goal, communication) in enumerate(FULL)
    )
    assert compared == 200


def test_a_jax_team_of_one_is_the_single_agent_jax_env():
    params = make_params_for("HARD", "map-water", worlds=4, seed=2, step_reward_offset=0.5, long_term_weight=3.0)
    env, team_env = Environment(params), jteam.TeamEnvironment(jteam.make_team(params, 1))
    rng = np.random.default_rng(0)
    for world in range(4):
        single, single_step = env.reset_at(world, params.bank.starts[world, 0])
        team, team_step = team_env.reset_at(world, params.bank.starts[world, :1])
        while not bool(single_step.terminated):
            np.testing.assert_array_equal(team_step.action_mask[0], single_step.action_mask)
            action = int(rng.choice(np.flatnonzero(np.asarray(single_step.action_mask))))
            single, single_step = env.step(single, action)
            team, team_step = team_env.step(team, jnp.array([action]))
            np.testing.assert_array_equal(team_step.observation[0], single_step.observation)
            assert float(team_step.reward[0]) == float(single_step.reward)
            assert bool(team_step.terminated) == bool(single_step.terminated)
            assert int(team_step.end_reason) == int(single_step.end_reason)


def test_reset_draws_distinct_start_cells_and_bad_teams_are_refused():
    params = make_params_for("EASY", "find-human", worlds=3, seed=1)
    tp = jteam.make_team(params, 4, "full")
    states, timesteps = jax.jit(jax.vmap(jteam.reset, in_axes=(0, None)))(jax.random.split(jax.random.key(0), 500), tp)
    positions = np.asarray(states.position)
    assert all(len(set(row)) == 4 for row in positions.tolist())
    starts = np.asarray(params.bank.starts)
    counts = np.asarray(params.bank.start_count)
    for world, row in zip(np.asarray(states.world), positions, strict=True):
        assert set(row.tolist()) <= set(starts[world, : counts[world]].tolist())
    assert timesteps.observation.shape == (500, 4, 102) and states.known.shape[1] == 1  # one shared map
    with pytest.raises(ScoutError, match="message budget"):
        jteam.Team.of(2, Communication("range", 2.0, 5))
    with pytest.raises(ScoutError, match="start cells"):
        jteam.make_team(params, 64)
    with pytest.raises(ScoutError, match="1 to 64 agents"):
        jteam.Team(0)


@pytest.mark.slow
def test_parameter_shared_ppo_beats_a_random_policy_on_fixed_team_operations():
    settings = TeamPPOSettings(
        agents=2, communication="full", timesteps=98_304, envs=64, rollout=64, worlds=16, seed=0,
        step_reward_offset=1.0, long_term_weight=10.0, max_steps=100, learning_rate=1e-3,
    )  # fmt: skip
    policy, summary = train(settings)
    assert summary["steps"] == 64 * 64 * 24 and summary["agent_steps"] == 2 * summary["steps"]
    evaluation = jteam.make_team(
        make_params_for("EASY", "find-human", worlds=16, seed=5000, max_steps=100, step_reward_offset=1.0,
                        long_term_weight=10.0),
        2, "full",
    )  # fmt: skip
    trained = float(team_returns(policy, evaluation, 128, seed=1, greedy=False).mean())
    random = float(random_returns(evaluation, 128, seed=1).mean())
    assert trained >= random + MARGIN, (random, trained)


MARGIN = 5.0
"""Mean agent return the trained shared policy (sampled from) must gain over uniformly
random valid actions on the same operations, under the step-cost reward (seen: about
-3.4 random, +5.3 after 98,304 team steps)."""
