"""SCOUt-FH and SCOUt-MW trained under `scout-2018` with the thesis's protocol (C5's
120 iterations, 20 iteration-test operations per template, 5 training replicates)
and run through Experiment 1 (200 worlds × 5 operations per template): each cell a
mean with its 95 % interval over replicates × worlds, beside the published one, and
the paired SCOUt − heuristic difference that decides "SCOUt beats the heuristics".

    python benchmarks/scout_2018_full.py [--out DIR] [--workers N] [--rules scout-2018]
                                         [--replicates 5] [--worlds 200]

Results are stored in DIR's workspace, so a second run (or `scout reproduce`'s
scout-2018 half, with the same DIR) serves them from the store. Prints the figures
and the wall time of each step.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from scoutsim.experiments.backends import make_backend
from scoutsim.experiments.batch import averages
from scoutsim.experiments.claims import (
    CLAIMS,
    PUBLISHED_EXPERIMENT_1,
    PUBLISHED_SCOUT_MW_EASY_HEALTH,
)
from scoutsim.experiments.findings import StudyResults, decide_claim
from scoutsim.experiments.runner import RunContext, run_spec
from scoutsim.experiments.study import memories_folder, study_specs, suffix
from scoutsim.rules import Rules
from scoutsim.store.workspace import Workspace

NAMES = ("train-scout-fh", "train-scout-mw", "experiment-1-find-human", "experiment-1-map-water")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("scout-2018-full"))
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--rules", default="scout-2018")
    parser.add_argument("--replicates", type=int, default=5)
    parser.add_argument("--worlds", type=int, default=200)
    args = parser.parse_args()
    rules = Rules.parse(args.rules)
    end = suffix("full", rules)
    specs = [s for s in study_specs("full", rules=rules) if s.name.removesuffix(end) in NAMES]
    specs = [
        s.model_copy(
            update={"replicates": args.replicates, **({"worlds": args.worlds} if hasattr(s, "worlds") else {})}
        )
        for s in specs
    ]
    args.out.mkdir(parents=True, exist_ok=True)
    workspace = Workspace(args.out / "workspace.sqlite")
    with make_backend("local", args.workers) as backend:
        ctx = RunContext(workspace, backend, memories_folder(args.out))
        for spec in specs:
            started = time.monotonic()
            run_spec(spec, ctx)
            print(f"{spec.name}: {time.monotonic() - started:.0f} s", flush=True)
    for goal, name in (("find-human", "experiment-1-find-human"), ("map-water", "experiment-1-map-water")):
        print(f"\n{name}{end} ({rules.label()}), goal completion % [95 % interval] (published):")
        for row in averages(workspace.experiment_rows(name + end)):
            published = PUBLISHED_EXPERIMENT_1.get((goal, row["controller"]))
            low, high = row["goal_completion_ci95"]
            index = ("EASY", "MEDIUM", "HARD").index(row["template"])
            extra = ""
            if (goal, row["controller"], row["template"]) == ("map-water", "SCOUt-MW", "EASY"):
                h_low, h_high = row["remaining_health_ci95"]
                extra = (
                    f"; remaining health {row['remaining_health']:.1f} [{h_low:.1f}, {h_high:.1f}] "
                    f"(published {PUBLISHED_SCOUT_MW_EASY_HEALTH})"
                )
            print(
                f"  {row['controller']:12s} {row['template']:6s} {row['goal_completion']:5.1f} [{low:5.1f}, {high:5.1f}]"
                f" ({published[index] if published else '–'}){extra}"
            )
    results = StudyResults(workspace, end)
    print("\nclaims:")
    for claim in CLAIMS:
        if claim.id.startswith(("headline", "e1-fh", "e1-mw", "train-fh", "train-mw-")) and "plus" not in claim.id:
            finding = decide_claim(claim, results, rules.label())
            d = finding.difference
            number = f"{d.mean:+.1f} [{d.low:+.1f}, {d.high:+.1f}]" if d else finding.reason
            print(f"  {claim.id:34s} {finding.verdict:15s} {number}")


if __name__ == "__main__":
    main()
