"""PPO on the JAX env, compiled: each training iteration — a `lax.scan` rollout of
`vmap`ped envs with `auto_reset`, GAE, and minibatch epochs of the clipped objective
with a value loss and an entropy bonus — is one jitted call (docs/gym.md, "Compiled
PPO"). Invalid actions are masked out of the logits with the env's action mask, so
the policy never picks one. jax + optax only; the networks are `scoutsim.jax.network`'s
pytrees, the host loop and the bank are `scoutsim.jax.training`'s, and the policy is
saved for `scoutsim.controllers.npz_policy` (numpy).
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

from scoutsim.controllers.npz_policy import save_policy
from scoutsim.jax.env import auto_reset, step
from scoutsim.jax.network import Policy, architecture, init_policy, masked_logits, to_numpy, value
from scoutsim.jax.training import (
    ACTIONS,
    OBSERVATION,
    TRAIN_WORLD_SEED,
    EnvSettings,
    Progress,
    env_params_for,
    fixed_operations,
    greedy_returns_of,
    resets,
    run_chunks,
)
from scoutsim.jax.types import Array, Params, State, TimeStep

__all__ = [
    "ACTIONS",
    "OBSERVATION",
    "TRAIN_WORLD_SEED",
    "PPOSettings",
    "Progress",
    "env_params_for",
    "fixed_operations",
    "greedy_returns",
    "save",
    "train",
    "train_to_file",
]


@dataclass(frozen=True, kw_only=True)
class PPOSettings(EnvSettings):
    """What the compiled PPO trains on (`EnvSettings`' fields) and how (defaults after
    CleanRL's discrete PPO, with more envs since they are cheap here)."""

    timesteps: int = 1_000_000
    """Env steps to train for (rounded up to whole iterations of envs x rollout)."""
    envs: int = 128
    rollout: int = 128
    """Steps per env per iteration."""
    epochs: int = 4
    minibatches: int = 4
    learning_rate: float = 2.5e-4
    anneal_lr: bool = True
    """Linearly to 0 over the run."""
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip: float = 0.2
    """PPO's ratio clip, also the value clip."""
    value_coef: float = 0.5
    entropy_coef: float = 0.01
    max_grad_norm: float = 0.5
    hidden: tuple[int, ...] = (64, 64)

    @property
    def batch(self) -> int:
        return self.envs * self.rollout

    @property
    def iterations(self) -> int:
        return max(1, -(-self.timesteps // self.batch))


class Runner(NamedTuple):
    state: State
    timestep: TimeStep
    returns: Array
    """(envs,) the running return of each env's operation."""


class TrainState(NamedTuple):
    policy: Policy
    opt_state: Any
    runner: Runner
    key: Array


class Batch(NamedTuple):
    observation: Array
    mask: Array
    action: Array
    logp: Array
    value: Array
    advantage: Array
    target: Array


def optimizer_for(settings: PPOSettings) -> optax.GradientTransformation:
    steps = settings.iterations * settings.epochs * settings.minibatches
    rate = optax.linear_schedule(settings.learning_rate, 0.0, steps) if settings.anneal_lr else settings.learning_rate
    return optax.chain(optax.clip_by_global_norm(settings.max_grad_norm), optax.adam(rate, eps=1e-5))


def init_state(settings: PPOSettings, params: Params, optimizer: optax.GradientTransformation) -> TrainState:
    key, policy_key, reset_key = jax.random.split(jax.random.key(settings.seed), 3)
    policy = init_policy(policy_key, OBSERVATION, settings.hidden, ACTIONS)
    state, timestep = resets(jax.random.split(reset_key, settings.envs), params)
    runner = Runner(state, timestep, jnp.zeros(settings.envs, dtype=timestep.reward.dtype))
    return TrainState(policy, optimizer.init(policy), runner, key)


def _rollout(settings: PPOSettings, params: Params, policy: Policy, runner: Runner, key: Array):
    """`settings.rollout` steps of every env: (runner, transitions, episode stats)."""

    def one(runner: Runner, key: Array):
        act_key, reset_key = jax.random.split(key)
        observation, mask = runner.timestep.observation, runner.timestep.action_mask
        logits = masked_logits(policy, observation, mask)
        action = jax.random.categorical(act_key, logits)
        logp = jnp.take_along_axis(jax.nn.log_softmax(logits), action[:, None], axis=1)[:, 0]
        state, timestep = jax.vmap(step, in_axes=(0, 0, None))(runner.state, action, params)
        keys = jax.random.split(reset_key, settings.envs)
        state, timestep = jax.vmap(auto_reset, in_axes=(0, None, 0, 0))(keys, params, state, timestep)
        done = timestep.terminated | timestep.truncated
        returns = runner.returns + timestep.reward
        out = (observation, mask, action, logp, value(policy, observation), timestep.reward, done, returns)
        return Runner(state, timestep, jnp.where(done, 0.0, returns)), out

    runner, out = jax.lax.scan(one, runner, jax.random.split(key, settings.rollout))
    observation, mask, action, logp, values, reward, done, returns = out
    episodes = done.sum()
    stats = {"episodes": episodes, "return": jnp.where(done, returns, 0.0).sum() / jnp.maximum(episodes, 1)}
    last = value(policy, runner.timestep.observation)
    advantage, target = gae(settings, reward, values, done, last)
    batch = Batch(observation, mask, action, logp, values, advantage, target)
    return runner, jax.tree.map(lambda x: x.reshape(settings.batch, *x.shape[2:]), batch), stats


def gae(settings: PPOSettings, reward: Array, values: Array, done: Array, last: Array) -> tuple[Array, Array]:
    """Generalised advantage estimates and value targets over (rollout, envs) arrays;
    an ended or truncated operation bootstraps nothing (as CleanRL's PPO)."""

    def back(carry: tuple[Array, Array], x: tuple[Array, Array, Array]):
        advantage, next_value = carry
        r, v, d = x
        live = 1.0 - d.astype(r.dtype)
        delta = r + settings.gamma * next_value * live - v
        advantage = delta + settings.gamma * settings.gae_lambda * live * advantage
        return (advantage, v), advantage

    _, advantage = jax.lax.scan(back, (jnp.zeros_like(last), last), (reward, values, done), reverse=True)
    return advantage, advantage + values


def loss(settings: PPOSettings, policy: Policy, batch: Batch) -> tuple[Array, dict[str, Array]]:
    """The clipped surrogate, plus value_coef x the clipped value loss, minus
    entropy_coef x the entropy over the valid actions."""
    logits = masked_logits(policy, batch.observation, batch.mask)
    log_probs = jax.nn.log_softmax(logits)
    logp = jnp.take_along_axis(log_probs, batch.action[:, None], axis=1)[:, 0]
    ratio = jnp.exp(logp - batch.logp)
    advantage = (batch.advantage - batch.advantage.mean()) / (batch.advantage.std() + 1e-8)
    clipped = jnp.clip(ratio, 1.0 - settings.clip, 1.0 + settings.clip)
    policy_loss = jnp.maximum(-advantage * ratio, -advantage * clipped).mean()
    predicted = value(policy, batch.observation)
    kept = batch.value + jnp.clip(predicted - batch.value, -settings.clip, settings.clip)
    value_loss = 0.5 * jnp.maximum((predicted - batch.target) ** 2, (kept - batch.target) ** 2).mean()
    probs = jnp.exp(log_probs)
    entropy = -(probs * log_probs).sum(axis=1).mean()  # a masked action's probability is exactly 0
    total = policy_loss + settings.value_coef * value_loss - settings.entropy_coef * entropy
    return total, {"policy_loss": policy_loss, "value_loss": value_loss, "entropy": entropy}


def _epochs(
    settings: PPOSettings,
    optimizer: optax.GradientTransformation,
    train: TrainState,
    batch: Any,
    key: Array,
    objective: Callable[[Any, Policy, Any], tuple[Array, dict[str, Array]]] = loss,
):
    """`settings.epochs` passes over the batch (any pytree of arrays with one leading
    sample axis) in shuffled minibatches of `objective` (`loss`, or the team PPO's)."""
    size = jax.tree.leaves(batch)[0].shape[0]

    def minibatch(carry: tuple[Policy, Any], part: Any):
        policy, opt_state = carry
        grads, info = jax.grad(lambda p: objective(settings, p, part), has_aux=True)(policy)
        updates, opt_state = optimizer.update(grads, opt_state, policy)
        return (optax.apply_updates(policy, updates), opt_state), info

    def epoch(carry: tuple[Policy, Any], key: Array):
        order = jax.random.permutation(key, size)
        parts = jax.tree.map(lambda x: x[order].reshape(settings.minibatches, -1, *x.shape[1:]), batch)
        return jax.lax.scan(minibatch, carry, parts)

    (policy, opt_state), info = jax.lax.scan(
        epoch, (train.policy, train.opt_state), jax.random.split(key, settings.epochs)
    )
    return policy, opt_state, jax.tree.map(jnp.mean, info)


def iteration(settings: PPOSettings, optimizer: optax.GradientTransformation, params: Params, train: TrainState):
    """One training iteration (jit it with `settings` and `optimizer` bound)."""
    key, rollout_key, epoch_key = jax.random.split(train.key, 3)
    runner, batch, stats = _rollout(settings, params, train.policy, train.runner, rollout_key)
    policy, opt_state, info = _epochs(settings, optimizer, train, batch, epoch_key)
    return TrainState(policy, opt_state, runner, key), {**stats, **info}


@functools.lru_cache(maxsize=4)
def _compiled(settings: PPOSettings) -> tuple[optax.GradientTransformation, Callable[[Params, TrainState], Any]]:
    """The optimizer and the jitted iteration of `settings`, kept so that another training
    with the same settings but another seed (a replicate) reuses the compiled code:
    call it with the seed at 0 (only the start state reads the seed)."""
    optimizer = optimizer_for(settings)
    return optimizer, jax.jit(lambda p, t: iteration(settings, optimizer, p, t))


def train(
    settings: PPOSettings, params: Params | None = None, on_progress: Progress | None = None
) -> tuple[Policy, dict[str, Any]]:
    """Train a policy; returns it and a summary (steps, seconds, steps/s after the first
    iteration's compile, the last iterations' mean episode return)."""
    params = params if params is not None else env_params_for(settings)
    optimizer, run = _compiled(dataclasses.replace(settings, seed=0))
    train_state = init_state(settings, params, optimizer)
    train_state, summary = run_chunks(
        lambda t: run(params, t), train_state, settings.iterations, settings.batch, on_progress
    )
    return train_state.policy, summary


def save(path: str | Path, policy: Policy, settings: PPOSettings, summary: dict[str, Any]) -> Path:
    """The policy as `scoutsim.controllers.npz_policy`'s `.npz` (run it with `jaxppo:PATH`)."""
    metadata = {
        "algorithm": "ppo",
        "backend": "jax",
        "architecture": architecture(OBSERVATION, settings.hidden, ACTIONS),
        "training": settings.to_metadata(),
        "steps": summary.get("steps"),
        "summary": summary,
    }
    return save_policy(path, to_numpy(policy), metadata)


def greedy_returns(policy: Policy, params: Params, worlds: Array, positions: Array, max_steps: int) -> Array:
    """Each operation's return under the deterministic policy (argmax of the masked
    logits) from the given bank worlds and start cells, over at most `max_steps` steps."""
    return greedy_returns_of(masked_logits, policy, params, worlds, positions, max_steps=max_steps)


def train_to_file(settings: PPOSettings, output: str | Path, on_progress: Progress | None = None) -> Path:
    """Train (`train`) and save (`save`); returns the policy file."""
    policy, summary = train(settings, on_progress=on_progress)
    return save(output, policy, settings, summary)
