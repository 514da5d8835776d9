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
    identity: list[object] = [setting, spec.spec, memory, spec.weights, spec.sensors, spec.replicate, spec.replicates]
    if spec.behaviour or spec.variant is not None or spec.network is not None:  # SCOUt-2's, only when set
        variant = spec.variant.to_json() if spec.variant is not None else None
        identity += [list(spec.behaviour), variant, spec.network is not None]
    return json.dumps(identity, sort_keys=True, default=str)


@dataclass
class Known:
    """What the cache knows of a unit: its controllers' keys, the rows of those whose
    rows are all known (by position), and the unit reduced to the others (None if
    none is left)."""

    keys: list[str]
    rows: dict[int, list[ResultRow]]
    left: WorkUnit | None


@dataclass
class RowCache:
    rows: dict[tuple[str, OperationSpec], ResultRow] = field(default_factory=dict)
    reused: int = 0
    """Rows handed out instead of run."""

    def split(self, unit: WorkUnit) -> Known:
        """The known rows of the unit's controllers, and the unit left to run."""
        setting = _setting_key(unit)
        keys = [controller_key(setting, spec) for spec in unit.controllers]
        known: dict[int, list[ResultRow]] = {}
        for position, spec in enumerate(unit.controllers):
            operations = [op for op in unit.operations if spec.runs(op)]
            found = [self.rows.get((keys[position], op)) for op in operations]
            if operations and all(row is not None for row in found):
                known[position] = [replace(row, controller=spec.label) for row in found if row is not None]
        if not known:
            return Known(keys, {}, unit)
        left = [spec for position, spec in enumerate(unit.controllers) if position not in known]
        self.reused += sum(len(rows) for rows in known.values())
        return Known(keys, known, replace(unit, controllers=left) if left else None)

    def merge(self, unit: WorkUnit, ran: list[ResultRow], known: Known) -> list[ResultRow]:
        """The unit's rows in (operation, controller) order from the rows it ran and
        the known ones; every row is kept for later units."""
        by_position: dict[int, dict[OperationSpec, ResultRow]] = {}
        ran_at = iter(ran)
        left = [position for position in range(len(unit.controllers)) if position not in known.rows]
        for op in unit.operations:
            for position in left:
                if unit.controllers[position].runs(op):
                    by_position.setdefault(position, {})[op] = next(ran_at)
        for position, rows in known.rows.items():
            operations = [op for op in unit.operations if unit.controllers[position].runs(op)]
            by_position[position] = dict(zip(operations, rows))
        out = []
        for op in unit.operations:
            for position in range(len(unit.controllers)):
                row = by_position.get(position, {}).get(op)
                if row is not None:
                    out.append(row)
                    self.rows[(known.keys[position], op)] = row
        return out
