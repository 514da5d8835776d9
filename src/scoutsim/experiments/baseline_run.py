"""A deep-RL baseline trained from a baseline spec: its replicates, each its own
seed and policy file (`<policy>.zip`, `<policy>-r2.zip`, ...; `.npz` with the jax
backend), one after another or side by side as whole jobs on the backend's workers.
`scoutsim.baselines` trains the sb3 backend's (Stable-Baselines3, the `rl` extra),
`scoutsim.jax.ppo` / `scoutsim.jax.dqn` the jax backend's (compiled, the `jax`
extra). The results store records each finished replicate (its file's fingerprint
and training time), so an interrupted run keeps the replicates it finished and a
re-run of a finished one is served."""

from __future__ import annotations

import importlib
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from scoutsim.baselines import BaselineSettings, train_baseline
from scoutsim.errors import ScoutError
from scoutsim.experiments.context import RunContext, file_fingerprint, marks_interruption
from scoutsim.experiments.specs import POLICY_SUFFIX, BaselineSpec


@marks_interruption
def run_baseline(spec: BaselineSpec, ctx: RunContext) -> dict[str, Any]:
    """Train (or carry on, or serve from the store) every replicate's policy; the
    stored record of the replicates, by replicate number."""
    store = ctx.store
    identity = json.dumps({"spec": spec.identity()}, sort_keys=True)
    status = store.begin_experiment(spec.name, "baseline", spec.model_dump(mode="json"), identity, ctx.force)
    replicates = spec.replicate_policies()
    paths = {k: ctx.policy_path(name, POLICY_SUFFIX[spec.runner]) for k, name, _ in replicates}
    record: dict[str, Any] = dict(store.data(spec.name).get("policies", {})) if status != "new" else {}

    def finished(k: int) -> bool:
        entry = record.get(str(k))
        return entry is not None and entry["fingerprint"] == file_fingerprint(paths[k])

    if status == "done" and all(finished(k) for k in paths):
        ctx.served(spec.name, "train again")
        return record
    todo = [(k, seed) for k, _, seed in replicates if not finished(k)]
    unit = None
    if ctx.progress is not None:
        unit, ctx.progress.unit = ctx.progress.unit, "step"
        ctx.progress.start(spec.replicates * spec.timesteps, (spec.replicates - len(todo)) * spec.timesteps, spec.name)

    def done(position: int, seconds: float) -> None:
        k = todo[position][0]
        record[str(k)] = {"policy": str(paths[k]), "fingerprint": file_fingerprint(paths[k]), "seconds": seconds}
        store.set_data(spec.name, "policies", record)
        if ctx.progress is not None:
            ctx.progress.advance(spec.timesteps, f"{spec.name}: replicate {k} done")
        ctx.log(f"{spec.name} replicate {k}/{spec.replicates}: {spec.timesteps} steps in {seconds:.0f} s")

    for path in paths.values():
        path.parent.mkdir(parents=True, exist_ok=True)
    calls: list[tuple[Callable[..., float], tuple[Any, Path]]] = [
        (train_jax_policy, (jax_settings(spec, seed), paths[k]))
        if spec.backend == "jax"
        else (train_policy, (settings(spec, seed), paths[k]))
        for k, seed in todo
    ]
    try:
        ctx.backend.call_all(calls, done)
    finally:
        if ctx.progress is not None and unit is not None:
            ctx.progress.unit = unit
    store.finish_experiment(
        spec.name,
        {
            "algo": spec.algo,
            "backend": spec.backend,
            "timesteps": spec.timesteps,
            "replicates": spec.replicates,
            "policy": str(paths[1]),
            "seconds": [record[str(k)]["seconds"] for k in sorted(paths)],
        },
    )
    return record


def settings(spec: BaselineSpec, seed: int) -> BaselineSettings:
    """The training settings of one replicate (trained on every template of the spec)."""
    return BaselineSettings(
        algo=spec.algo,
        goal=spec.goal,
        template=",".join(spec.templates),
        sensors=spec.sensors,
        timesteps=spec.timesteps,
        seed=seed,
        max_steps=spec.max_steps,
        envs=spec.envs,
        step_reward_offset=spec.step_reward_offset,
        long_term_weight=spec.long_term_weight,
        rules=spec.rules,
    )


def train_policy(settings: BaselineSettings, path: Path) -> float:
    """Train one policy into `path` (a job a worker runs); its training time in s."""
    start = time.perf_counter()
    train_baseline(settings, path)
    return time.perf_counter() - start


def jax_settings(spec: BaselineSpec, seed: int) -> dict[str, Any]:
    """The jax backend's training settings of one replicate (the fields its PPO and
    DQN settings share; the rest keep their documented defaults)."""
    return {
        "algo": spec.algo,
        "template": spec.templates[0],
        "goal": spec.goal,
        "sensors": spec.sensors,
        "timesteps": spec.timesteps,
        "seed": seed,
        "max_steps": spec.max_steps,
        "envs": spec.envs,
        "step_reward_offset": spec.step_reward_offset,
        "long_term_weight": spec.long_term_weight,
        **({"agents": spec.agents, "communication": spec.communication} if spec.agents > 1 else {}),
    }


def train_jax_policy(values: dict[str, Any], path: Path) -> float:
    """Train one compiled policy into `path` (a job a worker runs): `scoutsim.jax.ppo`
    or `scoutsim.jax.dqn`, by the settings' algo; its training time in s."""

    values = dict(values)
    algo = values.pop("algo")
    team = "agents" in values  # a team: the parameter-shared PPO on the JAX team env
    try:
        module = importlib.import_module("scoutsim.jax.team_ppo" if team else f"scoutsim.jax.{algo}")
    except ImportError as exc:
        raise ScoutError(f"the jax backend needs JAX and optax (pip install 'scoutsim[jax]'): {exc}") from None
    start = time.perf_counter()
    settings_class = module.TeamPPOSettings if team else getattr(module, f"{algo.upper()}Settings")
    module.train_to_file(settings_class(**values), path)
    return time.perf_counter() - start
