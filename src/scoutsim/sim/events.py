"""Events of an operation (thesis 3.4): one short-term event per action, one
long-term event at the end."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from scoutsim.agent.state import AgentState


@dataclass(slots=True)
class Event:
    """What happened when the agent took `action` in `state`."""

    index: int
    state: AgentState
    action: str
    success: bool
    health_change: float
    energy_change: float
    short_term_reward: float
    row: int
    col: int
    long_term_reward: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "action": self.action,
            "success": self.success,
            "healthChange": self.health_change,
            "energyChange": self.energy_change,
            "shortTermReward": self.short_term_reward,
            "longTermReward": self.long_term_reward,
            "row": self.row,
            "col": self.col,
            "state": self.state.to_dict(),
        }


@dataclass(slots=True)
class LongTermEvent:
    """The end of an operation (thesis 3.4): final status and the long-term rewards."""

    reason: str
    actions: int
    goal_completion: float
    remaining_health: float
    remaining_energy: float
    long_term_reward: float
    action_long_term_rewards: list[float] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "reason": self.reason,
            "actions": self.actions,
            "goalCompletion": self.goal_completion,
            "remainingHealth": self.remaining_health,
            "remainingEnergy": self.remaining_energy,
            "longTermReward": self.long_term_reward,
            "actionLongTermRewards": self.action_long_term_rewards,
        }
