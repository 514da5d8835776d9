"""SCOUt's operation in JAX: pure `reset`/`step` over fixed-shape arrays, batched
with `vmap` over a device-resident bank of worlds built by `scoutsim.world`
(docs/gym.md, "JAX environment"). Needs the `jax` extra: `pip install 'scoutsim[jax]'`.
"""

from __future__ import annotations

try:
    import jax as _jax  # noqa: F401  (only to fail early with the install hint)
except ImportError as exc:  # pragma: no cover - depends on the install
    raise ImportError("scoutsim.jax needs JAX: pip install 'scoutsim[jax]'") from exc

from scoutsim.jax.bank import make_params, world_bank
from scoutsim.jax.env import Environment, auto_reset, long_term_reward, reset, reset_at, step
from scoutsim.jax.make import make, make_params_for
from scoutsim.jax.types import END_REASONS, Bank, Params, State, TimeStep

__all__ = [
    "END_REASONS",
    "Bank",
    "Environment",
    "Params",
    "State",
    "TimeStep",
    "auto_reset",
    "long_term_reward",
    "make",
    "make_params",
    "make_params_for",
    "reset",
    "reset_at",
    "step",
    "world_bank",
]
