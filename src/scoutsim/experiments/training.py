"""SCOUt training (thesis 5.3, figure 5.2).

Each iteration runs one training operation per template with roulette selection
(the hybrid goal "both" alternates Find Human and Map Water between iterations),
adding the selected SARs to the memory file; then the iteration test: 20
operations per template (and, for "both", per goal) with the
current memory and no learning, and the Random controller on the same operations.
The four averages of both and their differences (SCOUt − Random) form one row of
the training curves.

Every training operation's SARs are appended to the memory file together with
the progress record in one transaction, and the iteration test's row likewise, so
a run killed at any moment resumes from the last complete operation and gives the
same memory and curves as an uninterrupted run.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from scoutsim.agent.body import default_agent
from scoutsim.agent.sensors import resolve_sensors
from scoutsim.controllers.scout.controller import ScoutController
from scoutsim.controllers.scout.weights import ScoutWeights
from scoutsim.errors import ScoutError
from scoutsim.experiments.batch import MEASURES, BatchSettings, averages, plan_operations, run_batch
from scoutsim.experiments.seeds import derive_seed
from scoutsim.sim.goals import get_goal
from scoutsim.sim.operation import run_operation
from scoutsim.sim.rewards import RewardConfig
from scoutsim.sim.rewards import variation as reward_variation
from scoutsim.sim.simulation import Simulation
from scoutsim.store.files import atomic_write_bytes, atomic_write_text
from scoutsim.store.memory_file import MemoryFile
from scoutsim.world.builder import build_world
from scoutsim.world.template import resolve_template

GOALS_FOR = {"find-human": ("find-human",), "map-water": ("map-water",), "both": ("find-human", "map-water")}


@dataclass
class TrainingSettings:
    goal: str = "find-human"
    iterations: int = 30
    templates: tuple[str, ...] = ("EASY", "MEDIUM", "HARD")
    sensors: str = "elevation,water,temperature,decibel"
    seed: int = 0
    variation: int = 2
    test_operations: int = 20
    weights: ScoutWeights = field(default_factory=ScoutWeights)

    def goals(self) -> tuple[str, ...]:
        if self.goal not in GOALS_FOR:
            raise ScoutError(f"unknown training goal {self.goal!r}; use find-human, map-water or both")
        return GOALS_FOR[self.goal]

    def identity(self) -> dict:
        """What must match for a memory file's training to be continued."""
        return {
            "goal": self.goal,
            "templates": list(self.templates),
            "sensors": self.sensors,
            "seed": self.seed,
            "variation": self.variation,
            "test_operations": self.test_operations,
            "weights": self.weights.model_dump(),
        }

    def rewards(self) -> RewardConfig:
        return reward_variation(self.variation)


@dataclass
class Progress:
    """Callbacks a face uses to show progress."""

    start: Callable[[int, int], None] = lambda done, total: None
    operation: Callable[[str], None] = lambda text: None
    iteration: Callable[[dict], None] = lambda row: None


def training_operations(settings: TrainingSettings, iteration: int) -> list[tuple[str, str, int, int]]:
    """(goal, template, world seed, operation seed) of one iteration's training
    operations: one per template. The hybrid goal alternates its goals from one
    iteration to the next (the thesis's SCOUt-H trained 15 of its 30 iterations on
    Find Human, 5.4)."""
    goals = settings.goals()
    goal = goals[iteration % len(goals)]
    return [
        (
            goal,
            template,
            derive_seed(settings.seed, "train", "world", goal, template, iteration),
            derive_seed(settings.seed, "train", "operation", goal, template, iteration),
        )
        for template in settings.templates
    ]


def iteration_plan(settings: TrainingSettings, iteration: int):
    plan = []
    for goal in settings.goals():
        plan += plan_operations(
            derive_seed(settings.seed, "iteration-test", iteration),
            "iteration-test",
            goal,
            settings.templates,
            settings.test_operations,
            1,
        )
    return plan


def serial_tester(plan, controllers, settings: BatchSettings, on_operation) -> list[dict]:
    """Run an iteration test in this process (backends replace this)."""
    from scoutsim.experiments.units import controller_factory

    return run_batch(
        plan,
        [controller_factory(c) for c in controllers],
        settings,
        labels=[c.label for c in controllers],
        on_operation=on_operation,
    )


def train(
    settings: TrainingSettings,
    memory_path: Path,
    curves_path: Path | None = None,
    progress: Progress | None = None,
    tester=serial_tester,
) -> list[dict]:
    """Train (or continue training) the memory at `memory_path`; return the curves.
    `tester(plan, controllers, batch_settings, on_operation)` runs iteration tests."""
    progress = progress or Progress()
    if settings.iterations < 0:
        raise ScoutError("iterations must be 0 or more")
    templates = {name: resolve_template(name) for name in settings.templates}
    agent = default_agent(resolve_sensors(settings.sensors))
    sensors = tuple(s.name for s in agent.sensors)
    memory_file = MemoryFile(memory_path)
    state = memory_file.progress().get("training")
    if state is None:
        if memory_file.info()["sars"]:
            state = {"settings": settings.identity(), "iterations_done": 0, "operations_done": 0, "curves": []}
            state["settings"]["continued_from_existing_memory"] = True
        else:
            state = {"settings": settings.identity(), "iterations_done": 0, "operations_done": 0, "curves": []}
    else:
        recorded = {k: v for k, v in state["settings"].items() if k != "continued_from_existing_memory"}
        if recorded != settings.identity():
            differing = sorted(k for k in settings.identity() if recorded.get(k) != settings.identity()[k])
            raise ScoutError(
                f"memory file {memory_path} was trained with other settings ({', '.join(differing)}); "
                "continue with the same settings or train a new memory file"
            )
    rewards = settings.rewards()
    controller = ScoutController(memory_file.load(), settings.weights, sensors, training=True)
    operations_per_iteration = len(training_operations(settings, 0))
    test_operations = len(iteration_plan(settings, 0)) * 2
    total = settings.iterations * (operations_per_iteration + test_operations)
    done = min(state["iterations_done"], settings.iterations) * (operations_per_iteration + test_operations)
    done += state["operations_done"] if state["iterations_done"] < settings.iterations else 0
    progress.start(done, total)
    curves = list(state["curves"])
    for iteration in range(state["iterations_done"], settings.iterations):
        operations = training_operations(settings, iteration)
        first = state["operations_done"] if iteration == state["iterations_done"] else 0
        for number, (goal, template, world_seed, seed) in enumerate(operations):
            if number < first:
                continue
            world = build_world(templates[template], world_seed)
            sim = Simulation(world, agent, get_goal(goal), seed=seed, rewards=rewards)
            run_operation(sim, controller)
            batches = [
                (
                    batch,
                    {
                        "goal": goal,
                        "template": template,
                        "sensors": sensors,
                        "source": {"iteration": iteration, "operation": number, "seed": seed},
                    },
                )
                for batch in controller.take_new_sars()
            ]
            memory_file.append(
                batches,
                progress={
                    "training": {
                        "settings": state["settings"],
                        "iterations_done": iteration,
                        "operations_done": number + 1,
                        "curves": curves,
                    }
                },
            )
            progress.operation(f"iteration {iteration + 1}: trained on {template} ({goal})")
        row = iteration_test(settings, iteration, controller, progress, tester)
        curves.append(row)
        memory_file.append(
            [],
            progress={
                "training": {
                    "settings": state["settings"],
                    "iterations_done": iteration + 1,
                    "operations_done": 0,
                    "curves": curves,
                }
            },
        )
        if curves_path is not None:
            write_curves(curves, curves_path)
        progress.iteration(row)
    if curves_path is not None and curves:
        write_curves(curves, curves_path)
    return curves


def iteration_test(
    settings: TrainingSettings, iteration: int, trained: ScoutController, progress: Progress, tester=serial_tester
) -> dict:
    """The iteration test: SCOUt with the current memory (no learning) and Random on
    the same operations; the four averages of each and their differences."""
    from scoutsim.experiments.units import ControllerSpec, MemoryRef

    controllers = [
        ControllerSpec(
            "scout", "scout", memory=MemoryRef.from_memory(trained.memory), weights=settings.weights.model_dump()
        ),
        ControllerSpec("random", "random"),
    ]
    batch = BatchSettings(sensors=settings.sensors, rewards=settings.rewards())
    rows = tester(
        iteration_plan(settings, iteration),
        controllers,
        batch,
        lambda: progress.operation(f"iteration {iteration + 1}: testing"),
    )
    means = {entry["controller"]: entry for entry in averages(rows, keys=("controller",))}
    row = {"iteration": iteration + 1, "memory_sars": trained.memory.size}
    for measure in MEASURES:
        row[f"scout_{measure}"] = means["scout"][measure]
        row[f"random_{measure}"] = means["random"][measure]
        row[f"difference_{measure}"] = means["scout"][measure] - means["random"][measure]
    return row


def write_curves(curves: Sequence[dict], path: Path) -> None:
    """The curves as CSV at `path` (.csv) and a PNG plot beside it (.png)."""
    path = Path(path)
    csv_path = path.with_suffix(".csv")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(curves[0]))
    writer.writeheader()
    writer.writerows(curves)
    atomic_write_text(csv_path, buffer.getvalue())
    atomic_write_bytes(path.with_suffix(".png"), plot_curves(curves))


def plot_curves(curves: Sequence[dict], title: str = "SCOUt training: iteration tests") -> bytes:
    """Figures 5.3-5.10: each measure per iteration for SCOUt and Random, and the
    difference, as PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    iterations = [row["iteration"] for row in curves]
    labels = {
        "goal_completion": "goal completion (%)",
        "actions": "actions",
        "remaining_health": "remaining health",
        "remaining_energy": "remaining energy",
    }
    figure, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for axis, measure in zip(axes.ravel(), MEASURES):
        axis.plot(iterations, [r[f"scout_{measure}"] for r in curves], marker="o", ms=3, label="SCOUt")
        axis.plot(iterations, [r[f"random_{measure}"] for r in curves], marker="s", ms=3, label="Random")
        axis.plot(iterations, [r[f"difference_{measure}"] for r in curves], ls="--", label="SCOUt − Random")
        axis.axhline(0.0, color="grey", lw=0.5)
        axis.set_title(labels[measure])
        axis.grid(alpha=0.3)
    for axis in axes[1]:
        axis.set_xlabel("training iteration")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle(title)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    plt.close(figure)
    return buffer.getvalue()
