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
import json
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from scoutsim.compose import AgentConfig, TeamConfig
from scoutsim.controllers.base import Controller, ControllerContext, make_controller
from scoutsim.controllers.scout.ann import RewardNetwork
from scoutsim.controllers.scout.kernel import PreparedMemory
from scoutsim.controllers.scout.memory import Memory
from scoutsim.controllers.scout.memory_file import MemoryFile
from scoutsim.controllers.scout.variant import THESIS_VARIANT, ScoutVariant
from scoutsim.controllers.scout.views import clustered_view, element_types_of, scout_for
from scoutsim.controllers.scout.weights import ScoutWeights
from scoutsim.experiments.batch import OperationSpec, TeamSource, WorldCache, run_batch, with_sensors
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
        digest.update(("|".join(memory.elements) + "#" + "|".join(memory.goals)).encode())
        for array in (
            memory.health,
            memory.energy,
            memory.action,
            memory.short,
            memory.long,
            memory.average,
            memory.weight,
        ):
            digest.update(array.tobytes())
        if memory.normalization is not None:  # a clustered memory normalizes with its SARs' statistics
            digest.update(json.dumps(memory.normalization.to_dict()).encode())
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
    replicate: int = 0
    """Which training replicate's memory this is (rows are tagged with it); 0: none."""
    behaviour: tuple[str, ...] = ()
    """Behaviour rules for this controller only (beside the batch's own)."""
    variant: ScoutVariant | None = None
    """For scout: the SCOUt variant to run (default: the thesis's)."""
    network: dict[str, Any] | None = None
    """For scout with the `ann` feature: the reward network (`RewardNetwork.to_dict`);
    default: the one the memory file stores."""
    replicates: int = 0
    """With `replicate`: the number of replicates sharing the batch's worlds; this one
    runs the operations of worlds whose index is `replicate - 1` modulo it."""
    team: dict[str, Any] | None = None
    """A team column (`TeamConfig` fields: agents, communication, budget): every agent
    runs this controller (docs/teams.md)."""

    def runs(self, operation: OperationSpec) -> bool:
        """Whether this controller runs `operation` (a replicate runs its share)."""
        return not self.replicates or operation.world_index % self.replicates == self.replicate - 1

    @property
    def key(self) -> str:
        """The controller's label, made distinct per replicate within a unit."""
        return f"{self.label}\x00{self.replicate}" if self.replicate else self.label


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
        import ray  # lazily: the ray extra is optional and slow to import

        memory: Memory = ray.get(ref.object_ref)
        return memory

    if ref.path is None:
        raise ValueError(f"memory reference {ref.key!r} holds no memory")
    return MemoryFile(ref.path, create=False).load()


ControllerFactory = Callable[[ControllerContext], Controller]


def controller_factory(spec: ControllerSpec) -> ControllerFactory | TeamSource:
    """What runs the controller of `spec` in a batch: a factory, or for a team column
    a `TeamSource` around one."""
    if spec.team:
        return TeamSource(_single_factory(spec), TeamConfig.of(**spec.team))
    return _single_factory(spec)


def _single_factory(spec: ControllerSpec) -> ControllerFactory:
    if spec.spec == "scout":
        memory = spec.memory
        if memory is None:
            raise ValueError(f"controller {spec.label!r}: scout needs a memory")
        weights = ScoutWeights.model_validate(spec.weights) if spec.weights else ScoutWeights()
        variant = spec.variant or THESIS_VARIANT
        raw = None if variant.on("cluster") else prepared_memory(memory)
        behaviour = (*spec.behaviour, *variant.rules_applied)
        network = reward_network(spec) if variant.on("ann") else None

        def scout(context: ControllerContext) -> Controller:
            prepared = (
                raw
                if raw is not None
                else clustered_view(
                    memory.key,
                    memory.path,
                    lambda: load_memory(memory),
                    context.goal,
                    element_types_of(context.sensors),
                    weights,
                    variant,
                    context.rules,
                )
            )
            return scout_for(context, prepared, weights, variant, network, _merged(context.behaviour, behaviour))

        return scout
    if spec.behaviour:
        return lambda context: make_controller(
            spec.spec, replace(context, behaviour=_merged(context.behaviour, spec.behaviour))
        )
    return lambda context: make_controller(spec.spec, context)


_NETWORKS: OrderedDict[str, Any] = OrderedDict()


def reward_network(spec: ControllerSpec) -> Any:
    """The reward network of a scout controller spec (its own, or its memory file's;
    loaded once per process), or None when there is none."""

    if spec.network is not None:
        return RewardNetwork.from_dict(spec.network)
    if spec.memory is None or spec.memory.path is None:
        return None
    key = spec.memory.key
    if key not in _NETWORKS:
        stored = MemoryFile(spec.memory.path, create=False).network()
        _NETWORKS[key] = RewardNetwork.from_dict(stored[0]) if stored is not None else None
        while len(_NETWORKS) > _PREPARED_LIMIT:
            _NETWORKS.popitem(last=False)
    return _NETWORKS[key]


def _merged(first: Sequence[str], second: Sequence[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys([*first, *second]))


def run_unit(unit: WorkUnit) -> list[ResultRow]:
    """Every controller of the unit on every one of its operations -> rows (a
    replicate's rows carry its label and its replicate number)."""
    rows = _run_unit(unit)
    replicates = {s.key: s for s in unit.controllers if s.replicate}
    if not replicates:
        return rows
    return [
        replace(row, controller=replicates[row.controller].label, replicate=replicates[row.controller].replicate)
        if row.controller in replicates
        else row
        for row in rows
    ]


def _run_unit(unit: WorkUnit) -> list[ResultRow]:
    templates = {name: parse_template(data) for name, data in unit.templates.items()}
    groups = _sensor_groups(unit.controllers)
    if len(groups) == 1 and not any(s.replicates for s in unit.controllers):
        sensors, specs = groups[0]
        return run_batch(
            unit.operations,
            [controller_factory(s) for s in specs],
            with_sensors(unit.config, sensors),
            labels=[s.key for s in specs],
            templates=templates,
        )
    # controllers with their own sensor sets or their own share of the worlds: run
    # per operation, one world kept across, so rows keep the (operation, controller)
    # order of the single-group case
    rows: list[ResultRow] = []
    worlds = WorldCache(templates, unit.config.rules)
    for operation in unit.operations:
        for sensors, specs in _sensor_groups([s for s in unit.controllers if s.runs(operation)]):
            rows += run_batch(
                [operation],
                [controller_factory(s) for s in specs],
                with_sensors(unit.config, sensors),
                labels=[s.key for s in specs],
                worlds=worlds,
            )
    return rows


def _sensor_groups(controllers: Sequence[ControllerSpec]) -> list[tuple[str | None, list[ControllerSpec]]]:
    """Consecutive controllers with the same sensors, grouped."""
    groups: list[tuple[str | None, list[ControllerSpec]]] = []
    for spec in controllers:
        if groups and groups[-1][0] == spec.sensors:
            groups[-1][1].append(spec)
        else:
            groups.append((spec.sensors, [spec]))
    return groups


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
