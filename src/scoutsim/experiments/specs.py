"""Experiment specs: declarative TOML (or JSON) files validated by pydantic.

Four kinds, told apart by `kind`:

- `train`: train a SCOUt memory (thesis 5.3) — goal, iterations, variation, the
  memory to write, optionally a memory to start from (additional training, 5.5.3).
- `evaluate`: run controllers on identical operations (thesis 5.4, 5.5) — goal,
  templates, worlds per template, operations per world, controllers (each with a
  label, a registry spec, and for SCOUt a memory and optional weights and sensors).
- `tune`: GA weight tuning (thesis 4.2; SPEC) of a SCOUt memory's weights.
- `baseline`: train a deep-RL policy (PPO or DQN, `scoutsim.baselines`) in
  replicates, each its own seed, for evaluations to run as `spec = "sb3"` with
  `policy = NAME` beside the other controllers.

Memories and weights are named; a name resolves to `<memories>/<name>.scoutmem`,
`<memories>/<name>.weights.json` or (a policy) `<memories>/<name>.zip` in the run's
memory folder, a path with a `/` or a
suffix is used as it is.
"""

from __future__ import annotations

import json
import tomllib
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    TypeAdapter,
    ValidationError,
    field_serializer,
    field_validator,
    model_validator,
)

from scoutsim.compose import defaults
from scoutsim.compose.config import Behaviours, GoalName, RuleSet
from scoutsim.errors import ScoutError
from scoutsim.experiments.goals import HYBRID, training_goals
from scoutsim.files import parse_json, parse_toml, read_text
from scoutsim.rules import THESIS_RULES, Rules

if TYPE_CHECKING:
    from scoutsim.controllers.scout.variant import ScoutVariant

NAME = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"
REPLICATES = 5
"""Training replicates of a training spec (each its own seeded memory)."""
MAX_REPLICATES = 50


def replicate_name(memory: str, replicate: int) -> str:
    """The memory (name or path) of training replicate `replicate`: the first is
    `memory` itself, replicate k is `<memory>-r<k>` (before a file suffix)."""
    if replicate <= 1:
        return memory
    for ending in (".scoutmem", ".zip"):
        if memory.endswith(ending):
            return f"{memory.removesuffix(ending)}-r{replicate}{ending}"
    return f"{memory}-r{replicate}"


def replicate_seed(seed: int, replicate: int) -> int:
    """The seed of training replicate `replicate`: the spec's own for the first."""
    if replicate <= 1:
        return seed
    from scoutsim.experiments.seeds import derive_seed

    return derive_seed(seed, "replicate", replicate)


def _known_sensors(value: str) -> str:
    from scoutsim.agent.sensors import resolve_sensors

    try:
        resolve_sensors(list(defaults.parse_sensors(value)))
    except ScoutError as exc:
        raise ValueError(str(exc)) from None
    return value


def _training_goal(value: str) -> str:
    try:
        goals = training_goals(value)
    except ScoutError as exc:
        raise ValueError(str(exc)) from None
    return value if value == HYBRID else goals[0]


def _features(value: str | None) -> str | None:
    from scoutsim.controllers.scout.variant import THESIS_VARIANT, apply_features

    if value is None:
        return None
    try:
        apply_features(THESIS_VARIANT, value)
    except ScoutError as exc:
        raise ValueError(str(exc)) from None
    return ",".join(v.strip().lower() for v in value.split(",") if v.strip())


def _variant(value: str) -> str:
    from scoutsim.controllers.scout.variant import VARIANTS

    key = value.strip().lower()
    if key not in VARIANTS:
        raise ValueError(f"unknown SCOUt variant {value!r}; known: {', '.join(VARIANTS)}")
    return key


Features = Annotated[str | None, AfterValidator(_features)]
"""SCOUt-2 features, comma-separated (rules, cluster, goal-state, ann; all, none), or
changes to a memory's own ("-ann" off, "+rules" on)."""


def _controller_spec(value: str) -> str:
    from scoutsim.controllers.base import CONTROLLERS

    if value.partition(":")[0] not in CONTROLLERS:
        raise ValueError(f"unknown controller {value!r}; known: {', '.join(CONTROLLERS.names())}")
    return value


_RULES: TypeAdapter[Rules] = TypeAdapter(RuleSet)
SensorList = Annotated[str, AfterValidator(_known_sensors)]
"""Comma-separated registered sensor names, kept as written (the spec's identity)."""
TrainingGoal = Annotated[str, AfterValidator(_training_goal)]
"""A registered goal, or "both" (SCOUt-H: find-human and map-water alternately)."""
DEFAULT_SENSORS = ",".join(defaults.SENSORS)


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(pattern=NAME, description="Name of the experiment in the results store")
    description: str = ""
    seed: int = Field(defaults.SEED, ge=0, description="Seed of every world and operation")
    templates: tuple[str, ...] = defaults.TEMPLATES
    sensors: SensorList = Field(DEFAULT_SENSORS, description="Comma-separated sensors")
    rules: RuleSet = Field(
        default_factory=lambda: THESIS_RULES,
        description='Rule set: a profile ("thesis", "scout-2018") or a table {profile = "scout-2018", W6 = "off"}',
    )

    @field_serializer("rules")
    def _rules_table(self, rules: Rules) -> dict[str, Any]:
        return {"profile": rules.profile, **{code: "on" if on else "off" for code, on in rules.overrides.items()}}

    def identity(self) -> str:
        """What decides whether stored results belong to this spec (a thesis spec's
        identity leaves the rules out, as it was before rule sets existed)."""
        exclude = {"description"} | ({"rules"} if self.rules.is_thesis else set())
        if not getattr(self, "any_memory_rules", False):
            exclude.add("any_memory_rules")
        if getattr(self, "variant", None) == "scout":
            exclude.add("variant")
        if getattr(self, "features", "") is None:
            exclude.add("features")
        data = self.model_dump(exclude=exclude)
        for entry in data.get("controllers", ()):  # SCOUt-2's and policies' fields, left out while unused
            for key, unused in (("behaviour", ()), ("features", None), ("policy", None)):
                if entry.get(key) == unused:
                    entry.pop(key)
        return json.dumps(data, sort_keys=True)


class TrainSpec(_Spec):
    @model_validator(mode="before")
    @classmethod
    def _c5_iterations(cls, data: Any) -> Any:
        """Without `iterations`, a training under a rule set with C5 runs the 2018
        software's 120 (RULES-2018 C5) rather than the thesis's 30."""
        if isinstance(data, dict) and "iterations" not in data and data.get("rules") is not None:
            try:
                rules = _RULES.validate_python(data["rules"])
            except (ValidationError, ScoutError):
                return data  # the field's own validation names the problem
            return {**data, "iterations": defaults.training_iterations(rules)}
        return data

    kind: Literal["train"] = "train"
    goal: TrainingGoal = Field(description="A registered goal, or both (SCOUt-H)")
    iterations: int = Field(defaults.ITERATIONS, ge=0)
    variation: int = Field(defaults.VARIATION, ge=0, le=2, description="Long-term reward set-up (thesis 5.3.2)")
    test_operations: int = Field(
        defaults.TEST_OPERATIONS, ge=1, description="Iteration-test operations per template (and goal)"
    )
    memory: str = Field(description="Name of the memory this training writes")
    start_from: str | None = Field(None, description="Memory to copy first (additional training)")
    weights: str | None = Field(None, description="Weights file for SCOUt (default: table 4.1)")
    replicates: int = Field(
        REPLICATES,
        ge=1,
        le=MAX_REPLICATES,
        description="Training replicates: each its own memory (memory, memory-r2, ...) from its own seed",
    )
    variant: Annotated[str, AfterValidator(_variant)] = Field(
        "scout", description="SCOUt variant trained: scout (the thesis's) or scout2"
    )
    features: Features = Field(None, description="SCOUt-2 features one by one (replace the variant's)")

    def scout_variant(self) -> ScoutVariant:
        from scoutsim.controllers.scout.variant import resolve_variant

        return resolve_variant(self.variant, self.features)

    @model_validator(mode="after")
    def _shares(self) -> TrainSpec:
        if self.replicates > self.test_operations:
            raise ValueError(
                f"the {self.replicates} replicates share the iteration tests' {self.test_operations} operations per "
                "template: test_operations must be at least replicates"
            )
        return self

    def replicate_memories(self) -> list[tuple[int, str, int]]:
        """(replicate, memory name, seed) of each replicate: the first keeps the
        spec's memory name and seed, replicate k writes `<memory>-r<k>`."""
        return [
            (k, replicate_name(self.memory, k), replicate_seed(self.seed, k)) for k in range(1, self.replicates + 1)
        ]


class ControllerEntry(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    label: str = Field(min_length=1, max_length=512)
    spec: Annotated[str, AfterValidator(_controller_spec)] = Field(
        description="A registered controller: name or name:argument (scout takes a memory)"
    )
    memory: str | None = Field(None, description="For scout: the memory name or path")
    weights: str | None = Field(None, description="For scout: a weights name or path")
    sensors: SensorList | None = Field(None, description="Sensors for this controller only (sensor-set change)")
    behaviour: Behaviours = Field((), description="Behaviour rules for this controller (thesis 6.1.1)")
    features: Features = Field(None, description="For scout: run with these SCOUt-2 features, not the memory's")
    policy: str | None = Field(
        None, description="For sb3: the name of a policy a baseline spec trained (replicated like a memory)"
    )

    @model_validator(mode="after")
    def _policy(self) -> ControllerEntry:
        if self.policy is not None and self.spec != "sb3":
            raise ValueError(f'controller {self.label!r}: a policy is run by spec = "sb3", not {self.spec!r}')
        if self.spec == "sb3" and self.policy is None:
            raise ValueError(f"controller {self.label!r}: sb3 needs a policy name, or a file as sb3:PATH")
        return self


class EvaluateSpec(_Spec):
    kind: Literal["evaluate"] = "evaluate"
    goal: GoalName
    worlds: int = Field(defaults.WORLDS, ge=1, description="Worlds per template")
    per_world: int = Field(defaults.PER_WORLD, ge=1, description="Operations per world")
    max_actions: int | None = Field(defaults.MAX_ACTIONS, ge=1)
    controllers: tuple[ControllerEntry, ...] = Field(min_length=1)
    any_memory_rules: bool = Field(
        False, description="Run SCOUt memories trained under other rules (refused otherwise)"
    )
    replicates: int = Field(
        1,
        ge=1,
        le=MAX_REPLICATES,
        description="Training replicates of each SCOUt memory (memory, memory-r2, ...); each runs its share of the worlds",
    )

    @model_validator(mode="after")
    def _shares(self) -> EvaluateSpec:
        if self.replicates > self.worlds:
            raise ValueError(
                f"the {self.replicates} replicates of each SCOUt share the {self.worlds} worlds per template: "
                "worlds must be at least replicates"
            )
        return self

    @field_validator("controllers")
    @classmethod
    def _labels(cls, value: tuple[ControllerEntry, ...]) -> tuple[ControllerEntry, ...]:
        labels = [c.label for c in value]
        if len(set(labels)) != len(labels):
            raise ValueError("controller labels must be distinct")
        for entry in value:
            if entry.spec == "scout" and not entry.memory:
                raise ValueError(f"controller {entry.label!r}: scout needs a memory")
        return value


class TuneSpec(_Spec):
    kind: Literal["tune"] = "tune"
    goal: GoalName
    memory: str = Field(description="The memory whose weights are tuned")
    output: str = Field(description="Name of the weights file written")
    population: int = Field(defaults.POPULATION, ge=2)
    generations: int = Field(defaults.GENERATIONS, ge=0)
    mutants: int = Field(defaults.MUTANTS, ge=0)
    crossovers: int = Field(defaults.CROSSOVERS, ge=0)
    elite: int = Field(defaults.ELITE, ge=0, description="Fittest individuals that always survive")
    mutation_probability: float = Field(defaults.MUTATION_PROBABILITY, ge=0, le=1)
    operations: dict[str, int] = Field(
        default_factory=defaults.tune_operations, description="Fitness operations per template"
    )
    max_actions: int = Field(defaults.TUNE_MAX_ACTIONS, ge=1, description="Action cap of fitness operations")


class BaselineSpec(_Spec):
    kind: Literal["baseline"] = "baseline"
    goal: GoalName
    algo: Literal["ppo", "dqn"] = "ppo"
    policy: str = Field(pattern=NAME, description="Name of the policy this training writes (<policy>.zip)")
    timesteps: int = Field(200_000, ge=64, le=100_000_000, description="Environment steps of each replicate")
    replicates: int = Field(REPLICATES, ge=1, le=MAX_REPLICATES, description="Training replicates, each its own seed")
    envs: int = Field(6, ge=1, le=64, description="Parallel envs (PPO); env i trains on template i mod templates")
    max_steps: int = Field(300, ge=1, description="Steps before an episode is truncated")
    step_reward_offset: float = Field(0.0, description="Subtracted from every step's short-term reward")
    long_term_weight: float = Field(1.0, ge=0, description="Weight of the long-term reward at the end")

    def replicate_policies(self) -> list[tuple[int, str, int]]:
        """(replicate, policy name, seed) of each replicate, named and seeded as a
        training spec's memories are."""
        return [
            (k, replicate_name(self.policy, k), replicate_seed(self.seed, k)) for k in range(1, self.replicates + 1)
        ]


AnySpec = TrainSpec | EvaluateSpec | TuneSpec | BaselineSpec
Spec = Annotated[AnySpec, Field(discriminator="kind")]
_ADAPTER: TypeAdapter[AnySpec] = TypeAdapter(Spec)


def spec_schema() -> dict[str, Any]:
    """The JSON Schema of a spec file (as TOML or JSON): one of the kinds, by `kind`."""
    return _ADAPTER.json_schema()


def parse_spec(data: dict[str, Any]) -> AnySpec:
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as exc:
        details = "\n".join(
            f"{'.'.join(map(str, e['loc'])) or 'spec'}: {e['msg'].removeprefix('Value error, ')}" for e in exc.errors()
        )
        raise ScoutError(f"invalid experiment spec:\n{details}") from None


def load_spec(path: str | Path) -> AnySpec:
    path = Path(path)
    text = read_text(path, "experiment spec").text
    parse = parse_json if path.suffix == ".json" else parse_toml
    data = parse(text, str(path), "experiment spec")
    try:
        return parse_spec(data)
    except ScoutError as exc:
        raise ScoutError(f"{path}: {exc}") from None


def builtin_specs() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files("scoutsim.data.specs").iterdir() if p.name.endswith(".toml"))


def resolve_spec(name_or_path: str) -> AnySpec:
    """A shipped spec by name (`scout experiment list`) or a spec file."""
    if Path(name_or_path).is_file():
        return load_spec(name_or_path)
    entry = resources.files("scoutsim.data.specs").joinpath(f"{name_or_path}.toml")
    if entry.is_file():
        return parse_spec(tomllib.loads(entry.read_text(encoding="utf-8")))
    raise ScoutError(f"spec {name_or_path!r} is neither a file nor a shipped spec ({', '.join(builtin_specs())})")
