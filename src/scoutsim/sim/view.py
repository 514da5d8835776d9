"""What an agent may know of its team beside its own state (`TeamView`), for
team-aware controllers (docs/teams.md); a single-agent operation gives a controller
that asks for one the view of a team of one (`solo_view`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from scoutsim.sim.simulation import Simulation


class Team(Protocol):
    """What a TeamView reads of a team: its agents' simulations, who hears whom, and
    the targets claimed."""

    sims: list[Simulation]
    claims: dict[int, tuple[int, int]]

    def heard_by(self, index: int) -> list[int]: ...


@dataclass
class TeamView:
    """What agent `index` may know of its team beside its own state: its own
    internal map and position, and its teammates' positions and claimed targets
    where the communication model lets it hear them. A team-aware controller gets
    one through `bind_team`."""

    team: Team
    index: int

    @property
    def sim(self) -> Simulation:
        return self.team.sims[self.index]

    def known(self, element: str | None = None) -> np.ndarray:
        """(height, width) bool: the cells this agent knows (of `element`, or of any element)."""
        mask = self.sim.known_mask()
        if element is None:
            return np.asarray(mask.any(axis=0))
        return np.asarray(mask[self.sim.element_types.index(element)])

    def values(self, element: str) -> np.ndarray | None:
        """(height, width): the values of `element` this agent knows, NaN where unknown
        (None when it carries no sensor for it)."""
        if element not in self.sim.element_types:
            return None
        return self.sim.internal_map[element]

    @property
    def position(self) -> tuple[int, int]:
        return self.sim.row_col

    def teammates(self) -> list[tuple[int, int, int]]:
        """(index, row, col) of each teammate this agent hears now."""
        return [(j, *self.team.sims[j].row_col) for j in self.team.heard_by(self.index)]

    def claims(self) -> dict[int, tuple[int, int]]:
        """The targets that teammates this agent hears have claimed (index -> cell)."""
        heard = set(self.team.heard_by(self.index))
        return {j: cell for j, cell in self.team.claims.items() if j in heard}

    def claim(self, cell: tuple[int, int] | None) -> None:
        """Announce (or with None withdraw) this agent's target."""
        if cell is None:
            self.team.claims.pop(self.index, None)
        else:
            self.team.claims[self.index] = (int(cell[0]), int(cell[1]))


class _Alone:
    """A team of one around a single-agent Simulation."""

    def __init__(self, sim: Simulation) -> None:
        self.sims = [sim]
        self.claims: dict[int, tuple[int, int]] = {}

    def heard_by(self, index: int) -> list[int]:
        return []


def solo_view(sim: Simulation) -> TeamView:
    """The TeamView of a single-agent operation's agent: its own map, no teammates."""
    return TeamView(_Alone(sim), 0)
