"""How much SCOUt-2's memory clustering changes SCOUt's predictions, per radius.

A memory of every SAR of random-controller operations (all templates, both goals,
four sensors, as benchmarks/decision.py builds it) is clustered with each radius.
Printed per radius: centroids and compression, clustering time, SCOUt's difference
between each member and its centroid (`member_differences`, the kernel's compare),
how much a query state's difference to a qualifying SAR moves when the SAR is
replaced by its centroid, and for query states from other operations the change of
each action's prediction (similar-SAR count, mean short- and long-term rewards,
confidence) and how often the best action stays the same; beside it the same
for a baseline of equal size: a uniform sample of the SARs, each weighted by
memory size / sample size (what keeping a share of the SARs, as thesis 4.2.1 does,
gives at the same decision cost). The last line is a JSON object with the same figures.
With --birch, also Birch's clusters without the k-means refinement.
Usage: python3 benchmarks/cluster_quality.py [--sars 200000] [--radii 0.05,0.065,0.08] [--states 300] [--birch]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from decision import SENSORS, build_memory, random_operations
from scoutsim.controllers.scout import ScoutController, ScoutWeights
from scoutsim.controllers.scout.cluster import ClusterConfig, cluster_memory, member_differences
from scoutsim.controllers.scout.kernel import PreparedMemory, compare
from scoutsim.controllers.scout.memory import Memory

ACTIONS = ("north", "south", "west", "east") + tuple(f"scan:{s}" for s in SENSORS)


def percentiles(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {}
    return {f"p{q}": float(np.percentile(values, q)) for q in (50, 90, 99)} | {"max": float(values.max())}


def query_shift(raw: PreparedMemory, clustering, states, weights: ScoutWeights) -> np.ndarray:
    """|d(x, centroid) - d(x, member)| for every member qualifying for a query state x
    (a centroid beyond threshold + 0.3 counts as threshold + 0.3)."""
    centroids = PreparedMemory(clustering.centroids, raw.normalization)
    wide = weights.model_copy(update={"similarity_threshold": weights.similarity_threshold + 0.3})
    shifts = []
    for state in states:
        current = raw.normalize_state(state)
        members = compare(raw, current, weights)
        near = compare(centroids, current, wide)
        d = np.full(centroids.size, wide.similarity_threshold)
        d[near.index] = near.difference
        shifts.append(np.abs(d[clustering.labels[members.index]] - members.difference))
    return np.concatenate(shifts) if shifts else np.zeros(0)


def prediction_change(raw: Memory, centroids: Memory, states) -> dict[str, object]:
    a = ScoutController(prepared=PreparedMemory(raw), sensors=SENSORS)
    b = ScoutController(prepared=PreparedMemory(centroids), sensors=SENSORS)
    rows = []
    same_best = 0
    for state in states:
        _, p = a.evaluate(ACTIONS, state)
        _, q = b.evaluate(ACTIONS, state)
        same_best += int(np.argmax(p.score) == np.argmax(q.score))
        rows.append(np.column_stack([p.count, q.count, p.short, q.short, p.long, q.long, p.confidence, q.confidence]))
    table = np.concatenate(rows)
    both = (table[:, 0] > 0) & (table[:, 1] > 0)
    return {
        "best_action_same": same_best / len(states),
        "count_relative": percentiles(np.abs(table[both, 1] - table[both, 0]) / table[both, 0]),
        "one_side_empty": float(((table[:, 0] > 0) != (table[:, 1] > 0)).mean()),
        "short_abs": percentiles(np.abs(table[both, 3] - table[both, 2])),
        "long_abs": percentiles(np.abs(table[both, 5] - table[both, 4])),
        "confidence_abs": percentiles(np.abs(table[:, 7] - table[:, 6])),
        "reward_sd": {"short": float(raw.short.std()), "long": float(raw.long.std())},
    }


def sampled(memory: Memory, size: int, seed: int = 0) -> Memory:
    """A uniform sample of `size` SARs, each standing for memory.size / size of them."""
    index = np.sort(np.random.default_rng(seed).choice(memory.size, size, replace=False))
    sample = memory.subset(index)
    sample.weight = np.full(size, memory.size / size)
    return sample


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sars", type=int, default=200_000, help="SARs in the memory")
    parser.add_argument("--radii", default="0.05,0.065,0.08", help="comma-separated radii")
    parser.add_argument("--birch", action="store_true", help="also Birch alone (refine=False)")
    parser.add_argument("--states", type=int, default=300, help="query states")
    args = parser.parse_args()
    weights = ScoutWeights()
    print(f"building {args.sars} SARs", file=sys.stderr, flush=True)
    raw = Memory.concatenate(build_memory(args.sars)).subset(np.arange(args.sars))
    states = [e.state for result in random_operations(40, 10**6) for e in result.events][: args.states]
    prepared = PreparedMemory(raw)
    report: dict[str, dict] = {}
    variants = [
        (float(r), refine) for r in args.radii.split(",") for refine in ((True, False) if args.birch else (True,))
    ]
    for radius, refine in variants:
        label = f"{radius}" + ("" if refine else " birch")
        print(f"radius {label}", file=sys.stderr, flush=True)
        start = time.perf_counter()
        config = ClusterConfig(radius=radius, refine=refine, max_clusters=None)
        clustering = cluster_memory(raw, weights, config)
        seconds = time.perf_counter() - start
        _, member = member_differences(raw, clustering, weights, sample=2000)
        report[label] = {
            "centroids": clustering.centroids.size,
            "compression": raw.size / clustering.centroids.size,
            "cluster_s": seconds,
            "member_to_centroid": percentiles(member),
            "query_shift": percentiles(query_shift(prepared, clustering, states, weights)),
            "prediction": prediction_change(raw, clustering.centroids, states),
            "sampled_prediction": prediction_change(raw, sampled(raw, clustering.centroids.size), states),
        }
        r = report[label]
        print(
            f"radius {label}: {r['centroids']} centroids (x{r['compression']:.1f}) in {seconds:.1f} s; "
            f"member-centroid p50 {r['member_to_centroid']['p50']:.3f} p99 {r['member_to_centroid']['p99']:.3f}; "
            f"query shift p50 {r['query_shift']['p50']:.3f} p99 {r['query_shift']['p99']:.3f}; "
            f"best action same {r['prediction']['best_action_same']:.1%}; "
            f"short p50 {r['prediction']['short_abs']['p50']:.4f} p90 {r['prediction']['short_abs']['p90']:.4f}; "
            f"long p50 {r['prediction']['long_abs']['p50']:.4f} p90 {r['prediction']['long_abs']['p90']:.4f}; "
            f"sampled: best action same {r['sampled_prediction']['best_action_same']:.1%}, "
            f"short p50 {r['sampled_prediction']['short_abs']['p50']:.4f}, "
            f"long p50 {r['sampled_prediction']['long_abs']['p50']:.4f}"
        )
    print(json.dumps({"benchmark": "cluster_quality", "sars": raw.size, "radii": report}, default=_finite))


def _finite(value: object) -> object:
    return None if isinstance(value, float) and not math.isfinite(value) else value


if __name__ == "__main__":
    main()
