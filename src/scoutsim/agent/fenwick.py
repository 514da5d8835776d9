"""The compiled side of `scoutsim.agent.tally`: Fenwick trees per line, the running
quadrant totals, a scan's additions, a move's shift and the state's read-out (the
layout and the algorithm are described there)."""

from __future__ import annotations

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
    u_off, u_low, u_len, v_off, v_low, v_len = layout[0], layout[1], layout[2], layout[3], layout[4], layout[5]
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
    u_off, u_low, u_len, v_off, v_low, v_len = layout[0], layout[1], layout[2], layout[3], layout[4], layout[5]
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
def _clear_cells(trees, known, elements, cells, width, height, layout):
    """Zero every tree entry the cells' additions touched and forget the cells (an
    exact reset); `elements[k]` is the element of `cells[k]`."""
    u_off, u_low, u_len, v_off, v_low, v_len = layout[0], layout[1], layout[2], layout[3], layout[4], layout[5]
    for k in range(cells.size):
        tree = trees[elements[k]]
        known[elements[k], cells[k]] = False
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


@numba.njit(cache=True)
def _scan(trees, totals, compensation, known, truth, e, row, col, height, width, offsets, starts, layout, uv):
    """Mark element e's disc around (row, col) known; add its newly known cells
    (ascending) to the trees and totals. Returns (those cells, cells of the disc)."""
    begin, end = starts[e], starts[e + 1]
    fresh = np.empty(end - begin, dtype=np.int64)
    newly = 0
    scanned = 0
    for k in range(begin, end):
        r = row + offsets[0, k]
        c = col + offsets[1, k]
        if 0 <= r < height and 0 <= c < width:
            scanned += 1
            index = r * width + c
            if not known[e, index]:
                known[e, index] = True
                fresh[newly] = index
                newly += 1
    cells = fresh[:newly].copy()
    values = np.empty(newly)
    for k in range(newly):
        values[k] = truth[e, cells[k]]
    _add_cells(trees, totals, compensation, e, cells, values, width, height, layout, uv[0], uv[1])
    return cells, scanned


@numba.njit(cache=True)
def _state(
    trees, totals, compensation, layout, uv, known, truth, row, col, height, width, offsets, starts, ranges, quads
):
    """Move the totals to (row, col), then read the state into `ranges` (n,) and
    `quads` (4, n, 4): percent known, average, immediate, neighbour values."""
    target_u = row + col
    target_v = col - row + height - 1
    if target_u != uv[0] or target_v != uv[1]:
        _shift(trees, totals, compensation, height, layout, uv[0], uv[1], target_u, target_v)
        uv[0] = target_u
        uv[1] = target_v
    cells = height * width
    here = row * width + col
    neighbours = np.empty(4, dtype=np.int64)
    neighbours[0] = here - width if row > 0 else cells
    neighbours[1] = here + width if row < height - 1 else cells
    neighbours[2] = here - 1 if col > 0 else cells
    neighbours[3] = here + 1 if col < width - 1 else cells
    parts = (ranges, quads[0], quads[1], quads[2], quads[3])
    _read_state(known, truth, totals, compensation, row, col, height, width, neighbours, offsets, starts, parts)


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
