"""Environment templates (thesis 3.5.1, appendix C-1, E-2..E-4).

The JSON format is the appendix's: `name`, `height`, `width`, optional `scale`
(feet per cell, default 10), `elements`, `seeds` (keyed by element name),
`terrain-modifications` (each tagged by "terrain-modification") and `anomalies`
(each tagged by "anomaly"). The pydantic model is built from the registries, so a
newly registered seed, modification or anomaly is accepted and appears in the
JSON Schema without an edit here.
"""

from __future__ import annotations

import warnings
from functools import lru_cache
from importlib import resources
from pathlib import Path
from types import GenericAlias
from typing import TYPE_CHECKING, Annotated, Any, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, field_validator, model_validator

from scoutsim.errors import ScoutError, TemplateError, TemplateNote
from scoutsim.files import decode, parse_json, read_text
from scoutsim.world import seeds as _seeds  # noqa: F401  (registers components)
from scoutsim.world.anomalies import AnomalySpec  # (and registers the built-in anomalies)
from scoutsim.world.components import ANOMALIES, MODIFICATIONS, SEEDS
from scoutsim.world.display import template_html
from scoutsim.world.elements import ELEMENTS
from scoutsim.world.gui_import import convert_gui_template, is_gui_template
from scoutsim.world.modifications import TerrainModification  # (and the built-in modifications)
from scoutsim.world.quantities import Quantity

MAX_SIDE = 2048
"""Largest height or width a template may ask for (cells)."""
MAX_CELLS = 2048 * 2048
"""Largest height × width a template may ask for (cells)."""
DEFAULT_SCALE_FT = 10.0
BUILTIN_TEMPLATES = ("EASY", "MEDIUM", "HARD")
STUDY_TEMPLATES = ("WIDE-256",)
"""Templates shipped for the platform's own studies, loadable by name but not listed
with the thesis's: WIDE-256, a 256 x 256 random template (`scout template random`,
seed 1) for the team study (docs/teams.md)."""
SHIPPED_TEMPLATES = BUILTIN_TEMPLATES + STUDY_TEMPLATES


class TemplateBase(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    name: str = Field(min_length=1, max_length=64, description="Name of the environment")
    height: int = Field(ge=1, le=MAX_SIDE, description=f"Rows of cells (1–{MAX_SIDE})")
    width: int = Field(ge=1, le=MAX_SIDE, description=f"Columns of cells (1–{MAX_SIDE})")
    scale: Annotated[float, Quantity("ft", DEFAULT_SCALE_FT, "Width of one cell", gt=0, le=10000)] = Field(
        DEFAULT_SCALE_FT, description="Feet per cell"
    )
    elements: list[str] = Field(min_length=1, description="Element types present in the world")
    if TYPE_CHECKING:
        # the fields `template_model()` adds from the registries
        seeds: BaseModel
        terrain_modifications: list[TerrainModification]
        anomalies: list[AnomalySpec]

    def _repr_html_(self) -> str:
        """In a notebook: the template's fields, elements, modifications and anomalies."""

        return template_html(self)

    @field_validator("height", "width", mode="before")
    @classmethod
    def _integer_size(cls, value: Any) -> Any:
        if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
            raise ValueError("must be a whole number of cells")
        return value

    @field_validator("elements")
    @classmethod
    def _known_elements(cls, value: list[str]) -> list[str]:
        for name in value:
            if name not in ELEMENTS:
                raise ValueError(f"unknown element {name!r}; known: {', '.join(ELEMENTS)}")
            if ELEMENTS.key(name) not in SEEDS:
                raise ValueError(
                    f"{name!r} has no seed registered, so no world can hold it "
                    "(a plugin registers an element with its seed: register_element)"
                )
        if len(set(value)) != len(value):
            raise ValueError("elements are listed more than once")
        return value

    @model_validator(mode="before")
    @classmethod
    def _check_components(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        seeds = data.get("seeds", {})
        if isinstance(seeds, dict):
            elements = data.get("elements")
            if not isinstance(elements, list):
                elements = []
            for key in seeds:
                if key not in SEEDS:
                    raise ValueError(f"seeds: unknown element {key!r}; known: {', '.join(SEEDS.names())}")
                if key not in elements:
                    raise ValueError(f"seeds: {key!r} has a seed but is not listed in elements")
        for field, tag, registry in (
            ("terrain-modifications", "terrain-modification", MODIFICATIONS),
            ("anomalies", "anomaly", ANOMALIES),
        ):
            items = data.get(field, [])
            if not isinstance(items, list):
                continue
            for index, item in enumerate(items):
                if not isinstance(item, dict):
                    continue
                if tag not in item:
                    raise ValueError(f"{field}.{index}: missing {tag!r} naming its type")
                if item[tag] not in registry:
                    raise ValueError(
                        f"{field}.{index}: unknown {registry.kind} {item[tag]!r}; known: {', '.join(registry.names())}"
                    )
        return data

    @model_validator(mode="after")
    def _check_size_and_needs(self) -> TemplateBase:
        if self.height * self.width > MAX_CELLS:
            raise ValueError(f"height × width = {self.height * self.width} exceeds the cap of {MAX_CELLS} cells")
        for index, modification in enumerate(self.terrain_modifications):
            for element in modification.elements:
                if element not in self.elements:
                    raise ValueError(
                        f"terrain-modifications.{index} ({modification.kind}) needs element {element!r}, "
                        "which is not listed in elements"
                    )
        return self

    def seed_for(self, element: str):
        """The template's seed for `element`, or the element's default seed."""
        given = getattr(self.seeds, _field_name(element), None)
        return given if given is not None else SEEDS.get(element)()

    def to_json_dict(self) -> dict[str, Any]:
        return self.model_dump(by_alias=True, mode="json", exclude_none=True)


def _field_name(element: str) -> str:
    return element.lower().replace(" ", "_")


def _tagged_union(registry, tag: str):
    classes = [cls for _, cls in registry.items()]
    if len(classes) == 1:
        return classes[0]
    return Annotated[Union[tuple(classes)], Field(discriminator="kind")]  # noqa: UP007 (a runtime union)


@lru_cache(maxsize=8)
def _template_model(versions: tuple[int, int, int]) -> type[TemplateBase]:
    seed_fields: dict[str, Any] = {
        _field_name(element): (cls | None, Field(None, alias=element)) for element, cls in SEEDS.items()
    }
    seeds_model = create_model("Seeds", __config__=ConfigDict(extra="forbid", populate_by_name=True), **seed_fields)
    fields: dict[str, Any] = {  # typed as a whole: pydantic's create_model signature varies by version
        "seeds": (seeds_model, Field(default_factory=seeds_model, description="Element seeds, keyed by element name")),
        "terrain_modifications": (
            GenericAlias(list, _tagged_union(MODIFICATIONS, "terrain-modification")),
            Field(default_factory=list, alias="terrain-modifications", description="Applied in order"),
        ),
        "anomalies": (GenericAlias(list, _tagged_union(ANOMALIES, "anomaly")), Field(default_factory=list)),
    }
    return create_model("Template", __base__=TemplateBase, **fields)


def template_model() -> type[TemplateBase]:
    return _template_model((SEEDS.version, MODIFICATIONS.version, ANOMALIES.version))


Template = TemplateBase


def template_schema() -> dict[str, Any]:
    return template_model().model_json_schema(by_alias=True)


def format_validation_error(error: ValidationError) -> str:
    lines = []
    for item in error.errors():
        location = ".".join(str(part) for part in item["loc"]) or "template"
        message = item["msg"]
        if message.startswith("Value error, "):
            message = message[len("Value error, ") :]
        lines.append(f"{location}: {message}")
    return "; ".join(lines)


def parse_template_json(text: str | bytes) -> Any:
    try:
        return parse_json(text, None, "template")
    except ScoutError as exc:
        raise TemplateError(str(exc)) from None


def parse_template(data: Any) -> TemplateBase:
    """Validate a template given as a dict (or JSON text); raise TemplateError naming the field."""
    if isinstance(data, (str, bytes)):
        data = parse_template_json(data)
    if not isinstance(data, dict):
        raise TemplateError("a template must be a JSON object")
    try:
        return template_model().model_validate(data)
    except ValidationError as exc:
        raise TemplateError(format_validation_error(exc)) from None


def read_template_data(path: str | Path) -> tuple[Any, list[str]]:
    """A template file's JSON value in our format, and notes: a template written by
    the thesis's GUI (`scoutsim.world.gui_import`) is converted, and may be Latin-1;
    any other file must be UTF-8."""
    path = Path(path)
    try:
        text = read_text(path, "template", latin1=True)
    except ScoutError as exc:
        raise TemplateError(str(exc)) from None
    try:
        data = parse_template_json(text.text)
    except TemplateError as exc:
        raise TemplateError(f"{path}: {exc}") from None
    notes: list[str] = []
    if is_gui_template(data):
        data, changes = convert_gui_template(data)
        notes.append(f"{path}: a template of the thesis's GUI, converted (`scout template import` writes ours)")
        notes += [f"{path}: {change}" for change in changes]
        if text.note:
            notes.insert(0, text.note)
    elif text.note:  # Latin-1 is the GUI's; any other template is UTF-8
        try:
            decode(path.read_bytes(), str(path), "template")
        except ScoutError as exc:
            raise TemplateError(str(exc)) from None
    return data, notes


def load_template(path: str | Path, notes: list[str] | None = None) -> TemplateBase:
    """A template file, validated. What the loading changed (`TemplateNote`) goes to
    `notes` when given, else is issued as a warning."""
    data, found = read_template_data(path)
    try:
        template = parse_template(data)
    except TemplateError as exc:
        raise TemplateError(f"{path}: {exc}") from None
    if notes is not None:
        notes.extend(found)
    else:
        for note in found:
            warnings.warn(note, TemplateNote, stacklevel=2)
    return template


def load_builtin_template(name: str) -> TemplateBase:
    key = name.upper()
    if key not in SHIPPED_TEMPLATES:
        raise TemplateError(f"unknown built-in template {name!r}; built-in: {', '.join(BUILTIN_TEMPLATES)}")
    text = resources.files("scoutsim.data.templates").joinpath(f"{key}.json").read_text(encoding="utf-8")
    return parse_template(text)


def resolve_template(name_or_path: str) -> TemplateBase:
    """A built-in template by name (EASY, MEDIUM, HARD) or a template file by path."""
    if name_or_path.upper() in SHIPPED_TEMPLATES:
        return load_builtin_template(name_or_path)
    if Path(name_or_path).is_file():
        return load_template(name_or_path)
    raise TemplateError(f"template {name_or_path!r} is neither a built-in ({', '.join(BUILTIN_TEMPLATES)}) nor a file")
