"""The Simulation (thesis 3.3-3.4): one agent in one world, one action at a time.

It owns the true world, the agent's body and internal map, and is pure given its
seed: the same world, agent, goal and seed give the same start cell and, with the
same controller decisions, the same events.

Fast path: the world is static, so every cell's durability damage is computed once
per world with numpy, and the moves from a cell (destination, energy cost, failure,
fall damage) the first time an agent stands there, both kept with the world; the
state's quadrant statistics come from running totals that a scan and a move update
in time independent of the world's size (`scoutsim.agent.tally`). Nothing an
operation does costs time or memory proportional to the world's area.
"""

from __future__ import annotations

from collections.abc import Sequence
from collections.abc import Set as AbstractSet

import numpy as np

from scoutsim.agent.body import AgentSpec
from scoutsim.agent.geometry import MOVES, disc_radius_cells, grid_geometry
from scoutsim.agent.state import AgentState
from scoutsim.agent.tally import ConeTally
from scoutsim.errors import ScoutError
from scoutsim.rules import THESIS_RULES, Rules
from scoutsim.sim import rules2018
from scoutsim.sim.events import Event, LongTermEvent
from scoutsim.sim.goals import Goal
from scoutsim.sim.moves import moves_from
from scoutsim.sim.rewards import RewardConfig, long_term_reward, propagate
from scoutsim.sim.start import SeedLike, draw_start, operation_streams, start_candidates
from scoutsim.world.world import World

MOVE_CACHE_POSITIONS = 262_144
"""Cells whose moves a world keeps per agent and rule set; past it the cache restarts."""


class Simulation:
    def __init__(
        self,
        world: World,
        agent: AgentSpec,
        goal: Goal,
        seed: SeedLike = 0,
        rewards: RewardConfig | None = None,
        max_actions: int | None = None,
        start: tuple[int, int] | None = None,
        rules: Rules | None = None,
    ) -> None:
        if max_actions is not None and max_actions < 1:
            raise ScoutError("max_actions must be at least 1 (or None for no cap)")
        for sensor in agent.sensors:
            if sensor.element_type not in world.layers:
                raise ScoutError(
                    f"sensor {sensor.name!r} measures {sensor.element_type!r}, which world {world.name!r} does not have"
                )
        self.world = world
        self.agent = agent
        self.goal = goal
        self.rewards = rewards or RewardConfig()
        self.max_actions = max_actions
        self.seed = seed
        self.rules = rules or THESIS_RULES
        self._switches = self.rules.enabled
        self._a3 = "A3" in self._switches
        self._a4 = "A4" in self._switches
        self._state_switches = tuple(sorted(c for c in self._switches if c in ("S1", "S2", "S3", "S4")))
        self._start_rng, _ = operation_streams(seed)  # reset() makes the controller's stream
        self._prepare_tables()
        goal.attach(self)
        self.blocked: AbstractSet[int] = frozenset()
        """Cells a move may not enter: a team's other agents (`scoutsim.sim.team`); empty alone."""
        self._start = start if start is not None else self._draw_start()
        self.reset()

    # ---------- static tables ----------

    def _prepare_tables(self) -> None:
        world, agent = self.world, self.agent
        height, width, scale = world.height, world.width, world.scale
        cells = height * width
        self.cells = cells
        sensors = agent.sensors
        self.sensor_names = tuple(s.name for s in sensors)
        self.element_types = tuple(s.element_type for s in sensors)
        self._element_row = {element: e for e, element in enumerate(self.element_types)}
        self.geometry = grid_geometry(height, width, tuple(disc_radius_cells(s.range, scale) for s in sensors))
        self._discs = self.geometry.disc_offsets()
        self._indicator = np.array([s.element_type in self.goal.indicators for s in sensors], dtype=bool)
        self._hazard = np.array([s.hazard for s in sensors], dtype=bool)
        self._scan_cost = [s.energy_expense * agent.scan_energy_factor for s in sensors]
        self._scan_actions = tuple(f"scan:{name}" for name in self.sensor_names)
        self._action_kind = {name: (True, q) for q, name in enumerate(MOVES)}
        self._action_kind.update({a: (False, e) for e, a in enumerate(self._scan_actions)})
        config = self.rewards
        self._reward_weights = (
            config.short_health_weight,
            config.short_energy_weight,
            config.short_action_weight,
            (config.short_health_weight + config.short_energy_weight + config.short_action_weight) or 1.0,
            config.max_health,
            config.max_energy,
        )
        self._n = len(sensors)
        self._width = width
        self._agent_key = agent.model_dump_json()
        key = ("simulation", self._agent_key, tuple(sorted(self._switches)))
        tables = world.cached(key, self._static_tables)
        self._truth, self._elevation, self._cell_damage, self.hazard_cells, self._shallow_rate, self._lethal = tables[
            :6
        ]
        self._moves = tables[6]

    def _static_tables(self) -> tuple:
        """What depends only on the world, the agent and the rule switches: the true
        layers, every cell's durability damage, and (filled as agents stand on
        cells) the moves from each cell; kept with the world (`World.cached`), so a
        new operation on the same world builds none of it."""
        truth = np.full((self._n, self.cells + 1), np.nan)
        for e, element in enumerate(self.element_types):
            truth[e, : self.cells] = self.world.layers[element].ravel()
        elevation = self.world.layers.get("Elevation")
        flat = np.zeros(self.cells) if elevation is None else np.ascontiguousarray(elevation.ravel())
        return (truth, flat, *self._prepare_damage(), {})

    def _at(self, position: int) -> tuple:
        """The moves from `position` (destinations, energy costs, failures, fall
        damage, cells travelled; in MOVES order) and the actions possible there
        ignoring energy with their costs and the largest cost; built on first use
        and kept with the world (at most `MOVE_CACHE_POSITIONS` cells)."""
        moves = self._moves
        if len(moves) >= MOVE_CACHE_POSITIONS:
            moves.clear()
        entry = self._moves_from(position)
        dest, cost = entry[0], entry[1]
        options = [(MOVES[q], 0.0 if self._a4 else cost[q]) for q in range(4) if dest[q] != self.cells]
        options += list(zip(self._scan_actions, self._scan_cost))
        if "A2" in self._switches:
            options = rules2018.order_actions(options)
        entry += (tuple(a for a, _ in options), tuple(options), max(c for _, c in options))
        moves[position] = entry
        return entry

    def _moves_from(self, position: int) -> tuple:
        return moves_from(
            position,
            self._width,
            self.cells,
            self._elevation,
            self.world.scale,
            self.agent.mobility,
            "S2" in self._switches,
        )

    def _prepare_damage(self) -> tuple:
        damage = np.zeros(self.cells)
        for durability in self.agent.durabilities:
            layer = self.world.layers.get(durability.element_type)
            if layer is None or (self._a3 and durability.element_type == "Water Depth"):
                continue
            damage += durability.damages(layer.ravel())
        shallow_rate, lethal = None, None
        if self._a3:  # water damage by the time spent in it instead
            depth = self.world.layers.get("Water Depth", np.zeros((self.world.height, self.world.width))).ravel()
            shallow_rate, lethal = rules2018.shallow_water_rates(depth)
        hazard_cells = damage > 0
        if "Water Depth" in self.world.layers:
            hazard_cells |= self.world.layers["Water Depth"].ravel() > 0
        return damage, hazard_cells, shallow_rate, lethal

    def start_candidates(self) -> tuple[np.ndarray | None, list[np.ndarray]]:
        """The cells this agent may start on in this world (`start.start_candidates`), kept with the world."""
        key = ("start", self._agent_key, "W7" in self._switches)
        return self.world.cached(
            key, lambda: start_candidates(self.world, self.hazard_cells, self._cell_damage, "W7" in self._switches)
        )

    def place(self, start: tuple[int, int]) -> AgentState:
        """Move the start cell to `start` and reset the operation there."""
        self._start = (int(start[0]), int(start[1]))
        return self.reset()

    @property
    def start_rng(self) -> np.random.Generator:
        """The stream the start cell was drawn from (a team draws a taken start again from it)."""
        return self._start_rng

    def _draw_start(self) -> tuple[int, int]:
        return draw_start(self.world, self.start_candidates(), self._start_rng)

    # ---------- operation ----------

    def reset(self) -> AgentState:
        """Put the agent back on its start cell with an empty internal map."""
        r, c = self._start
        if not (0 <= r < self.world.height and 0 <= c < self.world.width):
            raise ScoutError(f"start cell {self._start} lies outside the {self.world.height}x{self.world.width} grid")
        self.position = r * self.world.width + c
        # a fresh controller stream, so re-running this simulation repeats its events
        _, self.controller_rng = operation_streams(self.seed)
        self.health = float(self.agent.health)
        self.energy = float(self.agent.energy)
        n = len(self.element_types)
        tally = getattr(self, "_tally", None)
        if tally is None:
            self._tally = tally = ConeTally(self.world.height, self.world.width, n)
        tally.reset(self.position)
        self._known = tally.known  # the internal map: the true value where known
        self._known_count = [0] * n
        self._visited = {self.position}
        self.events: list[Event] = []
        self.end: LongTermEvent | None = None
        self._state: AgentState | None = None
        self._valid: Sequence[str] | None = None  # valid_actions() until the next step
        self._completion = self.goal.completion(self)
        return self.state()

    @property
    def start(self) -> tuple[int, int]:
        return self._start

    @property
    def row_col(self) -> tuple[int, int]:
        return divmod(self.position, self.world.width)

    @property
    def done(self) -> bool:
        return self.end is not None

    @property
    def internal_map(self) -> dict[str, np.ndarray]:
        """What the agent knows, per element type: (height, width) arrays, NaN unknown."""
        shape = (self.world.height, self.world.width)
        internal = np.where(self._known[:, :-1], self._truth[:, :-1], np.nan)
        return {element: internal[e].reshape(shape) for e, element in enumerate(self.element_types)}

    def known_mask(self) -> np.ndarray:
        """Cells the agent has scanned, one (height, width) bool plane per element type
        in `element_types` order."""
        shape = (len(self.element_types), self.world.height, self.world.width)
        return self._known[:, :-1].reshape(shape).copy()

    def revealed(self) -> list[tuple[int, np.ndarray]]:
        """The scans of this operation that revealed cells, in order: (element row,
        flat indices of the cells it revealed). Read-only."""
        return self._tally.added

    def known_fraction(self, element: str) -> float:
        e = self._element_row.get(element)
        return 0.0 if e is None else self._known_count[e] / self.cells

    def goal_completion(self) -> float:
        return self._completion

    def valid_actions(self) -> Sequence[str]:
        """Moves that stay on the grid and scans, each only if the agent can pay for it."""
        if self._valid is not None:
            return self._valid
        if self.end is not None:
            return ()
        entry = self._moves.get(self.position) or self._at(self.position)
        names, options, most = entry[5:]
        if self.energy >= most:
            self._valid = names
        else:
            self._valid = tuple(action for action, cost in options if cost <= self.energy)
        return self._valid

    def state(self) -> AgentState:
        if self._state is None:
            self._state = self._compute_state()
        return self._state

    def _compute_state(self) -> AgentState:
        position = self.position
        r, c = divmod(position, self._width)
        in_range, known, average, immediate, neighbours = self._tally.state(position, self._truth, self._discs)
        if self._state_switches:
            in_range, known, average, immediate, neighbours = rules2018.transform_state(
                self._known[:, position], in_range, known, average, immediate, neighbours, self._state_switches
            )
        return AgentState(
            r,
            c,
            self.health,
            self.energy,
            self.element_types,
            self._indicator,
            self._hazard,
            in_range,
            known,
            average,
            immediate,
            neighbours,
        )

    def step(self, action: str) -> Event:
        if self.end is not None:
            raise ScoutError("the operation has ended; call reset() to start again")
        kind = self._action_kind.get(action)
        if kind is None:
            raise ScoutError(f"unknown action {action!r}; actions: {', '.join(self._action_kind)}")
        state = self._state if self._state is not None else self.state()
        position = origin = self.position
        is_move, slot = kind
        if is_move:
            moves = self._moves.get(position) or self._at(position)
            dest = moves[0][slot]
            if dest == self.cells:
                raise ScoutError(f"action {action!r} would leave the grid")
            cost = moves[1][slot]
            if cost > self.energy and not self._a4:
                raise ScoutError(f"action {action!r} costs {cost:.3f} energy; the agent has {self.energy:.3f}")
            if moves[2][slot] or dest in self.blocked:  # too steep, or a teammate's cell
                success, damage, action_share = False, 0.0, 0.0
            else:
                success = True
                damage = moves[3][slot]
                action_share = 0.0 if dest in self._visited else 1.0
                self.position = position = dest
                self._visited.add(dest)
        else:
            cost = self._scan_cost[slot]
            if cost > self.energy:
                raise ScoutError(f"action {action!r} costs {cost:.3f} energy; the agent has {self.energy:.3f}")
            success, damage = True, 0.0
            action_share = self._scan(slot, position)
        damage += self._cell_damage.item(position)
        if self._a3:
            damage += self._shallow_damage(position, is_move, slot, origin)
        health_before, energy_before = self.health, self.energy
        health = health_before - damage
        energy = energy_before - cost
        self.health = health = health if health > 0.0 else 0.0
        self.energy = energy = energy if energy > 0.0 else 0.0
        health_change = health - health_before
        energy_change = energy - energy_before
        # algorithm 1, with the weights folded in by _reward_weights
        if health > 0.0:
            w_health, w_energy, w_action, w_total, max_health, max_energy = self._reward_weights
            reward = (
                (1.0 + health_change / max_health) * w_health
                + (1.0 + energy_change / max_energy) * w_energy
                + action_share * w_action
            ) / w_total
        else:
            reward = 0.0
        r, c = divmod(position, self._width)
        event = Event(len(self.events), state, action, success, health_change, energy_change, reward, r, c)
        self.events.append(event)
        self._state = self._valid = None
        self._completion = completion = self.goal.completion(self)
        if (
            health <= 0.0
            or completion >= 1.0
            or energy <= 0.0
            or (self.max_actions is not None and len(self.events) >= self.max_actions)
            or not self.valid_actions()
        ):
            self._finish(self._end_reason())
        return event

    def _shallow_damage(self, position: int, is_move: bool, slot: int, origin: int) -> float:
        """A3: 5 health a second in water 0.25–1 ft deep, all of it in deeper water."""
        if self._lethal.item(position):
            return self.health
        cells = (self._moves.get(origin) or self._at(origin))[4][slot] if is_move else 1.0
        return self._shallow_rate.item(position) * rules2018.action_seconds(is_move, cells)

    def _scan(self, slot: int, position: int) -> float:
        """Copy the true values of the sensor's disc into the internal map; return the
        share of scanned cells that were unknown before."""
        newly, scanned = self._tally.scan(slot, position, self._truth, self._discs)
        self._known_count[slot] += newly
        return newly / scanned

    def _end_reason(self) -> str:
        if self.health <= 0.0:
            return "health"
        if self._completion >= 1.0:
            return "goal"
        if self.energy <= 0.0 or not self.valid_actions():
            return "energy"
        return "action-cap"

    def _finish(self, reason: str) -> None:
        self._valid = ()
        config = self.rewards
        health = self.health / config.max_health
        energy = self.energy / config.max_energy
        long_term = long_term_reward(
            config, goal_completion=self._completion, remaining_health=health, remaining_energy=energy
        )
        per_action = propagate(config, long_term, len(self.events)).tolist()
        for event, value in zip(self.events, per_action):
            event.long_term_reward = value
        self.end = LongTermEvent(
            reason, len(self.events), self._completion, self.health, self.energy, long_term, per_action
        )

    def receive(self, element: str, cells: np.ndarray) -> int:
        """Knowledge from a teammate: `cells` (flat indices) of `element` become known
        with their true values, as if scanned, without an action. Returns how many
        were new; an element this agent has no sensor for is ignored."""
        e = self._element_row.get(element)
        if e is None or not cells.size:
            return 0
        fresh = cells[~self._known[e, cells]]
        if fresh.size:
            self._tally.add(e, fresh, self._truth[e, fresh])
            self._known_count[e] += int(fresh.size)
            self._state = None
        return int(fresh.size)

    def settle(self, reason: str, completion: float) -> LongTermEvent:
        """End (or end again) with `reason` and the team's goal `completion`: the
        long-term rewards of a team operation rest on the team's outcome."""
        self._completion = completion
        self._finish(reason)
        assert self.end is not None
        return self.end

    def stop(self, reason: str = "stopped") -> LongTermEvent:
        """End the operation now (a face's own limit); rewards are assigned as usual."""
        if self.end is None:
            self._finish(reason)
        assert self.end is not None  # _finish sets it
        return self.end
