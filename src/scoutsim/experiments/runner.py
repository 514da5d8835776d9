"""Run experiment specs against a backend, with the workspace as the results store.

Every spec's results go into the workspace under the spec's name: evaluation rows
unit by unit as they finish (so Ctrl-C loses no finished work and a re-run carries
on), training curves, GA generations. A re-run of a finished experiment with the
same spec and inputs is served from the store unless `force`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from scoutsim.compose import BatchConfig
from scoutsim.controllers.scout.weights import ScoutWeights
from scoutsim.errors import ScoutError
from scoutsim.experiments.baseline_run import run_baseline
from scoutsim.experiments.batch import averages, configured, plan_operations
from scoutsim.experiments.context import (
    UNIT_OPERATIONS,
    RunContext,
    check_memory_rules,
    file_fingerprint,
    marks_interruption,
    memory_fingerprint,
    memory_variant,
    run_units,
    templates_json,
)
from scoutsim.experiments.seeds import split_seed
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
from scoutsim.experiments.train_run import run_training
from scoutsim.experiments.tune_run import run_tuning
from scoutsim.experiments.units import ControllerSpec, MemoryRef, WorkUnit, split


def run_spec(spec: AnySpec, ctx: RunContext) -> Any:
    if isinstance(spec, TrainSpec):
        return run_train(spec, ctx)
    if isinstance(spec, BaselineSpec):
        return run_baseline(spec, ctx)
    if isinstance(spec, EvaluateSpec):
        return run_evaluate(spec, ctx)
    if isinstance(spec, TuneSpec):
        return run_tune(spec, ctx)
    raise ScoutError(f"unknown spec {spec!r}")


# ----------------------------- batches -----------------------------


# ----------------------------- evaluate -----------------------------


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
                inputs[f"memory:{name}"] = memory_fingerprint(path)
        runner, _, argument = entry.spec.partition(":")
        if runner in POLICY_SUFFIX and argument:
            inputs[f"policy:{entry.label}"] = file_fingerprint(Path(argument))
        specs = {0: entry.spec}
        if entry.policy is not None:
            specs = policy_specs(entry, spec.replicates, ctx, inputs)
            memories = [(k, None) for k in specs]
        if entry.weights:
            path = ctx.weights_path(entry.weights)
            weights = ScoutWeights.load(path).model_dump()
            inputs[f"weights:{entry.weights}"] = file_fingerprint(path)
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
                    team=None if entry.team is None else entry.team.describe(),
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
        inputs[f"policy:{name}"] = file_fingerprint(path)
        found[k if replicates > 1 else 0] = f"{entry.spec}:{path.resolve()}"
    return found


@marks_interruption
def run_evaluate(spec: EvaluateSpec, ctx: RunContext) -> list[dict[str, Any]]:
    """Run (or carry on, or serve from the store) an evaluation; its rows as stored."""
    controllers, inputs = controller_specs(spec, ctx)
    identity = json.dumps({"spec": spec.identity(), "inputs": inputs}, sort_keys=True)
    status = ctx.store.begin_experiment(spec.name, "evaluate", spec.model_dump(mode="json"), identity, ctx.force)
    if status == "done":
        ctx.served(spec.name)
        return ctx.store.experiment_rows(spec.name)
    config = configured(
        BatchConfig,
        goal=spec.goal,
        sensors=spec.sensors,
        max_actions=spec.max_actions,
        templates=spec.templates,
        worlds=spec.worlds,
        per_world=spec.per_world,
        seed=split_seed(spec.seed, spec.split),
        rules=spec.rules,
        energy=spec.energy,
        health=spec.health,
    )
    plan = plan_operations(config.seed, "evaluate", config.goal, config.templates, config.worlds, config.per_world)
    templates = templates_json(spec.templates)
    chunks = split(plan, UNIT_OPERATIONS)
    units = [WorkUnit(i, chunk, controllers, config, templates) for i, chunk in enumerate(chunks)]
    rows = run_units(ctx, spec.name, units, spec.name)
    ctx.store.finish_experiment(spec.name, {"averages": averages(rows), "operations": len(rows)})
    return [row.to_dict() for row in rows]


# ----------------------------- train -----------------------------


def run_train(spec: TrainSpec, ctx: RunContext) -> list[dict[str, Any]]:
    """Run (or continue, or serve from the store) a training, replicate by replicate
    (`scoutsim.experiments.train_run`); the first replicate's curves as stored."""

    return run_training(spec, ctx)


# ----------------------------- tune -----------------------------


def run_tune(spec: TuneSpec, ctx: RunContext) -> dict[str, Any]:
    """Run (or resume, or serve from the store) a GA tuning; its state as stored
    (`scoutsim.experiments.tune_run`)."""

    return run_tuning(spec, ctx)
