"""The composition layer: typed descriptions of operations and batches, the one
builder that turns them into Simulations and controllers, the one resolver for
templates, worlds and memories (every default is in `scoutsim.defaults`)."""

from scoutsim.compose.config import (
    AgentConfig,
    BatchConfig,
    MemberConfig,
    Operation,
    OperationConfig,
    TeamConfig,
    agent_for,
    build_operation,
    build_world,
    controller_context,
    record_operation,
    resolve_controller_spec,
    rewards_for,
    simulation,
)
from scoutsim.compose.resolve import MEMORY_SUFFIX, WEIGHTS_SUFFIX, Resolver, TemplateRef
from scoutsim.compose.team import TeamOperation, build_team_operation

__all__ = [
    "MEMORY_SUFFIX",
    "WEIGHTS_SUFFIX",
    "AgentConfig",
    "BatchConfig",
    "MemberConfig",
    "Operation",
    "OperationConfig",
    "Resolver",
    "TeamConfig",
    "TeamOperation",
    "TemplateRef",
    "agent_for",
    "build_operation",
    "build_team_operation",
    "build_world",
    "controller_context",
    "record_operation",
    "resolve_controller_spec",
    "rewards_for",
    "simulation",
]
