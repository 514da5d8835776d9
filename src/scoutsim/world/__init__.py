"""Worlds: element types, templates, the builder and the World itself."""

from scoutsim.world.builder import build_world
from scoutsim.world.elements import ELEMENTS, ElementType, get_element
from scoutsim.world.template import Template, load_builtin_template, load_template, parse_template
from scoutsim.world.world import Anomaly, World

__all__ = [
    "ELEMENTS",
    "Anomaly",
    "ElementType",
    "Template",
    "World",
    "build_world",
    "get_element",
    "load_builtin_template",
    "load_template",
    "parse_template",
]
