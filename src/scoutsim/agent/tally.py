"""Known-cell counts and value sums of the agent's four quadrant cones, kept in time
proportional to a scan's disc and independent of the world's size.

SPEC's cones are 45-degree wedges with shared edges. In rotated coordinates
u = row + col and v = col − row + (height − 1), the wedges of an agent at
(U, V) are quadrants (the agent's own cell lies in all four and is taken out when
the state is read):

    north: u ≤ U and v ≥ V      south: u ≥ U and v ≤ V
    west:  u ≤ U and v ≤ V      east:  u ≥ U and v ≥ V

Cells only ever become known, so each element keeps, per anti-diagonal (a line of
constant u) and per diagonal (constant v), a Fenwick tree of known counts and of
known values, indexed by row and packed into one array of `cells` entries per
orientation. The four quadrant totals at the agent's (U, V) are running sums:

- a scan adds each newly known cell to the trees (O(log) each) and to the totals of
  the quadrants it lies in;
- a move changes U by ±1 and V by ±1, and each unit change moves every quadrant's
  boundary by one line, whose part inside the quadrant is a ray: one Fenwick query.

The running value sums use Neumaier's compensated summation, so adding and later
taking away the same rays leaves no drift over long operations. Counts are exact.
"""

from __future__ import annotations

import weakref

import numba
import numpy as np

_COUNT_U, _SUM_U, _COUNT_V, _SUM_V = 0, 1, 2, 3


@numba.njit(cache=True, inline="always")
def _fenwick_add(tree: np.ndarray, offset: int, length: int, position: int, value: float) -> None:
    p = position + 1
    while p <= length:
        tree[offset + p - 1] += value
        p += p & -p


@numba.njit(cache=True, inline="always")
def _fenwick_prefix(tree: np.ndarray, offset: int, length: int, position: int) -> float:
    """Sum of positions 0..position of one line's tree (clipped to the line)."""
    if position >= length:
        position = length - 1
    total = 0.0
    p = position + 1
    while p > 0:
        total += tree[offset + p - 1]
        p -= p & -p
    return total


@numba.njit(cache=True)
def _ray(tree, offset, low, length, lines, line, split, upper, count_row, sum_row, out):
    """Count and sum of the cells of line `line` whose row is ≤ split (upper) or
    > split (not upper) into out[0], out[1]."""
    out[0] = 0.0
    out[1] = 0.0
    if line < 0 or line >= lines:
        return
    off, lo, n = offset[line], low[line], length[line]
    cut = split - lo
    if upper:
        if cut < 0:
            return
        out[0] = _fenwick_prefix(tree[count_row], off, n, cut)
        out[1] = _fenwick_prefix(tree[sum_row], off, n, cut)
    else:
        if cut >= n - 1:
            return
        out[0] = _fenwick_prefix(tree[count_row], off, n, n - 1)
        out[1] = _fenwick_prefix(tree[sum_row], off, n, n - 1)
        if cut >= 0:
            out[0] -= _fenwick_prefix(tree[count_row], off, n, cut)
            out[1] -= _fenwick_prefix(tree[sum_row], off, n, cut)


@numba.njit(cache=True, inline="always")
def _accumulate(totals, compensation, e, q, count, value, sign):
    totals[e, q, 0] += sign * count
    x = sign * value
    s = totals[e, q, 1]
    t = s + x
    if abs(s) >= abs(x):
        compensation[e, q] += (s - t) + x
    else:
        compensation[e, q] += (x - t) + s
    totals[e, q, 1] = t


@numba.njit(cache=True)
def _add_cells(trees, totals, compensation, e, cells, values, width, height, layout, U, V):
    u_off, u_low, u_len, v_off, v_low, v_len = layout
    tree = trees[e]
    for k in range(cells.size):
        index = cells[k]
        i = index // width
        j = index - i * width
        x = values[k]
        a = i + j
        b = j - i + height - 1
        _fenwick_add(tree[_COUNT_U], u_off[a], u_len[a], i - u_low[a], 1.0)
        _fenwick_add(tree[_SUM_U], u_off[a], u_len[a], i - u_low[a], x)
        _fenwick_add(tree[_COUNT_V], v_off[b], v_len[b], i - v_low[b], 1.0)
        _fenwick_add(tree[_SUM_V], v_off[b], v_len[b], i - v_low[b], x)
        if a <= U and b >= V:
            _accumulate(totals, compensation, e, 0, 1.0, x, 1.0)
        if a >= U and b <= V:
            _accumulate(totals, compensation, e, 1, 1.0, x, 1.0)
        if a <= U and b <= V:
            _accumulate(totals, compensation, e, 2, 1.0, x, 1.0)
        if a >= U and b >= V:
            _accumulate(totals, compensation, e, 3, 1.0, x, 1.0)


@numba.njit(cache=True)
def _shift(trees, totals, compensation, height, layout, U, V, target_u, target_v):
    """Move the quadrant totals of every element from (U, V) to (target_u, target_v)."""
    u_off, u_low, u_len, v_off, v_low, v_len = layout
    lines = u_off.size
    ray = np.zeros(2)
    elements = trees.shape[0]
    while target_u != U:
        step = 1 if target_u > U else -1
        new = U + step
        for e in range(elements):
            tree = trees[e]
            # line u = a: row i has v = a − 2i + height − 1, so v ≥ V ⟺ i ≤ (a + height − 1 − V) // 2
            for a, quadrant_pairs in ((new if step > 0 else U, 0), (U if step > 0 else new, 1)):
                split = (a + height - 1 - V) // 2
                # rows ≤ split: v ≥ V (north, east); rows > split: v < V, plus v = V exactly at split
                for upper in (True, False):
                    cut = split if upper else split - (1 if (a + height - 1 - V) % 2 == 0 else 0)
                    _ray(tree, u_off, u_low, u_len, lines, a, cut, upper, _COUNT_U, _SUM_U, ray)
                    if quadrant_pairs == 0:  # the line joins the u ≤ side (step > 0) or leaves it
                        q = 0 if upper else 2
                        sign = 1.0 if step > 0 else -1.0
                    else:  # the line leaves the u ≥ side (step > 0) or joins it
                        q = 3 if upper else 1
                        sign = -1.0 if step > 0 else 1.0
                    _accumulate(totals, compensation, e, q, ray[0], ray[1], sign)
        U = new
    while target_v != V:
        step = 1 if target_v > V else -1
        new = V + step
        for e in range(elements):
            tree = trees[e]
            for b, quadrant_pairs in ((V if step > 0 else new, 0), (new if step > 0 else V, 1)):
                d = b - (height - 1)
                # line v = b: row i has u = 2i + d, so u ≤ U ⟺ i ≤ (U − d) // 2
                split = (U - d) // 2
                for upper in (True, False):
                    cut = split if upper else split - (1 if (U - d) % 2 == 0 else 0)
                    _ray(tree, v_off, v_low, v_len, lines, b, cut, upper, _COUNT_V, _SUM_V, ray)
                    if quadrant_pairs == 0:  # the line leaves the v ≥ side (step > 0) or joins it
                        q = 0 if upper else 3
                        sign = -1.0 if step > 0 else 1.0
                    else:  # the line joins the v ≤ side (step > 0) or leaves it
                        q = 2 if upper else 1
                        sign = 1.0 if step > 0 else -1.0
                    _accumulate(totals, compensation, e, q, ray[0], ray[1], sign)
        V = new


@numba.njit(cache=True)
def _clear_cells(trees, e, cells, width, height, layout):
    """Zero every tree entry the cells' additions touched (an exact reset)."""
    u_off, u_low, u_len, v_off, v_low, v_len = layout
    tree = trees[e]
    for k in range(cells.size):
        i = cells[k] // width
        j = cells[k] - i * width
        a = i + j
        b = j - i + height - 1
        p = i - u_low[a] + 1
        while p <= u_len[a]:
            tree[_COUNT_U, u_off[a] + p - 1] = 0.0
            tree[_SUM_U, u_off[a] + p - 1] = 0.0
            p += p & -p
        p = i - v_low[b] + 1
        while p <= v_len[b]:
            tree[_COUNT_V, v_off[b] + p - 1] = 0.0
            tree[_SUM_V, v_off[b] + p - 1] = 0.0
            p += p & -p


def _lines(height: int, width: int) -> tuple[np.ndarray, ...]:
    """(offset, lowest row, length) of each anti-diagonal u = a, then of each
    diagonal v = b, packed row by row into `cells` entries per orientation."""
    lines = np.arange(height + width - 1)
    u_low = np.maximum(0, lines - (width - 1))
    u_len = np.minimum(height - 1, lines) - u_low + 1
    d = lines - (height - 1)
    v_low = np.maximum(0, -d)
    v_len = np.minimum(height - 1, width - 1 - d) - v_low + 1
    offsets = [np.concatenate(([0], np.cumsum(length)[:-1])) for length in (u_len, v_len)]
    return tuple(np.ascontiguousarray(x, dtype=np.int64) for x in (offsets[0], u_low, u_len, offsets[1], v_low, v_len))


POOLED_BUFFERS = 4
"""Cleared buffers (trees and known-cell flags) kept per grid shape for the next
tally, so a new operation on a big world zeroes nothing proportional to its area."""
_POOL: dict[tuple[int, int, int], list[tuple[np.ndarray, np.ndarray]]] = {}


def _release(key: tuple[int, int, int], buffers: tuple[np.ndarray, np.ndarray], added: list, layout) -> None:
    """Clear what a tally touched and keep its buffers for the next one."""
    trees, known = buffers
    _clear(trees, known, added, key[1], key[0], layout)
    free = _POOL.setdefault(key, [])
    if len(free) < POOLED_BUFFERS:
        free.append(buffers)


def _clear(trees: np.ndarray, known: np.ndarray, added: list, width: int, height: int, layout) -> None:
    for element, cells in added:
        _clear_cells(trees, element, cells, width, height, layout)
        known[element, cells] = False
    added.clear()


class ConeTally:
    """The quadrant totals (known count and known-value sum per element and
    quadrant, the agent's own cell included) at the agent's position, and which
    cells are known (`known`, (elements, cells + 1), the last column off the grid)."""

    def __init__(self, height: int, width: int, elements: int) -> None:
        self.height, self.width, self.elements = height, width, elements
        self.layout = _lines(height, width)
        key = (height, width, elements)
        free = _POOL.get(key)
        if free:
            self.trees, self.known = free.pop()
        else:
            self.trees = np.zeros((elements, 4, height * width))
            self.known = np.zeros((elements, height * width + 1), dtype=bool)
        self.totals = np.zeros((elements, 4, 2))
        self.compensation = np.zeros((elements, 4))
        self._added: list[tuple[int, np.ndarray]] = []
        self.u = self.v = 0
        weakref.finalize(self, _release, key, (self.trees, self.known), self._added, self.layout)

    def reset(self, position: int) -> None:
        """Forget every known cell; put the agent at `position`."""
        _clear(self.trees, self.known, self._added, self.width, self.height, self.layout)
        self.totals[:] = 0.0
        self.compensation[:] = 0.0
        self.u, self.v = self._rotated(position)

    def _rotated(self, position: int) -> tuple[int, int]:
        row, col = divmod(position, self.width)
        return row + col, col - row + self.height - 1

    def add(self, element: int, cells: np.ndarray, values: np.ndarray) -> None:
        """Cells of `element` that have just become known, with their values."""
        if cells.size:
            cells = np.ascontiguousarray(cells, dtype=np.int64)
            self._added.append((element, cells))
            self.known[element, cells] = True
            _add_cells(
                self.trees,
                self.totals,
                self.compensation,
                element,
                cells,
                np.ascontiguousarray(values, dtype=np.float64),
                self.width,
                self.height,
                self.layout,
                self.u,
                self.v,
            )

    def move(self, position: int) -> None:
        """Move the totals to the agent's new position (cost ∝ the distance)."""
        u, v = self._rotated(position)
        if (u, v) != (self.u, self.v):
            _shift(self.trees, self.totals, self.compensation, self.height, self.layout, self.u, self.v, u, v)
            self.u, self.v = u, v

    def quadrants(self) -> tuple[np.ndarray, np.ndarray]:
        """(counts, sums), each (elements, 4) in QUADRANTS order, own cell included."""
        return self.totals[:, :, 0].copy(), self.totals[:, :, 1] + self.compensation


@numba.njit(cache=True, inline="always")
def _capped(depth: int, cap: int) -> int:
    """sum over t = 1..depth of min(t, cap)."""
    if depth <= cap:
        return depth * (depth + 1) // 2
    return cap * (cap + 1) // 2 + (depth - cap) * cap


@numba.njit(cache=True, inline="always")
def _wedge(depth: int, left: int, right: int) -> int:
    """Cells of a cone `depth` rows deep with `left` and `right` cells of room beside it."""
    return depth + _capped(depth, left) + _capped(depth, right)


@numba.njit(cache=True)
def _read_state(known_cells, truth, totals, compensation, row, col, height, width, neighbours, offsets, starts, out):
    """The state's arrays at (row, col) into `out` = (in_range, known, average,
    immediate, neighbour values): every statistic from the running totals, the
    agent's own cell taken out of the cones, each disc read cell by cell. Known
    fractions are count / size, correctly rounded (a whole disc reads exactly 1)."""
    in_range, known, average, immediate, values = out
    position = row * width + col
    sizes = (
        _wedge(row, col, width - 1 - col),
        _wedge(height - 1 - row, col, width - 1 - col),
        _wedge(col, row, height - 1 - row),
        _wedge(width - 1 - col, row, height - 1 - row),
    )
    for e in range(truth.shape[0]):
        here_known = known_cells[e, position]
        here = truth[e, position] if here_known else np.nan
        for q in range(4):
            count = totals[e, q, 0]
            total = totals[e, q, 1] + compensation[e, q]
            if here_known:
                count -= 1.0
                total -= here
            n = int(count)
            known[e, q] = n / sizes[q] if sizes[q] > 0 else 1.0  # an empty cone reads as known
            average[e, q] = total * (1.0 / n) - here if n > 0 else np.nan
            cell = neighbours[q]
            values[e, q] = truth[e, cell] if known_cells[e, cell] else np.nan
            immediate[e, q] = values[e, q] - here
        seen = 0
        inside = 0
        for k in range(starts[e], starts[e + 1]):
            r = row + offsets[0, k]
            c = col + offsets[1, k]
            if 0 <= r < height and 0 <= c < width:
                inside += 1
                if known_cells[e, r * width + c]:
                    seen += 1
        in_range[e] = seen / inside


def read_state(
    tally: ConeTally, known: np.ndarray, truth: np.ndarray, row: int, col: int, neighbours: np.ndarray, discs
) -> tuple:
    """(in_range, percent_known, average, immediate, neighbour values) at (row, col)
    from the known cells (elements, cells + 1) and the true values; `discs`: the
    geometry's `disc_offsets()`."""
    n = truth.shape[0]
    out = (np.empty(n), np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4)))
    offsets, starts = discs
    _read_state(
        known,
        truth,
        tally.totals,
        tally.compensation,
        row,
        col,
        tally.height,
        tally.width,
        neighbours,
        offsets,
        starts,
        out,
    )
    return out


def cone_sizes(height: int, width: int, row: int, col: int) -> tuple[int, int, int, int]:
    """Cells of the grid in each quadrant cone of (row, col), its own cell excluded
    (north, south, west, east): O(1)."""
    return (
        _wedge(row, col, width - 1 - col),
        _wedge(height - 1 - row, col, width - 1 - col),
        _wedge(col, row, height - 1 - row),
        _wedge(width - 1 - col, row, height - 1 - row),
    )
