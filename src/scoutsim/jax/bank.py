"""The world bank and the parameters of the JAX env, built on the host with the numpy
kernel's own functions (`moves_from`, `Durability.damages`, `start_candidates`), so
the static numbers — move costs, failures, fall damage, cell damage, start cells —
are the kernel's to the bit; only the operation itself runs in JAX."""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from scoutsim.agent.body import AgentSpec
from scoutsim.agent.geometry import disc_radius_cells
from scoutsim.errors import ScoutError
from scoutsim.jax.types import Bank, Params
from scoutsim.rules import Rules
from scoutsim.rules.switches import WORLD_ONLY
from scoutsim.sim.goals import FindHuman, MapWater
from scoutsim.sim.moves import moves_from
from scoutsim.sim.observation import SCALES, SLOT_ELEMENTS, SLOTS
from scoutsim.sim.rewards import RewardConfig
from scoutsim.sim.start import start_candidates
from scoutsim.world.layers import neighbours8
from scoutsim.world.world import World

GOALS = {FindHuman.name: FindHuman, MapWater.name: MapWater}
NO_CAP = np.iinfo(np.int32).max


def _float(values: object) -> jax.Array:
    """An array of JAX's default float type: float32, or float64 under `jax.enable_x64`."""
    return jnp.asarray(values, dtype=jax.dtypes.canonicalize_dtype(jnp.float64))


WORLD_SWITCHES = WORLD_ONLY
"""The scout-2018 switches the JAX env runs: the bank holds the builder's worlds, so
their layers are the numpy kernel's. The others change a step, the state or a
reward, and are refused."""


def check_supported(agent: AgentSpec, goal: str, rules: Rules | None) -> None:
    """Raise a clear error for what this JAX env does not model."""
    unsupported = sorted(set(rules.enabled) - WORLD_SWITCHES) if rules is not None else []
    if unsupported:
        raise ScoutError(
            "the JAX env implements the thesis rules and the world switches "
            f"({', '.join(sorted(WORLD_SWITCHES))}) only; the scout-2018 switches "
            f"{', '.join(unsupported)} are not in it yet — use the Gymnasium env (scoutsim.gym)"
        )
    if goal not in GOALS:
        raise ScoutError(f"the JAX env has the goals {', '.join(GOALS)}, not {goal!r}")
    for sensor in agent.sensors:
        if sensor.element_type not in SLOT_ELEMENTS or sensor.name != SLOTS[SLOT_ELEMENTS.index(sensor.element_type)]:
            raise ScoutError(
                f"the JAX env takes the observation's sensors ({', '.join(SLOTS)}), not {sensor.name!r} "
                f"measuring {sensor.element_type!r}"
            )


def _move_tables(world: World, agent: AgentSpec) -> tuple[np.ndarray, ...]:
    cells = world.height * world.width
    elevation = world.layers.get("Elevation")
    flat = np.zeros(cells) if elevation is None else np.ascontiguousarray(elevation.ravel())
    dest = np.empty((cells, 4), dtype=np.int32)
    cost, fall = np.empty((cells, 4)), np.empty((cells, 4))
    fail = np.empty((cells, 4), dtype=bool)
    for position in range(cells):
        moves = moves_from(position, world.width, cells, flat, world.scale, agent.mobility, False)
        dest[position], cost[position], fail[position], fall[position] = moves[:4]
    return dest, cost, fail, fall


def cell_damage(world: World, agent: AgentSpec) -> tuple[np.ndarray, np.ndarray]:
    """Every cell's durability damage, summed in the kernel's order, and its hazard cells."""
    damage = np.zeros(world.height * world.width)
    for durability in agent.durabilities:
        layer = world.layers.get(durability.element_type)
        if layer is not None:
            damage += durability.damages(layer.ravel())
    hazard = damage > 0
    if "Water Depth" in world.layers:
        hazard |= world.layers["Water Depth"].ravel() > 0
    return damage, hazard


def _world_tables(world: World, agent: AgentSpec, goal: str) -> dict[str, np.ndarray]:
    cells = world.height * world.width
    truth = np.zeros((len(SLOTS), cells + 1))
    carried = {sensor.element_type for sensor in agent.sensors}
    for slot, element in enumerate(SLOT_ELEMENTS):
        if element in carried:
            if element not in world.layers:
                raise ScoutError(f"the agent's {element!r} sensor has no layer in world {world.name!r}")
            truth[slot, :cells] = world.layers[element].ravel()
    dest, cost, fail, fall = _move_tables(world, agent)
    damage, hazard = cell_damage(world, agent)
    human = world.anomaly_mask(FindHuman.anomaly)
    if goal == FindHuman.name and not human.any():
        raise ScoutError(f"goal {goal!r} needs a Human anomaly, and world {world.name!r} has none")
    if goal == MapWater.name and MapWater.element not in world.layers:
        raise ScoutError(f"goal {goal!r} needs a {MapWater.element!r} layer, and world {world.name!r} has none")
    _, preferred = start_candidates(world, hazard, damage.tolist(), False)
    if not preferred:
        raise ScoutError(f"world {world.name!r} has no cell an agent can start on")
    starts = np.zeros(cells, dtype=np.int32)
    starts[: preferred[0].size] = preferred[0]
    return {
        "truth": truth,
        "dest": dest,
        "cost": cost,
        "fail": fail,
        "fall": fall,
        "damage": damage,
        "near_human": (human | neighbours8(human)).ravel(),
        "starts": starts,
        "start_count": np.int32(preferred[0].size),
    }


def world_bank(worlds: Sequence[World], agent: AgentSpec, goal: str) -> Bank:
    """The worlds' tables stacked into device arrays (the worlds must share a shape and scale)."""
    if not worlds:
        raise ScoutError("a world bank needs at least one world")
    shape = (worlds[0].height, worlds[0].width, worlds[0].scale)
    for world in worlds:
        if (world.height, world.width, world.scale) != shape:
            raise ScoutError(
                f"a world bank's worlds share one shape and scale: {world.name!r} is "
                f"{world.height}x{world.width} at {world.scale} ft, not {shape[0]}x{shape[1]} at {shape[2]} ft"
            )
    tables = [_world_tables(world, agent, goal) for world in worlds]
    stacked = {name: np.stack([t[name] for t in tables]) for name in tables[0]}
    return Bank(
        truth=_float(stacked["truth"]),
        dest=jnp.asarray(stacked["dest"]),
        cost=_float(stacked["cost"]),
        fail=jnp.asarray(stacked["fail"]),
        fall=_float(stacked["fall"]),
        damage=_float(stacked["damage"]),
        near_human=jnp.asarray(stacked["near_human"]),
        starts=jnp.asarray(stacked["starts"]),
        start_count=jnp.asarray(stacked["start_count"]),
    )


def make_params(
    worlds: Sequence[World],
    agent: AgentSpec,
    goal: str,
    rewards: RewardConfig | None = None,
    *,
    rules: Rules | None = None,
    max_actions: int | None = None,
    max_steps: int = 500,
    long_term_weight: float = 1.0,
    step_reward_offset: float = 0.0,
    invalid_action_reward: float = 0.0,
) -> Params:
    """The JAX env's parameters: `worlds` (from `scoutsim.world.build_world`) in a bank,
    the agent, the goal ("find-human" or "map-water") and the Gymnasium env's reward
    settings (the same names and defaults as `ScoutEnv`)."""
    check_supported(agent, goal, rules)
    if max_steps < 1 or (max_actions is not None and max_actions < 1):
        raise ScoutError("max_steps and max_actions must be at least 1")
    config = rewards or RewardConfig()
    scale = worlds[0].scale if worlds else 1.0
    by_slot = {SLOTS.index(sensor.name): sensor for sensor in agent.sensors}
    present = np.array([slot in by_slot for slot in range(len(SLOTS))])
    radii = np.array([disc_radius_cells(by_slot[s].range, scale) if s in by_slot else 1.0 for s in range(len(SLOTS))])
    cost = [by_slot[s].energy_expense * agent.scan_energy_factor if s in by_slot else 0.0 for s in range(len(SLOTS))]
    w_short = (config.short_health_weight, config.short_energy_weight, config.short_action_weight)
    w_long = (config.goal_weight, config.long_health_weight, config.long_energy_weight)
    bank = world_bank(worlds, agent, goal)
    cells = int(bank.damage.shape[1])
    width = worlds[0].width
    indices = np.arange(cells, dtype=np.int32)
    return Params(
        bank=bank,
        rows=jnp.asarray(indices // width),
        cols=jnp.asarray(indices % width),
        present=jnp.asarray(present),
        indicator=jnp.asarray([element in GOALS[goal].indicators for element in SLOT_ELEMENTS]) & present,
        hazard=jnp.asarray([by_slot[s].hazard if s in by_slot else False for s in range(len(SLOTS))]),
        scan_cost=_float(cost),
        disc_reach=_float(radii * radii + 1e-9),
        scales=_float(SCALES),
        health=_float(agent.health),
        energy=_float(agent.energy),
        reward_weights=_float([*w_short, sum(w_short) or 1.0, config.max_health, config.max_energy]),
        long_term_weights=_float([*w_long, sum(w_long)]),
        goal_requires_health=jnp.asarray(config.goal_reward_requires_health),
        map_water=jnp.asarray(goal == MapWater.name),
        max_actions=jnp.asarray(NO_CAP if max_actions is None else max_actions, dtype=jnp.int32),
        max_steps=jnp.asarray(max_steps, dtype=jnp.int32),
        long_term_weight=_float(long_term_weight),
        step_reward_offset=_float(step_reward_offset),
        invalid_action_reward=_float(invalid_action_reward),
    )
