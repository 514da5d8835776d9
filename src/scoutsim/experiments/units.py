"""Work units: the pieces a batch of operations is split into for a backend.

A unit names its operations (OperationSpec), the controllers to run on each, and
the agent's configuration (a `compose.AgentConfig`); a worker builds each world once
and runs every controller on the identical operation. Units are plain picklable
data, so a process pool and a Ray cluster run the same code (`run_unit`) on them;
the rows of a batch (`ResultRow`s) are the rows of its units in unit order,
whatever ran them.

A SCOUt controller's memory travels as a `MemoryRef`: a file path (loaded once per
worker process and kept while the file is unchanged), an in-memory `Memory`
(training's changing memory; kept per process under its key), or, on Ray, an object
in the cluster's object store.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scoutsim.compose import AgentConfig
from scoutsim.controllers.base import Controller, ControllerContext, make_controller
from scoutsim.controllers.scout.controller import ScoutController
from scoutsim.controllers.scout.kernel import PreparedMemory
from scoutsim.controllers.scout.memory import Memory
from scoutsim.controllers.scout.weights import ScoutWeights
from scoutsim.experiments.batch import OperationSpec, run_batch, with_sensors
from scoutsim.experiments.records import ResultRow
from scoutsim.world.template import parse_template


@dataclass
class MemoryRef:
    key: str
    path: str | None = None
    memory: Memory | None = None
    object_ref: Any = None

    @classmethod
    def from_path(cls, path: str | Path) -> MemoryRef:
        path = Path(path).resolve()
        stat = path.stat()
        return cls(key=f"file:{path}:{stat.st_mtime_ns}:{stat.st_size}", path=str(path))

    @classmethod
    def from_memory(cls, memory: Memory) -> MemoryRef:
        digest = hashlib.sha1()
        digest.update("|".join(memory.elements).encode())
        for array in (memory.health, memory.energy, memory.action, memory.short, memory.long, memory.average):
            digest.update(array.tobytes())
        return cls(key=f"memory:{memory.size}:{digest.hexdigest()}", memory=memory)


@dataclass
class ControllerSpec:
    """A controller to build in a worker: a registry spec ('random', 'heuristic',
    'heuristic-fh', ...) or 'scout' with a memory and optional weights; optional
    sensors replace the batch's (sensor-set change)."""

    label: str
    spec: str
    memory: MemoryRef | None = None
    weights: dict[str, Any] | None = None
    sensors: str | None = None


@dataclass
class WorkUnit:
    index: int
    operations: list[OperationSpec]
    controllers: list[ControllerSpec]
    config: AgentConfig
    templates: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Template JSON by name for templates that are not built in (files, saved)."""


_PREPARED: OrderedDict[str, PreparedMemory] = OrderedDict()
_PREPARED_LIMIT = 6


def prepared_memory(ref: MemoryRef) -> PreparedMemory:
    """The normalized memory for `ref`, built once per process."""
    cached = _PREPARED.get(ref.key)
    if cached is not None:
        _PREPARED.move_to_end(ref.key)
        return cached
    cached = PreparedMemory(load_memory(ref))
    _PREPARED[ref.key] = cached
    while len(_PREPARED) > _PREPARED_LIMIT:
        _PREPARED.popitem(last=False)
    return cached


def load_memory(ref: MemoryRef) -> Memory:
    """The memory `ref` refers to: in memory, in the Ray object store, or in a file."""
    if ref.memory is not None:
        return ref.memory
    if ref.object_ref is not None:
        import ray

        memory: Memory = ray.get(ref.object_ref)
        return memory
    from scoutsim.store.memory_file import MemoryFile

    if ref.path is None:
        raise ValueError(f"memory reference {ref.key!r} holds no memory")
    return MemoryFile(ref.path, create=False).load()


ControllerFactory = Callable[[ControllerContext], Controller]


def controller_factory(spec: ControllerSpec) -> ControllerFactory:
    if spec.spec == "scout":
        if spec.memory is None:
            raise ValueError(f"controller {spec.label!r}: scout needs a memory")
        prepared = prepared_memory(spec.memory)
        weights = ScoutWeights.model_validate(spec.weights) if spec.weights else ScoutWeights()

        def scout(context: ControllerContext) -> Controller:
            return ScoutController(weights=weights, sensors=context.sensors, prepared=prepared, rules=context.rules)

        return scout
    return lambda context: make_controller(spec.spec, context)


def run_unit(unit: WorkUnit) -> list[ResultRow]:
    """Every controller of the unit on every one of its operations -> rows."""
    templates = {name: parse_template(data) for name, data in unit.templates.items()}
    rows: list[ResultRow] = []
    groups: list[tuple[str | None, list[ControllerSpec]]] = []
    for spec in unit.controllers:
        if groups and groups[-1][0] == spec.sensors:
            groups[-1][1].append(spec)
        else:
            groups.append((spec.sensors, [spec]))
    if len(groups) == 1:
        sensors, specs = groups[0]
        return run_batch(
            unit.operations,
            [controller_factory(s) for s in specs],
            with_sensors(unit.config, sensors),
            labels=[s.label for s in specs],
            templates=templates,
        )
    # controllers with their own sensor sets: run per operation so rows keep the
    # (operation, controller) order of the single-group case
    for operation in unit.operations:
        for sensors, specs in groups:
            rows += run_batch(
                [operation],
                [controller_factory(s) for s in specs],
                with_sensors(unit.config, sensors),
                labels=[s.label for s in specs],
                templates=templates,
            )
    return rows


def split(operations: Sequence[OperationSpec], size: int) -> list[list[OperationSpec]]:
    """Consecutive chunks of about `size` operations, never splitting one world's
    operations unless the world alone is bigger."""
    chunks: list[list[OperationSpec]] = []
    current: list[OperationSpec] = []
    for operation in operations:
        same_world = current and (current[-1].template, current[-1].world_seed) == (
            operation.template,
            operation.world_seed,
        )
        if current and len(current) >= size and not same_world:
            chunks.append(current)
            current = []
        current.append(operation)
    if current:
        chunks.append(current)
    return chunks
