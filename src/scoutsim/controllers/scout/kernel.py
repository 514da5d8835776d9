"""The SCOUt decision kernel (thesis 4.2.2-4.2.4): the prepared memory, the state
comparison (`compare`, in `scout.compare`) and the prediction.

`PreparedMemory` normalizes a memory once (equation 4.1; statistics per attribute
and element type over the loaded memory, weighted by each SAR's weight when a
weight is not 1, so a clustered memory normalizes as the SARs it stands for) and
keeps it as a structure of arrays (SAR axis first, then the element vocabulary,
then quadrants). `compare` runs one
numba-compiled loop over every SAR: the health, energy and element-state
differences (equations 4.2-4.5), then, for a movement SAR, the quadrant-to-quadrant
differences in the four orientations of figures 4.3/4.4 and the best of them.
Only SARs whose overall difference is below the similarity threshold are
returned. A movement SAR whose health, energy and element terms plus the
orientation-free part of its quadrant term already reach the threshold cannot
qualify, so its 16 quadrant pairings are skipped; this changes nothing in the
result (tests compare with a plain per-SAR reference). `predict` turns the
qualifying SARs into per-action predictions and scores (equations 4.6, 4.7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scoutsim.agent.state import AgentState
from scoutsim.controllers.scout.compare import (
    ORIENTATIONS,
    PAIR_MEMORY,
    PRUNE_MARGIN,
    ROTATE_MOVE,
    Comparison,
    compare,
    weight_vector,
)
from scoutsim.controllers.scout.memory import SCAN_BASE, Memory
from scoutsim.controllers.scout.weights import ScoutWeights

ATTRIBUTES = ("in_range", "immediates", "known", "average", "immediate")


def _gaussian(values: np.ndarray, weights: np.ndarray | None = None) -> tuple[float, float]:
    """Mean and standard deviation of the known values (appendix D-1); a
    deviation of 0 (or no data) is read as 1 so that differences stay finite.
    With `weights` (a clustered memory: the SARs each row stands for) both are
    weighted, so a clustered memory normalizes as the SARs it stands for do."""
    known = ~np.isnan(values)
    values = values[known]
    if values.size == 0:
        return 0.0, 1.0
    if weights is not None:
        w = weights[known]
        mean = float(np.sum(w * values) / np.sum(w))
        sd = float(np.sqrt(np.sum(w * (values - mean) ** 2) / np.sum(w)))
        return mean, (sd if sd > 0.0 else 1.0)
    mean = float(values.mean())
    sd = float(values.std())
    return mean, (sd if sd > 0.0 else 1.0)


@dataclass
class Normalization:
    """Equation 4.1's statistics of a memory: (mean, sd) of health and energy, and
    per attribute of `ATTRIBUTES` and element, with a dummy last column (0, 1) for
    elements the memory has never seen."""

    health: tuple[float, float]
    energy: tuple[float, float]
    means: np.ndarray  # (len(ATTRIBUTES), V + 1)
    sds: np.ndarray  # (len(ATTRIBUTES), V + 1)

    @classmethod
    def of(cls, memory: Memory) -> Normalization:
        """Over the SARs `memory` stands for: plain statistics when every weight is 1
        (the thesis's memory), weighted ones otherwise."""
        weight = None if bool(np.all(memory.weight == 1.0)) else memory.weight
        v = len(memory.elements)
        means = np.zeros((len(ATTRIBUTES), v + 1))
        sds = np.ones((len(ATTRIBUTES), v + 1))
        for e in range(v):
            rows = memory.present[:, e]
            for a, name in enumerate(ATTRIBUTES):
                array = getattr(memory, name)[rows, e]
                w = None if weight is None else np.repeat(weight[rows], array.shape[1] if array.ndim > 1 else 1)
                means[a, e], sds[a, e] = _gaussian(array.ravel(), w)
        return cls(_gaussian(memory.health, weight), _gaussian(memory.energy, weight), means, sds)

    def to_dict(self) -> dict[str, list]:
        return {
            "health": list(self.health),
            "energy": list(self.energy),
            "means": self.means.tolist(),
            "sds": self.sds.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, list]) -> Normalization:
        health, energy = data["health"], data["energy"]
        return cls(
            (float(health[0]), float(health[1])),
            (float(energy[0]), float(energy[1])),
            np.array(data["means"], dtype=float),
            np.array(data["sds"], dtype=float),
        )

    def equals(self, other: Normalization) -> bool:
        return (
            self.health == other.health
            and self.energy == other.energy
            and np.array_equal(self.means, other.means)
            and np.array_equal(self.sds, other.sds)
        )


class PreparedMemory:
    """A memory normalized over itself, laid out for `compare`."""

    def __init__(self, memory: Memory, normalization: Normalization | None = None) -> None:
        """`normalization`: statistics to normalize with; default: those a clustered
        memory carries (its SARs'), else the memory's own (equation 4.1). Another
        memory's puts two memories in the same units."""
        self.memory = memory
        self.elements = list(memory.elements)
        self.vocabulary = {e: v for v, e in enumerate(self.elements)}
        self.size = memory.size
        v = len(self.elements)
        present = memory.present
        stats = normalization if normalization is not None else memory.normalization
        if stats is None:
            stats = Normalization.of(memory)
        if stats.means.shape[1] != v + 1:
            raise ValueError("a normalization must come from a memory with the same element vocabulary")
        self.normalization = stats
        self.health_stats = stats.health
        self.energy_stats = stats.energy
        # mean and sd per attribute and element, with a dummy last column for
        # elements the memory has never seen
        self.means = stats.means
        self.sds = stats.sds
        self.health = (memory.health - self.health_stats[0]) / self.health_stats[1]
        self.energy = (memory.energy - self.energy_stats[0]) / self.energy_stats[1]
        self.present = np.ascontiguousarray(present)
        self.indicator = np.ascontiguousarray(memory.indicator)
        self.hazard = np.ascontiguousarray(memory.hazard)

        def normalized(name: str) -> np.ndarray:
            a = ATTRIBUTES.index(name)
            array = getattr(memory, name)
            shape = (1, v) + (1,) * (array.ndim - 2)
            mean = self.means[a, :v].reshape(shape)
            sd = self.sds[a, :v].reshape(shape)
            mask = present.reshape(present.shape + (1,) * (array.ndim - 2))
            return np.ascontiguousarray(np.where(mask, (array - mean) / sd, np.nan))

        self.in_range = normalized("in_range")
        self.immediates = normalized("immediates")
        self.known = normalized("known")
        self.average = normalized("average")
        self.immediate = normalized("immediate")
        self.action = np.ascontiguousarray(memory.action, dtype=np.int64)
        self.short = memory.short
        self.long = memory.long
        self.weight = memory.weight
        self.no_goal_term = np.zeros(self.size)

    def normalize_state(self, state: AgentState) -> NormalizedState:
        """The current state over this memory's statistics; elements the memory has
        never seen get index -1 (every SAR then differs by 1 on them)."""
        index = np.array([self.vocabulary.get(e, -1) for e in state.element_types], dtype=np.int64)
        column = np.where(index >= 0, index, self.means.shape[1] - 1)
        means, sds = self.means[:, column], self.sds[:, column]
        return NormalizedState(
            health=(state.health - self.health_stats[0]) / self.health_stats[1],
            energy=(state.energy - self.energy_stats[0]) / self.energy_stats[1],
            index=index,
            indicator=np.ascontiguousarray(state.indicator, dtype=np.bool_),
            hazard=np.ascontiguousarray(state.hazard, dtype=np.bool_),
            in_range=(state.percent_known_in_range - means[0]) / sds[0],
            immediates=(state.immediates_known - means[1]) / sds[1],
            known=np.ascontiguousarray((state.percent_known - means[2][:, None]) / sds[2][:, None]),
            average=np.ascontiguousarray((state.average_differential - means[3][:, None]) / sds[3][:, None]),
            immediate=np.ascontiguousarray((state.immediate_differential - means[4][:, None]) / sds[4][:, None]),
        )


@dataclass
class NormalizedState:
    health: float
    energy: float
    index: np.ndarray  # (C,) vocabulary index or -1
    indicator: np.ndarray  # (C,) bool
    hazard: np.ndarray
    in_range: np.ndarray  # (C,)
    immediates: np.ndarray  # (C,)
    known: np.ndarray  # (C, 4)
    average: np.ndarray  # (C, 4) NaN unknown
    immediate: np.ndarray  # (C, 4) NaN unknown


@dataclass
class Prediction:
    """Per candidate action: similar SARs, predicted rewards, confidence, score."""

    actions: tuple[str, ...]
    count: np.ndarray
    short: np.ndarray
    long: np.ndarray
    confidence: np.ndarray
    score: np.ndarray


def predict(
    prepared: PreparedMemory, comparison: Comparison, actions: tuple[str, ...], codes: np.ndarray, weights: ScoutWeights
) -> Prediction:
    """Equations 4.6-4.7 and the action score (thesis 4.2.4). `codes` are the
    candidates' memory codes (-1: nothing in memory can match). Each SAR counts
    with its weight (1 for a recorded SAR; a cluster centroid counts as the SARs it
    stands for, its rewards being their means), so sums and counts are weighted."""
    size = SCAN_BASE + len(prepared.elements)
    effective = comparison.action
    weight = prepared.weight[comparison.index]
    count = np.bincount(effective, weights=weight, minlength=size)
    short = np.bincount(effective, weights=prepared.short[comparison.index] * weight, minlength=size)
    long = np.bincount(effective, weights=prepared.long[comparison.index] * weight, minlength=size)
    similarity = np.bincount(effective, weights=(1.0 - comparison.difference) * weight, minlength=size)
    valid = codes >= 0
    safe = np.where(valid, codes, 0)
    n = np.where(valid, count[safe], 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_short = np.where(n > 0, short[safe] / n, 0.0)
        mean_long = np.where(n > 0, long[safe] / n, 0.0)
        confidence = np.where(
            n > 0, np.where(valid, similarity[safe], 0.0) / np.maximum(n, weights.minimum_similar), 0.0
        )
    score = action_scores(codes, mean_short, mean_long, confidence, weights)
    return Prediction(actions, n, mean_short, mean_long, confidence, score)


def action_scores(
    codes: np.ndarray, short: np.ndarray, long: np.ndarray, confidence: np.ndarray, weights: ScoutWeights
) -> np.ndarray:
    """Thesis 4.2.4: each action's score, the movement or scanning weights' average of
    its predicted short- and long-term rewards and confidence."""
    is_move = (codes < SCAN_BASE) & (codes >= 0)
    w_short = np.where(is_move, weights.movement_short_term, weights.scan_short_term)
    w_long = np.where(is_move, weights.movement_long_term, weights.scan_long_term)
    w_conf = np.where(is_move, weights.movement_confidence, weights.scan_confidence)
    total = w_short + w_long + w_conf
    return np.where(
        total > 0,
        (w_short * short + w_long * long + w_conf * confidence) / np.where(total > 0, total, 1.0),
        0.0,
    )


def warm_up() -> None:
    """Compile (or load from numba's cache) the kernel now, on a one-SAR memory."""
    memory = Memory.from_rows(["Decibel"], np.zeros((1, 5 + 16)))
    prepared = PreparedMemory(memory)
    state = AgentState(
        0,
        0,
        100.0,
        100.0,
        ("Decibel",),
        np.zeros(1, dtype=bool),
        np.zeros(1, dtype=bool),
        np.zeros(1),
        np.zeros((1, 4)),
        np.zeros((1, 4)),
        np.zeros((1, 4)),
        np.zeros((1, 4)),
    )
    compare(prepared, prepared.normalize_state(state), ScoutWeights())


__all__ = [
    "ATTRIBUTES",
    "ORIENTATIONS",
    "PAIR_MEMORY",
    "PRUNE_MARGIN",
    "ROTATE_MOVE",
    "Comparison",
    "Normalization",
    "NormalizedState",
    "Prediction",
    "PreparedMemory",
    "action_scores",
    "compare",
    "predict",
    "warm_up",
    "weight_vector",
]
