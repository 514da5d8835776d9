"""The compiled world-builder primitives equal the plain numpy/Python reading they
replaced (tests/legacy_builder.py), bit for bit, on random inputs and on whole
worlds of every built-in template and of random templates, under both rule sets."""

from __future__ import annotations

import numpy as np
import pytest

from scoutsim.rules import Rules
from scoutsim.world import build_world, kernels, load_builtin_template, modifications, seeds
from scoutsim.world.layers import disc_offsets, edge_depth, smooth
from scoutsim.world.random_template import random_template
from tests import legacy_builder as legacy


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint8), b.view(np.uint8))


def test_the_compiled_walk_joins_the_same_cells_in_the_same_order_and_draws_the_same_numbers():
    rng = np.random.default_rng(3)
    for _ in range(150):
        height, width = (int(x) for x in rng.integers(1, 30, size=2))
        free = rng.random((height, width)) < rng.random()
        target, seed = int(rng.integers(1, height * width + 2)), int(rng.integers(1 << 30))
        mine, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        assert np.array_equal(kernels.grow_feature(free, target, mine), legacy.grow_feature(free, target, theirs))
        assert mine.random() == theirs.random()  # the generator advanced by the same draws


def test_a_walk_stops_at_its_target_or_where_it_cannot_grow():
    free = np.zeros((6, 6), dtype=bool)
    free[1:3, 1:4] = True  # six free cells in one blob
    cells = kernels.grow_feature(free, 100, np.random.default_rng(1))
    assert sorted(cells.tolist()) == sorted(np.flatnonzero(free).tolist())
    assert kernels.grow_feature(free, 4, np.random.default_rng(1)).size == 4
    assert kernels.grow_feature(np.zeros((3, 3), dtype=bool), 5, np.random.default_rng(1)).size == 0


def test_rim_distance_and_smoothing_equal_the_numpy_reading():
    rng = np.random.default_rng(4)
    for _ in range(100):
        height, width = (int(x) for x in rng.integers(1, 30, size=2))
        mask = rng.random((height, width)) < rng.random()
        assert _same_bits(edge_depth(mask), legacy.edge_depth(mask))
        layer = rng.normal(size=(height, width)) * 10
        for radius, weight in ((1, 3), (3, 3), (2.5, 0.0), (0.5, 1)):
            assert _same_bits(smooth(layer, radius, weight), legacy.smooth(layer, radius, weight))
    assert np.isinf(edge_depth(np.ones((4, 5), dtype=bool))).all()
    ring = np.ones((5, 5), dtype=bool)
    ring[2, 2] = False
    assert edge_depth(ring)[2, 2] == 0 and edge_depth(ring)[0, 0] == 2 and edge_depth(ring)[1, 1] == 1


def _legacy_world(monkeypatch, template, seed, rules):
    with monkeypatch.context() as patch:
        patch.setattr(modifications, "grow_feature", legacy.grow_feature)
        patch.setattr(modifications, "edge_depth", legacy.edge_depth)
        patch.setattr(seeds, "smooth", legacy.smooth)
        patch.setattr(modifications.WaterStreamModification, "_lay_channel", legacy.lay_channel)
        return build_world(template, seed, rules)


TEMPLATES = [load_builtin_template(name) for name in ("EASY", "MEDIUM", "HARD")] + [
    random_template(f"random-{h}x{w}", h, w, seed=s) for h, w, s in ((40, 40, 1), (64, 64, 2), (100, 37, 3))
]


@pytest.mark.parametrize("rules", ["thesis", "scout-2018"])
@pytest.mark.parametrize("template", TEMPLATES, ids=lambda t: t.name)
def test_whole_worlds_are_bit_for_bit_those_of_the_numpy_builder(monkeypatch, template, rules):
    rule_set = Rules.coerce(rules)
    streams = any(m.kind == "Water Stream Modification" for m in template.terrain_modifications)
    for seed in range(3):
        world = build_world(template, seed, rule_set)
        reference = _legacy_world(monkeypatch, template, seed, rule_set)
        assert world.layers.keys() == reference.layers.keys()
        for name, values in world.layers.items():
            assert _same_bits(values, reference.layers[name]), (template.name, seed, name)
        assert [a.cells for a in world.anomalies] == [a.cells for a in reference.anomalies]
    if template.name == "HARD":
        assert streams  # the stream's laying is compared too


def test_the_smoothing_offsets_are_the_specs_disc():
    assert len(disc_offsets(3, False)) == 28 and (0, 0) not in disc_offsets(3, False)
