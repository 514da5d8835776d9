"""Layer operations on (height, width) float arrays: smoothing and neighbourhoods."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def disc_offsets(radius: float, include_centre: bool) -> tuple[tuple[int, int], ...]:
    """Integer (dr, dc) offsets with Euclidean length <= radius."""
    reach = int(np.floor(radius))
    offsets = []
    for dr in range(-reach, reach + 1):
        for dc in range(-reach, reach + 1):
            if dr == 0 and dc == 0 and not include_centre:
                continue
            if dr * dr + dc * dc <= radius * radius + 1e-9:
                offsets.append((dr, dc))
    return tuple(offsets)


def smooth(layer: np.ndarray, radius: float, weight: float) -> np.ndarray:
    """One synchronous smoothing pass (SPEC "Smoothing").

    A cell's new value is (weight * its value + sum of the values at distance
    0 < d <= radius) / (weight + number of those cells inside the grid).
    """
    height, width = layer.shape
    reach = int(np.floor(radius))
    if reach == 0:
        return layer.copy()
    padded = np.zeros((height + 2 * reach, width + 2 * reach))
    padded[reach : reach + height, reach : reach + width] = layer
    inside = np.zeros_like(padded)
    inside[reach : reach + height, reach : reach + width] = 1.0
    total = weight * layer
    count = np.full(layer.shape, float(weight))
    for dr, dc in disc_offsets(radius, False):
        rows = slice(reach + dr, reach + dr + height)
        cols = slice(reach + dc, reach + dc + width)
        total = total + padded[rows, cols]
        count = count + inside[rows, cols]
    return total / count


def neighbours8(mask: np.ndarray) -> np.ndarray:
    """Cells that touch `mask` by side or corner, excluding `mask` itself."""
    grown = mask.copy()
    grown[1:, :] |= mask[:-1, :]
    grown[:-1, :] |= mask[1:, :]
    grown[:, 1:] |= mask[:, :-1]
    grown[:, :-1] |= mask[:, 1:]
    grown[1:, 1:] |= mask[:-1, :-1]
    grown[1:, :-1] |= mask[:-1, 1:]
    grown[:-1, 1:] |= mask[1:, :-1]
    grown[:-1, :-1] |= mask[1:, 1:]
    return grown & ~mask


def edge_depth(mask: np.ndarray) -> np.ndarray:
    """For each cell of `mask`, its Chebyshev distance (in cells) to the nearest cell
    outside `mask` within the grid: 1 on the feature's rim, 2 one ring in, and so on.
    Cells of a feature that fills the grid get +inf. Zero outside `mask`."""
    depth = np.zeros(mask.shape)
    if not mask.any():
        return depth
    if mask.all():
        depth[:] = np.inf
        return depth
    remaining = mask.copy()
    ring = 1
    while remaining.any():
        outside = ~remaining
        # the grid border counts as feature, not as outside
        padded = np.pad(outside, 1, constant_values=False)
        touches = np.zeros_like(remaining)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr or dc:
                    touches |= padded[1 + dr : 1 + dr + mask.shape[0], 1 + dc : 1 + dc + mask.shape[1]]
        rim = remaining & touches
        depth[rim] = ring
        remaining &= ~rim
        ring += 1
    return depth
