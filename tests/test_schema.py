"""The template JSON Schema describes what the parser accepts, from the registries."""

from __future__ import annotations

import jsonschema
import pytest
from pydantic import Field

from scoutsim.world.components import MODIFICATIONS
from scoutsim.world.modifications import TerrainModification
from scoutsim.world.template import BUILTIN_TEMPLATES, load_builtin_template, parse_template, template_schema


@pytest.mark.parametrize("name", BUILTIN_TEMPLATES)
def test_builtin_templates_validate_against_schema_and_round_trip(name):
    data = load_builtin_template(name).to_json_dict()
    jsonschema.validate(data, template_schema())
    assert parse_template(data).to_json_dict() == data


def test_schema_rejects_out_of_bounds_coverage():
    data = load_builtin_template("EASY").to_json_dict()
    data["terrain-modifications"][0]["Coverage"] = {"value": 101, "unit": "%"}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, template_schema())


def test_a_newly_registered_modification_is_parsed_and_in_the_schema():
    from typing import ClassVar, Literal

    name = "Test Crater Modification"

    @MODIFICATIONS.register(name)
    class Crater(TerrainModification):
        elements: ClassVar[tuple[str, ...]] = ("Elevation",)
        kind: Literal["Test Crater Modification"] = Field(name, alias="terrain-modification")
        depth: float = Field(5.0, alias="Depth", gt=0)

        def modify(self, layers, modified, scale, rng) -> None:
            layers["Elevation"][0, 0] -= self.depth
            modified[0, 0] = True

    try:
        data = load_builtin_template("EASY").to_json_dict()
        data["terrain-modifications"] = [{"terrain-modification": name, "Depth": 7}]
        template = parse_template(data)
        assert template.terrain_modifications[0].depth == 7
        assert name in str(template_schema())
    finally:
        MODIFICATIONS.unregister(name)
    assert name not in str(template_schema())
