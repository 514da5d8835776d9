"""Teams in the composition layer (docs/teams.md): `TeamConfig`, the team table of an
operation or a batch, and `build_team_operation`, which turns an `OperationConfig`
with a team into a `TeamSimulation` and one controller per agent."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from scoutsim import defaults
from scoutsim.compose.config import (
    AgentConfig,
    TeamConfig,
    agent_for,
    build_world,
    check_world_rules,
    controller_context,
    resolve_controller_spec,
)
from scoutsim.controllers.base import ControllerContext, make_controller
from scoutsim.sim.goals import get_goal
from scoutsim.sim.team import TeamResult, TeamSimulation, run_team_operation

if TYPE_CHECKING:
    from scoutsim.agent.body import AgentSpec
    from scoutsim.compose.config import OperationConfig
    from scoutsim.compose.resolve import Resolver
    from scoutsim.controllers.base import Controller
    from scoutsim.sim.rewards import RewardConfig
    from scoutsim.world.world import World


def member_agent(config: AgentConfig, team: TeamConfig, k: int) -> AgentSpec:
    """Agent k's body: the operation's, with its member's sensors and reserves."""
    member = team.members[k] if team.members else None
    if member is None:
        return config.agent()
    return agent_for(
        member.sensors if member.sensors is not None else config.sensors,
        member.energy if member.energy is not None else config.energy,
        member.health if member.health is not None else config.health,
    )


def member_rewards(config: AgentConfig, agent: AgentSpec) -> RewardConfig:
    """The reward set-up of `config`, counting this agent's own reserves as 1.0."""
    rewards = config.rewards()
    if (agent.energy, agent.health) != (rewards.max_energy, rewards.max_health):
        rewards = rewards.model_copy(update={"max_energy": agent.energy, "max_health": agent.health})
    return rewards


@dataclass
class TeamOperation:
    """A configured team operation: the world, the TeamSimulation, one controller per
    agent and the metadata its log records."""

    config: OperationConfig
    world: World
    team: TeamSimulation
    controllers: list[Controller]
    specs: list[str]

    @property
    def metadata(self) -> dict[str, Any]:
        c = self.config
        team = c.team or TeamConfig()
        return {
            "template": self.world.template,
            "world_seed": self.world.seed,
            "seed": c.seed,
            "goal": c.goal,
            "controller": c.label or ",".join(dict.fromkeys(self.specs)),
            "controllers": list(self.specs),
            "sensors": list(c.sensors),
            "variation": c.variation,
            "rules": c.rules.to_dict(),
            "team": team.describe(),
            "starts": [list(sim.start) for sim in self.team.sims],
            **({"energy": c.energy} if c.energy != defaults.ENERGY else {}),
            **({"health": c.health} if c.health != defaults.HEALTH else {}),
        }

    def run(self) -> TeamResult:
        return run_team_operation(self.team, self.controllers, self.metadata)


def team_simulation(
    config: OperationConfig, world: World, starts: Sequence[tuple[int, int] | None] | None = None
) -> TeamSimulation:
    """The TeamSimulation of `config`'s team (a team of one without one) in `world`:
    each member's body and reward set-up, the operation's goal, seed, cap and rules."""
    team = config.team or TeamConfig()
    agents = [member_agent(config, team, k) for k in range(team.agents)]
    return TeamSimulation(
        world,
        agents,
        get_goal(config.goal),
        seed=config.seed,
        rewards=[member_rewards(config, agent) for agent in agents],
        max_actions=config.max_actions,
        starts=starts,
        rules=config.rules,
        communication=team.model(),
    )


def build_team_operation(
    config: OperationConfig, resolver: Resolver | None = None, world: World | None = None
) -> TeamOperation:
    """`config` with its team (a team of one when it has none) as a ready
    TeamSimulation and controllers."""
    team = config.team or TeamConfig()
    world = world if world is not None else build_world(config, resolver)
    check_world_rules(world, config.rules)
    starts: list[tuple[int, int] | None] = [
        (team.members[k].start if team.members else None) for k in range(team.agents)
    ]
    if config.start is not None and starts[0] is None:
        starts[0] = config.start
    sim = team_simulation(config, world, starts if any(s is not None for s in starts) else None)
    agents = [s.agent for s in sim.sims]
    specs = [team.controller_for(k, config.controller) for k in range(team.agents)]
    controllers = []
    base = controller_context(config, world)
    for k, spec in enumerate(specs):
        context = base if agents[k] == base.agent else _with_agent(base, agents[k])
        controllers.append(make_controller(resolve_controller_spec(spec, resolver), context))
    return TeamOperation(config, world, sim, controllers, specs)


def _with_agent(context: ControllerContext, agent: AgentSpec) -> ControllerContext:
    return replace(context, agent=agent, sensors=tuple(s.name for s in agent.sensors))
