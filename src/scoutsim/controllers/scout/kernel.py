"""The SCOUt comparison kernel (thesis 4.2.2-4.2.4): one compiled pass over the
whole memory per decision.

`PreparedMemory` normalizes a memory once (equation 4.1; statistics per attribute
and element type over the loaded memory) and keeps it as a structure of arrays
(SAR axis first, then the element vocabulary, then quadrants). `compare` runs one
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

import numba
import numpy as np

from scoutsim.agent.state import AgentState
from scoutsim.controllers.scout.memory import SCAN_BASE, Memory
from scoutsim.controllers.scout.weights import ScoutWeights

# quadrant storage order is north, south, west, east; clockwise order is N, E, S, W
_CLOCKWISE = np.array([0, 2, 3, 1])  # storage index -> clockwise index
_STORAGE = np.array([0, 3, 1, 2])  # clockwise index -> storage index
ORIENTATIONS = ("north-to-north", "north-to-west", "north-to-south", "north-to-east")
"""Orientation k compares the current quadrant at clockwise index j with the SAR's
quadrant at clockwise index j - k; k = 1 matches the SAR's west with our north."""
PAIR_MEMORY = np.array([[_STORAGE[(_CLOCKWISE[q] - k) % 4] for q in range(4)] for k in range(4)], dtype=np.int64)
"""PAIR_MEMORY[k, q]: the SAR quadrant compared with our quadrant q in orientation k."""
ROTATE_MOVE = np.array([[_STORAGE[(_CLOCKWISE[a] + k) % 4] for a in range(4)] for k in range(4)], dtype=np.int64)
"""ROTATE_MOVE[k, a]: the move that corresponds, in the current state, to the SAR's
move a under orientation k (figure 4.4: north-to-south turns east into west)."""

PRUNE_MARGIN = 1e-12
ATTRIBUTES = ("in_range", "immediates", "known", "average", "immediate")


def _gaussian(values: np.ndarray) -> tuple[float, float]:
    """Mean and standard deviation of the known values (appendix D-1); a
    deviation of 0 (or no data) is read as 1 so that differences stay finite."""
    values = values[~np.isnan(values)]
    if values.size == 0:
        return 0.0, 1.0
    mean = float(values.mean())
    sd = float(values.std())
    return mean, (sd if sd > 0.0 else 1.0)


class PreparedMemory:
    """A memory normalized over itself, laid out for `compare`."""

    def __init__(self, memory: Memory) -> None:
        self.memory = memory
        self.elements = list(memory.elements)
        self.vocabulary = {e: v for v, e in enumerate(self.elements)}
        self.size = memory.size
        v = len(self.elements)
        present = memory.present
        self.health_stats = _gaussian(memory.health)
        self.energy_stats = _gaussian(memory.energy)
        # mean and sd per attribute and element, with a dummy last column for
        # elements the memory has never seen
        self.means = np.zeros((len(ATTRIBUTES), v + 1))
        self.sds = np.ones((len(ATTRIBUTES), v + 1))
        for e in range(v):
            rows = present[:, e]
            for a, name in enumerate(ATTRIBUTES):
                self.means[a, e], self.sds[a, e] = _gaussian(getattr(memory, name)[rows, e].ravel())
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
class Comparison:
    """The SARs below the similarity threshold, in memory order: their indices,
    overall differences, effective action codes (moves rotated by their best
    orientation) and orientations (-1 for scans)."""

    index: np.ndarray
    difference: np.ndarray
    action: np.ndarray
    orientation: np.ndarray


@numba.njit(inline="always")
def _option(x: float, y: float) -> float:
    """Equation 4.5: both known -> |x - y|; one known -> 1; neither -> 0."""
    x_known = x == x
    y_known = y == y
    if x_known and y_known:
        return abs(x - y)
    if x_known or y_known:
        return 1.0
    return 0.0


@numba.njit(cache=True, nogil=True)
def _compare(
    health,
    energy,
    present,
    indicator,
    hazard,
    in_range,
    immediates,
    known,
    average,
    immediate,
    action,
    cur_health,
    cur_energy,
    cur_index,
    cur_indicator,
    cur_hazard,
    cur_in_range,
    cur_immediates,
    cur_known,
    cur_average,
    cur_immediate,
    w,
    threshold,
    margin,
    pair_memory,
    rotate_move,
):
    m_total = health.shape[0]
    c_total = cur_index.shape[0]
    out_index = np.empty(m_total, dtype=np.int64)
    out_difference = np.empty(m_total)
    out_action = np.empty(m_total, dtype=np.int64)
    out_orientation = np.empty(m_total, dtype=np.int64)
    (
        w_health,
        w_energy,
        w_elements,
        w_quadrants,
        we_ind,
        we_haz,
        we_range,
        we_imm,
        wq_ind,
        wq_haz,
        wq_known,
        wq_avg,
        wq_imm,
    ) = (w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8], w[9], w[10], w[11], w[12])
    element_total = we_ind + we_haz + we_range + we_imm
    quadrant_total = wq_ind + wq_haz + wq_known + wq_avg + wq_imm
    scan_total = w_health + w_energy + w_elements
    move_total = scan_total + w_quadrants
    flags = np.empty(c_total)
    absent = np.empty(c_total, dtype=np.bool_)
    pairs = np.empty((4, 4))
    found = 0
    for m in range(m_total):
        base = w_health * abs(cur_health - health[m]) + w_energy * abs(cur_energy - energy[m])
        element_sum = 0.0
        bound_sum = 0.0
        for c in range(c_total):
            v = cur_index[c]
            if v < 0 or not present[m, v]:
                absent[c] = True
                element_sum += 1.0
                bound_sum += 1.0
                continue
            absent[c] = False
            ind = 1.0 if indicator[m, v] != cur_indicator[c] else 0.0
            haz = 1.0 if hazard[m, v] != cur_hazard[c] else 0.0
            if element_total > 0.0:
                element_sum += (
                    we_ind * ind
                    + we_haz * haz
                    + we_range * abs(cur_in_range[c] - in_range[m, v])
                    + we_imm * abs(cur_immediates[c] - immediates[m, v])
                ) / element_total
            flag = (wq_ind * ind + wq_haz * haz) / quadrant_total if quadrant_total > 0.0 else 0.0
            flags[c] = flag
            bound_sum += flag
        elements = element_sum / c_total if c_total > 0 else 0.0
        partial = base + w_elements * elements
        if action[m] >= 4:
            difference = partial / scan_total if scan_total > 0.0 else 0.0
            if difference < threshold:
                out_index[found] = m
                out_difference[found] = difference
                out_action[found] = action[m]
                out_orientation[found] = -1
                found += 1
            continue
        bound = partial + w_quadrants * (bound_sum / c_total if c_total > 0 else 0.0)
        if move_total > 0.0:
            bound /= move_total
        if bound >= threshold + margin:
            continue
        for q in range(4):
            for p in range(4):
                total = 0.0
                for c in range(c_total):
                    if absent[c]:
                        total += 1.0
                        continue
                    v = cur_index[c]
                    if quadrant_total > 0.0:
                        total += (
                            flags[c]
                            + (
                                wq_known * abs(cur_known[c, q] - known[m, v, p])
                                + wq_avg * _option(cur_average[c, q], average[m, v, p])
                                + wq_imm * _option(cur_immediate[c, q], immediate[m, v, p])
                            )
                            / quadrant_total
                        )
                pairs[q, p] = total / c_total if c_total > 0 else 0.0
        best = 0
        best_value = 0.0
        for k in range(4):
            value = 0.0
            for q in range(4):
                value += pairs[q, pair_memory[k, q]]
            value /= 4.0
            if k == 0 or value < best_value:
                best = k
                best_value = value
        difference = (partial + w_quadrants * best_value) / move_total if move_total > 0.0 else 0.0
        if difference < threshold:
            out_index[found] = m
            out_difference[found] = difference
            out_action[found] = rotate_move[best, action[m]]
            out_orientation[found] = best
            found += 1
    return out_index[:found], out_difference[:found], out_action[:found], out_orientation[:found]


def weight_vector(weights: ScoutWeights) -> np.ndarray:
    return np.array(
        [
            weights.health,
            weights.energy,
            weights.element_states,
            weights.quadrant_states,
            weights.element_indicator,
            weights.element_hazard,
            weights.element_percent_known_in_range,
            weights.element_immediates_known,
            weights.quadrant_indicator,
            weights.quadrant_hazard,
            weights.quadrant_percent_known,
            weights.quadrant_average_value,
            weights.quadrant_immediate_value,
        ],
        dtype=float,
    )


def compare(prepared: PreparedMemory, state: NormalizedState, weights: ScoutWeights) -> Comparison:
    index, difference, action, orientation = _compare(
        prepared.health,
        prepared.energy,
        prepared.present,
        prepared.indicator,
        prepared.hazard,
        prepared.in_range,
        prepared.immediates,
        prepared.known,
        prepared.average,
        prepared.immediate,
        prepared.action,
        float(state.health),
        float(state.energy),
        state.index,
        state.indicator,
        state.hazard,
        state.in_range,
        state.immediates,
        state.known,
        state.average,
        state.immediate,
        weight_vector(weights),
        float(weights.similarity_threshold),
        PRUNE_MARGIN,
        PAIR_MEMORY,
        ROTATE_MOVE,
    )
    return Comparison(index, difference, action, orientation)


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
    candidates' memory codes (-1: nothing in memory can match)."""
    size = SCAN_BASE + len(prepared.elements)
    effective = comparison.action
    count = np.bincount(effective, minlength=size).astype(float)
    short = np.bincount(effective, weights=prepared.short[comparison.index], minlength=size)
    long = np.bincount(effective, weights=prepared.long[comparison.index], minlength=size)
    similarity = np.bincount(effective, weights=1.0 - comparison.difference, minlength=size)
    valid = codes >= 0
    safe = np.where(valid, codes, 0)
    n = np.where(valid, count[safe], 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_short = np.where(n > 0, short[safe] / n, 0.0)
        mean_long = np.where(n > 0, long[safe] / n, 0.0)
        confidence = np.where(
            n > 0, np.where(valid, similarity[safe], 0.0) / np.maximum(n, weights.minimum_similar), 0.0
        )
    is_move = codes < SCAN_BASE
    is_move &= valid
    w_short = np.where(is_move, weights.movement_short_term, weights.scan_short_term)
    w_long = np.where(is_move, weights.movement_long_term, weights.scan_long_term)
    w_conf = np.where(is_move, weights.movement_confidence, weights.scan_confidence)
    total = w_short + w_long + w_conf
    score = np.where(
        total > 0,
        (w_short * mean_short + w_long * mean_long + w_conf * confidence) / np.where(total > 0, total, 1.0),
        0.0,
    )
    return Prediction(actions, n, mean_short, mean_long, confidence, score)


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
