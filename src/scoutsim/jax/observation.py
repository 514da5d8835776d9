"""The agent state's statistics, the 102-float observation and the action mask, as
whole-grid array expressions (the built-in worlds have at most a few hundred
cells). The numbers are `scoutsim.agent.geometry`'s masks read directly: the
quadrant cones (45°, edges shared, own cell in none), the sensor discs, the side
neighbours; `scoutsim.agent.tally` keeps the same counts and sums incrementally.
The layout is `scoutsim.sim.observation`'s."""

from __future__ import annotations

import jax.numpy as jnp

from scoutsim.jax.types import Array, Params, State
from scoutsim.sim.observation import CLIP


def quadrant_masks(params: Params, position: Array) -> Array:
    """(4, cells) bool: the north, south, west and east cones of `position`."""
    width = _width(params)
    dr = params.rows - position // width
    dc = params.cols - position % width
    return jnp.stack(
        [
            (dr < 0) & (jnp.abs(dc) <= -dr),
            (dr > 0) & (jnp.abs(dc) <= dr),
            (dc < 0) & (jnp.abs(dr) <= -dc),
            (dc > 0) & (jnp.abs(dr) <= dc),
        ]
    )


def _width(params: Params) -> Array:
    """The grid's width: one more than the last cell's column."""
    return params.cols[-1] + 1


def disc_masks(params: Params, position: Array) -> Array:
    """(4, cells) bool: each slot's sensor disc around `position`, clipped to the grid."""
    width = _width(params)
    dr = params.rows - position // width
    dc = params.cols - position % width
    d2 = (dr * dr + dc * dc).astype(params.disc_reach.dtype)
    return d2[None, :] <= params.disc_reach[:, None]


def neighbours(params: Params, state: State) -> Array:
    """(4,) the side neighbours of the agent's cell (`cells` off the grid), in MOVES order."""
    return params.bank.dest[state.world, state.position]


def statistics(params: Params, state: State) -> tuple[Array, Array, Array, Array, Array]:
    """(in_range (4,), percent known, average differential, immediate differential,
    immediates known) per slot and quadrant (4, 4); NaN where a differential is unknown."""
    cells = params.rows.shape[0]
    truth = params.bank.truth[state.world]
    known = state.known
    cones = quadrant_masks(params, state.position)
    grid_known = known[:, :cells]
    in_cone = grid_known[:, None, :] & cones[None, :, :]
    count = in_cone.sum(axis=2)
    total = jnp.where(in_cone, truth[:, None, :cells], 0.0).sum(axis=2)
    size = cones.sum(axis=1)
    percent = jnp.where(size > 0, count / jnp.maximum(size, 1), 1.0)
    here = jnp.where(known[:, state.position], truth[:, state.position], jnp.nan)
    average = jnp.where(count > 0, total * (1.0 / jnp.maximum(count, 1)) - here[:, None], jnp.nan)
    side = neighbours(params, state)
    side_known = known[:, side]
    value = jnp.where(side_known, truth[:, side], jnp.nan)
    immediate = value - here[:, None]
    discs = disc_masks(params, state.position)
    in_range = (grid_known & discs).sum(axis=1) / discs.sum(axis=1)
    return in_range, percent, average, immediate, side_known.sum(axis=1)


def encode(params: Params, state: State) -> Array:
    """The (102,) float32 observation of `state` (`scoutsim.sim.observation.encode`)."""
    in_range, percent, average, immediate, immediates = statistics(params, state)
    scales = params.scales[:, None]

    def differential(values: Array) -> tuple[Array, Array]:
        known = ~jnp.isnan(values)
        return known, jnp.clip(jnp.where(known, values, 0.0) / scales, -CLIP, CLIP)

    average_known, average_value = differential(average)
    immediate_known, immediate_value = differential(immediate)
    quadrants = jnp.stack([percent, average_known, average_value, immediate_known, immediate_value], axis=2)
    head = jnp.stack([jnp.ones(4), params.indicator, params.hazard, in_range, immediates / 4.0], axis=1)
    slots = jnp.concatenate([head, quadrants.reshape(4, 20)], axis=1)
    slots = jnp.where(params.present[:, None], slots, 0.0)
    weights = params.reward_weights
    vitals = jnp.stack([state.health / weights[4], state.energy / weights[5]])
    return jnp.concatenate([vitals, slots.reshape(-1)]).astype(jnp.float32)


def move_mask(params: Params, state: State) -> Array:
    """(4,) bool: the moves that stay on the grid and that the agent can pay for."""
    cells = params.rows.shape[0]
    on_grid = params.bank.dest[state.world, state.position] != cells
    return on_grid & (params.bank.cost[state.world, state.position] <= state.energy)


def action_mask(params: Params, state: State) -> Array:
    """(8,) bool: the valid actions (`Simulation.valid_actions` as
    `scoutsim.sim.observation.action_mask` lays them out); none once the operation has ended."""
    scans = params.present & (params.scan_cost <= state.energy)
    return jnp.concatenate([move_mask(params, state), scans]) & ~state.done
