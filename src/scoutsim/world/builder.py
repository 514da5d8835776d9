"""The environment builder (thesis 3.5): template + seed -> World, deterministically.

Order (thesis 3.5): seed every element layer in template order, apply the terrain
modifications in order (never overlapping), place each anomaly on hazard-free cells,
apply its effects, clip every layer to its element's bounds.
"""

from __future__ import annotations

import numpy as np

from scoutsim.errors import TemplateError
from scoutsim.rules import THESIS_RULES, Rules
from scoutsim.world.anomalies import place_cells
from scoutsim.world.elements import ELEMENTS
from scoutsim.world.template import TemplateBase
from scoutsim.world.world import Anomaly, World


def build_world(template: TemplateBase, seed: int, rules: Rules | None = None) -> World:
    """The world of `template` and `seed` under `rules` (default: the thesis's); the
    world switches W1–W6 act here and in the components they change."""
    rules = rules or THESIS_RULES
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise TemplateError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    height, width, scale = template.height, template.width, float(template.scale)
    layers = {
        element: template.seed_for(element).build_layer(height, width, scale, rng).astype(float, copy=False)
        for element in template.elements
    }
    modified = np.zeros((height, width), dtype=bool)
    for modification in template.terrain_modifications:
        modification.modify_under(layers, modified, scale, rng, rules)
    placed: list[Anomaly] = []
    for spec in template.anomalies:
        free = _placeable(layers, modified, rules)
        for anomaly in placed:
            for cell in anomaly.cells:
                free[cell] = False
        cells = place_cells(free, spec.cell_count(scale), rng)
        if not cells:
            raise TemplateError(f"no hazard-free cell left to place anomaly {spec.kind!r}")
        spec.apply_effects_under(layers, cells, scale, rules)
        placed.append(Anomaly(spec.kind, tuple(cells), spec.parameters()))
    for element, values in layers.items():
        bounds = ELEMENTS[element]
        np.clip(values, bounds.lower_bound, bounds.upper_bound, out=values)
    return World(
        name=template.name,
        height=height,
        width=width,
        scale=scale,
        layers=layers,
        anomalies=placed,
        template=template.name,
        seed=int(seed),
        rules=rules,
    )


def _placeable(layers: dict[str, np.ndarray], modified: np.ndarray, rules: Rules) -> np.ndarray:
    """Where an anomaly may go: hazard-free cells (off every modification and out of
    water), or, under W1 (human anywhere), any cell of the grid."""
    if rules.on("W1"):
        return np.ones(modified.shape, dtype=bool)
    free = ~modified
    if "Water Depth" in layers:
        free &= layers["Water Depth"] <= 0.0
    return free
