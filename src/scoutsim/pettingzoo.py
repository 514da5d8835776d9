"""`ScoutParallelEnv`: a SCOUt team operation as a PettingZoo `ParallelEnv`, over the
kernel's `TeamSimulation` (no rule is re-implemented here; see docs/pettingzoo.md).

Agents are `agent_0` … `agent_{N-1}`, one per member of the team. Each has the
spaces of `ScoutEnv` (`scoutsim.gym.env`): a `Box` of `OBSERVATION_SIZE` numbers,
`scoutsim.sim.observation.encode` of the agent's own state, and `Discrete` over
`actions_for` its sensors. Each `reset` builds a new world from the template (its
seed drawn from the env's generator, or given in `options["world_seed"]`) and a
`TeamSimulation` (operation seed likewise, or `options["seed"]`), drawing both as
`ScoutEnv.reset` does, so a team of one is `ScoutEnv` step for step.

`step(actions)` takes one action index per live agent and makes it one kernel step
(`TeamSimulation.step`: simultaneous actions applied in the rotating order, blocked
moves, `None` for an agent that is out). Rewards are `ScoutEnv`'s, per agent: the
short-term reward of the agent's action minus `step_reward_offset`, plus, at the
agent's own end, `long_term_weight` times its long-term reward (the kernel's end of
that agent: `TeamEnd.agents[k]` when the team ends, resting on the team's goal
completion). An agent is terminated when it is out or the team operation ends, and
leaves `env.agents`; every live agent is truncated at `max_steps` env steps.

An invalid action (off the grid, unaffordable, or a scan with a sensor the agent
lacks) changes nothing, as in `ScoutEnv`: the kernel has no way to let one agent sit
a step out while the others act, so a joint action with an invalid action in it is
not applied at all. The agents that gave one earn `invalid_action_reward`, the
others 0, and `info["invalid_action"]` names the former; the env step still counts
towards `max_steps`. `info["action_mask"]` always holds the valid actions for the
next step; with it no joint action is ever refused.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from typing import Any

import numpy as np

from scoutsim import defaults
from scoutsim.compose import AgentConfig, Resolver
from scoutsim.errors import DependencyMissing, Invalid, ScoutError
from scoutsim.render import draw_ansi
from scoutsim.rules import Rules
from scoutsim.sim.events import Event
from scoutsim.sim.goals import get_goal
from scoutsim.sim.observation import CLIP, OBSERVATION_SIZE, action_mask, actions_for, encode
from scoutsim.sim.rewards import RewardConfig
from scoutsim.sim.team import MAX_AGENTS, Communication, TeamSimulation
from scoutsim.world.builder import build_world
from scoutsim.world.world import World

try:
    from gymnasium import spaces
    from gymnasium.utils import seeding
    from pettingzoo import ParallelEnv
except ImportError:
    raise DependencyMissing("pettingzoo", "pettingzoo", "The PettingZoo env (scoutsim.pettingzoo)") from None

__all__ = ["AGENT_PREFIX", "WORLD_CACHE", "ScoutParallelEnv", "parallel_env"]

AGENT_PREFIX = "agent_"
"""Agent k is named AGENT_PREFIX + str(k)."""
WORLD_CACHE = 1
"""Worlds an env keeps by world seed (the last one built, by default), as `ScoutEnv`."""
SEED_BOUND = 2**31 - 1
"""World and operation seeds are drawn from [0, SEED_BOUND), as `ScoutEnv` draws them."""


def _team_size(agents: object) -> int:
    if isinstance(agents, bool) or not isinstance(agents, int | np.integer):
        raise Invalid(f"agents must be a whole number of agents (1 to {MAX_AGENTS}), got {agents!r}")
    count = int(agents)
    if not 1 <= count <= MAX_AGENTS:
        raise Invalid(f"a team has 1 to {MAX_AGENTS} agents, got {count}")
    return count


class ScoutParallelEnv(ParallelEnv[str, np.ndarray, int]):
    """A team operation of `agents` agents (module docstring). The options are
    `ScoutEnv`'s (template, goal, sensors, max_steps, long_term_weight,
    invalid_action_reward, render_mode, rewards, step_reward_offset, rules,
    world_cache, energy, health), for every agent alike, plus `communication`
    (none, full or range:R) and `budget` (cells each agent may pass each teammate a
    step; None: no limit)."""

    metadata: dict[str, Any] = {  # noqa: RUF012 (PettingZoo's own attribute)
        "name": "scoutsim_team_v0",
        "render_modes": ["ansi"],
        "render_fps": 8,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        template: str = defaults.TEMPLATE,
        agents: int = 2,
        goal: str = defaults.GOAL,
        communication: str | Communication = "none",
        budget: int | None = None,
        sensors: str = ",".join(defaults.SENSORS),
        max_steps: int = 500,
        long_term_weight: float = 1.0,
        invalid_action_reward: float = 0.0,
        render_mode: str | None = None,
        rewards: RewardConfig | None = None,
        step_reward_offset: float = 0.0,
        rules: str | dict[str, Any] | Rules | None = None,
        world_cache: int = WORLD_CACHE,
        energy: float = defaults.ENERGY,
        health: float = defaults.HEALTH,
    ) -> None:
        count = _team_size(agents)
        if world_cache < 0:
            raise Invalid("world_cache must be 0 (no cache) or more worlds")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise Invalid(f"render_mode must be one of {self.metadata['render_modes']} or None, not {render_mode!r}")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer) or max_steps < 1:
            raise Invalid(f"max_steps must be a whole number of at least 1, got {max_steps!r}")
        if not isinstance(communication, str | Communication):
            raise Invalid(f"communication must be none, full or range:R (R cells), got {communication!r}")
        self.communication = Communication.parse(communication, budget)
        self.template_name = template
        self.template = Resolver().template(template)
        self.config = AgentConfig.of(goal=goal, sensors=sensors, rules=rules, energy=energy, health=health)
        self.goal_name = self.config.goal
        get_goal(self.goal_name)  # an unknown goal is refused here, not at the first reset
        self.agent = self.config.agent()
        self.rewards = rewards or self.config.rewards()
        self.max_steps = int(max_steps)
        self.long_term_weight = float(long_term_weight)
        self.invalid_action_reward = float(invalid_action_reward)
        self.step_reward_offset = float(step_reward_offset)
        self.render_mode = render_mode
        self.world_cache = world_cache
        self.actions = actions_for([sensor.name for sensor in self.agent.sensors])
        """The action of each index of every agent's action space."""
        self.possible_agents: list[str] = [f"{AGENT_PREFIX}{k}" for k in range(count)]
        self.agents: list[str] = []
        self._index = {agent: k for k, agent in enumerate(self.possible_agents)}
        self.observation_spaces = {
            agent: spaces.Box(low=-CLIP, high=CLIP, shape=(OBSERVATION_SIZE,), dtype=np.float32)
            for agent in self.possible_agents
        }
        self.action_spaces = {agent: spaces.Discrete(len(self.actions)) for agent in self.possible_agents}
        self._np_random: np.random.Generator | None = None
        self._team: TeamSimulation | None = None
        self.world: World | None = None
        self._steps = 0
        self._worlds: OrderedDict[int, World] = OrderedDict()

    # ---------- spaces and names ----------

    def _agent_index(self, agent: str) -> int:
        index = self._index.get(agent)
        if index is None:
            raise Invalid(f"unknown agent {agent!r}; this env's agents are {', '.join(self.possible_agents)}")
        return index

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[self.possible_agents[self._agent_index(agent)]]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[self.possible_agents[self._agent_index(agent)]]

    @property
    def np_random(self) -> np.random.Generator:
        """The generator of world and operation seeds (seeded by `reset(seed=...)`)."""
        if self._np_random is None:
            self._np_random, _ = seeding.np_random()
        return self._np_random

    @property
    def team(self) -> TeamSimulation:
        """The team operation of the current episode."""
        if self._team is None:
            raise ScoutError("call reset() before step()")
        return self._team

    # ---------- episodes ----------

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._np_random, _ = seeding.np_random(seed)
        options = options or {}
        world_seed = int(options.get("world_seed", self.np_random.integers(0, SEED_BOUND)))
        operation_seed = int(options.get("seed", self.np_random.integers(0, SEED_BOUND)))
        self.world = self._world(world_seed)
        self._team = TeamSimulation(
            self.world,
            [self.agent] * len(self.possible_agents),
            get_goal(self.goal_name),
            seed=operation_seed,
            rewards=self.rewards,
            max_actions=self.config.max_actions,
            rules=self.config.rules,
            communication=self.communication,
        )
        self._steps = 0
        self.agents = list(self.possible_agents)
        observations = {agent: self._observation(self._index[agent]) for agent in self.agents}
        infos = {
            agent: self._info(self._index[agent], world_seed=world_seed, seed=operation_seed) for agent in self.agents
        }
        return observations, infos

    def _world(self, world_seed: int) -> World:
        """The world of `world_seed`; the last `world_cache` built are kept (as `ScoutEnv`)."""
        world = self._worlds.get(world_seed)
        if world is None:
            world = build_world(self.template, world_seed, self.config.rules)
            if self.world_cache:
                self._worlds[world_seed] = world
                while len(self._worlds) > self.world_cache:
                    self._worlds.popitem(last=False)
        else:
            self._worlds.move_to_end(world_seed)
        return world

    def _action_names(self, actions: Mapping[str, Any]) -> dict[int, str]:
        """Each live agent's action by name, after checking that `actions` gives one
        action of its space for every live agent and none for anyone else."""
        if not isinstance(actions, Mapping):
            raise Invalid(f"give the actions as a dict of agent name to action index, not {type(actions).__name__}")
        live = set(self.agents)
        for agent in actions:
            if agent not in live:
                if agent in self._index:
                    raise Invalid(f"agent {agent!r} has left the episode (terminated or truncated) and takes no action")
                self._agent_index(agent)
        missing = [agent for agent in self.agents if agent not in actions]
        if missing:
            raise Invalid(f"give an action for every live agent; missing: {', '.join(missing)}")
        names: dict[int, str] = {}
        for agent in self.agents:
            action = actions[agent]
            try:
                index = int(action)
            except (TypeError, ValueError):
                raise Invalid(f"action {action!r} of {agent} is not an action index") from None
            if not 0 <= index < len(self.actions):
                raise Invalid(f"action {action!r} of {agent} is outside Discrete({len(self.actions)})")
            names[self._index[agent]] = self.actions[index]
        return names

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]]:
        team = self.team
        if not self.agents:
            raise ScoutError("the episode has ended; call reset()")
        names = self._action_names(actions)
        sims = team.sims
        invalid = {k for k, name in names.items() if name not in sims[k].valid_actions()}
        self._steps += 1
        events: list[Event | None] = [None] * len(sims)
        if not invalid:
            events = team.step([names.get(k) for k in range(len(sims))])
        observations: dict[str, np.ndarray] = {}
        rewards: dict[str, float] = {}
        terminations: dict[str, bool] = {}
        truncations: dict[str, bool] = {}
        infos: dict[str, dict[str, Any]] = {}
        for agent in self.agents:
            k = self._index[agent]
            event = events[k]
            if k in invalid:
                reward = self.invalid_action_reward
            elif event is None:
                reward = 0.0  # a teammate's invalid action held the whole step
            else:
                reward = float(event.short_term_reward) - self.step_reward_offset
                end = team.end.agents[k] if team.end is not None else sims[k].end
                if end is not None:
                    reward += self.long_term_weight * float(end.long_term_reward)
            terminated = sims[k].end is not None or team.end is not None
            observations[agent] = self._observation(k)
            rewards[agent] = reward
            terminations[agent] = terminated
            truncations[agent] = not terminated and self._steps >= self.max_steps
            infos[agent] = self._info(k, invalid_action=k in invalid, step_applied=not invalid)
        self.agents = [agent for agent in self.agents if not (terminations[agent] or truncations[agent])]
        return observations, rewards, terminations, truncations, infos

    # ---------- views ----------

    def action_mask(self, agent: str) -> np.ndarray:
        """The valid actions of `agent` now (int8; all zeros once it is out)."""
        return action_mask(self.team.sims[self._agent_index(agent)].valid_actions(), self.actions)

    def _observation(self, k: int) -> np.ndarray:
        return encode(self.team.sims[k].state(), self.rewards.max_health, self.rewards.max_energy)

    def _info(self, k: int, **extra: Any) -> dict[str, Any]:
        team = self.team
        sim = team.sims[k]
        info: dict[str, Any] = {
            "action_mask": action_mask(sim.valid_actions(), self.actions),
            "goal_completion": team.goal_completion() * 100.0,
            "agent_goal_completion": sim.goal_completion() * 100.0,
            "health": sim.health,
            "energy": sim.energy,
            "actions": len(sim.events),
            "position": sim.row_col,
            "team_steps": team.steps,
        }
        if sim.end is not None:
            info["end_reason"] = sim.end.reason
            info["long_term_reward"] = float(sim.end.long_term_reward)
        if team.end is not None:
            info["team_end_reason"] = team.end.reason
        info.update(extra)
        return info

    def render(self) -> str | None:
        """`ansi`: each agent's own view (`scoutsim.render.draw_ansi`: its position,
        the cells it knows, its reserves), one panel per agent; None without a
        render mode or before `reset`."""
        if self._team is None or self.world is None or self.render_mode is None:
            return None
        world = self.world
        return "\n".join(
            f"{agent}\n{draw_ansi(world, sim)}" for agent, sim in zip(self.possible_agents, self._team.sims)
        )

    def close(self) -> None:
        self._worlds.clear()


def parallel_env(
    template: str = defaults.TEMPLATE,
    agents: int = 2,
    goal: str = defaults.GOAL,
    communication: str | Communication = "none",
    **options: Any,
) -> ScoutParallelEnv:
    """A team operation as a PettingZoo ParallelEnv: `agents` agents in worlds of
    `template`, after `goal`, sharing knowledge by `communication` (none, full or
    range:R); `options` are `ScoutParallelEnv`'s (budget, sensors, max_steps, ...)."""
    return ScoutParallelEnv(template, agents, goal, communication, **options)
