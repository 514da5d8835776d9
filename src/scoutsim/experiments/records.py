"""Typed records of the experiments: result rows, training curves and progress, and
the GA's state.

The records travel inside the package; `to_dict()` and `from_dict()` are used only
where they are stored or shown (the workspace's JSON, a memory file's progress, CSV
export, JSON output). The dicts are exactly those stored before the records existed
(same keys, order and values), so existing workspaces, memory files and reports read.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

MEASURES = ("goal_completion", "actions", "remaining_health", "remaining_energy")
"""The thesis's four measures of an operation, in the order tables show them."""

Row = Mapping[str, Any]
"""A stored row as a dict (what the workspace, CSV readers and hand-made data give)."""


def value(row: ResultRow | Row, name: str) -> Any:
    """Field `name` of a result row, whether a record or a stored dict."""
    return row[name] if isinstance(row, Mapping) else getattr(row, name)


@dataclass(frozen=True)
class Measures:
    """The four measures, of one operation or averaged over several."""

    goal_completion: float
    actions: float
    remaining_health: float
    remaining_energy: float

    @classmethod
    def mean(cls, rows: Sequence[ResultRow | Row]) -> Measures:
        """The mean of each measure over `rows` (summed in row order)."""
        return cls(*(sum(float(value(r, m)) for r in rows) / len(rows) for m in MEASURES))

    def minus(self, other: Measures) -> Measures:
        return Measures(*(getattr(self, m) - getattr(other, m) for m in MEASURES))


@dataclass(frozen=True)
class ResultRow:
    """One operation of one controller in a batch, with its four measures."""

    controller: str
    goal: str
    template: str
    world_index: int
    operation_index: int
    world_seed: int
    seed: int
    goal_completion: float
    actions: int
    remaining_health: float
    remaining_energy: float
    end_reason: str
    rules: str = "thesis"
    """The label of the rule set the operation ran under."""
    replicate: int = 0
    """Which training replicate of a replicated SCOUt ran it (1, 2, ...); 0 for a
    controller that is not replicated (its dict then leaves the key out)."""
    agents: int = 0
    """A team operation's agents (docs/teams.md); 0 for a single-agent operation
    (its dict then leaves the team keys out). A team row's `actions` is the team's
    total, its health and energy the agents' means."""
    steps: int | None = None
    """A team operation's steps (every agent acts once a step): its actions to the goal."""
    coverage: float | None = None
    """A team operation's coverage: the share of cells some agent explored (%)."""

    def to_dict(self) -> dict[str, Any]:
        row = {name: getattr(self, name) for name in COLUMNS}
        if self.replicate:
            row["replicate"] = self.replicate
        if self.agents:
            row.update(agents=self.agents, steps=self.steps, coverage=self.coverage)
        return row

    @classmethod
    def from_dict(cls, data: Row) -> ResultRow:
        """A row from its dict; a row stored before rule sets existed ran under the
        thesis's, one without a replicate is not replicated."""
        fields_ = {name: data[name] for name in COLUMNS if name != "rules"}
        row = cls(**fields_, rules=data.get("rules", "thesis"), replicate=int(data.get("replicate", 0)))
        if not data.get("agents"):
            return row
        steps, coverage = data.get("steps"), data.get("coverage")
        return replace(
            row,
            agents=int(data["agents"]),
            steps=None if steps is None else int(steps),
            coverage=None if coverage is None else float(coverage),
        )


TEAM_COLUMNS = ("agents", "steps", "coverage")
"""The keys a team operation's row adds."""
COLUMNS: tuple[str, ...] = tuple(
    f.name for f in fields(ResultRow) if f.name != "replicate" and f.name not in TEAM_COLUMNS
)
"""A result row's keys, in stored (and CSV) order; a replicated row adds `replicate`,
a team's `agents`, `steps` and `coverage`."""


@dataclass(frozen=True)
class CurveRow:
    """One iteration test of a training run: SCOUt's and Random's means on the same
    operations, and their difference (SCOUt − Random)."""

    iteration: int
    memory_sars: int
    scout: Measures
    random: Measures
    difference: Measures

    @classmethod
    def of(cls, iteration: int, memory_sars: int, scout: Measures, random: Measures) -> CurveRow:
        return cls(iteration, memory_sars, scout, random, scout.minus(random))

    def to_dict(self) -> dict[str, Any]:
        row: dict[str, Any] = {"iteration": self.iteration, "memory_sars": self.memory_sars}
        for measure in MEASURES:
            for side in ("scout", "random", "difference"):
                row[f"{side}_{measure}"] = getattr(getattr(self, side), measure)
        return row

    @classmethod
    def from_dict(cls, data: Row) -> CurveRow:
        def side(name: str) -> Measures:
            return Measures(*(data[f"{name}_{m}"] for m in MEASURES))

        return cls(data["iteration"], data["memory_sars"], side("scout"), side("random"), side("difference"))


def curve_dicts(curves: Iterable[CurveRow]) -> list[dict[str, Any]]:
    return [row.to_dict() for row in curves]


@dataclass(frozen=True)
class TrainingProgress:
    """Where a training run stands, as its memory file records it with every batch:
    the settings it was started with (their identity, as stored), the iterations
    completed, the training operations done in the next one, and the curves."""

    settings: Mapping[str, Any]
    iterations_done: int = 0
    operations_done: int = 0
    curves: tuple[CurveRow, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "settings": dict(self.settings),
            "iterations_done": self.iterations_done,
            "operations_done": self.operations_done,
            "curves": curve_dicts(self.curves),
        }

    @classmethod
    def from_dict(cls, data: Row) -> TrainingProgress:
        return cls(
            dict(data["settings"]),
            data["iterations_done"],
            data["operations_done"],
            tuple(CurveRow.from_dict(c) for c in data["curves"]),
        )


Genome = tuple[float, ...]


@dataclass(frozen=True)
class GAEntry:
    """One generation in the GA's history: its best and mean fitness, how many
    individuals were evaluated, and the best genome."""

    generation: int
    best_fitness: float
    mean_fitness: float
    evaluated: int
    best_genome: Genome

    def to_dict(self) -> dict[str, Any]:
        return {
            "generation": self.generation,
            "best_fitness": self.best_fitness,
            "mean_fitness": self.mean_fitness,
            "evaluated": self.evaluated,
            "best_genome": list(self.best_genome),
        }

    @classmethod
    def from_dict(cls, data: Row) -> GAEntry:
        return cls(
            data["generation"],
            data["best_fitness"],
            data["mean_fitness"],
            data["evaluated"],
            tuple(data["best_genome"]),
        )


@dataclass(frozen=True)
class GAState:
    """The GA after a generation: the surviving population, its fitness and the
    history; enough to resume exactly."""

    generation: int
    population: tuple[Genome, ...]
    fitness: tuple[float, ...]
    history: tuple[GAEntry, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "generation": self.generation,
            "population": [list(genome) for genome in self.population],
            "fitness": list(self.fitness),
            "history": [entry.to_dict() for entry in self.history],
        }

    @classmethod
    def from_dict(cls, data: Row) -> GAState:
        return cls(
            data["generation"],
            tuple(tuple(genome) for genome in data["population"]),
            tuple(data["fitness"]),
            tuple(GAEntry.from_dict(entry) for entry in data["history"]),
        )
