"""Team operations (docs/teams.md): several agents in one world, acting at once.

Each agent is a `Simulation` of its own — its body, health, energy, start cell,
random streams and internal map — over one shared world (the world's tables are
built once and shared). A step asks every active agent for its action on the state
it had at the start of the step, then applies the actions one agent at a time in a
rotating order (step t starts with agent t mod N), so no agent always goes first:

- a move into a cell another agent stands on (after the earlier agents' moves of
  this step) fails, as a move up a slope too steep fails: the agent pays the move's
  energy and stays. Two agents therefore never share a cell, and the result is the
  same as running the step's actions one after another;
- an agent that is out (health or energy gone, or no action it can pay for) stays
  on its cell, which stays taken, and acts no more.

Knowledge travels by the team's `Communication`: `none` (each agent knows what its
own sensors gave it), `full` (one shared map: every scan is every agent's at once)
or `range` (agents within R cells, Euclidean, exchange what they know at the end of
each step: every pair in range, found from the step's final positions, passes in
the order sender 0, 1, ... and, per sender, receiver 0, 1, ...; what an agent
received earlier in that exchange is passed on, so knowledge relays along a chain
of agents in range, towards higher-numbered agents within the step), optionally at
most `budget` cells per sender and receiver each step, oldest first. An agent learns a
cell of an element only if it carries a sensor for that element.

The operation ends when the team's goal is met (`Goal.team_completion`: Find Human
when any agent reaches the human, Map Water and coverage on the team's union of
scans), when every agent is out, or when `max_actions` steps have been taken. Every
agent's long-term rewards then rest on the team's goal completion. A team of one is
the single-agent operation, bit for bit: agent 0 uses the operation's own seed, start
and streams; agent k > 0 the seed `agent_seed(seed, k)`.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from scoutsim.errors import Invalid, ScoutError
from scoutsim.jit import kernel
from scoutsim.rules import Rules
from scoutsim.sim.events import Event, LongTermEvent
from scoutsim.sim.goals import Goal
from scoutsim.sim.operation import LOG_FORMAT, OperationResult, StateActionReward
from scoutsim.sim.rewards import RewardConfig
from scoutsim.sim.simulation import Simulation
from scoutsim.sim.start import draw_start
from scoutsim.sim.view import TeamView

if TYPE_CHECKING:
    from scoutsim.agent.body import AgentSpec
    from scoutsim.agent.state import AgentState
    from scoutsim.controllers.base import Controller
    from scoutsim.world.world import World

MAX_AGENTS = 64
"""The most agents one team operation holds."""
COMMUNICATION_MODELS = ("none", "full", "range")
TEAM_SEED_KEY = 0x7EA3
"""The spawn key of team members' seeds (`agent_seed`)."""
TEAM_LOG_VERSION = 1
START_DRAWS = 64
"""Draws from an agent's start stream before a taken start falls back to the first free candidate."""


def agent_seed(seed: int, index: int) -> int:
    """Agent `index`'s seed in an operation seeded `seed`: the seed itself for agent 0
    (so a team of one is the single-agent operation), else a 63-bit seed derived from
    (seed, TEAM_SEED_KEY, index)."""
    if index == 0:
        return int(seed)
    sequence = np.random.SeedSequence(entropy=int(seed), spawn_key=(TEAM_SEED_KEY, int(index)))
    return int(sequence.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


@kernel(cache=True)
def _fold_cells(cells, union, explored):
    """Mark `cells` in the team's `union` of their element and in `explored` (any
    element): (cells new to the union, of them new to explored)."""
    fresh = 0
    new = 0
    for i in range(cells.size):
        cell = cells[i]
        if not union[cell]:
            union[cell] = True
            fresh += 1
            if not explored[cell]:
                explored[cell] = True
                new += 1
    return fresh, new


@dataclass(frozen=True)
class Communication:
    """How a team's agents share what they know: `model` none, full or range, with
    `range` (cells, Euclidean, at least 1) for range and an optional per-step
    `budget` of cells each sender passes each receiver."""

    model: str = "none"
    range: float | None = None
    budget: int | None = None

    def __post_init__(self) -> None:
        if self.model not in COMMUNICATION_MODELS:
            raise Invalid(
                f"unknown communication model {self.model!r}; known: none, full, range:R (R cells, at least 1)"
            )
        if self.model == "range":
            if self.range is None or not math.isfinite(self.range) or self.range < 1:
                raise Invalid(f"communication range must be a number of cells of at least 1, got {self.range!r}")
        elif self.range is not None:
            raise Invalid(f"communication {self.model!r} takes no range (range:R does)")
        if self.budget is not None and (isinstance(self.budget, bool) or self.budget < 1):
            raise Invalid(f"message budget must be at least 1 cell a step, got {self.budget!r}")

    @classmethod
    def parse(cls, text: str | Communication | None, budget: int | None = None) -> Communication:
        """'none', 'full' or 'range:R' (R cells); `budget` cells a step, or None for no limit."""
        if isinstance(text, Communication):
            return text if budget is None else cls(text.model, text.range, budget)
        if text is None:
            return cls(budget=budget)
        name, _, argument = str(text).strip().lower().partition(":")
        if name == "range":
            try:
                reach = float(argument)
            except ValueError:
                raise Invalid(f"communication {text!r}: give range:R with R a number of cells (range:5)") from None
            return cls("range", reach, budget)
        if argument:
            raise Invalid(f"communication {text!r}: only range takes an argument (range:R)")
        return cls(name, None, budget)

    def label(self) -> str:
        text = self.model if self.model != "range" else f"range:{self.range:g}"
        return text + (f"@{self.budget}" if self.budget is not None else "")

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "range": self.range, "budget": self.budget}


@dataclass
class TeamEnd:
    """How a team operation ended: the reason (goal, out, action-cap), the steps
    taken, the team's goal completion and every agent's own end."""

    reason: str
    steps: int
    goal_completion: float
    agents: list[LongTermEvent]

    def to_dict(self) -> dict[str, Any]:
        return {
            "reason": self.reason,
            "steps": self.steps,
            "goalCompletion": self.goal_completion,
            "agents": [end.to_dict() for end in self.agents],
        }


@dataclass
class _Link:
    """Where a sender's log was read up to for one receiver: (entry, offset in it)."""

    entry: int = 0
    offset: int = 0


class TeamSimulation:
    """N agents in one world (module docstring). `agents`: one AgentSpec per agent;
    `starts`: None, or one start (or None, drawn) per agent; `rewards`: one set-up
    for all or one per agent."""

    def __init__(
        self,
        world: World,
        agents: Sequence[AgentSpec],
        goal: Goal,
        seed: int = 0,
        rewards: RewardConfig | Sequence[RewardConfig] | None = None,
        max_actions: int | None = None,
        starts: Sequence[tuple[int, int] | None] | None = None,
        rules: Rules | None = None,
        communication: Communication | str | None = None,
        simulation: type[Simulation] = Simulation,
    ) -> None:
        count = len(agents)
        if not 1 <= count <= MAX_AGENTS:
            raise Invalid(f"a team has 1 to {MAX_AGENTS} agents, got {count}")
        if starts is not None and len(starts) != count:
            raise Invalid(f"give one start per agent: {len(starts)} starts for {count} agents")
        if rewards is None or isinstance(rewards, RewardConfig):
            per_agent = [rewards] * count
        else:
            per_agent = list(rewards)
            if len(per_agent) != count:
                raise Invalid(f"give one reward set-up for the team or one per agent: {len(per_agent)} for {count}")
        self.world = world
        self.goal = goal
        self.seed = seed
        self.max_actions = max_actions
        self.communication = Communication.parse(communication)
        self.cells = world.height * world.width
        self.sims: list[Simulation] = []
        taken: set[tuple[int, int]] = set()
        for k, spec in enumerate(agents):
            given = None if starts is None else starts[k]
            if given is not None and tuple(given) in taken:
                raise Invalid(f"agents share the start cell {tuple(given)}: each agent needs its own")
            sim = simulation(
                world,
                spec,
                goal if k == 0 else copy.copy(goal),
                seed=agent_seed(seed, k),
                rewards=per_agent[k],
                max_actions=max_actions,
                start=None if given is None else (int(given[0]), int(given[1])),
                rules=rules,
            )
            if given is None and sim.start in taken:
                sim.place(self._free_start(sim, taken, count))
            taken.add(sim.start)
            self.sims.append(sim)
        self._occupied: set[int] = set()
        for sim in self.sims:
            sim.blocked = self._occupied if count > 1 else frozenset()
        self.reset()

    def _free_start(self, sim: Simulation, taken: set[tuple[int, int]], count: int) -> tuple[int, int]:
        """Draw again from the agent's start stream until the cell is free; after
        `START_DRAWS` draws, the first free candidate cell."""
        candidates = sim.start_candidates()
        for _ in range(START_DRAWS):
            cell = draw_start(self.world, candidates, sim.start_rng)
            if cell not in taken:
                return cell
        for flat in candidates[1]:
            for index in flat:
                cell = divmod(int(index), self.world.width)
                if cell not in taken:
                    return cell
        free = int(candidates[1][0].size) if candidates[1] else 0
        raise Invalid(
            f"more agents ({count}) than free start cells ({free}) in world {self.world.name!r}: "
            "use fewer agents or give the starts"
        )

    # ---------- operation ----------

    def reset(self) -> list[AgentState]:
        """Every agent back on its start with an empty internal map."""
        states = [sim.reset() for sim in self.sims]
        self._occupied.clear()
        self._occupied.update(sim.position for sim in self.sims)
        self.steps = 0
        self.end: TeamEnd | None = None
        self.claims: dict[int, tuple[int, int]] = {}
        count = len(self.sims)
        self._links = [[_Link() for _ in range(count)] for _ in range(count)]
        # each agent's log length after its last action or message: what follows is its own scan
        self._seen = [len(sim.revealed()) for sim in self.sims]
        self._journal: list[tuple[int, int, int]] = []  # (agent, first, end) of its own scans, in order
        self._folded = 0  # journal entries folded into the team's union
        self._orders = [[(first + i) % count for i in range(count)] for first in range(count)]
        self._active = count
        self._logs = [sim.revealed() for sim in self.sims]  # the tallies' own lists: cleared in place on reset
        self.completions = [sim.goal_completion() for sim in self.sims]
        """Each agent's own goal completion, as of its last action."""
        self._union: dict[str, np.ndarray] = {}
        self._union_count: dict[str, int] = {}
        self._explored = np.zeros(0, dtype=bool)
        self._explored_count = 0
        self.contributions: list[dict[str, int]] = [{} for _ in range(count)]
        self.explored_by = [0] * count
        self.found_by: int | None = None
        self._completion = self.goal.team_completion(self)
        return states

    @property
    def agents(self) -> int:
        return len(self.sims)

    def active(self) -> list[int]:
        """The agents still acting."""
        return [k for k, sim in enumerate(self.sims) if sim.end is None]

    def order(self) -> list[int]:
        """This step's order of application: agent steps mod N first."""
        return self._orders[self.steps % len(self.sims)]

    def goal_completion(self) -> float:
        return self._completion

    def heard_by(self, index: int) -> list[int]:
        """The teammates agent `index` hears now under the communication model."""
        model = self.communication.model
        if model == "none" or len(self.sims) == 1:
            return []
        others = [j for j in range(len(self.sims)) if j != index]
        if model == "full":
            return others
        reach = float(self.communication.range or 0.0)
        r, c = self.sims[index].row_col
        heard = []
        for j in others:
            rj, cj = self.sims[j].row_col
            if (rj - r) ** 2 + (cj - c) ** 2 <= reach * reach:
                heard.append(j)
        return heard

    def step(self, actions: Sequence[str | None]) -> list[Event | None]:
        """Apply one action per agent (None for an agent that is out), in this step's
        order; then exchange knowledge and check the end."""
        if self.end is not None:
            raise ScoutError("the team operation has ended; call reset() to start again")
        if len(actions) != len(self.sims):
            raise ScoutError(f"give one action per agent: {len(actions)} for {len(self.sims)}")
        sims = self.sims
        events: list[Event | None] = [None] * len(sims)
        full = self.communication.model == "full" and len(sims) > 1
        seen, journal, occupied, logs, completions = (
            self._seen,
            self._journal,
            self._occupied,
            self._logs,
            self.completions,
        )
        order = self._orders[self.steps % len(sims)]
        for k in order:
            sim = sims[k]
            if sim.end is not None:
                continue
            action = actions[k]
            if action is None:
                raise ScoutError(f"agent {k} is active and was given no action")
            before = sim.position
            events[k] = sim.step(action)
            if sim.position != before:
                occupied.discard(before)
                occupied.add(sim.position)
            completions[k] = sim._completion
            if sim.end is not None:
                self._active -= 1
            length = len(logs[k])
            if length != seen[k]:  # a scan that revealed cells
                journal.append((k, seen[k], length))
                seen[k] = length
                if full:
                    self._broadcast(k, journal[-1])
        if self.communication.model == "range" and len(sims) > 1:
            self._exchange()
        self.steps += 1
        self._completion = completion = self.goal.team_completion(self)
        if self.found_by is None and completion >= 1.0 and self.goal.goal_type == "anomaly-search":
            self.found_by = next((k for k in order if sims[k].goal_completion() >= 1.0), None)
        reason = None
        if len(self.sims) == 1:
            if self.sims[0].end is not None:  # a team of one ends as its agent does
                reason = self.sims[0].end.reason
        elif completion >= 1.0:
            reason = "goal"
        elif self.max_actions is not None and self.steps >= self.max_actions:
            reason = "action-cap"
        elif self._active == 0:
            reason = "out"
        if reason is not None:
            self._finish(reason)
        return events

    def _finish(self, reason: str) -> None:
        completion = self._completion
        if len(self.sims) == 1:
            sim = self.sims[0]
            if sim.end is None:
                sim.settle(reason, completion)
            ends = [sim.end]
        else:
            ends = []
            for sim in self.sims:
                own = sim.end.reason if sim.end is not None and sim.end.reason in ("health", "energy") else None
                ends.append(sim.settle(own or ("goal" if reason == "goal" else reason), completion))
        self.end = TeamEnd(reason, self.steps, completion, [e for e in ends if e is not None])

    def stop(self, reason: str = "stopped") -> TeamEnd:
        """End the team operation now (a face's own limit)."""
        if self.end is None:
            self._finish(reason)
        assert self.end is not None
        return self.end

    # ---------- knowledge ----------

    def _fold(self) -> None:
        """Fold the agents' own scans since the last fold into the team's union, in the
        order they were made, crediting each agent with the cells it was first to know."""
        journal = self._journal
        if self._folded < len(journal) and not self._explored.size:
            self._explored = np.zeros(self.cells, dtype=bool)
        explored = self._explored
        while self._folded < len(journal):
            k, first, end = journal[self._folded]
            self._folded += 1
            sim = self.sims[k]
            log = sim.revealed()
            for entry in range(first, end):
                e, cells = log[entry]
                element = sim.element_types[e]
                union = self._union.get(element)
                if union is None:
                    union = self._union[element] = np.zeros(self.cells, dtype=bool)
                    self._union_count[element] = 0
                fresh, new = _fold_cells(cells, union, explored)
                if fresh:
                    self._union_count[element] += fresh
                    counts = self.contributions[k]
                    counts[element] = counts.get(element, 0) + fresh
                    if new:
                        self._explored_count += new
                        self.explored_by[k] += new

    def known_count(self, element: str) -> int:
        """Cells of `element` some agent of the team scanned."""
        self._fold()
        return self._union_count.get(element, 0)

    def explored_count(self) -> int:
        """Cells some agent of the team knows in at least one element."""
        self._fold()
        return self._explored_count

    def coverage(self) -> float:
        """The share of the map's cells the team explored."""
        return self.explored_count() / self.cells

    def _send(self, sender: int, receiver: int, budget: int | None) -> None:
        """What `sender` knows that `receiver` has not heard from it yet, from where
        their link stopped, at most `budget` cells."""
        source, target = self.sims[sender], self.sims[receiver]
        log = source.revealed()
        link = self._links[sender][receiver]
        left = budget
        elements = source.element_types
        target_log = target.revealed()
        while link.entry < len(log) and (left is None or left > 0):
            e, cells = log[link.entry]
            part = cells[link.offset :]
            if left is not None and part.size > left:
                part = part[:left]
            target.receive(elements[e], part)
            if left is not None:
                left -= int(part.size)
            link.offset += int(part.size)
            if link.offset >= cells.size:
                link.entry, link.offset = link.entry + 1, 0
        self._seen[receiver] = len(target_log)

    def _broadcast(self, k: int, scan: tuple[int, int, int]) -> None:
        """Full communication: agent k's new scan is every agent's at once (with a
        message budget, each receiver takes at most that many of k's cells a step)."""
        budget = self.communication.budget
        sims = self.sims
        if budget is not None:
            for j in range(len(sims)):
                if j != k:
                    self._send(k, j, budget)
            return
        # one shared map: what k scanned is new to every agent that could know it
        _, first, end = scan
        source = sims[k]
        log = source.revealed()
        for entry in range(first, end):
            e, cells = log[entry]
            element = source.element_types[e]
            for j, target in enumerate(sims):
                if j != k:
                    target.receive(element, cells)
                    self._seen[j] = len(target.revealed())

    def _exchange(self) -> None:
        """Range communication: every pair within range exchanges (the pairs found
        before any message is passed), in sender-then-receiver index order; a sender
        passes what it received earlier in the same exchange too (module docstring)."""
        pairs = [(i, j) for i in range(len(self.sims)) for j in self.heard_by(i)]
        budget = self.communication.budget
        for sender, receiver in pairs:
            self._send(sender, receiver, budget)

    # ---------- results ----------

    def agent_summaries(self) -> list[dict[str, Any]]:
        self._fold()
        out = []
        for k, sim in enumerate(self.sims):
            end = sim.end
            out.append(
                {
                    "agent": k,
                    "start": list(sim.start),
                    "position": list(sim.row_col),
                    "actions": len(sim.events),
                    "remaining_health": sim.health,
                    "remaining_energy": sim.energy,
                    "end_reason": None if end is None else end.reason,
                    "explored_cells": self.explored_by[k],
                    "mapped_cells": dict(self.contributions[k]),
                }
            )
        return out


@dataclass
class TeamResult:
    """A finished team operation: every agent's events and end, and the team's."""

    events: list[list[Event]]
    end: TeamEnd
    agents: list[dict[str, Any]]
    coverage: float
    found_by: int | None
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def summary(self) -> dict[str, Any]:
        """The team's goal completion (%), steps, total and mean actions, mean remaining
        health and energy, coverage, and a per-agent list."""
        count = len(self.agents)
        return {
            "goal_completion": self.end.goal_completion * 100.0,
            "steps": self.end.steps,
            "actions": sum(a["actions"] for a in self.agents),
            "remaining_health": sum(a["remaining_health"] for a in self.agents) / count,
            "remaining_energy": sum(a["remaining_energy"] for a in self.agents) / count,
            "coverage": self.coverage * 100.0,
            "end_reason": self.end.reason,
            "long_term_reward": sum(end.long_term_reward for end in self.end.agents) / count,
            "found_by": self.found_by,
            "agents": [
                {k: a[k] for k in ("agent", "actions", "remaining_health", "remaining_energy", "end_reason")}
                | {"explored_cells": a["explored_cells"]}
                for a in self.agents
            ],
        }

    def agent_result(self, k: int) -> OperationResult:
        """Agent k's events and end as a single-agent OperationResult."""
        return OperationResult(self.events[k], self.end.agents[k], dict(self.metadata))

    def state_action_rewards(self) -> list[list[StateActionReward]]:
        return [self.agent_result(k).state_action_rewards() for k in range(len(self.events))]

    def to_log(self, world: World | None = None) -> dict[str, Any]:
        """The team's event log: every agent's events (`agents[k].events`, the
        single-agent format), its end, and the team's end."""
        log: dict[str, Any] = {
            "format": LOG_FORMAT,
            "version": TEAM_LOG_VERSION,
            "team": {"agents": len(self.events)},
            **self.metadata,
            "summary": self.summary,
            "agents": [
                {
                    **self.agents[k],
                    "events": [event.to_dict() for event in self.events[k]],
                    "end": self.end.agents[k].to_dict(),
                }
                for k in range(len(self.events))
            ],
            "end": self.end.to_dict(),
        }
        if world is not None:
            log["world"] = world.to_dict()
        return log


def run_team_operation(
    team: TeamSimulation, controllers: Sequence[Controller], metadata: dict[str, Any] | None = None
) -> TeamResult:
    """Run one controller per agent on `team` until the operation ends. Every active
    agent chooses on its state at the start of the step; a controller with
    `bind_team(view)` gets its `TeamView` first."""
    if len(controllers) != team.agents:
        raise Invalid(f"give one controller per agent: {len(controllers)} controllers for {team.agents} agents")
    team.reset()
    height, width = team.world.height, team.world.width
    for k, (sim, controller) in enumerate(zip(team.sims, controllers)):
        controller.setup(height, width, sim.controller_rng)
        bind = getattr(controller, "bind_team", None)
        if bind is not None:
            bind(TeamView(team, k))
    sims = team.sims
    pairs = list(zip(sims, controllers))
    while team.end is None:
        team.step(
            [None if sim.end is not None else c.select_action(sim.valid_actions(), sim.state()) for sim, c in pairs]
        )
    end = team.end
    result = TeamResult(
        [sim.events for sim in sims], end, team.agent_summaries(), team.coverage(), team.found_by, dict(metadata or {})
    )
    for k, controller in enumerate(controllers):
        controller.shutdown(result.agent_result(k).state_action_rewards())
    return result
