"""Run experiment specs against a backend, with the workspace as the results store.

Every spec's results go into the workspace under the spec's name: evaluation rows
unit by unit as they finish (so Ctrl-C loses no finished work and a re-run carries
on), training curves, GA generations. A re-run of a finished experiment with the
same spec and inputs is served from the store unless `force`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scoutsim.compose import AgentConfig, BatchConfig, Resolver
from scoutsim.controllers.scout.variant import ScoutVariant
from scoutsim.controllers.scout.weights import ScoutWeights
from scoutsim.errors import Invalid, ScoutError
from scoutsim.experiments.backends import Backend
from scoutsim.experiments.batch import OperationSpec, averages, configured, plan_operations
from scoutsim.experiments.records import ResultRow
from scoutsim.experiments.reuse import Known, RowCache
from scoutsim.experiments.specs import (
    POLICY_SUFFIX,
    AnySpec,
    BaselineSpec,
    ControllerEntry,
    EvaluateSpec,
    TrainSpec,
    TuneSpec,
    replicate_name,
)
from scoutsim.experiments.training import Tester
from scoutsim.experiments.units import ControllerSpec, MemoryRef, WorkUnit, split
from scoutsim.progress import ProgressReporter
from scoutsim.rules import Rules
from scoutsim.store.memory_file import MemoryFile
from scoutsim.store.workspace import Workspace

UNIT_OPERATIONS = 25
"""Operations per work unit; fixed, so stored units match whatever the worker count."""


@dataclass
class RunContext:
    workspace: Workspace | None
    backend: Backend
    memories: Path
    progress: ProgressReporter | None = None
    force: bool = False
    rows: RowCache = field(default_factory=RowCache)
    """Rows of this run's evaluations, reused by later units (`experiments.reuse`)."""

    def memory_path(self, name: str) -> Path:
        return _named_path(self.memories, name, ".scoutmem")

    def weights_path(self, name: str) -> Path:
        return _named_path(self.memories, name, ".weights.json")

    def policy_path(self, name: str, suffix: str = ".zip") -> Path:
        return _named_path(self.memories, name, suffix)

    def log(self, text: str) -> None:
        if self.progress is not None:
            self.progress.log(text)

    @property
    def store(self) -> Workspace:
        """The results store (a run of a spec needs one)."""
        if self.workspace is None:
            raise ScoutError("running an experiment spec needs a workspace")
        return self.workspace


def _named_path(folder: Path, name: str, suffix: str) -> Path:
    if "/" in name or name.endswith((suffix, ".json", ".zip", ".npz")):
        return Path(name)
    return folder / f"{name}{suffix}"


def _fingerprint(path: Path) -> str:
    if not path.exists():
        return "missing"
    stat = path.stat()
    wal = path.with_name(path.name + "-wal")
    extra = wal.stat().st_size if wal.exists() else 0
    return f"{stat.st_size}:{extra}:{stat.st_mtime_ns}"


def _memory_fingerprint(path: Path) -> str:
    """What a memory file holds (batches, last batch, SARs), unaffected by journal
    checkpoints, so stored results stay valid until the memory really changes."""
    if not path.exists():
        return "missing"
    info = MemoryFile(path, create=False).summary()
    return f"{info[0]}:{info[1]}:{info[2]}"


def _templates_json(names: Iterable[str]) -> dict[str, dict[str, Any]]:
    """The JSON of the templates a worker cannot resolve by name (not built in)."""
    resolver = Resolver()
    found = {name: resolver.template_json(name) for name in names}
    return {name: data for name, data in found.items() if data is not None}


def run_spec(spec: AnySpec, ctx: RunContext) -> Any:
    if isinstance(spec, TrainSpec):
        return run_train(spec, ctx)
    if isinstance(spec, BaselineSpec):
        from scoutsim.experiments.baseline_run import run_baseline

        return run_baseline(spec, ctx)
    if isinstance(spec, EvaluateSpec):
        return run_evaluate(spec, ctx)
    if isinstance(spec, TuneSpec):
        return run_tune(spec, ctx)
    raise ScoutError(f"unknown spec {spec!r}")


# ----------------------------- batches -----------------------------


def run_units(ctx: RunContext, name: str | None, units: list[WorkUnit], description: str) -> list[ResultRow]:
    """Run units on the backend; with `name`, store each finished unit and skip the
    units stored before."""
    stored = stored_units(ctx.store, name) if name else {}
    todo = [u for u in units if u.index not in stored]
    per_unit = {u.index: sum(c.runs(op) for c in u.controllers for op in u.operations) for u in units}
    results = dict(stored)
    if ctx.progress is not None:
        ctx.progress.start(sum(per_unit.values()), sum(per_unit[i] for i in stored if i in per_unit), description)

    def done(unit: WorkUnit, rows: list[ResultRow]) -> None:
        if name:
            ctx.store.store_unit(name, unit.index, [row.to_dict() for row in rows])
        results[unit.index] = rows
        if ctx.progress is not None:
            ctx.progress.advance(per_unit[unit.index])

    reduced: dict[int, tuple[WorkUnit, Known]] = {}
    to_run = []
    for unit in todo:
        known = ctx.rows.split(unit)
        reduced[unit.index] = (unit, known)
        if known.left is None:
            done(unit, ctx.rows.merge(unit, [], known))
        else:
            to_run.append(known.left)

    def ran(left: WorkUnit, rows: list[ResultRow]) -> None:
        unit, known = reduced[left.index]
        done(unit, ctx.rows.merge(unit, rows, known))

    ctx.backend.run(to_run, ran)
    return [row for u in units for row in results[u.index]]


def stored_units(workspace: Workspace, name: str) -> dict[int, list[ResultRow]]:
    """The rows of the units of `name` stored so far, by unit."""
    return {i: [ResultRow.from_dict(r) for r in rows] for i, rows in workspace.stored_units(name).items()}


def batch_tester(ctx: RunContext, description: str) -> Tester:
    """An iteration-test runner for training that fans out over the backend."""

    def tester(
        plan: Sequence[OperationSpec],
        controllers: list[ControllerSpec],
        config: AgentConfig,
        on_operation: Callable[[], None],
    ) -> list[ResultRow]:
        chunks = split(plan, UNIT_OPERATIONS)
        units = [WorkUnit(i, chunk, controllers, config) for i, chunk in enumerate(chunks)]
        results: dict[int, list[ResultRow]] = {}

        def done(unit: WorkUnit, rows: list[ResultRow]) -> None:
            results[unit.index] = rows
            for _ in rows:
                on_operation()

        ctx.backend.run(units, done)
        return [row for u in units for row in results[u.index]]

    return tester


# ----------------------------- evaluate -----------------------------


def check_memory_rules(path: Path, rules: Rules, allowed: bool, label: str) -> None:
    """Refuse a memory trained under other rules than the evaluation's, unless allowed."""
    from scoutsim.store.memory_file import MemoryFile

    trained = MemoryFile(path, create=False).rules()
    if trained != rules and not allowed:
        raise Invalid(
            f"controller {label!r}: memory {str(path)!r} was trained under the rules {trained.label()!r} and the "
            f"evaluation runs under {rules.label()!r}; train one under these rules or allow any memory's rules"
        )


def controller_specs(spec: EvaluateSpec, ctx: RunContext) -> tuple[list[ControllerSpec], dict[str, str]]:
    controllers, inputs = [], {}
    for entry in spec.controllers:
        weights = None
        variant = None
        memories: list[tuple[int, MemoryRef | None]] = [(0, None)]
        if entry.spec == "scout" and entry.memory:
            memories = []
            for k in range(1, spec.replicates + 1):
                name = replicate_name(entry.memory, k)
                path = ctx.memory_path(name)
                if not path.is_file():
                    raise ScoutError(
                        f"controller {entry.label!r}: memory {str(path)!r} does not exist "
                        + (f"(replicate {k} of {spec.replicates}; " if spec.replicates > 1 else "(")
                        + "train it first, e.g. with its train spec)"
                    )
                check_memory_rules(path, spec.rules, spec.any_memory_rules, entry.label)
                variant = memory_variant(path, entry.features)
                memories.append((k if spec.replicates > 1 else 0, MemoryRef.from_path(path)))
                inputs[f"memory:{name}"] = _memory_fingerprint(path)
        runner, _, argument = entry.spec.partition(":")
        if runner in POLICY_SUFFIX and argument:
            inputs[f"policy:{entry.label}"] = _fingerprint(Path(argument))
        specs = {0: entry.spec}
        if entry.policy is not None:
            specs = policy_specs(entry, spec.replicates, ctx, inputs)
            memories = [(k, None) for k in specs]
        if entry.weights:
            path = ctx.weights_path(entry.weights)
            weights = ScoutWeights.load(path).model_dump()
            inputs[f"weights:{entry.weights}"] = _fingerprint(path)
        for replicate, memory in memories:
            controllers.append(
                ControllerSpec(
                    entry.label,
                    specs.get(replicate, entry.spec),
                    memory=memory,
                    weights=weights,
                    sensors=entry.sensors,
                    replicate=replicate,
                    replicates=spec.replicates if replicate else 0,
                    behaviour=entry.behaviour,
                    variant=variant,
                )
            )
    return controllers, inputs


def policy_specs(entry: ControllerEntry, replicates: int, ctx: RunContext, inputs: dict[str, str]) -> dict[int, str]:
    """The `sb3:PATH` (or `jaxppo:PATH`, ...) spec of each replicate of the entry's
    trained policy (by replicate; 0 alone when there is one), with each file's
    fingerprint in `inputs`."""
    found = {}
    label, policy = entry.label, str(entry.policy)
    for k in range(1, replicates + 1):
        name = replicate_name(policy, k)
        path = ctx.policy_path(name, POLICY_SUFFIX[entry.spec])
        if not path.is_file():
            raise ScoutError(
                f"controller {label!r}: policy {str(path)!r} does not exist "
                + (f"(replicate {k} of {replicates}; " if replicates > 1 else "(")
                + "train it first, e.g. with its baseline spec)"
            )
        inputs[f"policy:{name}"] = _fingerprint(path)
        found[k if replicates > 1 else 0] = f"{entry.spec}:{path.resolve()}"
    return found


def memory_variant(path: Path, features: str | None = None) -> ScoutVariant:
    """The SCOUt variant a memory file records, with `features` in place of its own
    when given (an ablation runs one memory with a feature switched off)."""
    from scoutsim.controllers.scout.variant import apply_features

    variant = MemoryFile(path, create=False).variant()
    return variant if features is None else apply_features(variant, features)


def run_evaluate(spec: EvaluateSpec, ctx: RunContext) -> list[dict[str, Any]]:
    """Run (or carry on, or serve from the store) an evaluation; its rows as stored."""
    controllers, inputs = controller_specs(spec, ctx)
    identity = json.dumps({"spec": spec.identity(), "inputs": inputs}, sort_keys=True)
    status = ctx.store.begin_experiment(spec.name, "evaluate", spec.model_dump(mode="json"), identity, ctx.force)
    if status == "done":
        ctx.log(f"{spec.name}: served from the results store (force a re-run to run it again)")
        return ctx.store.experiment_rows(spec.name)
    config = configured(
        BatchConfig,
        goal=spec.goal,
        sensors=spec.sensors,
        max_actions=spec.max_actions,
        templates=spec.templates,
        worlds=spec.worlds,
        per_world=spec.per_world,
        seed=spec.seed,
        rules=spec.rules,
    )
    plan = plan_operations(config.seed, "evaluate", config.goal, config.templates, config.worlds, config.per_world)
    templates = _templates_json(spec.templates)
    chunks = split(plan, UNIT_OPERATIONS)
    units = [WorkUnit(i, chunk, controllers, config, templates) for i, chunk in enumerate(chunks)]
    rows = run_units(ctx, spec.name, units, spec.name)
    ctx.store.finish_experiment(spec.name, {"averages": averages(rows), "operations": len(rows)})
    return [row.to_dict() for row in rows]


# ----------------------------- train -----------------------------


def run_train(spec: TrainSpec, ctx: RunContext) -> list[dict[str, Any]]:
    """Run (or continue, or serve from the store) a training, replicate by replicate
    (`scoutsim.experiments.train_run`); the first replicate's curves as stored."""
    from scoutsim.experiments.train_run import run_training

    return run_training(spec, ctx)


def curves_key(replicate: int) -> str:
    """Where a training experiment stores the curves of replicate `replicate`."""
    return "curves" if replicate <= 1 else f"curves-r{replicate}"


def replicate_curves(workspace: Workspace, name: str) -> dict[int, list[dict[str, Any]]]:
    """The stored curves (as dicts) of each replicate of training `name` that has any."""
    entry = workspace.experiment(name)
    replicates = int(entry["spec"].get("replicates", 1)) if entry else 1
    data = workspace.data(name)
    found = {k: list(data.get(curves_key(k), [])) for k in range(1, replicates + 1)}
    return {k: rows for k, rows in found.items() if rows}


# ----------------------------- tune -----------------------------


def run_tune(spec: TuneSpec, ctx: RunContext) -> dict[str, Any]:
    """Run (or resume, or serve from the store) a GA tuning; its state as stored
    (`scoutsim.experiments.tune_run`)."""
    from scoutsim.experiments.tune_run import run_tuning

    return run_tuning(spec, ctx)
