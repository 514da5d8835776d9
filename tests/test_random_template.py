"""Random templates (the web UI's Random environment)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from scoutsim.world import build_world
from scoutsim.world.random_template import MAX_TOTAL_COVERAGE, MIN_CELLS_FOR_FEATURES, random_template


def test_same_seed_same_template_and_other_seeds_differ():
    first = random_template("R", 32, 24, 5).to_json_dict()
    assert first == random_template("R", 32, 24, 5).to_json_dict()
    others = [random_template("R", 32, 24, s).to_json_dict() for s in range(6, 12)]
    assert all(other != first for other in others)


def test_name_and_size_are_the_ones_asked_for():
    template = random_template("Ridge-1", 40, 17, 2)
    assert (template.name, template.height, template.width) == ("Ridge-1", 40, 17)
    assert [a.kind for a in template.anomalies] == ["Human"]
    assert set(template.elements) == {"Elevation", "Water Depth", "Temperature", "Decibel"}


@settings(max_examples=60, deadline=None)
@given(height=st.integers(1, 64), width=st.integers(1, 64), seed=st.integers(0, 2**32))
def test_every_random_template_builds_and_keeps_coverage_under_the_cap(height, width, seed):
    template = random_template("R", height, width, seed)
    assert sum(getattr(m, "coverage", 0.0) for m in template.terrain_modifications) <= MAX_TOTAL_COVERAGE
    if height * width < MIN_CELLS_FOR_FEATURES:
        assert template.terrain_modifications == []
    world = build_world(template, seed)
    assert world.anomaly_mask("Human").any()


def test_over_the_size_cap_is_refused_with_the_field_named():
    import pytest

    from scoutsim.errors import TemplateError
    from scoutsim.world.template import MAX_SIDE

    with pytest.raises(TemplateError, match="height"):
        random_template("R", MAX_SIDE + 1, 10, 0)
    with pytest.raises(TemplateError, match="width"):
        random_template("R", 10, 0, 0)
