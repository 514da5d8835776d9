"""Parameter-shared PPO over the JAX team env (`scoutsim.jax.team`, docs/gym.md,
"Teams"): independent learners with one network — every agent acts on its own
observation and action mask with the same actor, and the update trains that actor and
critic on every agent's experience at once. Each iteration (a `lax.scan` rollout of
`vmap`ped team envs with auto-reset, GAE per agent, and minibatch epochs) is one jitted
call, as `scoutsim.jax.ppo`'s, whose settings, optimizer, GAE and epoch loop it reuses.

An agent-step counts in the policy loss and the entropy bonus only when the agent acted
(it was in the operation at the start of the step); the critic learns from every
agent-step, so an agent that is out still carries the team's end reward back to its last
actions through the value targets.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax

from scoutsim.jax.network import Policy, init_policy, masked, masked_logits, value
from scoutsim.jax.ppo import PPOSettings, _epochs, gae, optimizer_for, save
from scoutsim.jax.team import TeamParams, TeamState, TeamTimeStep, make_team, reset, step, step_auto_reset
from scoutsim.jax.training import ACTIONS, OBSERVATION, Progress, env_params_for, run_chunks
from scoutsim.jax.types import Array

__all__ = ["TeamPPOSettings", "random_returns", "team_params_for", "team_returns", "train", "train_to_file"]


@dataclass(frozen=True, kw_only=True)
class TeamPPOSettings(PPOSettings):
    """`PPOSettings` plus the team: `agents` per operation and their `communication`
    (none, full or range:R). `timesteps`, `envs` and `rollout` count team env steps; a
    batch holds `agents` times as many agent-steps (`samples`)."""

    agents: int = 2
    communication: str = "none"

    @property
    def samples(self) -> int:
        """Agent-steps per iteration."""
        return self.batch * self.agents


class Runner(NamedTuple):
    state: TeamState
    timestep: TeamTimeStep
    returns: Array
    """(envs, agents) each agent's running return in its env's operation."""


class TrainState(NamedTuple):
    policy: Policy
    opt_state: Any
    runner: Runner
    key: Array


class TeamBatch(NamedTuple):
    observation: Array
    mask: Array
    action: Array
    logp: Array
    value: Array
    advantage: Array
    target: Array
    active: Array
    """bool: the agent acted in this step."""


def team_params_for(settings: TeamPPOSettings) -> TeamParams:
    """The training bank (`env_params_for`) with the settings' team."""
    return make_team(env_params_for(settings), settings.agents, settings.communication)


team_resets = jax.jit(jax.vmap(reset, in_axes=(0, None)))


def init_state(settings: TeamPPOSettings, tp: TeamParams, optimizer: optax.GradientTransformation) -> TrainState:
    key, policy_key, reset_key = jax.random.split(jax.random.key(settings.seed), 3)
    policy = init_policy(policy_key, OBSERVATION, settings.hidden, ACTIONS)
    state, timestep = team_resets(jax.random.split(reset_key, settings.envs), tp)
    runner = Runner(state, timestep, jnp.zeros((settings.envs, settings.agents), dtype=timestep.reward.dtype))
    return TrainState(policy, optimizer.init(policy), runner, key)


def _sample(policy: Policy, observation: Array, mask: Array, key: Array) -> tuple[Array, Array]:
    """(actions, their log-probabilities) of the shared actor over (..., agents) observations."""
    logits = masked_logits(policy, observation, mask)
    action = jax.random.categorical(key, logits)
    logp = jnp.take_along_axis(jax.nn.log_softmax(logits), action[..., None], axis=-1)[..., 0]
    return action, logp


def _rollout(settings: TeamPPOSettings, tp: TeamParams, policy: Policy, runner: Runner, key: Array):
    """`settings.rollout` team steps of every env: (runner, flattened agent-steps, stats)."""
    batched = jax.vmap(step_auto_reset, in_axes=(0, 0, 0, None))

    def one(runner: Runner, key: Array):
        act_key, reset_key = jax.random.split(key)
        observation, mask = runner.timestep.observation, runner.timestep.action_mask
        action, logp = _sample(policy, observation, mask, act_key)
        state, timestep = batched(jax.random.split(reset_key, settings.envs), runner.state, action, tp)
        done = timestep.terminated | timestep.truncated
        returns = runner.returns + timestep.reward
        agents_done = jnp.broadcast_to(done[:, None], returns.shape)
        values = value(policy, observation)
        team_return, active = returns.mean(axis=1), mask.any(axis=-1)
        out = (observation, mask, action, logp, values, timestep.reward, agents_done, team_return, done, active)
        return Runner(state, timestep, jnp.where(done[:, None], 0.0, returns)), out

    runner, out = jax.lax.scan(one, runner, jax.random.split(key, settings.rollout))
    observation, mask, action, logp, values, reward, done, team_returns, ended, active = out
    episodes = ended.sum()
    stats = {"episodes": episodes, "return": jnp.where(ended, team_returns, 0.0).sum() / jnp.maximum(episodes, 1)}
    last = value(policy, runner.timestep.observation)
    per_agent = (settings.rollout, settings.samples // settings.rollout)
    advantage, target = gae(
        settings, reward.reshape(per_agent), values.reshape(per_agent), done.reshape(per_agent), last.reshape(-1)
    )
    batch = TeamBatch(
        observation, mask, action, logp, values, advantage.reshape(values.shape), target.reshape(values.shape), active
    )
    return runner, jax.tree.map(lambda x: x.reshape(settings.samples, *x.shape[3:]), batch), stats


def loss(settings: TeamPPOSettings, policy: Policy, batch: TeamBatch) -> tuple[Array, dict[str, Array]]:
    """`scoutsim.jax.ppo.loss` with the policy term, its advantage normalisation and the
    entropy over the agent-steps where the agent acted; the value loss over all."""
    weight = batch.active.astype(jnp.float32)
    count = jnp.maximum(weight.sum(), 1.0)
    logits = masked_logits(policy, batch.observation, batch.mask)
    log_probs = jax.nn.log_softmax(logits)
    logp = jnp.take_along_axis(log_probs, batch.action[:, None], axis=1)[:, 0]
    ratio = jnp.exp(logp - batch.logp)
    mean = (batch.advantage * weight).sum() / count
    std = jnp.sqrt((((batch.advantage - mean) ** 2) * weight).sum() / count)
    advantage = (batch.advantage - mean) / (std + 1e-8)
    clipped = jnp.clip(ratio, 1.0 - settings.clip, 1.0 + settings.clip)
    policy_loss = (jnp.maximum(-advantage * ratio, -advantage * clipped) * weight).sum() / count
    predicted = value(policy, batch.observation)
    kept = batch.value + jnp.clip(predicted - batch.value, -settings.clip, settings.clip)
    value_loss = 0.5 * jnp.maximum((predicted - batch.target) ** 2, (kept - batch.target) ** 2).mean()
    probs = jnp.exp(log_probs)
    entropy = (-(probs * log_probs).sum(axis=1) * weight).sum() / count
    total = policy_loss + settings.value_coef * value_loss - settings.entropy_coef * entropy
    return total, {"policy_loss": policy_loss, "value_loss": value_loss, "entropy": entropy}


def iteration(settings: TeamPPOSettings, optimizer: optax.GradientTransformation, tp: TeamParams, train: TrainState):
    """One training iteration (jit it with `settings` and `optimizer` bound)."""
    key, rollout_key, epoch_key = jax.random.split(train.key, 3)
    runner, batch, stats = _rollout(settings, tp, train.policy, train.runner, rollout_key)
    policy, opt_state, info = _epochs(settings, optimizer, train, batch, epoch_key, loss)  # type: ignore[arg-type]
    return TrainState(policy, opt_state, runner, key), {**stats, **info}


@functools.lru_cache(maxsize=4)
def _compiled(
    settings: TeamPPOSettings,
) -> tuple[optax.GradientTransformation, Callable[[TeamParams, TrainState], Any]]:
    optimizer = optimizer_for(settings)
    return optimizer, jax.jit(lambda tp, t: iteration(settings, optimizer, tp, t))


def train(
    settings: TeamPPOSettings, tp: TeamParams | None = None, on_progress: Progress | None = None
) -> tuple[Policy, dict[str, Any]]:
    """Train the shared policy; returns it and `run_chunks`' summary (team env steps)
    with `agent_steps` and `agent_steps_per_s` added."""
    if settings.samples % settings.minibatches:
        raise ValueError(f"agent-steps per iteration ({settings.samples}) must divide into {settings.minibatches}")
    tp = tp if tp is not None else team_params_for(settings)
    optimizer, run = _compiled(dataclasses.replace(settings, seed=0))
    train_state = init_state(settings, tp, optimizer)
    train_state, summary = run_chunks(
        lambda t: run(tp, t), train_state, settings.iterations, settings.batch, on_progress
    )
    summary["agent_steps"] = summary["steps"] * settings.agents
    summary["agent_steps_per_s"] = summary["steps_per_s"] * settings.agents
    return train_state.policy, summary


Chooser = Callable[[Any, Array, Array, Array], Array]
"""`choose(weights, observation (N, 102), mask (N, 8), key) -> actions (N,)`."""


@functools.partial(jax.jit, static_argnames=("choose", "count", "seed", "max_steps"))
def _returns(choose: Chooser, weights: Any, tp: TeamParams, count: int, seed: int, max_steps: int) -> Array:
    """Each of `count` team operations' mean agent return (operations drawn by `reset`
    from `seed`, played for `max_steps` steps: a step after the end earns 0)."""
    keys = jax.random.split(jax.random.key(seed), count)

    def operation(key: Array) -> Array:
        reset_key, act_key = jax.random.split(key)
        state, timestep = reset(reset_key, tp)

        def one(carry: tuple[TeamState, TeamTimeStep], key: Array):
            state, timestep = carry
            actions = choose(weights, timestep.observation, timestep.action_mask, key)
            state, timestep = step(state, actions, tp)
            return (state, timestep), timestep.reward

        _, rewards = jax.lax.scan(one, (state, timestep), jax.random.split(act_key, max_steps))
        return rewards.sum(axis=0).mean()

    return jax.vmap(operation)(keys)


def _greedy(policy: Policy, observation: Array, mask: Array, key: Array) -> Array:
    return jnp.argmax(masked_logits(policy, observation, mask), axis=-1)


def _sampled(policy: Policy, observation: Array, mask: Array, key: Array) -> Array:
    return _sample(policy, observation, mask, key)[0]


def _uniform(weights: Any, observation: Array, mask: Array, key: Array) -> Array:
    return jax.random.categorical(key, masked(jnp.zeros(mask.shape), mask))


def team_returns(
    policy: Policy, tp: TeamParams, count: int, seed: int, greedy: bool = True, max_steps: int | None = None
) -> Array:
    """(count,) mean agent return of the shared policy (argmax of its masked logits, or
    sampled) on `count` team operations drawn from `seed`, over at most `max_steps`
    steps (the params' truncation by default)."""
    length = int(tp.env.max_steps) if max_steps is None else max_steps
    return _returns(_greedy if greedy else _sampled, policy, tp, count, seed, length)


def random_returns(tp: TeamParams, count: int, seed: int, max_steps: int | None = None) -> Array:
    """(count,) mean agent return of uniformly random valid actions on the same operations."""
    length = int(tp.env.max_steps) if max_steps is None else max_steps
    return _returns(_uniform, None, tp, count, seed, length)


def train_to_file(settings: TeamPPOSettings, output: str | Path, on_progress: Progress | None = None) -> Path:
    """Train the shared policy (`train`) and save it as the single-agent PPO's policy
    file (`scoutsim.jax.ppo.save`): every agent of a team runs it with `jaxppo:PATH`."""
    policy, summary = train(settings, on_progress=on_progress)
    return save(output, policy, settings, summary)
