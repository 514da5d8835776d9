"""Masks that depend only on grid size, position and radius, built once and cached.

Cells are flattened row-major (index = row * width + col); index `cells` (one past
the last cell) is a sentinel that stands for "off the grid", so neighbour lookups
need no bounds checks.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

QUADRANTS = ("north", "south", "west", "east")
MOVES = QUADRANTS
"""A move and the quadrant of the same name always refer to the same side (SPEC)."""
STEP = {"north": (-1, 0), "south": (1, 0), "west": (0, -1), "east": (0, 1)}
PROJECTION_CACHE_BYTES = 32 * 2**20
"""Per-geometry budget for cached projection matrices; past it the cache restarts."""


def disc_radius_cells(range_ft: float, scale: float) -> float:
    """SPEC: sensors cover the disc of radius max(range / scale, 1) cells."""
    return max(range_ft / scale, 1.0)


class GridGeometry:
    """Per-position masks for one grid size and one list of sensor radii (in the
    agent's sensor order)."""

    def __init__(self, height: int, width: int, radii: tuple[float, ...]) -> None:
        self.height = height
        self.width = width
        self.cells = height * width
        self.radii = radii
        self.elements = len(radii)
        rows, cols = np.divmod(np.arange(self.cells), width)
        self._rows = rows
        self._cols = cols
        self.neighbours = self._neighbour_table()
        self._projections: dict[int, np.ndarray] = {}
        self._discs: dict[int, list[np.ndarray]] = {}
        self._lookups: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        reciprocal = np.full(self.cells + 1, np.nan)
        reciprocal[1:] = 1.0 / np.arange(1, self.cells + 1)
        self.reciprocal = reciprocal
        """reciprocal[k] = 1/k, and NaN for k = 0: a mean over no known cell is unknown."""

    def _neighbour_table(self) -> np.ndarray:
        table = np.full((self.cells, 4), self.cells, dtype=np.intp)
        for q, name in enumerate(QUADRANTS):
            dr, dc = STEP[name]
            r, c = self._rows + dr, self._cols + dc
            inside = (r >= 0) & (r < self.height) & (c >= 0) & (c < self.width)
            table[inside, q] = (r * self.width + c)[inside]
        return table

    def quadrant_masks(self, index: int) -> np.ndarray:
        """(4, cells) booleans: SPEC's 45-degree cones, edges shared, own cell in none."""
        r, c = divmod(index, self.width)
        dr = self._rows - r
        dc = self._cols - c
        return np.stack(
            [
                (dr < 0) & (np.abs(dc) <= -dr),
                (dr > 0) & (np.abs(dc) <= dr),
                (dc < 0) & (np.abs(dr) <= -dc),
                (dc > 0) & (np.abs(dr) <= dc),
            ]
        )

    def disc_mask(self, index: int, radius: float) -> np.ndarray:
        r, c = divmod(index, self.width)
        d2 = (self._rows - r) ** 2 + (self._cols - c) ** 2
        return d2 <= radius * radius + 1e-9

    def projection(self, index: int) -> np.ndarray:
        """(cells + 1, 8 + elements) matrix for the agent at `index`.

        Columns 0-3: the quadrant masks (a product with the known-cell indicator gives
        known counts, with the known values gives sums); columns 4-7: the masks
        divided by the quadrant's size (giving percentKnown directly; an empty cone
        reads the constant 1 kept in the sentinel row); then, per element, its
        sensor's disc divided by the disc's size (giving percentKnownInSensorRange).
        """
        cached = self._projections.get(index)
        if cached is None:
            columns = 8 + self.elements
            if (len(self._projections) + 1) * (self.cells + 1) * columns * 8 > PROJECTION_CACHE_BYTES:
                self._projections.clear()
            cached = np.zeros((self.cells + 1, columns))
            masks = self.quadrant_masks(index).T.astype(float)
            sizes = masks.sum(axis=0)
            cached[:-1, :4] = masks
            cached[:-1, 4:8] = masks / np.maximum(sizes, 1.0)
            cached[-1, 4:8] = sizes == 0
            for e, radius in enumerate(self.radii):
                disc = self.disc_mask(index, radius)
                cached[:-1, 8 + e] = disc / disc.sum()
            self._projections[index] = cached
        return cached

    def lookups(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Flat indices, in an (elements, cells + 1) array, of each element's value at
        `index` (shape (elements, 1)) and at its four neighbours (elements, 4)."""
        cached = self._lookups.get(index)
        if cached is None:
            base = np.arange(self.elements)[:, None] * (self.cells + 1)
            cached = (base + index, base + self.neighbours[index][None, :])
            self._lookups[index] = cached
        return cached

    def disc_indices(self, index: int, element: int) -> np.ndarray:
        """Cells (flat) in element `element`'s sensor disc around `index`."""
        cached = self._discs.get(index)
        if cached is None:
            cached = [np.flatnonzero(self.disc_mask(index, radius)) for radius in self.radii]
            self._discs[index] = cached
        return cached[element]


@lru_cache(maxsize=8)
def grid_geometry(height: int, width: int, radii: tuple[float, ...]) -> GridGeometry:
    return GridGeometry(height, width, radii)
