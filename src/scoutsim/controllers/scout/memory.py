"""SCOUt's memory of state-action rewards (thesis 4.2.1) as a structure of arrays.

Element-level attributes are stored over the memory's element vocabulary (the
element types its SARs have seen, in order of first appearance) with a presence
mask, so one vectorized pass compares a state with every SAR whatever sensors
produced them. Quadrant order is the state's: north, south, west, east.

Action codes: 0-3 the moves north, south, west, east; 4 + v a scan of vocabulary
element v (scans are matched by element type, not by sensor name).

Two per-SAR arrays serve SCOUt-2 (thesis 6.1.3, 6.1.4) and leave the thesis's
controller unchanged: `weight`, how many recorded SARs a row stands for (1 for a
recorded SAR, the member count for a cluster's centroid), and `goal`, the index of
the SAR's goal in the memory's goal vocabulary `goals` (-1: not known). A clustered
memory also carries `normalization`, equation 4.1's statistics of the SARs it stands
for (`kernel.Normalization`), which `PreparedMemory` then normalizes with: centroids
average away their members' spread, so their own statistics would be narrower.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from scoutsim.agent.geometry import MOVES
from scoutsim.agent.state import AgentState

if TYPE_CHECKING:
    from scoutsim.controllers.scout.kernel import Normalization

MOVE_CODES = {name: code for code, name in enumerate(MOVES)}
SCAN_BASE = 4
ELEMENT_COLUMNS = 16
"""Per element: indicator, hazard, percentKnownInSensorRange, immediatesKnown,
percentKnown ×4, averageValueDifferential ×4, immediateValueDifferential ×4."""
SAR_COLUMNS = 5
"""Per SAR: health, energy, action code, short-term reward, long-term reward."""


ARRAY_FIELDS = (
    "health",
    "energy",
    "present",
    "indicator",
    "hazard",
    "in_range",
    "immediates",
    "known",
    "average",
    "immediate",
    "action",
    "short",
    "long",
    "weight",
    "goal",
)
"""The per-SAR arrays of a `Memory`, SAR axis first."""


@dataclass
class Memory:
    elements: list[str]
    health: np.ndarray  # (M,)
    energy: np.ndarray  # (M,)
    present: np.ndarray  # (M, V) bool
    indicator: np.ndarray  # (M, V) bool
    hazard: np.ndarray  # (M, V) bool
    in_range: np.ndarray  # (M, V) percentKnownInSensorRange
    immediates: np.ndarray  # (M, V) immediatesKnown
    known: np.ndarray  # (M, V, 4) percentKnown
    average: np.ndarray  # (M, V, 4) averageValueDifferential, NaN unknown
    immediate: np.ndarray  # (M, V, 4) immediateValueDifferential, NaN unknown
    action: np.ndarray  # (M,) int
    short: np.ndarray  # (M,)
    long: np.ndarray  # (M,)
    weight: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (M,) SARs a row stands for
    goal: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # (M,) index in goals, -1
    goals: list[str] = field(default_factory=list)
    normalization: Normalization | None = None  # a clustered memory's: its SARs' statistics (equation 4.1)

    def __post_init__(self) -> None:
        m = self.health.shape[0]
        if self.weight.shape[0] != m:
            self.weight = np.ones(m)
        if self.goal.shape[0] != m:
            self.goal = np.full(m, -1, dtype=np.int64)

    @property
    def size(self) -> int:
        return int(self.health.shape[0])

    def __len__(self) -> int:
        return self.size

    @classmethod
    def empty(cls, elements: Sequence[str] = ()) -> Memory:
        return cls.from_rows(list(elements), np.zeros((0, SAR_COLUMNS + ELEMENT_COLUMNS * len(elements))))

    @classmethod
    def from_rows(cls, elements: list[str], rows: np.ndarray, goal: str | None = None) -> Memory:
        """A memory from a (M, 5 + 16 × len(elements)) matrix (the file layout) whose
        SARs all have exactly `elements` (and, if given, the goal `goal`)."""
        m, v = rows.shape[0], len(elements)
        return cls(
            elements=list(elements),
            health=rows[:, 0].copy(),
            energy=rows[:, 1].copy(),
            present=np.ones((m, v), dtype=bool),
            **element_fields(rows[:, SAR_COLUMNS:].reshape(m, v, ELEMENT_COLUMNS)),
            action=rows[:, 2].astype(np.int64),
            short=rows[:, 3].copy(),
            long=rows[:, 4].copy(),
            goal=np.full(m, 0 if goal else -1, dtype=np.int64),
            goals=[goal] if goal else [],
        )

    def with_goal(self, goal: str) -> Memory:
        """This memory with every SAR's goal set to `goal`."""
        return Memory(
            elements=list(self.elements),
            **{f: getattr(self, f) for f in ARRAY_FIELDS if f != "goal"},
            goal=np.zeros(self.size, dtype=np.int64),
            goals=[goal],
            normalization=self.normalization,
        )

    def rows_for(self, elements: list[str]) -> np.ndarray:
        """The file layout of this memory's SARs, all of which must have exactly `elements`."""
        block = element_block(self, [self.elements.index(e) for e in elements])
        head = np.column_stack([self.health, self.energy, self.action.astype(float), self.short, self.long])
        return np.concatenate([head, block.reshape(self.size, -1)], axis=1)

    @staticmethod
    def concatenate(parts: Sequence[Memory]) -> Memory:
        parts = [p for p in parts]
        if not parts:
            return Memory.empty()
        vocabulary: list[str] = []
        goals: list[str] = []
        for part in parts:
            vocabulary += [e for e in part.elements if e not in vocabulary]
            goals += [g for g in part.goals if g not in goals]
        widened = [_remap_goals(_remap(part, vocabulary), goals) for part in parts]
        arrays = {f: np.concatenate([getattr(p, f) for p in widened]) for f in ARRAY_FIELDS}
        return Memory(elements=vocabulary, goals=goals, normalization=None, **arrays)

    def subset(self, index: np.ndarray) -> Memory:
        return Memory(
            elements=list(self.elements),
            goals=list(self.goals),
            normalization=self.normalization,
            **{f: getattr(self, f)[index] for f in ARRAY_FIELDS},
        )

    def equals(self, other: Memory) -> bool:
        """Exact equality of the SARs (NaN equal to NaN; each SAR's goal by name);
        `normalization` is not compared."""
        if self.elements != other.elements or self.size != other.size:
            return False
        if self.goal_names() != other.goal_names():
            return False
        return all(
            np.array_equal(getattr(self, f), getattr(other, f), equal_nan=True) for f in ARRAY_FIELDS if f != "goal"
        )

    def goal_names(self) -> list[str | None]:
        """Each SAR's goal (None: not known)."""
        names: list[str | None] = [*self.goals, None]
        return [names[g] for g in self.goal.tolist()]


def element_block(memory: Memory, index: Sequence[int] | None = None) -> np.ndarray:
    """The (M, V, 16) element columns of the file layout (`ELEMENT_COLUMNS`): indicator,
    hazard, percentKnownInSensorRange, immediatesKnown, percentKnown ×4,
    averageValueDifferential ×4, immediateValueDifferential ×4, for the vocabulary
    elements `index` (default: all)."""
    columns = list(range(len(memory.elements))) if index is None else list(index)
    block = np.empty((memory.size, len(columns), ELEMENT_COLUMNS))
    block[:, :, 0] = memory.indicator[:, columns]
    block[:, :, 1] = memory.hazard[:, columns]
    block[:, :, 2] = memory.in_range[:, columns]
    block[:, :, 3] = memory.immediates[:, columns]
    block[:, :, 4:8] = memory.known[:, columns]
    block[:, :, 8:12] = memory.average[:, columns]
    block[:, :, 12:16] = memory.immediate[:, columns]
    return block


def element_fields(block: np.ndarray) -> dict[str, Any]:
    """The inverse of `element_block`: the Memory fields its columns hold."""
    return {
        "indicator": block[:, :, 0] != 0.0,
        "hazard": block[:, :, 1] != 0.0,
        "in_range": block[:, :, 2].copy(),
        "immediates": block[:, :, 3].copy(),
        "known": block[:, :, 4:8].copy(),
        "average": block[:, :, 8:12].copy(),
        "immediate": block[:, :, 12:16].copy(),
    }


def _remap_goals(part: Memory, goals: list[str]) -> Memory:
    """`part` with its goal indices over the goal vocabulary `goals`."""
    if part.goals == goals:
        return part
    where = np.array([goals.index(g) for g in part.goals] + [-1], dtype=np.int64)
    return Memory(
        elements=list(part.elements),
        goals=list(goals),
        **{f: getattr(part, f) for f in ARRAY_FIELDS if f != "goal"},
        goal=where[part.goal],
    )


def _remap(part: Memory, vocabulary: list[str]) -> Memory:
    """`part` with its element axis laid out over `vocabulary`; scan codes follow."""
    if part.elements == vocabulary:
        return part
    m, v = part.size, len(vocabulary)
    where = [vocabulary.index(e) for e in part.elements]

    def spread(array: np.ndarray, fill) -> np.ndarray:
        out = np.full((m, v) + array.shape[2:], fill, dtype=array.dtype)
        out[:, where] = array
        return out

    action = part.action.copy()
    scans = action >= SCAN_BASE
    if scans.any():
        action[scans] = SCAN_BASE + np.asarray(where, dtype=np.int64)[action[scans] - SCAN_BASE]
    return Memory(
        elements=list(vocabulary),
        health=part.health,
        energy=part.energy,
        present=spread(part.present, False),
        indicator=spread(part.indicator, False),
        hazard=spread(part.hazard, False),
        in_range=spread(part.in_range, 0.0),
        immediates=spread(part.immediates, 0.0),
        known=spread(part.known, 0.0),
        average=spread(part.average, np.nan),
        immediate=spread(part.immediate, np.nan),
        action=action,
        short=part.short,
        long=part.long,
        weight=part.weight,
        goal=part.goal,
        goals=list(part.goals),
    )


def action_code(action: str, sensor_elements: dict[str, str], elements: list[str]) -> int:
    """The memory code of `action`; a scan's element must be in `elements`."""
    code = MOVE_CODES.get(action)
    if code is not None:
        return code
    sensor = action.partition(":")[2]
    return SCAN_BASE + elements.index(sensor_elements[sensor])


def encode_sars(sars: Sequence, sensor_names: Sequence[str]) -> Memory:
    """SARs of one operation (all states from one agent) as a Memory."""
    if not sars:
        return Memory.empty()
    first: AgentState = sars[0].state
    elements = list(first.element_types)
    sensor_elements = dict(zip(sensor_names, elements))
    m, v = len(sars), len(elements)
    rows = np.empty((m, SAR_COLUMNS + ELEMENT_COLUMNS * v))
    for i, sar in enumerate(sars):
        state: AgentState = sar.state
        rows[i, 0] = state.health
        rows[i, 1] = state.energy
        rows[i, 2] = action_code(sar.action, sensor_elements, elements)
        rows[i, 3] = sar.short_term_reward
        rows[i, 4] = sar.long_term_reward
        block = rows[i, SAR_COLUMNS:].reshape(v, ELEMENT_COLUMNS)
        block[:, 0] = state.indicator
        block[:, 1] = state.hazard
        block[:, 2] = state.percent_known_in_range
        block[:, 3] = state.immediates_known
        block[:, 4:8] = state.percent_known
        block[:, 8:12] = state.average_differential
        block[:, 12:16] = state.immediate_differential
    return Memory.from_rows(elements, rows)


def select_for_memory(sars: Sequence, keep_last: int = 20, sample_fraction: float = 0.05) -> list:
    """Thesis 4.2.1: the last `keep_last` SARs, plus floor(fraction × rest) of the
    others sampled uniformly from index 0 (5 % of 100 keeps 0, 20, 40, 60, 80)."""
    sars = list(sars)
    if keep_last >= len(sars):
        return sars
    cut = len(sars) - keep_last
    count = int(sample_fraction * cut + 1e-9)
    sampled = [sars[(i * cut) // count] for i in range(count)] if count else []
    return sampled + sars[cut:]
