"""The compiled baselines' networks: small MLPs (tanh for PPO's actor and critic, ReLU
for DQN's Q-network) kept as plain pytrees of arrays (a list of `(weight, bias)` per
network), written with `jax.nn` alone so the RL stack is jax + optax (no flax; see
docs/gym.md, "Compiled PPO"). The forward pass is the one
`scoutsim.controllers.npz_policy` runs in numpy."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from scoutsim.controllers.npz_policy import MASKED
from scoutsim.jax.types import Array

Layers = list[tuple[Array, Array]]
Policy = dict[str, Layers]
"""{"actor": layers to the 8 logits, "critic": layers to the value}."""


def init_mlp(key: Array, sizes: Sequence[int], last_scale: float) -> Layers:
    """Orthogonal weights (gain sqrt 2 between layers, `last_scale` on the last), zero biases."""
    layers: Layers = []
    keys = jax.random.split(key, len(sizes) - 1)
    for i, (fan_in, fan_out) in enumerate(itertools.pairwise(sizes)):
        gain = last_scale if i == len(sizes) - 2 else float(np.sqrt(2.0))
        weight = jax.nn.initializers.orthogonal(gain)(keys[i], (fan_in, fan_out), jnp.float32)
        layers.append((weight, jnp.zeros(fan_out, dtype=jnp.float32)))
    return layers


def init_policy(key: Array, inputs: int, hidden: Sequence[int], actions: int) -> Policy:
    """A separate actor (last gain 0.01: near-uniform at the start) and critic (gain 1)."""
    actor_key, critic_key = jax.random.split(key)
    return {
        "actor": init_mlp(actor_key, [inputs, *hidden, actions], 0.01),
        "critic": init_mlp(critic_key, [inputs, *hidden, 1], 1.0),
    }


ACTIVATIONS: dict[str, Callable[[Array], Array]] = {"tanh": jnp.tanh, "relu": jax.nn.relu}
"""Between layers (none after the last); the names are the saved files' `activation`."""


def forward(layers: Layers, x: Array, activation: str = "tanh") -> Array:
    act = ACTIVATIONS[activation]
    for i, (weight, bias) in enumerate(layers):
        x = x @ weight + bias
        if i < len(layers) - 1:
            x = act(x)
    return x


def masked(scores: Array, mask: Array) -> Array:
    """`scores` with invalid actions at `MASKED` (an all-False mask, an ended
    operation's, masks nothing)."""
    mask = mask | ~mask.any(axis=-1, keepdims=True)
    return jnp.where(mask, scores, MASKED)


def masked_logits(policy: Policy, observation: Array, mask: Array) -> Array:
    """The actor's logits with invalid actions at `MASKED`."""
    return masked(forward(policy["actor"], observation), mask)


def value(policy: Policy, observation: Array) -> Array:
    return forward(policy["critic"], observation)[..., 0]


def to_numpy(policy: Policy) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """The networks as numpy arrays, for `scoutsim.controllers.npz_policy.save_policy`."""
    return {name: [(np.asarray(w), np.asarray(b)) for w, b in layers] for name, layers in policy.items()}


def architecture(inputs: int, hidden: Sequence[int], actions: int, **extra: Any) -> dict[str, Any]:
    """The saved file's `architecture` (PPO's: tanh, a separate critic; `extra` overrides)."""
    base = {"inputs": inputs, "hidden": list(hidden), "actions": actions, "activation": "tanh", "critic": "separate"}
    return {**base, **extra}
