"""Evaluation (thesis 5.4): every controller on the identical operations, the four
averages per controller and template, and one row per operation."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from typing import Callable, Sequence

from scoutsim.controllers.base import ControllerContext, make_controller
from scoutsim.errors import ScoutError
from scoutsim.experiments.batch import BatchSettings, averages, plan_operations, run_batch
from scoutsim.sim.goals import get_goal
from scoutsim.world.template import resolve_template

CSV_COLUMNS = ("controller", "goal", "template", "world_index", "operation_index", "world_seed", "seed",
               "goal_completion", "actions", "remaining_health", "remaining_energy", "end_reason")


@dataclass
class EvaluationSettings:
    goal: str = "find-human"
    controllers: tuple[str, ...] = ("random", "heuristic")
    templates: tuple[str, ...] = ("EASY", "MEDIUM", "HARD")
    worlds: int = 200
    per_world: int = 5
    seed: int = 0
    sensors: str = "elevation,water,temperature,decibel"
    max_actions: int | None = None

    def spec(self) -> dict:
        return {"goal": self.goal, "controllers": list(self.controllers), "templates": list(self.templates),
                "worlds": self.worlds, "per_world": self.per_world, "seed": self.seed, "sensors": self.sensors,
                "max_actions": self.max_actions}

    def check(self) -> None:
        get_goal(self.goal)
        if self.worlds < 1 or self.per_world < 1:
            raise ScoutError("--worlds and --per-world must be at least 1")
        if not self.controllers:
            raise ScoutError("no controllers given")
        for template in self.templates:
            resolve_template(template)
        context = ControllerContext(self.goal, ())
        for spec in self.controllers:
            make_controller(spec, context)  # fail early on a bad spec or a missing memory


def evaluate(settings: EvaluationSettings, on_operation: Callable[[], None] | None = None) -> list[dict]:
    settings.check()
    plan = plan_operations(settings.seed, "evaluate", settings.goal, settings.templates, settings.worlds,
                           settings.per_world)
    batch = BatchSettings(sensors=settings.sensors, max_actions=settings.max_actions)
    return run_batch(plan, list(settings.controllers), batch, on_operation=on_operation)


def operation_count(settings: EvaluationSettings) -> int:
    return len(settings.templates) * settings.worlds * settings.per_world * len(settings.controllers)


def summary_table(rows: Sequence[dict]) -> list[dict]:
    return averages(rows, keys=("controller", "template"))


def rows_csv(rows: Sequence[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(CSV_COLUMNS), extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()
