"""Experiment specs: declarative TOML (or JSON) files validated by pydantic.

Three kinds, told apart by `kind`:

- `train`: train a SCOUt memory (thesis 5.3) — goal, iterations, variation, the
  memory to write, optionally a memory to start from (additional training, 5.5.3).
- `evaluate`: run controllers on identical operations (thesis 5.4, 5.5) — goal,
  templates, worlds per template, operations per world, controllers (each with a
  label, a registry spec, and for SCOUt a memory and optional weights and sensors).
- `tune`: GA weight tuning (thesis 4.2; SPEC) of a SCOUt memory's weights.

Memories and weights are named; a name resolves to `<memories>/<name>.scoutmem` or
`<memories>/<name>.weights.json` in the run's memory folder, a path with a `/` or a
suffix is used as it is.
"""

from __future__ import annotations

import json
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, field_validator

from scoutsim.agent.sensors import resolve_sensors
from scoutsim.errors import ScoutError
from scoutsim.sim.goals import GOALS

NAME = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=NAME, description="Name of the experiment in the results store")
    description: str = ""
    seed: int = Field(0, ge=0, description="Seed of every world and operation")
    templates: tuple[str, ...] = ("EASY", "MEDIUM", "HARD")
    sensors: str = Field("elevation,water,temperature,decibel", description="Comma-separated sensors")

    @field_validator("sensors")
    @classmethod
    def _sensors(cls, value: str) -> str:
        resolve_sensors(value)
        return value

    def identity(self) -> str:
        """What decides whether stored results belong to this spec."""
        return json.dumps(self.model_dump(exclude={"description"}), sort_keys=True)


def _goal(value: str) -> str:
    if value not in GOALS:
        raise ValueError(f"unknown goal {value!r}; goals: {', '.join(GOALS)}")
    return value


class TrainSpec(_Spec):
    kind: Literal["train"] = "train"
    goal: Literal["find-human", "map-water", "both"]
    iterations: int = Field(30, ge=0)
    variation: int = Field(2, ge=0, le=2, description="Long-term reward set-up (thesis 5.3.2)")
    test_operations: int = Field(20, ge=1, description="Iteration-test operations per template (and goal)")
    memory: str = Field(description="Name of the memory this training writes")
    start_from: str | None = Field(None, description="Memory to copy first (additional training)")
    weights: str | None = Field(None, description="Weights file for SCOUt (default: table 4.1)")


class ControllerEntry(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    label: str = Field(min_length=1, max_length=512)
    spec: str = Field(description="random, heuristic, heuristic-fh, heuristic-mw or scout")
    memory: str | None = Field(None, description="For scout: the memory name or path")
    weights: str | None = Field(None, description="For scout: a weights name or path")
    sensors: str | None = Field(None, description="Sensors for this controller only (sensor-set change)")

    @field_validator("sensors")
    @classmethod
    def _sensors(cls, value: str | None) -> str | None:
        if value is not None:
            resolve_sensors(value)
        return value

    @field_validator("spec")
    @classmethod
    def _spec(cls, value: str) -> str:
        from scoutsim.controllers.base import CONTROLLERS

        if value.partition(":")[0] not in CONTROLLERS:
            raise ValueError(f"unknown controller {value!r}; known: {', '.join(CONTROLLERS)}")
        return value


class EvaluateSpec(_Spec):
    kind: Literal["evaluate"] = "evaluate"
    goal: str
    worlds: int = Field(200, ge=1, description="Worlds per template")
    per_world: int = Field(5, ge=1, description="Operations per world")
    max_actions: int | None = Field(None, ge=1)
    controllers: tuple[ControllerEntry, ...] = Field(min_length=1)

    @field_validator("goal")
    @classmethod
    def _known_goal(cls, value: str) -> str:
        return _goal(value)

    @field_validator("controllers")
    @classmethod
    def _labels(cls, value):
        labels = [c.label for c in value]
        if len(set(labels)) != len(labels):
            raise ValueError("controller labels must be distinct")
        for entry in value:
            if entry.spec == "scout" and not entry.memory:
                raise ValueError(f"controller {entry.label!r}: scout needs a memory")
        return value


class TuneSpec(_Spec):
    kind: Literal["tune"] = "tune"
    goal: str
    memory: str = Field(description="The memory whose weights are tuned")
    output: str = Field(description="Name of the weights file written")
    population: int = Field(10, ge=2)
    generations: int = Field(50, ge=0)
    mutants: int = Field(5, ge=0)
    crossovers: int = Field(5, ge=0)
    elite: int = Field(2, ge=0, description="Fittest individuals that always survive")
    mutation_probability: float = Field(0.4, ge=0, le=1)
    operations: dict[str, int] = Field(
        default_factory=lambda: {"EASY": 25, "MEDIUM": 15, "HARD": 10}, description="Fitness operations per template"
    )
    max_actions: int = Field(75, ge=1, description="Action cap of fitness operations")

    @field_validator("goal")
    @classmethod
    def _known_goal(cls, value: str) -> str:
        return _goal(value)


Spec = Annotated[TrainSpec | EvaluateSpec | TuneSpec, Field(discriminator="kind")]
_ADAPTER = TypeAdapter(Spec)


def parse_spec(data: dict) -> TrainSpec | EvaluateSpec | TuneSpec:
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as exc:
        details = "\n".join(
            f"{'.'.join(map(str, e['loc'])) or 'spec'}: {e['msg'].removeprefix('Value error, ')}" for e in exc.errors()
        )
        raise ScoutError(f"invalid experiment spec:\n{details}") from None


def load_spec(path: str | Path) -> TrainSpec | EvaluateSpec | TuneSpec:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScoutError(f"cannot read spec {str(path)!r}: {exc.strerror}") from None
    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ScoutError(f"{path}: malformed {'JSON' if path.suffix == '.json' else 'TOML'}: {exc}") from None
    try:
        return parse_spec(data)
    except ScoutError as exc:
        raise ScoutError(f"{path}: {exc}") from None


def builtin_specs() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files("scoutsim.data.specs").iterdir() if p.name.endswith(".toml"))


def resolve_spec(name_or_path: str) -> TrainSpec | EvaluateSpec | TuneSpec:
    """A shipped spec by name (`scout experiment list`) or a spec file."""
    if Path(name_or_path).is_file():
        return load_spec(name_or_path)
    entry = resources.files("scoutsim.data.specs").joinpath(f"{name_or_path}.toml")
    if entry.is_file():
        return parse_spec(tomllib.loads(entry.read_text(encoding="utf-8")))
    raise ScoutError(f"spec {name_or_path!r} is neither a file nor a shipped spec ({', '.join(builtin_specs())})")
