"""The operation loop (thesis figure 3.8): ask the controller, step, repeat, then
hand the controller its state-action rewards."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from scoutsim.sim.events import Event, LongTermEvent
from scoutsim.sim.simulation import Simulation

if TYPE_CHECKING:
    from scoutsim.controllers.base import Controller

LOG_FORMAT = "scoutsim.operation"
LOG_VERSION = 1


@dataclass(frozen=True, slots=True)
class StateActionReward:
    """A SAR (thesis 4.2): the state when the action was chosen, the action, and its
    short- and long-term rewards."""

    state: Any
    action: str
    short_term_reward: float
    long_term_reward: float


@dataclass
class OperationResult:
    events: list[Event]
    end: LongTermEvent
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def summary(self) -> dict[str, Any]:
        """The thesis's four measures: goal completion (%), actions, remaining health and energy."""
        return {
            "goal_completion": self.end.goal_completion * 100.0,
            "actions": self.end.actions,
            "remaining_health": self.end.remaining_health,
            "remaining_energy": self.end.remaining_energy,
            "end_reason": self.end.reason,
            "long_term_reward": self.end.long_term_reward,
        }

    def state_action_rewards(self) -> list[StateActionReward]:
        return [StateActionReward(e.state, e.action, e.short_term_reward, e.long_term_reward) for e in self.events]

    def to_log(self) -> dict[str, Any]:
        return {
            "format": LOG_FORMAT,
            "version": LOG_VERSION,
            **self.metadata,
            "summary": self.summary,
            "events": [event.to_dict() for event in self.events],
            "end": self.end.to_dict(),
        }


def run_operation(sim: Simulation, controller: "Controller", metadata: dict[str, Any] | None = None) -> OperationResult:
    """Run `controller` on `sim` from its start until the operation ends."""
    sim.reset()
    controller.setup(sim.world.height, sim.world.width, sim.controller_rng)
    select = controller.select_action
    step = sim.step
    while sim.end is None:
        actions = sim.valid_actions()
        step(select(actions, sim.state()))
    result = OperationResult(sim.events, sim.end, dict(metadata or {}))
    controller.shutdown(result.state_action_rewards())
    return result
