"""Element types (thesis 3.2, appendix A-3/A-4): measurable attributes of a world.

Each element type is registered once; a world holds one numpy layer per element
type named in its template. Adding an element type is one `register_element` call.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class ElementType:
    """Identity, unit and limits of one element type.

    `radial` marks angular values (latitude, longitude); `constant` marks values that
    do not change during an operation (all of the thesis's elements).
    Layer values are clipped to [lower_bound, upper_bound] when a world is built.
    """

    name: str
    key: str
    unit: str
    lower_bound: float
    upper_bound: float
    radial: bool = False
    constant: bool = True
    description: str = ""


ELEMENTS: dict[str, ElementType] = {}


def register_element(element: ElementType) -> ElementType:
    if element.name in ELEMENTS:
        raise ValueError(f"element type {element.name!r} is already registered")
    ELEMENTS[element.name] = element
    return element


def get_element(name: str) -> ElementType:
    """Look an element type up by its name ("Water Depth") or key ("water_depth")."""
    if name in ELEMENTS:
        return ELEMENTS[name]
    lowered = name.strip().lower()
    for element in ELEMENTS.values():
        if lowered in (element.key, element.name.lower()):
            return element
    known = ", ".join(ELEMENTS)
    raise KeyError(f"unknown element type {name!r}; known: {known}")


ELEVATION = register_element(
    ElementType("Elevation", "elevation", "ft", -500.0, 500.0, description="Height of the ground")
)
WATER_DEPTH = register_element(
    ElementType("Water Depth", "water_depth", "ft", 0.0, 1000.0, description="Depth of standing or running water")
)
TEMPERATURE = register_element(
    ElementType("Temperature", "temperature", "degrees F", -200.0, 400.0, description="Air temperature")
)
DECIBEL = register_element(ElementType("Decibel", "decibel", "dB", 0.0, 200.0, description="Sound level"))
LATITUDE = register_element(
    ElementType("Latitude", "latitude", "degrees", -90.0, 90.0, radial=True, description="Geographic latitude")
)
LONGITUDE = register_element(
    ElementType("Longitude", "longitude", "degrees", -180.0, 180.0, radial=True, description="Geographic longitude")
)
