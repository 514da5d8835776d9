"""Means with 95 % intervals: the cluster bootstrap the results are reported with.

Operations in one world are not independent (they share the world), and operations
of one trained memory share the memory, so an interval resamples what varies: worlds
for one memory (`mean_interval(values, worlds)`), training replicates and then
worlds within each for a replicated learner (`mean_interval(values, worlds,
replicates)`). A difference between two controllers is taken on the identical
operations (`paired_interval`), so the shared worlds and starts cancel.

Percentile intervals from `resamples` bootstrap draws of a generator seeded by
`seed`: the same numbers always give the same interval. Written on numpy rather than
`scipy.stats.bootstrap`, which resamples single observations and has no nested
(replicate, then world) resampling; one code path serves both levels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

CONFIDENCE = 0.95
RESAMPLES = 2000
SEED = 0


@dataclass(frozen=True, slots=True)
class Interval:
    """A mean and its interval [low, high] at `confidence`."""

    mean: float
    low: float
    high: float
    confidence: float = CONFIDENCE

    def as_list(self) -> list[float]:
        return [self.low, self.high]

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2.0

    def excludes(self, value: float) -> bool:
        return value < self.low or value > self.high


def _groups(keys: Sequence[object]) -> np.ndarray:
    """Small integer codes for `keys`, in first-seen order."""
    codes: dict[object, int] = {}
    return np.array([codes.setdefault(k, len(codes)) for k in keys], dtype=np.int64)


def mean_interval(
    values: Sequence[float] | np.ndarray,
    worlds: Sequence[object] | None = None,
    replicates: Sequence[object] | None = None,
    *,
    confidence: float = CONFIDENCE,
    resamples: int = RESAMPLES,
    seed: int = SEED,
) -> Interval:
    """The mean of `values` with a percentile bootstrap interval, resampling worlds
    (each value's world key; default: every value its own world) and, if given,
    training replicates first and worlds within each replicate."""
    data = np.asarray(values, dtype=float)
    if data.size == 0:
        raise ValueError("no values to average")
    world = _groups(worlds) if worlds is not None else np.arange(data.size)
    replicate = _groups(replicates) if replicates is not None else np.zeros(data.size, dtype=np.int64)
    if world.size != data.size or replicate.size != data.size:
        raise ValueError("values, worlds and replicates must have the same length")
    mean = float(data.mean())
    if data.size == 1:
        return Interval(mean, mean, mean, confidence)
    rng = np.random.default_rng(seed)
    cluster = _groups(list(zip(replicate.tolist(), world.tolist())))
    sums = np.bincount(cluster, weights=data)
    counts = np.bincount(cluster).astype(float)
    cluster_replicate = np.zeros(cluster.max() + 1, dtype=np.int64)
    cluster_replicate[cluster] = replicate
    members = [np.flatnonzero(cluster_replicate == r) for r in range(int(replicate.max()) + 1)]
    estimates = np.empty(resamples)
    if len(members) == 1:  # one replicate: resample its worlds, all draws at once
        picked_all = rng.integers(0, sums.size, size=(resamples, sums.size))
        estimates = sums[picked_all].sum(axis=1) / counts[picked_all].sum(axis=1)
    for draw in range(resamples if len(members) > 1 else 0):
        chosen = rng.integers(0, len(members), size=len(members)) if len(members) > 1 else np.zeros(1, dtype=int)
        picked = np.concatenate([members[r][rng.integers(0, members[r].size, size=members[r].size)] for r in chosen])
        estimates[draw] = sums[picked].sum() / counts[picked].sum()
    tail = (1.0 - confidence) / 2.0
    low, high = np.quantile(estimates, [tail, 1.0 - tail])
    return Interval(mean, float(low), float(high), confidence)


def paired_interval(
    first: Sequence[float] | np.ndarray,
    second: Sequence[float] | np.ndarray,
    worlds: Sequence[object] | None = None,
    replicates: Sequence[object] | None = None,
    *,
    confidence: float = CONFIDENCE,
    resamples: int = RESAMPLES,
    seed: int = SEED,
) -> Interval:
    """The mean difference `first − second` over identical operations (the i-th
    values of both come from the same world, start and seed), with its interval."""
    a = np.asarray(first, dtype=float)
    b = np.asarray(second, dtype=float)
    if a.shape != b.shape:
        raise ValueError("a paired difference needs the same operations on both sides")
    return mean_interval(a - b, worlds, replicates, confidence=confidence, resamples=resamples, seed=seed)


def verdict(difference: Interval) -> str:
    """ "higher", "lower" or "inconclusive": whether the interval of a difference lies
    wholly above 0, wholly below it, or contains it."""
    if difference.low > 0:
        return "higher"
    if difference.high < 0:
        return "lower"
    return "inconclusive"
