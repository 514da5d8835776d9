"""A Gymnasium `VectorEnv` over the JAX env: `num_envs` operations stepped in one
compiled call, for Gymnasium code (and `scout evaluate`-style loops) that expects
the vector API. Needs the `gym` and `jax` extras.

Autoreset is SAME_STEP: an operation that ends in a step is replaced at once, the
observation returned for it is the new operation's first, and the ending
observation and info are in `infos["final_obs"]` and `infos["final_info"]`
(masked by `infos["_final_obs"]`), as Gymnasium's SAME_STEP wrappers give them.
`infos` always holds the batch's `action_mask` (num_envs, 8), `health`, `energy`,
`goal_completion` (%), `actions` and `invalid_action`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from scoutsim.errors import ScoutError
from scoutsim.jax.env import auto_reset, reset, step
from scoutsim.jax.make import make_params_for
from scoutsim.jax.types import END_REASONS, Params, TimeStep
from scoutsim.sim.observation import ACTIONS, CLIP, OBSERVATION_SIZE

INFO_FIELDS = ("health", "energy", "actions", "invalid_action")


def _batched_step(params: Params, state: Any, actions: jax.Array, keys: jax.Array) -> tuple[Any, TimeStep, TimeStep]:
    """Step every env; where one ended, reset it from its key. Returns (state, the
    timestep to report, the ending timestep)."""
    after, ending = jax.vmap(step, in_axes=(0, 0, None))(state, actions, params)
    state, shown = jax.vmap(auto_reset, in_axes=(0, None, 0, 0))(keys, params, after, ending)
    return state, shown, ending


class JaxVectorEnv(gym.vector.VectorEnv):
    """`num_envs` SCOUt operations of `template` and `goal` (or of `params`), stepped
    together under `jit`; `make_params_for`'s keyword arguments pick the worlds and
    rewards."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}  # noqa: RUF012 (gymnasium's own attribute)

    def __init__(
        self,
        num_envs: int,
        template: str = "EASY",
        goal: str = "find-human",
        *,
        params: Params | None = None,
        seed: int = 0,
        **settings: Any,
    ) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ScoutError(f"num_envs must be a positive integer, not {num_envs!r}")
        self.params = params if params is not None else make_params_for(template, goal, seed=seed, **settings)
        self.num_envs = num_envs
        self.single_observation_space = spaces.Box(-CLIP, CLIP, shape=(OBSERVATION_SIZE,), dtype=np.float32)
        self.single_action_space = spaces.Discrete(len(ACTIONS))
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._key = jax.random.key(seed)
        self._reset = jax.jit(jax.vmap(reset, in_axes=(0, None)))
        self._step = jax.jit(_batched_step)
        self._state: Any = None

    def _keys(self) -> jax.Array:
        self._key, sub = jax.random.split(self._key)
        return jax.random.split(sub, self.num_envs)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        if seed is not None:
            self._key = jax.random.key(seed)
        self._state, timestep = self._reset(self._keys(), self.params)
        return np.asarray(timestep.observation), self._infos(timestep)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        if self._state is None:
            raise ScoutError("call reset() before step()")
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ScoutError(f"actions must have shape ({self.num_envs},), not {actions.shape}")
        self._state, shown, ending = self._step(self.params, self._state, jnp.asarray(actions, jnp.int32), self._keys())
        infos = self._infos(shown)
        ended = np.asarray(ending.terminated | ending.truncated)
        if ended.any():
            infos["final_obs"] = np.where(ended[:, None], np.asarray(ending.observation), 0.0)
            infos["_final_obs"] = ended
            infos["final_info"] = self._infos(ending) | {
                "end_reason": np.array([END_REASONS[int(code)] for code in np.asarray(ending.end_reason)])
            }
            infos["_final_info"] = ended
        return (
            np.asarray(shown.observation),
            np.asarray(shown.reward, dtype=np.float64),
            np.asarray(shown.terminated),
            np.asarray(shown.truncated),
            infos,
        )

    def _infos(self, timestep: TimeStep) -> dict[str, Any]:
        infos: dict[str, Any] = {"action_mask": np.asarray(timestep.action_mask)}
        for name in INFO_FIELDS:
            infos[name] = np.asarray(getattr(timestep, name))
        infos["goal_completion"] = np.asarray(timestep.goal_completion) * 100.0
        return infos
