"""The thesis's whole study (`scout reproduce`, `scout demo`): the shipped specs in
order — training, optional GA tuning, Experiment 1, Experiment 2 — then the report.

Scales: `full` is the thesis's budget; `quick` keeps every step, table and plot at a
fraction of it (a few minutes here); `demo` is smaller still. Scaled runs store
their results and memories under names ending in `-quick` / `-demo`, so they never
mix with full-budget results.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from scoutsim.experiments.specs import EvaluateSpec, TrainSpec, TuneSpec, resolve_spec

SCALES = {
    "full": None,
    "quick": {
        "iterations": 6,
        "test_operations": 5,
        "worlds": 12,
        "per_world": 2,
        "generations": 2,
        "population": 4,
        "mutants": 2,
        "crossovers": 2,
        "operations": {"EASY": 5, "MEDIUM": 3, "HARD": 2},
    },
    "demo": {
        "iterations": 3,
        "test_operations": 3,
        "worlds": 4,
        "per_world": 2,
        "generations": 1,
        "population": 4,
        "mutants": 2,
        "crossovers": 2,
        "operations": {"EASY": 3, "MEDIUM": 2, "HARD": 1},
    },
}


def stages() -> dict[str, list[str]]:
    text = resources.files("scoutsim.data").joinpath("study.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def suffix(scale: str) -> str:
    return "" if scale == "full" else f"-{scale}"


def scaled(spec, scale: str):
    """`spec` at `scale`: smaller budgets, and names (of the experiment and of the
    memories and weights it reads or writes) with the scale's suffix."""
    if scale == "full":
        return spec
    budget, end = SCALES[scale], suffix(scale)
    update: dict = {"name": spec.name + end}
    if isinstance(spec, TrainSpec):
        update.update(
            iterations=min(spec.iterations, budget["iterations"]),
            test_operations=min(spec.test_operations, budget["test_operations"]),
            memory=spec.memory + end,
        )
        if spec.start_from:
            update["start_from"] = spec.start_from + end
    elif isinstance(spec, EvaluateSpec):
        update.update(
            worlds=min(spec.worlds, budget["worlds"]),
            per_world=min(spec.per_world, budget["per_world"]),
            controllers=tuple(
                c.model_copy(update={"memory": c.memory + end}) if c.memory else c for c in spec.controllers
            ),
        )
    elif isinstance(spec, TuneSpec):
        population = min(spec.population, budget["population"])
        update.update(
            generations=min(spec.generations, budget["generations"]),
            population=population,
            mutants=min(spec.mutants, budget["mutants"]),
            crossovers=min(spec.crossovers, budget["crossovers"]),
            elite=min(spec.elite, population),
            operations=budget["operations"],
            memory=spec.memory + end,
            output=spec.output + end,
        )
    return type(spec).model_validate({**spec.model_dump(), **update})


def study_specs(scale: str = "full", tune: bool = False) -> list:
    order = stages()
    names = order["train"] + (order["tune"] if tune else []) + order["experiment-1"] + order["experiment-2"]
    return [scaled(resolve_spec(name), scale) for name in names]


def memories_folder(out: Path) -> Path:
    return Path(out) / "memories"
