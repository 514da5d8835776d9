"""The heuristic controllers HeuristicFH and HeuristicMW (thesis 4.1, algorithms 4-7;
docs/spec.md "Heuristic controllers").

Both score every valid action in [0, 1] (1 = best) and pick the highest score; a
tie goes to the first action in the valid-actions order, and nothing is random.

Scan actions (`scan:<sensor>`) are scored by algorithm 4 from the element state of
the sensor's element type::

    (W_indicator·indicator + W_hazard·hazard + W_pkir·(1 − percentKnownInSensorRange)
     + W_immediates·(4 − immediatesKnown)/4) / (sum of the four weights)

Move actions (`north`, `south`, `west`, `east`, each judged on the quadrant of the
same name) are a weighted average of sub-scores in [0, 1] (algorithm 5 for FH, 6 for
MW). The thesis's pseudo-code has slips (algorithm 7 rewards large elevation steps);
as docs/spec.md records, we follow the prose of chapter 4.1:

* elevation (both): the quadrant's immediate elevation differential d, h =
  `elevation_hazard_ft` (12): |d| > h -> 0; known and within it -> 1 − (d / h)²
  (1 on the flat, falling to 0 at the hazard step, so flatter and cheaper moves are
  preferred and a step the agent cannot climb scores little); unknown -> neutral.
* water (FH): the immediate water-depth differential d; d > 0 (the neighbour is
  deeper than the agent's cell) -> 0, known and d <= 0 -> 1, unknown -> neutral.
* water (MW): (1 − percentKnown of the water quadrant) × safety, safety being the
  FH water sub-score (0 for deeper water, 1 known not deeper, neutral unknown): the
  less known the quadrant the better, a hazard still scores 0, and an unknown
  neighbour counts half, so the agent scans water before it steps blind.
* decibel, temperature (FH): the immediate differential d if known, else the
  quadrant's average differential, mapped by 0.5 + 0.5·tanh(d / scale)
  (`decibel_scale_db` 1 dB, `temperature_scale_f` 0.5 °F); louder or hotter over
  there scores above 0.5. No known differential -> neutral. The scales match the
  signal a Human gives one cell closer (1-2 dB, a few tenths of a °F) in the
  built-in templates; on 200 EASY operations 1 dB / 0.5 °F found the human in 80 %
  of them against 66 % with 5 dB / 2 °F.

A sub-score for a sensor the agent lacks is the neutral score (0.5).

Repetition (thesis 4.1): the controller remembers which action it chose at each
cell during the operation (cleared by `setup`); a considered action already chosen
at the agent's cell has its score multiplied by `repetition_factor` (0.5, "cut in
half").

Speed: per sensor set (the state's `element_types`) the controller precomputes which
row each sub-score reads and each scan action's row, once; a call then reads the
state's arrays as Python lists and does a few dozen float operations.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from scoutsim.agent.geometry import MOVES
from scoutsim.agent.sensors import SENSORS
from scoutsim.agent.state import AgentState
from scoutsim.controllers.base import Controller, ControllerContext, register_controller
from scoutsim.controllers.heuristic2018 import FindHuman2018
from scoutsim.controllers.heuristic_config import (
    HeuristicFHConfig,
    HeuristicMWConfig,
    _configure,
    _HeuristicConfig,
    _load_overrides,
)
from scoutsim.errors import ScoutError

ELEVATION = "Elevation"
WATER = "Water Depth"
DECIBEL = "Decibel"
TEMPERATURE = "Temperature"
_MOVE_SLOT = {name: q for q, name in enumerate(MOVES)}


class _Plan:
    """What one sensor set needs: per scan action its row, per sub-score its row (or
    None when the agent lacks the sensor).

    The state's rows are in the order of the agent's sensors, so with the sensors'
    names (the controller's context) `scan:<name>` is row i of the i-th sensor; a
    sensor the agent was given need not be registered anywhere. Without the names
    (a controller built with no context), a scan is matched through the sensor
    registry by its element type when it is first seen."""

    __slots__ = ("decibel", "element_types", "elevation", "scan_row", "temperature", "water")

    def __init__(self, element_types: tuple[str, ...], sensors: tuple[str, ...] = ()) -> None:
        self.element_types = element_types
        row = {element: e for e, element in enumerate(element_types)}
        self.scan_row: dict[str, int] = {}
        if len(sensors) == len(element_types):
            self.scan_row = {f"scan:{name}": e for e, name in enumerate(sensors)}
        self.elevation = row.get(ELEVATION)
        self.water = row.get(WATER)
        self.decibel = row.get(DECIBEL)
        self.temperature = row.get(TEMPERATURE)

    def row_of_scan(self, action: str) -> int | None:
        """The state row `action` scans, or None if it is not a scan by one of the
        state's sensors."""
        e = self.scan_row.get(action)
        if e is not None:
            return e
        kind, _, name = action.partition(":")
        sensor = SENSORS.find(name) if kind == "scan" else None
        if sensor is None or sensor.element_type not in self.element_types:
            return None
        e = self.scan_row[action] = self.element_types.index(sensor.element_type)
        return e


class _Heuristic:
    """The decision model shared by both heuristics (figure 4.1)."""

    name = "heuristic"
    config: _HeuristicConfig

    def __init__(self, sensors: Sequence[str] = ()) -> None:
        self.sensors = tuple(sensors)
        self._history: dict[tuple[int, int], set[str]] = {}
        self._plan: _Plan | None = None
        self._plans: dict[tuple[str, ...], _Plan] = {}
        self._flags_for: tuple[np.ndarray, np.ndarray] | None = None
        self._scan_base: list[float] = []
        c = self.config
        total = c.scan_weight_total
        self._w_pkir = c.scan_percent_known_in_range_weight / total
        self._w_imm = c.scan_immediates_weight / total / 4.0
        self._neutral = c.neutral_score
        self._hazard_ft = c.elevation_hazard_ft
        self._repeat = c.repetition_factor

    # ---------- protocol ----------

    def setup(self, map_height: int, map_width: int, rng: np.random.Generator) -> None:
        self._history = {}

    def shutdown(self, state_action_rewards: list) -> None:
        pass

    def select_action(self, actions: Sequence[str], state: AgentState) -> str:
        if not actions:
            raise ScoutError("select_action needs at least one valid action")
        best_action = actions[0]
        best = -1.0
        for action, score in zip(actions, self._rank(actions, state)):
            if score > best:  # strictly greater: a tie keeps the earlier action
                best, best_action = score, action
        cell = (state.row, state.col)
        done = self._history.get(cell)
        if done is None:
            self._history[cell] = {best_action}
        else:
            done.add(best_action)
        return best_action

    def scores(self, actions: Sequence[str], state: AgentState) -> dict[str, float]:
        """Each action's score as `select_action` ranks it now (repetition included),
        without recording a choice. For inspection and tests."""
        return dict(zip(actions, self._rank(actions, state)))

    # ---------- scoring ----------

    def _rank(self, actions: Sequence[str], state: AgentState) -> list[float]:
        plan = self._plan
        if plan is None or plan.element_types is not state.element_types:
            plan = self._plan_for(state.element_types)
        flags = self._flags_for
        if flags is None or flags[0] is not state.indicator or flags[1] is not state.hazard:
            self._prepare_flags(state)
        done = self._history.get((state.row, state.col))
        move_scores = None
        scan_known = None
        out = []
        for action in actions:
            slot = _MOVE_SLOT.get(action)
            if slot is not None:
                if move_scores is None:
                    move_scores = self._move_scores(plan, state)
                score = move_scores[slot]
            else:
                e = plan.scan_row.get(action)
                if e is None:
                    e = plan.row_of_scan(action)
                if e is None:
                    raise ScoutError(
                        f"action {action!r} is neither a move nor a scan by one of the state's sensors "
                        "(build the controller with its sensors' names: ControllerContext(sensors=...))"
                    )
                if scan_known is None:
                    scan_known = (state.percent_known_in_range.tolist(), state.immediates_known.tolist())
                # algorithm 4, the weights pre-divided by their total
                score = (
                    self._scan_base[e] + (1.0 - scan_known[0][e]) * self._w_pkir + (4 - scan_known[1][e]) * self._w_imm
                )
            if done is not None and action in done:
                score *= self._repeat
            out.append(score)
        return out

    def _plan_for(self, element_types: tuple[str, ...]) -> _Plan:
        plan = self._plans.get(element_types)
        if plan is None:
            plan = self._plans[element_types] = _Plan(element_types, self.sensors)
        # keep the state's own tuple so the identity check in select_action hits
        plan.element_types = element_types
        self._plan = plan
        return plan

    def _prepare_flags(self, state: AgentState) -> None:
        c = self.config
        total = c.scan_weight_total
        self._scan_base = [
            ((c.scan_indicator_weight if i else 0.0) + (c.scan_hazard_weight if h else 0.0)) / total
            for i, h in zip(state.indicator.tolist(), state.hazard.tolist())
        ]
        self._flags_for = (state.indicator, state.hazard)

    def _elevation_scores(self, plan: _Plan, immediate: list[list[float]]) -> list[float]:
        """Elevation sub-score per quadrant: 0 past the hazard step, 1 within it,
        neutral when unknown or without an elevation sensor."""
        neutral = self._neutral
        if plan.elevation is None:
            return [neutral] * 4
        inverse = 1.0 / self._hazard_ft
        out = []
        for d in immediate[plan.elevation]:
            if d != d:
                out.append(neutral)
            else:
                x = abs(d) * inverse
                out.append(0.0 if x > 1.0 else 1.0 - x * x)
        return out

    def _move_scores(self, plan: _Plan, state: AgentState) -> list[float]:
        raise NotImplementedError

    def _water_safety(self, plan: _Plan, immediate: list[list[float]]) -> list[float]:
        """Per quadrant: 0 if the neighbour is known to be deeper than here, 1 if known
        not to be, neutral if unknown or the agent has no water sensor."""
        neutral = self._neutral
        if plan.water is None:
            return [neutral] * 4
        return [neutral if d != d else (0.0 if d > 0.0 else 1.0) for d in immediate[plan.water]]


class HeuristicFH(_Heuristic):
    """Find Human (algorithm 5): elevation, water, decibel and temperature sub-scores,
    toward louder and hotter quadrants, away from water and steep steps."""

    name = "heuristic-fh"

    def __init__(self, config: HeuristicFHConfig | None = None, sensors: Sequence[str] = ()) -> None:
        self.config = config or HeuristicFHConfig()
        super().__init__(sensors)
        c = self.config
        total = c.movement_weight_total
        self._w = (
            c.elevation_weight / total,
            c.water_weight / total,
            c.decibel_weight / total,
            c.temperature_weight / total,
        )
        self._inv_db = 1.0 / c.decibel_scale_db
        self._inv_f = 1.0 / c.temperature_scale_f

    def _gradient_scores(
        self, row: int | None, immediate: list[list[float]], average: list[list[float]] | None, inverse_scale: float
    ) -> list[float]:
        """0.5 + 0.5·tanh(d / scale) per quadrant, d the immediate differential if
        known, else the average one; neutral if neither is known. `average` is None
        only when the agent has neither sensor that reads it (row None too)."""
        neutral = self._neutral
        if row is None or average is None:
            return [neutral] * 4
        out = []
        imm = immediate[row]
        avg = average[row]
        for q in range(4):
            d = imm[q]
            if d != d:
                d = avg[q]
                if d != d:
                    out.append(neutral)
                    continue
            out.append(0.5 + 0.5 * math.tanh(d * inverse_scale))
        return out

    def _move_scores(self, plan: _Plan, state: AgentState) -> list[float]:
        immediate = state.immediate_differential.tolist()
        average = (
            state.average_differential.tolist() if (plan.decibel is not None or plan.temperature is not None) else None
        )
        elevation = self._elevation_scores(plan, immediate)
        water = self._water_safety(plan, immediate)
        decibel = self._gradient_scores(plan.decibel, immediate, average, self._inv_db)
        temperature = self._gradient_scores(plan.temperature, immediate, average, self._inv_f)
        we, ww, wd, wt = self._w
        return [we * elevation[q] + ww * water[q] + wd * decibel[q] + wt * temperature[q] for q in range(4)]


class HeuristicMW(_Heuristic):
    """Map Water (algorithm 6): elevation and water sub-scores, toward quadrants whose
    water depth is less known, away from water and steep steps."""

    name = "heuristic-mw"

    def __init__(self, config: HeuristicMWConfig | None = None, sensors: Sequence[str] = ()) -> None:
        self.config = config or HeuristicMWConfig()
        super().__init__(sensors)
        c = self.config
        total = c.movement_weight_total
        self._w = (c.elevation_weight / total, c.water_weight / total)

    def _move_scores(self, plan: _Plan, state: AgentState) -> list[float]:
        immediate = state.immediate_differential.tolist()
        elevation = self._elevation_scores(plan, immediate)
        safety = self._water_safety(plan, immediate)
        if plan.water is None:
            water = safety
        else:
            water = [(1.0 - k) * s for s, k in zip(safety, state.percent_known[plan.water].tolist())]
        we, ww = self._w
        return [we * elevation[q] + ww * water[q] for q in range(4)]


# ---------- registry ----------


def make_heuristic_fh(argument: str | None = None, sensors: Sequence[str] = ()) -> HeuristicFH:
    """HeuristicFH with the config overrides in the JSON file `argument`; `sensors`
    are the agent's sensor names in order (its scans are `scan:<name>`)."""
    return HeuristicFH(_configure(HeuristicFHConfig, _load_overrides(argument, "heuristic-fh"), argument), sensors)


def make_heuristic_mw(argument: str | None = None, sensors: Sequence[str] = ()) -> HeuristicMW:
    """HeuristicMW, as `make_heuristic_fh`."""
    return HeuristicMW(_configure(HeuristicMWConfig, _load_overrides(argument, "heuristic-mw"), argument), sensors)


def _find_human(argument: str | None, context: ControllerContext) -> Controller:
    """HeuristicFH, or under H1 (scout-2018) the Find Human logic as 2018 scored it."""
    if context.rules.on("H1"):
        if argument is not None:
            raise ScoutError("the 2018 Find Human logic (rule H1) takes no config overrides")
        return FindHuman2018(context.sensors)
    return make_heuristic_fh(argument, context.sensors)


@register_controller("heuristic-fh", "HeuristicFH: scores actions for Find Human (thesis 4.1)")
def _make_fh(argument: str | None, context: ControllerContext) -> Controller:
    return _find_human(argument, context)


@register_controller("heuristic-mw", "HeuristicMW: scores actions for Map Water (thesis 4.1)")
def _make_mw(argument: str | None, context: ControllerContext) -> HeuristicMW:
    return make_heuristic_mw(argument, context.sensors)


def _map_water(argument: str | None, context: ControllerContext) -> Controller:
    """HeuristicMW, or under H2 (scout-2018: one heuristic for both goals) the Find
    Human logic."""
    if context.rules.on("H2"):
        return _find_human(argument, context)
    return make_heuristic_mw(argument, context.sensors)


_BY_GOAL: dict[str, Callable[[str | None, ControllerContext], Controller]] = {
    "find-human": _find_human,
    "map-water": _map_water,
    "coverage": lambda argument, context: make_heuristic_mw(argument, context.sensors),
}
"""The heuristic of each goal; coverage (exploration) takes HeuristicMW's preference for unknown quadrants."""


@register_controller(
    "heuristic", "the heuristic for the goal: HeuristicFH for find-human, HeuristicMW for map-water and coverage"
)
def _make_for_goal(argument: str | None, context: ControllerContext) -> Controller:
    goal = context.goal.strip().lower().replace("_", "-").replace(" ", "-")
    factory = _BY_GOAL.get(goal)
    if factory is None:
        raise ScoutError(f"no heuristic for goal {context.goal!r}; heuristics exist for {', '.join(_BY_GOAL)}")
    return factory(argument, context)
