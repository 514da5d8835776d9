"""Rows reused across the evaluations of one run.

The study's evaluations share their operations (every evaluation of one goal plans
the same operations from the same seed), and many share controllers: Experiment 2's
goal change, sensor and additional-training tests each run Random, the heuristic and
SCOUt memories that Experiment 1 already ran on those operations. An operation's row
depends only on the controller (its spec, memory, weights, sensors, replicate share),
the agent's configuration and the operation itself — never on which other
controllers share the unit — so a row computed once is the row. `RowCache` keeps the
rows of a run and hands them to any later unit that asks for the same controller on
the same operations; the unit then runs only the controllers it has not seen.
Results are identical with and without it (a test checks).
"""

from __future__ import annotations

import hashlib
import json
import pickle
from dataclasses import dataclass, field, replace

from scoutsim.experiments.batch import OperationSpec
from scoutsim.experiments.records import ResultRow
from scoutsim.experiments.units import ControllerSpec, WorkUnit


def _setting_key(unit: WorkUnit) -> str:
    """What the unit's controllers share: the agent's configuration and templates."""
    return hashlib.sha1(pickle.dumps((unit.config, sorted(unit.templates.items())))).hexdigest()


def controller_key(setting: str, spec: ControllerSpec) -> str:
    memory = spec.memory.key if spec.memory is not None else None
    identity = [setting, spec.spec, memory, spec.weights, spec.sensors, spec.replicate, spec.replicates]
    return json.dumps(identity, sort_keys=True, default=str)


@dataclass
class RowCache:
    rows: dict[tuple[str, OperationSpec], ResultRow] = field(default_factory=dict)
    reused: int = 0
    """Rows handed out instead of run."""

    def split(self, unit: WorkUnit) -> tuple[WorkUnit | None, dict[int, list[ResultRow]]]:
        """The unit reduced to the controllers whose rows are not all known (None if
        none is left), and the known rows of the others, by controller position."""
        setting = _setting_key(unit)
        known: dict[int, list[ResultRow]] = {}
        for position, spec in enumerate(unit.controllers):
            key = controller_key(setting, spec)
            operations = [op for op in unit.operations if spec.runs(op)]
            found = [self.rows.get((key, op)) for op in operations]
            if operations and all(row is not None for row in found):
                known[position] = [replace(row, controller=spec.label) for row in found if row is not None]
        if not known:
            return unit, {}
        left = [spec for position, spec in enumerate(unit.controllers) if position not in known]
        self.reused += sum(len(rows) for rows in known.values())
        return (replace(unit, controllers=left) if left else None), known

    def merge(self, unit: WorkUnit, ran: list[ResultRow], known: dict[int, list[ResultRow]]) -> list[ResultRow]:
        """The unit's rows in (operation, controller) order from the rows it ran and
        the known ones; every row is kept for later units."""
        setting = _setting_key(unit)
        by_position: dict[int, dict[OperationSpec, ResultRow]] = {}
        ran_at = iter(ran)
        left = [position for position in range(len(unit.controllers)) if position not in known]
        for op in unit.operations:
            for position in left:
                if unit.controllers[position].runs(op):
                    by_position.setdefault(position, {})[op] = next(ran_at)
        for position, rows in known.items():
            operations = [op for op in unit.operations if unit.controllers[position].runs(op)]
            by_position[position] = dict(zip(operations, rows))
        out = []
        for op in unit.operations:
            for position, spec in enumerate(unit.controllers):
                row = by_position.get(position, {}).get(op)
                if row is not None:
                    out.append(row)
                    self.rows[(controller_key(setting, spec), op)] = row
        return out
