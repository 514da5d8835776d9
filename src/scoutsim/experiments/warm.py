"""Compiling the simulation's kernels ahead of the first real operation.

numba compiles a kernel the first time it is called with a kind of argument, and
keeps the result in its on-disk cache (`scoutsim.jit`). `warm` runs a small real
workload that calls every kernel the way real work does — a world of each built-in
template, then a short SCOUt and a short SCOUt-2 training (their operations, the
iteration tests that compare states with the memory, SCOUt-2's clusters and reward
network) — so that the first `scout run`, or the first operation a fresh `scout
serve` is asked for, runs at full speed. `scout doctor --warm` runs it; `scout serve`
runs it in the background at start. With the caches filled it takes a few seconds.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from scoutsim import jit
from scoutsim.agent.body import default_agent
from scoutsim.controllers.base import make_controller
from scoutsim.controllers.scout.kernel import warm_up
from scoutsim.controllers.scout.variant import SCOUT2, THESIS_VARIANT
from scoutsim.experiments.goals import HYBRID
from scoutsim.experiments.training import TrainingSettings, train
from scoutsim.sim.goals import get_goal
from scoutsim.sim.operation import run_operation
from scoutsim.sim.simulation import Simulation
from scoutsim.sim.team import TeamSimulation, run_team_operation
from scoutsim.world.builder import build_world
from scoutsim.world.template import BUILTIN_TEMPLATES, load_builtin_template

WARM_TEMPLATE = "EASY"
"""The template of the warm-up trainings (the smallest world)."""
WARM_ITERATIONS = 1
"""Training iterations of each warm-up training: one is enough to call every kernel."""


@dataclass(frozen=True)
class KernelState:
    """One compiled kernel: its name, where numba caches it and whether a compiled
    version for this machine and these sources is there."""

    name: str
    cache: str
    compiled: bool


def kernel_states() -> list[KernelState]:
    """Every kernel numba caches on disk, and whether it is compiled (imports numba)."""
    states = []
    for marked in jit.iter_cached():
        cache, compiled = jit.cache_state(marked)
        states.append(KernelState(f"{marked.__module__}.{marked.__qualname__}", cache, compiled))
    return states


def warm(on_step: Callable[[str], None] | None = None) -> float:
    """Call every kernel as real work does, compiling what is not cached yet; returns
    the seconds it took. `on_step` hears what is being run."""
    say = on_step or (lambda text: None)
    started = time.perf_counter()
    say("the builder's kernels and an operation's")
    warm_operations()
    for name in BUILTIN_TEMPLATES:
        say(f"building a {name} world")
        build_world(load_builtin_template(name), 0)
    with tempfile.TemporaryDirectory(prefix="scoutsim-warm-") as folder:
        for label, variant in (("SCOUt", THESIS_VARIANT), ("SCOUt-2", SCOUT2)):
            say(f"training {label} for {WARM_ITERATIONS} iteration on {WARM_TEMPLATE}")
            settings = TrainingSettings(
                goal=HYBRID, iterations=WARM_ITERATIONS, templates=(WARM_TEMPLATE,), test_operations=1, variant=variant
            )
            train(settings, Path(folder) / f"{label}.scoutmem")
    return time.perf_counter() - started


def warm_operations() -> None:
    """Compile (or load from the cache) the kernels an operation runs — the builder's,
    the state's and SCOUt's comparison — in this process, compiled rather than
    interpreted. A process pool calls it before it forks, so its workers inherit the
    compiled kernels instead of each loading or compiling them, silently, again."""
    for marked in jit.kernels():
        marked.dispatcher  # noqa: B018  (numba's dispatcher, made now, so nothing runs interpreted)
    world = build_world(load_builtin_template(WARM_TEMPLATE), 0)
    for goal in ("find-human", "map-water"):
        run_operation(Simulation(world, default_agent(), get_goal(goal), seed=0), make_controller("random"))
    team = TeamSimulation(world, [default_agent()] * 2, get_goal("map-water"), seed=0)  # the team's union kernel
    run_team_operation(team, [make_controller("random"), make_controller("random")])
    warm_up()
