"""Goals (thesis 3.4.1, 5.0; SPEC): what an operation tries to do and how far it got.

A goal names the element types that indicate progress (the sensors' `indicator`
flags) and measures completion in [0, 1] from the simulation after each action.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from scoutsim.errors import ScoutError
from scoutsim.world.layers import neighbours8

if TYPE_CHECKING:
    from scoutsim.sim.simulation import Simulation


class Goal:
    name: ClassVar[str]
    indicators: ClassVar[tuple[str, ...]]

    def attach(self, sim: Simulation) -> None:
        """Prepare per-world data; called once when the simulation is created."""

    def completion(self, sim: Simulation) -> float:
        raise NotImplementedError


class FindHuman(Goal):
    """Anomaly search: complete when a Human is in the agent's cell or one of its
    8 neighbours (figure 5.1); completion is 1 or 0."""

    name = "find-human"
    indicators = ("Temperature", "Decibel")
    anomaly = "Human"

    def attach(self, sim: Simulation) -> None:
        mask = sim.world.anomaly_mask(self.anomaly)
        if not mask.any():
            raise ScoutError(
                f"goal {self.name!r} needs a {self.anomaly} anomaly, and world {sim.world.name!r} has none"
            )
        self._near = (mask | neighbours8(mask)).ravel().tolist()

    def completion(self, sim: Simulation) -> float:
        return 1.0 if self._near[sim.position] else 0.0


class MapWater(Goal):
    """Element mapping: the share of all cells whose water depth the agent knows."""

    name = "map-water"
    indicators = ("Water Depth",)
    element = "Water Depth"

    def attach(self, sim: Simulation) -> None:
        if self.element not in sim.world.layers:
            raise ScoutError(
                f"goal {self.name!r} needs a {self.element!r} layer, and world {sim.world.name!r} has none"
            )

    def completion(self, sim: Simulation) -> float:
        return sim.known_fraction(self.element)


GOALS: dict[str, type[Goal]] = {FindHuman.name: FindHuman, MapWater.name: MapWater}


def get_goal(name: str) -> Goal:
    key = name.strip().lower().replace("_", "-").replace(" ", "-")
    if key not in GOALS:
        raise ScoutError(f"unknown goal {name!r}; known goals: {', '.join(GOALS)}")
    return GOALS[key]()
