"""The coordinated frontier heuristic (`frontier`, docs/teams.md): frontier-based
exploration with targets shared among the team, after Burgard et al. (2005),
"Coordinated multi-robot exploration".

A frontier cell is a cell the agent knows (in any element) with a side neighbour it
does not. Each decision:

1. **Scan** with the sensor whose disc is least known, if less than `scan_below` of
   it is known (a scan is how the map grows), among the sensors whose element
   indicates the goal or is a hazard (the state's flags).
2. **Target.** Each frontier cell has utility 1, lowered near the targets that
   teammates the agent hears have claimed: by `discount` × (1 − d / `radius`) for a
   claimed target d ≤ `radius` cells away (Chebyshev), the largest such cut. The
   agent takes the frontier that maximises utility − `cost_weight` × (Manhattan
   distance / (height + width)) and claims it; agents choose in index order, so
   the assignment is greedy, each agent seeing the targets claimed before it. For
   Find Human, the loudest known cell, if it stands `peak_db` above the median of
   the known cells (else the hottest, by `peak_f`), is the target instead, for the
   whole team: the human is where sound and heat peak.
3. **Move** one cell towards the target: the valid move that brings the agent
   closest (Manhattan), never into known water deeper than `water_ft` or up a known
   step of more than `step_ft`, a move it chose from this cell before this operation
   scoring worse (ties: the valid-actions order). With no frontier, no target or no
   such move, a random valid action (the controller's own stream).

Without communication an agent hears no claims: each explores its own frontiers
("independent"). The controller reads its agent's map through the `TeamView` that
an operation binds (`bind_team`); alone, it is the view of a team of one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from scoutsim.agent.geometry import MOVES
from scoutsim.agent.sensors import SENSORS
from scoutsim.agent.state import AgentState
from scoutsim.controllers.base import Controller, ControllerContext, register_controller
from scoutsim.errors import ScoutError

if TYPE_CHECKING:
    from scoutsim.sim.view import TeamView

SCAN_BELOW = 0.75
"""Scan a sensor whose disc is known to less than this share."""
RADIUS = 3
"""Cells (Chebyshev) around a claimed target within which a frontier's utility is cut."""
DISCOUNT = 0.9
"""The cut at a claimed target itself (falling linearly to 0 at `RADIUS`)."""
COST_WEIGHT = 1.0
"""Weight of the path cost (Manhattan distance over height + width) against utility."""
PEAK_DB = 2.0
"""Find Human: a known cell this many decibels above the known cells' median is a peak."""
PEAK_F = 1.0
"""Find Human: or this many degrees Fahrenheit above it."""
WATER_FT = 0.25
"""Known water deeper than this (feet) is never stepped into."""
STEP_FT = 12.0
"""A known elevation step larger than this (feet) is never climbed or dropped."""
_STEP = {"north": (-1, 0), "south": (1, 0), "west": (0, -1), "east": (0, 1)}


@dataclass(frozen=True)
class FrontierConfig:
    scan_below: float = SCAN_BELOW
    radius: int = RADIUS
    discount: float = DISCOUNT
    cost_weight: float = COST_WEIGHT
    peak_db: float = PEAK_DB
    peak_f: float = PEAK_F
    water_ft: float = WATER_FT
    step_ft: float = STEP_FT


class FrontierController:
    """One agent's coordinated frontier heuristic (module docstring)."""

    name = "frontier"

    def __init__(self, goal: str = "find-human", config: FrontierConfig | None = None) -> None:
        self.goal = goal
        self.config = config or FrontierConfig()
        self.view: TeamView | None = None
        self._rng: np.random.Generator | None = None
        self._tried: dict[tuple[int, int], set[str]] = {}

    def bind_team(self, view: TeamView) -> None:
        self.view = view

    def setup(self, map_height: int, map_width: int, rng: np.random.Generator) -> None:
        self.height, self.width = map_height, map_width
        self._rng = rng
        self._tried = {}

    def shutdown(self, state_action_rewards: list) -> None:
        if self.view is not None:
            self.view.claim(None)

    def select_action(self, actions: Sequence[str], state: AgentState) -> str:
        view = self.view
        if view is None:
            raise ScoutError("the frontier controller reads its agent's map: run it through run_operation or a team")
        scan = self._scan(actions, state)
        if scan is not None:
            return scan
        target = self._target(view)
        view.claim(target)
        if target is not None:
            move = self._move(actions, state, target)
            if move is not None:
                self._tried.setdefault((state.row, state.col), set()).add(move)
                return move
        assert self._rng is not None
        return actions[int(self._rng.integers(len(actions)))]

    def _scan(self, actions: Sequence[str], state: AgentState) -> str | None:
        best, lowest = None, self.config.scan_below
        known = state.percent_known_in_range
        for action in actions:
            if not action.startswith("scan:"):
                continue
            sensor = action[5:]
            e = self._sensor_row(state, sensor)
            if e is None or not (state.indicator[e] or state.hazard[e]):
                continue
            if float(known[e]) < lowest:
                best, lowest = action, float(known[e])
        return best

    def _sensor_row(self, state: AgentState, sensor: str) -> int | None:
        element = SENSORS[sensor].element_type if sensor in SENSORS else None
        return state.element_types.index(element) if element in state.element_types else None

    def _target(self, view: TeamView) -> tuple[int, int] | None:
        if self.goal == "find-human":
            peak = self._peak(view)
            if peak is not None:
                return peak
        known = view.known()
        unknown = ~known
        frontier = np.zeros_like(known)
        frontier[1:, :] |= unknown[:-1, :]
        frontier[:-1, :] |= unknown[1:, :]
        frontier[:, 1:] |= unknown[:, :-1]
        frontier[:, :-1] |= unknown[:, 1:]
        frontier &= known
        here = view.position
        for _, r, c in view.teammates():
            frontier[r, c] = False
        frontier[here] = False
        rows, cols = np.nonzero(frontier)
        if rows.size == 0:
            return None
        config = self.config
        utility = np.ones(rows.size)
        for r, c in view.claims().values():
            d = np.maximum(np.abs(rows - r), np.abs(cols - c))
            cut = config.discount * np.clip(1.0 - d / max(config.radius, 1), 0.0, 1.0)
            utility = np.minimum(utility, 1.0 - cut)
        distance = np.abs(rows - here[0]) + np.abs(cols - here[1])
        score = utility - config.cost_weight * distance / (self.height + self.width)
        best = int(np.argmax(score))
        return int(rows[best]), int(cols[best])

    def _peak(self, view: TeamView) -> tuple[int, int] | None:
        """The loudest (or else hottest) known cell, if it stands `peak_db` dB
        (`peak_f` °F) above the median of the known cells."""
        for element, margin in (("Decibel", self.config.peak_db), ("Temperature", self.config.peak_f)):
            values = view.values(element)
            if values is None or np.count_nonzero(~np.isnan(values)) < 2:
                continue
            if float(np.nanmax(values)) - float(np.nanmedian(values)) >= margin:
                peak = divmod(int(np.nanargmax(values)), values.shape[1])
                return None if peak == view.position else (int(peak[0]), int(peak[1]))
        return None

    def _move(self, actions: Sequence[str], state: AgentState, target: tuple[int, int]) -> str | None:
        config = self.config
        tried = self._tried.get((state.row, state.col), set())
        water = state.element_types.index("Water Depth") if "Water Depth" in state.element_types else None
        elevation = state.element_types.index("Elevation") if "Elevation" in state.element_types else None
        neighbours = state.immediate_values
        choice, best = None, None
        for action in actions:
            step = _STEP.get(action)
            if step is None:
                continue
            q = MOVES.index(action)
            if water is not None and neighbours is not None:
                depth = float(neighbours[water, q])
                if depth == depth and depth > config.water_ft:
                    continue
            if elevation is not None:
                rise = float(state.immediate_differential[elevation, q])
                if rise == rise and abs(rise) > config.step_ft:
                    continue
            r, c = state.row + step[0], state.col + step[1]
            key = (abs(r - target[0]) + abs(c - target[1]), action in tried)
            if best is None or key < best:
                choice, best = action, key
        return choice


def make_frontier(argument: str | None, context: ControllerContext) -> Controller:
    if argument:
        raise ScoutError("the frontier controller takes no argument")
    return FrontierController(context.goal)


register_controller("frontier", "coordinated frontier exploration: targets shared by the team (docs/teams.md)")(
    make_frontier
)
