"""Experiment specs: declarative TOML (or JSON) files validated by pydantic.

Four kinds, told apart by `kind`:

- `train`: train a SCOUt memory (thesis 5.3) — goal, iterations, variation, the
  memory to write, optionally a memory to start from (additional training, 5.5.3).
- `evaluate`: run controllers on identical operations (thesis 5.4, 5.5) — goal,
  templates, worlds per template, operations per world, controllers (each with a
  label, a registry spec, and for SCOUt a memory and optional weights and sensors).
- `tune`: GA weight tuning (thesis 4.2; docs/spec.md) of a SCOUt memory's weights.
- `baseline`: train a deep-RL policy in replicates, each its own seed: PPO or DQN
  on Stable-Baselines3 (`backend = "sb3"`, `scoutsim.baselines`) or compiled on the
  JAX env (`backend = "jax"`, `scoutsim.jax`), for evaluations to run as
  `spec = "sb3"` (or `"jaxppo"`, `"jaxdqn"`) with `policy = NAME` beside the other
  controllers.

Memories and weights are named; a name resolves to `<memories>/<name>.scoutmem`,
`<memories>/<name>.weights.json` or (a policy) `<memories>/<name>.zip` (sb3) or
`<memories>/<name>.npz` (jax) in the run's memory folder, a path with a `/` or a
suffix is used as it is.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    TypeAdapter,
    ValidationError,
    field_serializer,
    field_validator,
    model_validator,
)

from scoutsim import defaults
from scoutsim.compose.config import MAX_RESERVE, Behaviours, GoalName, RuleSet, TeamConfig
from scoutsim.controllers.scout.variant import resolve_variant
from scoutsim.errors import ScoutError
from scoutsim.experiments.seeds import derive_seed
from scoutsim.experiments.spec_fields import ControllerName, Features, SensorList, TrainingGoal, VariantName
from scoutsim.files import parse_json, parse_toml, read_text
from scoutsim.rules import THESIS_RULES, Rules

if TYPE_CHECKING:
    from scoutsim.controllers.scout.variant import ScoutVariant

NAME = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"
REPLICATES = 5
"""Training replicates of a training spec (each its own seeded memory)."""
MAX_REPLICATES = 50
MAX_SB3_ENVS = 64
MAX_JAX_ENVS = 4096
"""Parallel envs of a baseline training: Stable-Baselines3 steps each in Python, the
jax backend steps them all in one compiled call."""


def replicate_name(memory: str, replicate: int) -> str:
    """The memory (name or path) of training replicate `replicate`: the first is
    `memory` itself, replicate k is `<memory>-r<k>` (before a file suffix)."""
    if replicate <= 1:
        return memory
    for ending in (".scoutmem", ".zip", ".npz"):
        if memory.endswith(ending):
            return f"{memory.removesuffix(ending)}-r{replicate}{ending}"
    return f"{memory}-r{replicate}"


def replicate_seed(seed: int, replicate: int) -> int:
    """The seed of training replicate `replicate`: the spec's own for the first."""
    if replicate <= 1:
        return seed

    return derive_seed(seed, "replicate", replicate)


_RULES: TypeAdapter[Rules] = TypeAdapter(RuleSet)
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
        if getattr(self, "split", None) == "dev":  # as it was before splits existed
            exclude.add("split")
        for reserve in ("energy", "health"):  # as it was before evaluations took reserves
            if getattr(self, reserve, None) == getattr(defaults, reserve.upper()):
                exclude.add(reserve)
        data = self.model_dump(exclude=exclude)
        for entry in data.get("controllers", ()):  # SCOUt-2's, policies' and teams' fields, left out while unused
            for key, unused in (("behaviour", ()), ("features", None), ("policy", None), ("team", None)):
                if entry.get(key) == unused:
                    entry.pop(key)
        return json.dumps(data, sort_keys=True)


class TrainSpec(_Spec):
    @model_validator(mode="before")
    @classmethod
    def _c5_iterations(cls, data: Any) -> Any:
        """Without `iterations`, a training under a rule set with C5 runs the 2018
        software's 120 (switch C5) rather than the thesis's 30."""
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
    variant: VariantName = Field("scout", description="SCOUt variant trained: scout (the thesis's) or scout2")
    features: Features = Field(None, description="SCOUt-2 features one by one (replace the variant's)")

    def scout_variant(self) -> ScoutVariant:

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
    spec: ControllerName = Field(description="A registered controller: name or name:argument (scout takes a memory)")
    memory: str | None = Field(None, description="For scout: the memory name or path")
    weights: str | None = Field(None, description="For scout: a weights name or path")
    sensors: SensorList | None = Field(None, description="Sensors for this controller only (sensor-set change)")
    behaviour: Behaviours = Field((), description="Behaviour rules for this controller (thesis 6.1.1)")
    features: Features = Field(None, description="For scout: run with these SCOUt-2 features, not the memory's")
    policy: str | None = Field(
        None,
        description="For sb3, jaxppo and jaxdqn: the name of a policy a baseline spec trained (replicated like a memory)",
    )
    team: TeamConfig | None = Field(
        None, description="Run as a team: agents (1-64), communication (none, full, range:R), budget (docs/teams.md)"
    )

    @model_validator(mode="after")
    def _policy(self) -> ControllerEntry:
        if self.policy is not None and self.spec not in POLICY_SUFFIX:
            runners = ", ".join(f'"{name}"' for name in POLICY_SUFFIX)
            raise ValueError(f"controller {self.label!r}: a policy is run by spec = {runners}, not {self.spec!r}")
        if self.spec in POLICY_SUFFIX and self.policy is None:
            raise ValueError(
                f"controller {self.label!r}: {self.spec} needs a policy name, or a file as {self.spec}:PATH"
            )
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
    energy: float = Field(
        defaults.ENERGY, gt=0, le=MAX_RESERVE, description="Each agent's starting energy (100, appendix E-1)"
    )
    health: float = Field(defaults.HEALTH, gt=0, le=MAX_RESERVE, description="Each agent's starting health (100)")
    split: Literal["dev", "test"] = Field(
        "dev",
        description="The evaluation worlds' seed namespace: dev (the seeds designs are made on) or test (held out "
        "for final tables; disjoint from dev)",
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
    backend: Literal["sb3", "jax"] = Field(
        "sb3", description="sb3: Stable-Baselines3 on ScoutEnv (the rl extra); jax: compiled on the JAX env (jax extra)"
    )
    policy: str = Field(
        pattern=NAME, description="Name of the policy this training writes (<policy>.zip, or .npz with jax)"
    )
    timesteps: int = Field(200_000, ge=64, le=100_000_000, description="Environment steps of each replicate")
    replicates: int = Field(REPLICATES, ge=1, le=MAX_REPLICATES, description="Training replicates, each its own seed")
    envs: int = Field(
        6,
        ge=1,
        le=MAX_JAX_ENVS,
        description="Parallel envs (sb3: at most 64, env i on template i mod templates; jax: one template, at most 4096)",
    )
    max_steps: int = Field(300, ge=1, description="Steps before an episode is truncated")
    step_reward_offset: float = Field(0.0, description="Subtracted from every step's short-term reward")
    long_term_weight: float = Field(1.0, ge=0, description="Weight of the long-term reward at the end")
    agents: int = Field(
        1, ge=1, le=64, description="Agents per operation: above 1, a parameter-shared PPO on the JAX team env"
    )
    communication: str = Field("none", description="The team's communication (none, full, range:R; docs/teams.md)")

    @field_validator("communication")
    @classmethod
    def _communication(cls, value: str) -> str:
        return TeamConfig(agents=2, communication=value).communication

    @model_validator(mode="after")
    def _backend(self) -> BaselineSpec:
        if self.agents > 1 and (self.backend != "jax" or self.algo != "ppo"):
            raise ValueError("agents: a team baseline is the jax backend's ppo (a parameter-shared PPO)")
        if self.backend == "sb3" and self.envs > MAX_SB3_ENVS:
            raise ValueError(f"envs: at most {MAX_SB3_ENVS} with the sb3 backend")
        if self.backend == "jax" and len(self.templates) != 1:
            raise ValueError("templates: the jax backend trains on one template (its world bank is one template's)")
        if self.backend == "jax" and not self.rules.is_thesis:
            raise ValueError("rules: the compiled baselines train under the thesis's rules only")
        return self

    @property
    def runner(self) -> str:
        """The controller spec that runs this baseline's policies."""
        return "sb3" if self.backend == "sb3" else f"jax{self.algo}"

    def identity(self) -> str:
        data = json.loads(super().identity())
        if self.backend == "sb3":  # as it was before the jax backend
            data.pop("backend")
        if self.agents == 1 and self.communication == "none":  # as it was before team baselines
            data.pop("agents")
            data.pop("communication")
        return json.dumps(data, sort_keys=True)

    def replicate_policies(self) -> list[tuple[int, str, int]]:
        """(replicate, policy name, seed) of each replicate, named and seeded as a
        training spec's memories are."""
        return [
            (k, replicate_name(self.policy, k), replicate_seed(self.seed, k)) for k in range(1, self.replicates + 1)
        ]


POLICY_SUFFIX = {"sb3": ".zip", "jaxppo": ".npz", "jaxdqn": ".npz"}
"""The controllers that run a baseline's named policy, and its file's suffix."""

AnySpec = TrainSpec | EvaluateSpec | TuneSpec | BaselineSpec
Spec = Annotated[AnySpec, Field(discriminator="kind")]
_ADAPTER: TypeAdapter[AnySpec] = TypeAdapter(Spec)


def spec_schema() -> dict[str, Any]:
    """The JSON Schema of a spec file (as TOML or JSON): one of the kinds, by `kind`."""
    return _ADAPTER.json_schema()


def parse_spec(data: dict[str, Any], options: Mapping[str, str] | None = None) -> AnySpec:
    """A spec from `data`, or one `ScoutError` line naming every bad field: as the
    spec file spells it (`controllers.1.spec`), or, for a spec a command line made,
    as the option that gave it (`options`: field name -> `--option`)."""
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as exc:
        details = "; ".join(
            f"{_where(e['loc'], options)}: {e['msg'].removeprefix('Value error, ')}" for e in exc.errors()
        )
        raise ScoutError(f"invalid experiment spec: {details}") from None


def _where(loc: tuple[Any, ...], options: Mapping[str, str] | None) -> str:
    """A validation error's place: the kind's tag dropped, or the option it came from."""
    parts = list(loc[1:]) if loc and loc[0] in ("train", "evaluate", "tune", "baseline") else list(loc)
    if options is not None and parts and str(parts[0]) in options:
        return options[str(parts[0])]
    return ".".join(map(str, parts)) or "spec"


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
