"""The operation loop (thesis figure 3.8): ask the controller, step, repeat, then
hand the controller its state-action rewards."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from scoutsim.sim.display import result_html
from scoutsim.sim.events import Event, LongTermEvent
from scoutsim.sim.simulation import Simulation
from scoutsim.sim.view import solo_view

if TYPE_CHECKING:
    from scoutsim.controllers.base import Controller
    from scoutsim.world.world import World

LOG_FORMAT = "scoutsim.operation"
LOG_VERSION = 1


@dataclass(frozen=True, slots=True)
class StateActionReward:
    """A SAR (thesis 4.2): the state when the action was chosen, the action, and its
    short- and long-term rewards."""

    state: Any
    action: str
    short_term_reward: float
    long_term_reward: float | None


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

    def _repr_html_(self) -> str:
        """In a notebook: the four measures and how the operation ended."""

        return result_html(self)

    def state_action_rewards(self) -> list[StateActionReward]:
        return [StateActionReward(e.state, e.action, e.short_term_reward, e.long_term_reward) for e in self.events]

    def to_log(self, world: World | None = None) -> dict[str, Any]:
        """The event log; with `world`, the world too, so the log can be viewed and
        replayed on its own."""
        log = {
            "format": LOG_FORMAT,
            "version": LOG_VERSION,
            **self.metadata,
            "summary": self.summary,
            "events": [event.to_dict() for event in self.events],
            "end": self.end.to_dict(),
        }
        if world is not None:
            log["world"] = world.to_dict()
        return log

    @property
    def entry_summary(self) -> dict[str, Any]:
        """What a workspace listing shows of a recorded operation."""
        return {**{k: self.metadata[k] for k in ("template", "seed", "goal", "controller")}, **self.summary}


def run_operation(sim: Simulation, controller: Controller, metadata: dict[str, Any] | None = None) -> OperationResult:
    """Run `controller` on `sim` from its start until the operation ends."""
    sim.reset()
    controller.setup(sim.world.height, sim.world.width, sim.controller_rng)
    bind = getattr(controller, "bind_team", None)
    if bind is not None:  # a team-aware controller: the view of a team of one
        bind(solo_view(sim))
    select = controller.select_action
    step = sim.step
    while sim.end is None:
        actions = sim.valid_actions()
        step(select(actions, sim.state()))
    result = OperationResult(sim.events, sim.end, dict(metadata or {}))
    controller.shutdown(result.state_action_rewards())
    return result
