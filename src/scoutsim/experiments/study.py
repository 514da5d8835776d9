"""The thesis's whole study (`scout reproduce`, `scout demo`): the shipped specs in
order — training, optional GA tuning, Experiment 1, Experiment 2 — then the report,
under one rule set or several (`thesis`, `scout-2018`).

Scales: `full` is the thesis's budget; `quick` keeps every step, table and plot at a
fraction of it (a few minutes here); `demo` runs the study's headline only
(SCOUt-FH and SCOUt-MW trained, Experiment 1) at a small budget. Scaled runs store
their results and memories under names ending in `-quick` / `-demo`, and a rule set
other than `thesis` adds its own ending (`-2018`), so they never mix.

Under a rule set with C5 (the 2018 training length) every training runs
`ITERATIONS_2018 / ITERATIONS` times the spec's iterations (120 for the thesis's 30),
scaled budgets likewise.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from scoutsim import defaults
from scoutsim.errors import Invalid
from scoutsim.experiments.specs import AnySpec, BaselineSpec, EvaluateSpec, TrainSpec, resolve_spec
from scoutsim.rules import THESIS_RULES, Rules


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
    replicates: int = 2
    """Training replicates (of trainings, and of the SCOUt memories evaluations run)."""
    explain_worlds: int = 20
    explain_per_world: int = 2
    """The budget of `scout explain`'s walk (per template, step and goal)."""
    timesteps: int = 4096
    """Environment steps of each deep-RL baseline replicate."""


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
        replicates=2,
        explain_worlds=30,
    ),
    "demo": Budget(
        iterations=4,
        test_operations=4,
        worlds=40,
        per_world=5,
        generations=1,
        population=4,
        mutants=2,
        crossovers=2,
        operations={"EASY": 3, "MEDIUM": 2, "HARD": 1},
        replicates=2,
        explain_worlds=10,
    ),
}


STUDIES: dict[str, tuple[str, str, str]] = {
    "thesis": ("study.toml", "claims.toml", "SCOUt: the thesis's study"),
    "scout2": ("scout2-study.toml", "scout2-claims.toml", "SCOUt-2: the thesis's future work, measured"),
    "rl": ("rl-study.toml", "rl-claims.toml", "Deep RL: compiled PPO on the JAX env against SCOUt and the heuristics"),
    "teams": ("teams-study.toml", "teams-claims.toml", "Teams: speed-up, coordination and communication"),
}
"""The shipped studies: (stages file, claims file, report title)."""


def study_files(study: str) -> tuple[str, str, str]:

    if study not in STUDIES:
        raise Invalid(f"unknown study {study!r}; known: {', '.join(STUDIES)}")
    return STUDIES[study]


def stages(study: str = "thesis") -> dict[str, list[str]]:
    text = resources.files("scoutsim.data").joinpath(study_files(study)[0]).read_text(encoding="utf-8")
    return tomllib.loads(text)


def suffix(scale: str, rules: Rules = THESIS_RULES) -> str:
    """The ending of a scaled, or other-rules, study's experiment and memory names."""
    return ("" if scale == "full" else f"-{scale}") + rules_suffix(rules)


def rules_suffix(rules: Rules) -> str:
    """ "" for the thesis's rules, "-2018" for scout-2018, else the label made a name."""
    if rules.is_thesis:
        return ""
    if rules.profile == "scout-2018" and not rules.overrides:
        return "-2018"
    return "-" + "".join(c if c.isalnum() else "-" for c in rules.label()).strip("-")[:40]


def iteration_factor(rules: Rules) -> float:
    """How many times the thesis's training length `rules` train (4 under C5)."""
    return defaults.training_iterations(rules) / defaults.ITERATIONS


def scaled(spec: AnySpec, scale: str, rules: Rules | None = None) -> AnySpec:
    """`spec` at `scale` (and under `rules`, if given): smaller budgets, and names (of
    the experiment and of the memories and weights it reads or writes) with the
    scale's and rule set's ending."""
    budget = SCALES[scale]
    rules = spec.rules if rules is None else rules
    end = suffix(scale, rules)
    if budget is None and not end and rules == spec.rules:
        return spec
    factor = iteration_factor(rules)
    update: dict[str, Any] = {"name": spec.name + end, "rules": rules}
    if budget is not None and spec.description:
        update["description"] = f"{spec.description} — the thesis's budget; this run is scaled down ({scale})"
    if isinstance(spec, TrainSpec):
        iterations = round(spec.iterations * factor)
        update.update(memory=spec.memory + end, iterations=iterations)
        if budget is not None:
            update.update(
                iterations=min(iterations, round(budget.iterations * factor)),
                test_operations=min(spec.test_operations, budget.test_operations),
                replicates=min(spec.replicates, budget.replicates),
            )
        if spec.start_from:
            update["start_from"] = spec.start_from + end
    elif isinstance(spec, EvaluateSpec):
        update["controllers"] = tuple(
            c.model_copy(
                update={
                    "memory": c.memory + end if c.memory else None,
                    "weights": c.weights + end if c.weights else None,
                    "policy": c.policy + end if c.policy else None,
                }
            )
            for c in spec.controllers
        )
        if budget is not None:
            update.update(
                worlds=min(spec.worlds, budget.worlds),
                per_world=min(spec.per_world, budget.per_world),
                replicates=min(spec.replicates, budget.replicates),
            )
    elif isinstance(spec, BaselineSpec):
        update["policy"] = spec.policy + end
        if budget is not None:
            update.update(
                timesteps=min(spec.timesteps, budget.timesteps), replicates=min(spec.replicates, budget.replicates)
            )
    else:
        update.update(memory=spec.memory + end, output=spec.output + end)
        if budget is not None:
            population = min(spec.population, budget.population)
            update.update(
                generations=min(spec.generations, budget.generations),
                population=population,
                mutants=min(spec.mutants, budget.mutants),
                crossovers=min(spec.crossovers, budget.crossovers),
                elite=min(spec.elite, population),
                operations=dict(budget.operations),
            )
    return type(spec).model_validate({**spec.model_dump(), **update})


RULE_SETS = ("thesis", "scout-2018")
"""The rule sets `scout reproduce` runs the study under, in order."""


def study_specs(
    scale: str = "full", tune: bool = False, rules: Rules | None = None, study: str = "thesis", split: str = "dev"
) -> list[AnySpec]:
    """The study's specs at `scale` under `rules` (default: the thesis's), their
    evaluations on `split` (`test`: held-out worlds, under names ending in
    `SPLIT_ENDS["test"]`; the trainings are the same on either)."""
    order = stages(study)
    if scale == "demo":
        names = order["demo"]
    else:
        names = order["train"] + (order["tune"] if tune else []) + order["experiment-1"] + order["experiment-2"]
    specs = [scaled(resolve_spec(name), scale, rules or THESIS_RULES) for name in names]
    return [on_split(spec, split) for spec in specs]


SPLIT_ENDS = {"dev": "", "test": "-test"}
"""The ending an evaluation's name gets on each split."""


def on_split(spec: AnySpec, split: str) -> AnySpec:
    """An evaluation spec on `split` (its name with the split's ending); other specs
    as they are."""
    if split not in SPLIT_ENDS:
        raise Invalid(f"unknown split {split!r}; known: {', '.join(SPLIT_ENDS)}")
    if not isinstance(spec, EvaluateSpec) or split == "dev":
        return spec
    return spec.model_copy(update={"name": spec.name + SPLIT_ENDS[split], "split": split})


def explain_budget(scale: str) -> tuple[int, int]:
    """(worlds per template, operations per world) of the study's explain walk."""
    budget = SCALES[scale]
    return (
        (defaults.WORLDS, defaults.PER_WORLD) if budget is None else (budget.explain_worlds, budget.explain_per_world)
    )


def memories_folder(out: Path) -> Path:
    return Path(out) / "memories"
