"""Team operations in JAX: N agents in one world (`scoutsim.sim.team`'s model, docs/gym.md,
"Teams"), as pure `reset`/`step` over fixed-shape arrays with a leading agent axis,
`jit`- and `vmap`-able. The team size N and the communication model are static (one
compiled shape per N and model); everything else is the single-agent env's.

A step takes one action per agent, chosen on the state at the start of the step, and
applies them one agent at a time in a rotating order (step t starts with agent t mod N)
through the single-agent `_apply`; a move into a cell another agent stands on (after the
earlier agents' moves of the step) fails as a too-steep move does (the move's energy is
paid, the agent stays). An agent that is out (health or energy 0, nothing affordable, or
its own goal or action cap reached) keeps its cell and acts no more; its action mask is
all False. Knowledge: `none` (each agent's own scans), `full` (one shared map: every scan
is every agent's at once, so a later agent of the step scans against the earlier agents'
fresh scans) or `range:R` (at the end of each step, from one snapshot of the positions,
each sender in index order passes all it knows to every teammate within R cells,
Euclidean, as `TeamSimulation._exchange` does); the message budget of the numpy kernel is
not supported. The team's goal completion is Find Human's "any agent next to the Human"
or Map Water's share of cells whose water depth some agent knows; the team ends on its
goal, when every agent is out, or at the action cap (a team of one ends as its agent does,
so it is the single-agent env bit for bit).

Rewards (per agent, for learning): the agent's own algorithm-1 reward minus
`step_reward_offset` for a step it acted in (0 when out, `invalid_action_reward` for an
invalid action, which changes nothing for that agent), plus at the team's end
`long_term_weight` times algorithm 2 of the team's completion and the agent's own health
and energy (the numpy kernel settles every agent on the team's outcome).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from scoutsim.errors import ScoutError
from scoutsim.jax.env import ACTION_CAP, GOAL, _apply, _completion, long_term_reward
from scoutsim.jax.observation import action_mask, encode
from scoutsim.jax.types import END_REASONS, Array, Params, State
from scoutsim.sim.team import MAX_AGENTS, Communication

OUT = len(END_REASONS)
TEAM_END_REASONS = (*END_REASONS, "out")
"""`TeamState.end_reason` codes: 0 while the team operates, else the numpy kernel's
`TeamEnd.reason` (a team of one: its agent's reason, health, goal, energy or action-cap;
a larger team: goal, action-cap or out)."""
MODELS = ("none", "full", "range")


@jax.tree_util.register_static
@dataclasses.dataclass(frozen=True)
class Team:
    """The static shape of a team: `agents` (N) and the communication model (`none`,
    `full`, or `range` with `reach` cells). A pytree without leaves, so it rides inside
    `TeamParams` through `jit` and `vmap` (a new team compiles anew)."""

    agents: int
    model: str = "none"
    reach: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.agents, bool) or not isinstance(self.agents, int) or not 1 <= self.agents <= MAX_AGENTS:
            raise ScoutError(f"a team has 1 to {MAX_AGENTS} agents, got {self.agents!r}")
        if self.model not in MODELS:
            raise ScoutError(
                f"the JAX team env has the communication models none, full and range:R, not {self.model!r}"
            )
        if (self.model == "range") != (self.reach is not None):
            raise ScoutError("give a reach (cells, at least 1) with range communication, and only with it")
        if self.reach is not None and (not math.isfinite(self.reach) or self.reach < 1):
            raise ScoutError(f"communication range must be a number of cells of at least 1, got {self.reach!r}")

    @classmethod
    def of(cls, agents: int, communication: str | Communication | None = None) -> Team:
        """A team from the numpy kernel's `Communication` (or its text: none, full,
        range:R); a message budget is refused."""
        parsed = Communication.parse(communication)
        if parsed.budget is not None:
            raise ScoutError("the JAX team env has no message budget (the numpy kernel's TeamSimulation does)")
        return cls(agents, parsed.model, parsed.range)

    @property
    def maps(self) -> int:
        """Internal maps held: one shared map under full communication, else one per agent."""
        return 1 if self.model == "full" else self.agents

    @property
    def exchanges(self) -> bool:
        return self.model == "range" and self.agents > 1

    @property
    def reach_cells2(self) -> int:
        """The largest squared distance (whole cells) within range."""
        return math.floor((self.reach or 0.0) ** 2)

    def label(self) -> str:
        model = f"range:{self.reach:g}" if self.model == "range" else self.model
        return f"{self.agents} agents, {model}"


class TeamParams(NamedTuple):
    """The single-agent env's parameters (every agent has the same body and sensors)
    and the static `Team`."""

    env: Params
    team: Team


class TeamState(NamedTuple):
    """One team operation in progress (N agents, M maps: 1 under full communication, else N)."""

    world: Array
    """int32 index into the bank."""
    position: Array
    """(N,) int32 flat cell of each agent."""
    health: Array
    """(N,)"""
    energy: Array
    """(N,)"""
    known: Array
    """(M, 4, cells + 1) bool: each agent's internal map, or the one shared map."""
    visited: Array
    """(N, cells + 1) bool: the cells each agent has stood on."""
    actions: Array
    """(N,) int32 actions each agent applied."""
    agent_completion: Array
    """(N,) each agent's own goal completion (as its `Simulation` keeps it)."""
    out: Array
    """(N,) bool: the agent has ended its own operation and acts no more."""
    agent_reason: Array
    """(N,) int32 `END_REASONS` code of why it is out (0 while it acts)."""
    steps: Array
    """int32 team steps taken (the rotating order, the cap and truncation read it)."""
    completion: Array
    """The team's goal completion in [0, 1]."""
    done: Array
    """bool: the team operation has ended (further steps change nothing)."""
    end_reason: Array
    """int32 code into `TEAM_END_REASONS`."""


class TeamTimeStep(NamedTuple):
    """What `reset` and `step` return beside the state."""

    observation: Array
    """(N, 102) float32: each agent's observation (`scoutsim.sim.observation`'s layout)."""
    action_mask: Array
    """(N, 8) bool: each agent's valid actions (all False for an out agent or an ended team)."""
    reward: Array
    """(N,) each agent's reward for the step."""
    terminated: Array
    truncated: Array
    invalid_action: Array
    """(N,) bool: an acting agent's action was invalid (nothing changed for it)."""
    health: Array
    energy: Array
    position: Array
    out: Array
    goal_completion: Array
    """The team's, in [0, 1]."""
    steps: Array
    end_reason: Array


def make_team(params: Params, agents: int, communication: str | Communication | None = None) -> TeamParams:
    """Team parameters over the single-agent env's `params` (`make_params`,
    `make_params_for`); every bank world needs at least `agents` start cells."""
    team = Team.of(agents, communication)
    fewest = int(jnp.min(params.bank.start_count))
    if fewest < team.agents:
        raise ScoutError(f"a bank world has {fewest} start cells, fewer than the team's {team.agents} agents")
    return TeamParams(params, team)


def agent_states(tp: TeamParams, state: TeamState) -> State:
    """The single-agent `State` of every agent, stacked on a leading agent axis (an
    out agent, or every agent of an ended team, reads as done)."""
    n = tp.team.agents
    known = state.known if tp.team.maps == n else jnp.broadcast_to(state.known, (n, *state.known.shape[1:]))
    return State(
        world=jnp.broadcast_to(state.world, (n,)),
        position=state.position,
        health=state.health,
        energy=state.energy,
        known=known,
        visited=state.visited,
        actions=state.actions,
        steps=jnp.broadcast_to(state.steps, (n,)),
        completion=state.agent_completion,
        done=state.out | state.done,
        end_reason=state.agent_reason,
    )


def _agent(tp: TeamParams, state: TeamState, k: Array) -> State:
    """Agent `k`'s single-agent `State` (k traced)."""
    m = k if tp.team.maps == tp.team.agents else 0
    return State(
        world=state.world,
        position=state.position[k],
        health=state.health[k],
        energy=state.energy[k],
        known=state.known[m],
        visited=state.visited[k],
        actions=state.actions[k],
        steps=state.steps,
        completion=state.agent_completion[k],
        done=state.out[k] | state.done,
        end_reason=state.agent_reason[k],
    )


def _put(tp: TeamParams, state: TeamState, k: Array, agent: State) -> TeamState:
    """`state` with agent `k`'s fields (and its map, or the shared one) from `agent`."""
    m = k if tp.team.maps == tp.team.agents else 0
    return state._replace(
        position=state.position.at[k].set(agent.position),
        health=state.health.at[k].set(agent.health),
        energy=state.energy.at[k].set(agent.energy),
        known=state.known.at[m].set(agent.known),
        visited=state.visited.at[k].set(agent.visited),
        actions=state.actions.at[k].set(agent.actions),
        agent_completion=state.agent_completion.at[k].set(agent.completion),
        out=state.out.at[k].set(agent.done),
        agent_reason=state.agent_reason.at[k].set(agent.end_reason),
    )


def _team_completion(tp: TeamParams, state: TeamState) -> Array:
    """Find Human: the best agent's (1 when any agent is next to the Human); Map Water:
    the share of cells whose water depth some agent knows."""
    cells = tp.env.rows.shape[0]
    water = state.known[:, 1, :cells].any(axis=0).sum() / cells
    return jnp.where(tp.env.map_water, water.astype(state.agent_completion.dtype), state.agent_completion.max())


def observe(tp: TeamParams, state: TeamState) -> tuple[Array, Array]:
    """(observations (N, 102), action masks (N, 8)) of every agent."""
    agents = agent_states(tp, state)
    observation = jax.vmap(encode, in_axes=(None, 0))(tp.env, agents)
    mask = jax.vmap(action_mask, in_axes=(None, 0))(tp.env, agents)
    return observation, mask


def _timestep(tp: TeamParams, state: TeamState, reward: Array, invalid: Array, terminated: Array, truncated: Array):
    observation, mask = observe(tp, state)
    return TeamTimeStep(
        observation=observation,
        action_mask=mask,
        reward=reward,
        terminated=terminated,
        truncated=truncated,
        invalid_action=invalid,
        health=state.health,
        energy=state.energy,
        position=state.position,
        out=state.out,
        goal_completion=state.completion,
        steps=state.steps,
        end_reason=state.end_reason,
    )


def _fresh(tp: TeamParams, world: Array | int, positions: Array) -> TeamState:
    params, team = tp.env, tp.team
    cells = params.rows.shape[0]
    n = team.agents
    world = jnp.asarray(world, dtype=jnp.int32)
    positions = jnp.asarray(positions, dtype=jnp.int32).reshape(n)
    known = jnp.zeros((team.maps, 4, cells + 1), dtype=bool)
    own = jax.vmap(lambda p: _completion(params, world, p, known[0]))(positions)
    state = TeamState(
        world=world,
        position=positions,
        health=jnp.broadcast_to(params.health, (n,)),
        energy=jnp.broadcast_to(params.energy, (n,)),
        known=known,
        visited=jnp.zeros((n, cells + 1), dtype=bool).at[jnp.arange(n), positions].set(True),
        actions=jnp.zeros(n, dtype=jnp.int32),
        agent_completion=own,
        out=jnp.zeros(n, dtype=bool),
        agent_reason=jnp.zeros(n, dtype=jnp.int32),
        steps=jnp.int32(0),
        completion=own.max(),
        done=jnp.bool_(False),
        end_reason=jnp.int32(0),
    )
    return state._replace(completion=_team_completion(tp, state))


def _first(tp: TeamParams, state: TeamState) -> TeamTimeStep:
    zeros = jnp.zeros(tp.team.agents, dtype=tp.env.health.dtype)
    no = jnp.zeros(tp.team.agents, dtype=bool)
    return _timestep(tp, state, zeros, no, jnp.bool_(False), jnp.bool_(False))


def reset_at(tp: TeamParams, world: Array | int, positions: Array) -> tuple[TeamState, TeamTimeStep]:
    """A new team operation in bank world `world` with agent k on flat cell `positions[k]`
    (the cells must differ)."""
    state = _fresh(tp, world, positions)
    return state, _first(tp, state)


def _draw(key: Array, tp: TeamParams) -> TeamState:
    """A bank world and N different start cells of it, uniformly (without replacement)."""
    bank = tp.env.bank
    world_key, start_key = jax.random.split(key)
    world = jax.random.randint(world_key, (), 0, bank.start_count.shape[0])
    slots = bank.starts.shape[1]
    scores = jnp.where(jnp.arange(slots) < bank.start_count[world], jax.random.uniform(start_key, (slots,)), -1.0)
    _, chosen = jax.lax.top_k(scores, tp.team.agents)
    return _fresh(tp, world, bank.starts[world, chosen])


def reset(key: Array, tp: TeamParams) -> tuple[TeamState, TeamTimeStep]:
    """A new team operation: a bank world and N different start cells of it (the start
    rule of docs/spec.md), drawn uniformly by `key`."""
    state = _draw(key, tp)
    return state, _first(tp, state)


def _exchange(tp: TeamParams, state: TeamState) -> Array:
    """Range communication at the end of a step: from one snapshot of the positions,
    sender 0, 1, ... in turn passes all it knows to every teammate within range."""
    width = tp.env.cols[-1] + 1
    rows, cols = state.position // width, state.position % width
    d2 = (rows[:, None] - rows[None, :]) ** 2 + (cols[:, None] - cols[None, :]) ** 2
    hears = (d2 <= tp.team.reach_cells2) & ~jnp.eye(tp.team.agents, dtype=bool)
    known = state.known
    for sender in range(tp.team.agents):
        known = known | (hears[sender][:, None, None] & known[sender][None])
    return known


def _select(condition: Array, new: TeamState | State, old: TeamState | State):
    """`new` where `condition`, else `old`, leaf by leaf."""
    return jax.tree.map(lambda a, b: jnp.where(condition, a, b), new, old)


def _advance(tp: TeamParams, state: TeamState, actions: Array) -> tuple[TeamState, Array, Array]:
    """The team step's dynamics: (next state, each agent's reward, invalid flags)."""
    params, team = tp.env, tp.team
    n = team.agents
    actions = jnp.asarray(actions, dtype=jnp.int32).reshape(n)
    dtype = params.health.dtype
    rewards = jnp.zeros(n, dtype=dtype)
    invalid = jnp.zeros(n, dtype=bool)
    current = state
    for i in range(n):  # the rotating order: step t starts with agent t mod N
        k = (state.steps + i) % n
        agent = _agent(tp, current, k)
        action = actions[k]
        acting = ~agent.done
        valid = action_mask(params, agent)[jnp.clip(action, 0, 7)] & (action >= 0) & (action < 8)
        dest = params.bank.dest[agent.world, agent.position, jnp.clip(action, 0, 3)]
        blocked = (current.position == dest).any()  # a teammate's cell (never the agent's own)
        after, short = _apply(params, agent, action, blocked)
        kept = _select(valid, after, agent)
        current = _put(tp, current, k, kept)  # an ended team's state is restored below
        reward = jnp.where(
            valid, short - params.step_reward_offset, jnp.where(acting, params.invalid_action_reward, 0.0)
        )
        rewards = rewards.at[k].set(reward.astype(dtype))
        invalid = invalid.at[k].set(acting & ~valid)
    if team.exchanges:
        current = current._replace(known=_exchange(tp, current))
    steps = current.steps + 1
    current = current._replace(steps=steps)
    completion = _team_completion(tp, current)
    if n == 1:
        reason = jnp.where(current.out[0], current.agent_reason[0], 0)
    else:
        reason = jnp.select(
            [completion >= 1.0, steps >= params.max_actions, current.out.all()], [GOAL, ACTION_CAP, OUT], 0
        )
    done = reason > 0
    current = current._replace(completion=completion, done=done, end_reason=reason.astype(jnp.int32))
    settled = agent_states(tp, current)._replace(completion=jnp.broadcast_to(completion, (n,)))
    final = jax.vmap(long_term_reward, in_axes=(None, 0))(params, settled)
    rewards = rewards + jnp.where(done, params.long_term_weight, 0.0) * final
    current = _select(state.done, state, current)
    rewards = jnp.where(state.done, 0.0, rewards).astype(dtype)
    return current, rewards, invalid & ~state.done


def _ends(tp: TeamParams, after: TeamState) -> tuple[Array, Array]:
    """(terminated, truncated) of a step from `before` to `after`."""
    truncated = ~after.done & (after.steps >= tp.env.max_steps)
    return after.done, truncated


def step(state: TeamState, actions: Array, tp: TeamParams) -> tuple[TeamState, TeamTimeStep]:
    """One team step of `actions` (N,): agent k's action 0-3 move north, south, west,
    east, 4-7 scan (ignored for an out agent); a step after the team's end changes
    nothing and earns 0."""
    after, rewards, invalid = _advance(tp, state, actions)
    terminated, truncated = _ends(tp, after)
    return after, _timestep(tp, after, rewards, invalid, terminated, truncated)


def auto_reset(key: Array, tp: TeamParams, state: TeamState, timestep: TeamTimeStep) -> tuple[TeamState, TeamTimeStep]:
    """Where the timestep ended or truncated the team operation, a fresh one from `key`
    (its first timestep, with the ending step's reward, terminated and truncated kept)."""
    fresh, first = reset(key, tp)
    ended = timestep.terminated | timestep.truncated
    state = jax.tree.map(lambda new, old: jnp.where(ended, new, old), fresh, state)
    kept = first._replace(reward=timestep.reward, terminated=timestep.terminated, truncated=timestep.truncated)
    return state, jax.tree.map(lambda new, old: jnp.where(ended, new, old), kept, timestep)


def step_auto_reset(key: Array, state: TeamState, actions: Array, tp: TeamParams) -> tuple[TeamState, TeamTimeStep]:
    """`step` then `auto_reset`, with the observations computed once (of the state that
    is kept): what batched rollouts use."""
    after, rewards, invalid = _advance(tp, state, actions)
    terminated, truncated = _ends(tp, after)
    fresh = _draw(key, tp)
    ended = terminated | truncated
    kept = jax.tree.map(lambda new, old: jnp.where(ended, new, old), fresh, after)
    return kept, _timestep(tp, kept, rewards, invalid, terminated, truncated)


class TeamEnvironment:
    """The JAX team env with its parameters bound: `reset(key)`, `step(state, actions)`
    and `reset_at(world, positions)`, jitted; `vmap` the module's functions for a batch."""

    def __init__(self, tp: TeamParams) -> None:
        self.params = tp
        self.reset = jax.jit(lambda key: reset(key, self.params))
        self.step = jax.jit(lambda state, actions: step(state, actions, self.params))
        self.reset_at = jax.jit(lambda world, positions: reset_at(self.params, world, positions))

    @property
    def agents(self) -> int:
        return self.params.team.agents

    @property
    def num_actions(self) -> int:
        return 8

    @property
    def observation_size(self) -> int:
        return 102

    def __repr__(self) -> str:
        worlds, _, cells = self.params.env.bank.truth.shape
        return f"TeamEnvironment({self.params.team.label()}, worlds={worlds}, cells={cells - 1})"
