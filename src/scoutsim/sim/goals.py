"""Goals (thesis 3.4.1, 5.0; docs/spec.md): what an operation tries to do and how far it got.

A goal names the element types that indicate progress (the sensors' `indicator`
flags) and measures completion in [0, 1] from the simulation after each action.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np

from scoutsim.errors import ScoutError
from scoutsim.registry import Registry, check_overrides, hook
from scoutsim.world.elements import ELEMENTS
from scoutsim.world.layers import neighbours8

if TYPE_CHECKING:
    from scoutsim.sim.simulation import Simulation
    from scoutsim.sim.team import TeamSimulation

COVERAGE_SHARE = 0.8
"""The `coverage` goal's target: the share of the map's cells to explore (no thesis value)."""


class Goal:
    """A goal: `name`, the element types that indicate progress (`indicators`), and
    `completion(sim)` in [0, 1]. Register a subclass with `register_goal`."""

    name: ClassVar[str]
    indicators: ClassVar[tuple[str, ...]]
    goal_type: ClassVar[str] = "other"
    """The kind of goal (thesis 6.1.4): "anomaly-search", "element-mapping", or other."""

    @classmethod
    def goal_instance(cls) -> str:
        """What the goal is about (6.1.4): the anomaly searched for, the element
        mapped; the goal's name for another kind."""
        return str(getattr(cls, "anomaly", None) or getattr(cls, "element", None) or cls.name)

    def attach(self, sim: Simulation) -> None:
        """Prepare per-world data; called once when the simulation is created."""

    @hook
    def completion(self, sim: Simulation) -> float:
        raise NotImplementedError

    def team_completion(self, team: TeamSimulation) -> float:
        """A team's completion (docs/teams.md): by default the best of its agents'
        (Find Human: complete when any agent reaches the human)."""
        return max(team.completions)


class FindHuman(Goal):
    """Anomaly search: complete when a Human is in the agent's cell or one of its
    8 neighbours (figure 5.1); completion is 1 or 0."""

    name = "find-human"
    indicators = ("Temperature", "Decibel")
    goal_type = "anomaly-search"
    anomaly = "Human"

    def attach(self, sim: Simulation) -> None:
        world = sim.world
        mask = world.cached(("anomaly", self.anomaly), lambda: world.anomaly_mask(self.anomaly))
        if not mask.any():
            raise ScoutError(
                f"goal {self.name!r} needs a {self.anomaly} anomaly, and world {sim.world.name!r} has none"
            )
        self._near = world.cached(
            ("near", self.anomaly), lambda: (mask | neighbours8(mask)).astype(np.uint8).ravel().tobytes()
        )

    def completion(self, sim: Simulation) -> float:
        return 1.0 if self._near[sim.position] else 0.0


class MapWater(Goal):
    """Element mapping: the share of all cells whose water depth the agent knows."""

    name = "map-water"
    indicators = ("Water Depth",)
    goal_type = "element-mapping"
    element = "Water Depth"

    def attach(self, sim: Simulation) -> None:
        if self.element not in sim.world.layers:
            raise ScoutError(
                f"goal {self.name!r} needs a {self.element!r} layer, and world {sim.world.name!r} has none"
            )

    def completion(self, sim: Simulation) -> float:
        return sim.known_fraction(self.element)

    def team_completion(self, team: TeamSimulation) -> float:
        """The share of cells whose water depth any agent of the team scanned."""
        return team.known_count(self.element) / team.cells


class Coverage(Goal):
    """Exploration: the share of the map's cells known in at least one element,
    against a target share (`COVERAGE_SHARE`); complete at the target."""

    name = "coverage"
    indicators = ("Elevation", "Water Depth", "Temperature", "Decibel")
    goal_type = "exploration"
    share = COVERAGE_SHARE

    def attach(self, sim: Simulation) -> None:
        self._explored = np.zeros(sim.cells, dtype=bool)
        self._count = 0
        self._read = 0

    def completion(self, sim: Simulation) -> float:
        added = sim.revealed()
        if len(added) < self._read or (not added and self._count):  # the simulation was reset
            self._explored[:] = False
            self._count = self._read = 0
        explored = self._explored
        for _, cells in added[self._read :]:
            fresh = cells[~explored[cells]]
            if fresh.size:
                fresh = np.unique(fresh)
                explored[fresh] = True
                self._count += int(fresh.size)
        self._read = len(added)
        return min(1.0, self._count / (self.share * sim.cells))

    def team_completion(self, team: TeamSimulation) -> float:
        return min(1.0, team.explored_count() / (self.share * team.cells))


def _goal_key(name: str) -> str:
    return name.strip().lower().replace("_", "-").replace(" ", "-")


def _check_goal(name: str, cls: type[Goal]) -> None:

    if not (isinstance(cls, type) and issubclass(cls, Goal)):
        raise TypeError(f"{cls!r} is not a Goal subclass")
    check_overrides(cls, "completion")
    if getattr(cls, "name", None) != name:
        raise TypeError(f"{cls.__name__}.name must be {name!r}")
    indicators = getattr(cls, "indicators", None)
    if not isinstance(indicators, tuple) or not indicators:
        raise TypeError(f"{cls.__name__}.indicators must be a non-empty tuple of element types")
    unknown = [e for e in indicators if e not in ELEMENTS]
    if unknown:
        raise TypeError(f"{cls.__name__}.indicators names unregistered element types {unknown}")


GOALS: Registry[type[Goal]] = Registry("goal", normalize=_goal_key, validate=_check_goal)


def register_goal(cls: type[Goal]) -> type[Goal]:
    """Register a Goal subclass under its `name` (usable as a class decorator)."""
    return GOALS.register(getattr(cls, "name", ""), cls)


register_goal(FindHuman)
register_goal(MapWater)
register_goal(Coverage)


def goal_descriptor(name: str) -> tuple[str, str]:
    """(goal type, goal instance) of the registered goal `name` (thesis 6.1.4)."""
    cls = GOALS.get(name)
    return cls.goal_type, cls.goal_instance()


def get_goal(name: str) -> Goal:
    """A new goal object by name ("find-human", "Map Water", ...)."""
    return GOALS.get(name)()
