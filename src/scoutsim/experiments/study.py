"""The thesis's whole study (`scout reproduce`, `scout demo`): the shipped specs in
order — training, optional GA tuning, Experiment 1, Experiment 2 — then the report.

Scales: `full` is the thesis's budget; `quick` keeps every step, table and plot at a
fraction of it (a few minutes here); `demo` is smaller still. Scaled runs store
their results and memories under names ending in `-quick` / `-demo`, so they never
mix with full-budget results.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from scoutsim.experiments.specs import EvaluateSpec, TrainSpec, TuneSpec, resolve_spec

AnySpec = TrainSpec | EvaluateSpec | TuneSpec


@dataclass(frozen=True)
class Budget:
    """The caps of a scaled study; a spec's own smaller numbers are kept."""

    iterations: int
    test_operations: int
    worlds: int
    per_world: int
    generations: int
    population: int
    mutants: int
    crossovers: int
    operations: Mapping[str, int] = field(default_factory=dict)
    """GA fitness operations per template (replacing the spec's)."""


SCALES: dict[str, Budget | None] = {
    "full": None,
    "quick": Budget(
        iterations=6,
        test_operations=5,
        worlds=12,
        per_world=2,
        generations=2,
        population=4,
        mutants=2,
        crossovers=2,
        operations={"EASY": 5, "MEDIUM": 3, "HARD": 2},
    ),
    "demo": Budget(
        iterations=3,
        test_operations=3,
        worlds=4,
        per_world=2,
        generations=1,
        population=4,
        mutants=2,
        crossovers=2,
        operations={"EASY": 3, "MEDIUM": 2, "HARD": 1},
    ),
}


def stages() -> dict[str, list[str]]:
    text = resources.files("scoutsim.data").joinpath("study.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def suffix(scale: str) -> str:
    return "" if scale == "full" else f"-{scale}"


def scaled(spec: AnySpec, scale: str) -> AnySpec:
    """`spec` at `scale`: smaller budgets, and names (of the experiment and of the
    memories and weights it reads or writes) with the scale's suffix."""
    budget = SCALES[scale]
    if budget is None:
        return spec
    end = suffix(scale)
    update: dict[str, Any] = {"name": spec.name + end}
    if isinstance(spec, TrainSpec):
        update.update(
            iterations=min(spec.iterations, budget.iterations),
            test_operations=min(spec.test_operations, budget.test_operations),
            memory=spec.memory + end,
        )
        if spec.start_from:
            update["start_from"] = spec.start_from + end
    elif isinstance(spec, EvaluateSpec):
        update.update(
            worlds=min(spec.worlds, budget.worlds),
            per_world=min(spec.per_world, budget.per_world),
            controllers=tuple(
                c.model_copy(update={"memory": c.memory + end}) if c.memory else c for c in spec.controllers
            ),
        )
    else:
        population = min(spec.population, budget.population)
        update.update(
            generations=min(spec.generations, budget.generations),
            population=population,
            mutants=min(spec.mutants, budget.mutants),
            crossovers=min(spec.crossovers, budget.crossovers),
            elite=min(spec.elite, population),
            operations=dict(budget.operations),
            memory=spec.memory + end,
            output=spec.output + end,
        )
    return type(spec).model_validate({**spec.model_dump(), **update})


def study_specs(scale: str = "full", tune: bool = False) -> list[AnySpec]:
    order = stages()
    names = order["train"] + (order["tune"] if tune else []) + order["experiment-1"] + order["experiment-2"]
    return [scaled(resolve_spec(name), scale) for name in names]


def memories_folder(out: Path) -> Path:
    return Path(out) / "memories"
