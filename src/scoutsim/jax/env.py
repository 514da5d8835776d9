"""SCOUt's operation as pure functions over fixed-shape arrays (the gymnax/Jumanji
style): `reset(key, params)` and `step(state, action, params)`, each returning
`(state, timestep)`, `jit`- and `vmap`-able. The dynamics are `Simulation.step`'s
under the thesis rules, and the reward, termination, truncation and invalid-action
handling are `ScoutEnv.step`'s (see docs/gym.md, "JAX environment").

A step after the operation has ended changes nothing and earns 0 (the Gymnasium
env raises instead); `auto_reset` starts a new operation where one has ended or
been truncated, for batched rollouts.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from scoutsim.jax.observation import action_mask, disc_masks, encode
from scoutsim.jax.types import Array, Params, State, TimeStep

HEALTH, GOAL, ENERGY, ACTION_CAP = 1, 2, 3, 4


def _completion(params: Params, world: Array, position: Array, known: Array) -> Array:
    """Find Human: 1 next to the Human, else 0; Map Water: the share of cells whose
    water depth the agent knows."""
    cells = params.rows.shape[0]
    water = known[1, :cells].sum() / cells
    near = params.bank.near_human[world, position].astype(water.dtype)
    return jnp.where(params.map_water, water, near)


def _timestep(params: Params, state: State, reward: Array, invalid: Array) -> TimeStep:
    truncated = ~state.done & (state.steps >= params.max_steps)
    return TimeStep(
        observation=encode(params, state),
        action_mask=action_mask(params, state),
        reward=reward,
        terminated=state.done,
        truncated=truncated,
        invalid_action=invalid,
        health=state.health,
        energy=state.energy,
        goal_completion=state.completion,
        actions=state.actions,
        end_reason=state.end_reason,
    )


def reset_at(params: Params, world: Array | int, position: Array | int) -> tuple[State, TimeStep]:
    """A new operation in bank world `world` with the agent on flat cell `position`."""
    cells = params.rows.shape[0]
    world = jnp.asarray(world, dtype=jnp.int32)
    position = jnp.asarray(position, dtype=jnp.int32)
    known = jnp.zeros((4, cells + 1), dtype=bool)
    state = State(
        world=world,
        position=position,
        health=params.health,
        energy=params.energy,
        known=known,
        visited=jnp.zeros(cells + 1, dtype=bool).at[position].set(True),
        actions=jnp.int32(0),
        steps=jnp.int32(0),
        completion=_completion(params, world, position, known),
        done=jnp.bool_(False),
        end_reason=jnp.int32(0),
    )
    return state, _timestep(params, state, jnp.zeros_like(params.health), jnp.bool_(False))


def reset(key: Array, params: Params) -> tuple[State, TimeStep]:
    """A new operation: a bank world and one of its start cells (docs/spec.md's rule: no
    hazard, no anomaly within 3 cells), each drawn uniformly by `key`."""
    world_key, start_key = jax.random.split(key)
    world = jax.random.randint(world_key, (), 0, params.bank.start_count.shape[0])
    count = params.bank.start_count[world]
    index = jnp.minimum((jax.random.uniform(start_key) * count).astype(jnp.int32), count - 1)
    return reset_at(params, world, params.bank.starts[world, index])


def _move(
    params: Params, state: State, side: Array, blocked: Array | bool = False
) -> tuple[Array, Array, Array, Array]:
    """(new position, energy cost, fall damage, action share) of a move; `blocked`: the
    destination is a teammate's cell (`scoutsim.jax.team`), so the move fails as a too
    steep one does."""
    w, p = state.world, state.position
    dest = params.bank.dest[w, p, side]
    failed = params.bank.fail[w, p, side] | blocked
    position = jnp.where(failed, p, dest)
    damage = jnp.where(failed, 0.0, params.bank.fall[w, p, side])
    share = jnp.where(failed | state.visited[dest], 0.0, 1.0)
    return position, params.bank.cost[w, p, side], damage, share


def _scan(params: Params, state: State, slot: Array) -> tuple[Array, Array]:
    """(internal map after the scan, share of the disc's cells newly known)."""
    cells = params.rows.shape[0]
    disc = disc_masks(params, state.position)[slot]
    before = state.known[slot, :cells]
    newly = (disc & ~before).sum()
    known = state.known.at[slot, :cells].set(before | disc)
    return known, newly / disc.sum()


def _short_term_reward(
    params: Params, health: Array, health_change: Array, energy_change: Array, share: Array
) -> Array:
    """Algorithm 1 (0 when the action leaves the agent without health)."""
    w_health, w_energy, w_action, w_total, max_health, max_energy = (params.reward_weights[i] for i in range(6))
    reward = (
        (1.0 + health_change / max_health) * w_health + (1.0 + energy_change / max_energy) * w_energy + share * w_action
    ) / w_total
    return jnp.where(health > 0.0, reward, 0.0)


def long_term_reward(params: Params, state: State) -> Array:
    """Algorithm 2 of the state's completion, health and energy (all as fractions);
    the last action's share of it, which the Gymnasium env adds at the end."""
    weights = params.long_term_weights
    health = state.health / params.reward_weights[4]
    energy = state.energy / params.reward_weights[5]
    goal = jnp.where(params.goal_requires_health & (health <= 0.0), 0.0, state.completion)
    value = (goal * weights[0] + health * weights[1] + energy * weights[2]) / jnp.where(
        weights[3] == 0, 1.0, weights[3]
    )
    return jnp.where(weights[3] == 0, 0.0, value)


def _end_reason(params: Params, state: State) -> Array:
    """0 while the operation can go on, else the code of why it ended."""
    stuck = ~action_mask(params, state).any()
    return jnp.select(
        [
            state.health <= 0.0,
            state.completion >= 1.0,
            (state.energy <= 0.0) | stuck,
            state.actions >= params.max_actions,
        ],
        [HEALTH, GOAL, ENERGY, ACTION_CAP],
        0,
    ).astype(jnp.int32)


def _apply(params: Params, state: State, action: Array, blocked: Array | bool = False) -> tuple[State, Array]:
    """`Simulation.step` of a valid `action`: the next state and the short-term reward
    (`blocked`: a move's destination is taken by a teammate, `_move`)."""
    is_move = action < 4
    moved, move_cost, fall, move_share = _move(params, state, jnp.clip(action, 0, 3), blocked)
    slot = jnp.clip(action - 4, 0, 3)
    scanned, scan_share = _scan(params, state, slot)
    position = jnp.where(is_move, moved, state.position)
    damage = jnp.where(is_move, fall, 0.0) + params.bank.damage[state.world, position]
    cost = jnp.where(is_move, move_cost, params.scan_cost[slot])
    health = jnp.maximum(state.health - damage, 0.0)
    energy = jnp.maximum(state.energy - cost, 0.0)
    known = jnp.where(is_move, state.known, scanned)
    reward = _short_term_reward(
        params, health, health - state.health, energy - state.energy, jnp.where(is_move, move_share, scan_share)
    )
    after = state._replace(
        position=position,
        health=health,
        energy=energy,
        known=known,
        visited=state.visited.at[position].set(True),
        actions=state.actions + 1,
        completion=_completion(params, state.world, position, known),
    )
    reason = _end_reason(params, after)
    return after._replace(done=reason > 0, end_reason=reason), reward


def step(state: State, action: Array | int, params: Params) -> tuple[State, TimeStep]:
    """One env step of `action` (0-3 move north, south, west, east; 4-7 scan with the
    elevation, water, temperature, decibel sensor), as `ScoutEnv.step`: an invalid
    action changes nothing but the step count and earns `invalid_action_reward`; the
    reward is algorithm 1's minus `step_reward_offset`, plus `long_term_weight` times
    algorithm 2's at the operation's end."""
    action = jnp.asarray(action, dtype=jnp.int32)
    valid = action_mask(params, state)[jnp.clip(action, 0, 7)] & (action >= 0) & (action < 8)
    after, short = _apply(params, state, action)
    reward = (
        short
        - params.step_reward_offset
        + jnp.where(after.done, params.long_term_weight, 0.0) * (long_term_reward(params, after))
    )
    chosen = jax.tree.map(lambda new, old: jnp.where(valid, new, old), after, state)
    chosen = chosen._replace(steps=state.steps + jnp.where(state.done, 0, 1).astype(jnp.int32))
    reward = jnp.where(valid, reward, jnp.where(state.done, 0.0, params.invalid_action_reward))
    return chosen, _timestep(params, chosen, reward.astype(params.health.dtype), ~valid & ~state.done)


def auto_reset(key: Array, params: Params, state: State, timestep: TimeStep) -> tuple[State, TimeStep]:
    """Where the timestep ended or truncated the operation, a fresh one from `key`
    (its first timestep, with the ending step's reward, terminated and truncated kept)."""
    fresh, first = reset(key, params)
    ended = timestep.terminated | timestep.truncated
    state = jax.tree.map(lambda new, old: jnp.where(ended, new, old), fresh, state)
    kept = first._replace(reward=timestep.reward, terminated=timestep.terminated, truncated=timestep.truncated)
    return state, jax.tree.map(lambda new, old: jnp.where(ended, new, old), kept, timestep)


class Environment:
    """The JAX env with its parameters bound (the Jumanji style): `reset(key)` and
    `step(state, action)`, both jitted; `vmap` them for a batch."""

    def __init__(self, params: Params) -> None:
        self.params = params
        self.reset = jax.jit(lambda key: reset(key, self.params))
        self.step = jax.jit(lambda state, action: step(state, action, self.params))
        self.reset_at = jax.jit(lambda world, position: reset_at(self.params, world, position))

    @property
    def num_actions(self) -> int:
        return 8

    @property
    def observation_size(self) -> int:
        return 102

    def __repr__(self) -> str:
        worlds, _, cells = self.params.bank.truth.shape
        return f"Environment(worlds={worlds}, cells={cells - 1})"
