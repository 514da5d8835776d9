"""The component registries as the UI's forms read them: each kind's entries, with
their JSON Schemas, straight from the registries (a plugin's components included)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.responses import Response
from pydantic import BaseModel

from scoutsim.agent.sensors import SENSORS
from scoutsim.controllers.base import CONTROLLERS
from scoutsim.errors import NotFound
from scoutsim.rules import PROFILE_DESCRIPTIONS, SWITCHES, profiles
from scoutsim.server.deps import SettingsDep
from scoutsim.server.middleware import StrictJsonRoute
from scoutsim.server.openapi import answers
from scoutsim.server.responses import json_response
from scoutsim.server.schemas import Component, Components
from scoutsim.sim.goals import GOALS
from scoutsim.sim.team import MAX_AGENTS
from scoutsim.world.components import ANOMALIES, MODIFICATIONS, SEEDS
from scoutsim.world.elements import ELEMENTS
from scoutsim.world.template import BUILTIN_TEMPLATES, MAX_CELLS, MAX_SIDE

router = APIRouter(route_class=StrictJsonRoute)

Listing = dict[str, list[dict[str, Any]]]


def _component(kind: str, name: str, cls: type[BaseModel], **extra: Any) -> dict[str, Any]:
    doc = (cls.__doc__ or "").strip()
    return {"kind": kind, "name": name, "description": doc, **extra, "schema": cls.model_json_schema(by_alias=True)}


def _elements() -> list[dict[str, Any]]:

    return [
        {
            "kind": "elements",
            "name": e.name,
            "key": e.key,
            "unit": e.unit,
            "lower_bound": e.lower_bound,
            "upper_bound": e.upper_bound,
            "radial": e.radial,
            "description": e.description,
            "has_seed": e.name in SEEDS,
        }
        for e in ELEMENTS.values()
    ]


def _world_components() -> Listing:

    return {
        "seeds": [_component("seeds", n, c, element=n) for n, c in SEEDS.items()],
        "modifications": [
            _component("modifications", n, c, elements=list(c.elements)) for n, c in MODIFICATIONS.items()
        ],
        "anomalies": [_component("anomalies", n, c) for n, c in ANOMALIES.items()],
    }


def _agent_components() -> Listing:

    return {
        "sensors": [{"kind": "sensors", "name": s.name, **s.model_dump(mode="json")} for s in SENSORS.values()],
        "goals": [
            {"kind": "goals", "name": name, "description": (cls.__doc__ or "").strip()} for name, cls in GOALS.items()
        ],
        "controllers": [
            {"kind": "controllers", "name": e.name, "description": e.description, "served": e.item.served}
            for e in CONTROLLERS.entries()
        ],
    }


def components() -> Listing:
    """Every registered component by kind: elements, seeds, modifications, anomalies,
    sensors, goals, controllers."""
    return {"elements": _elements(), **_world_components(), **_agent_components()}


@router.get(
    "/api/components", summary="The component registry, with each component's JSON Schema", response_model=Components
)
def list_components(settings: SettingsDep) -> Response:

    return json_response(
        {
            **components(),
            "limits": {
                "max_side": MAX_SIDE,
                "max_cells": MAX_CELLS,
                "max_world_cells": settings.max_world_cells,
                "max_operation_actions": settings.max_operation_actions,
                "max_agents": MAX_AGENTS,
                "max_team_actions": settings.max_team_actions,
            },
            "builtin_templates": list(BUILTIN_TEMPLATES),
            "rule_sets": rule_sets(),
        }
    )


def rule_sets() -> dict[str, Any]:
    """The shipped rule-set profiles and every switch (`scout rules list`)."""

    on = profiles()
    return {
        "profiles": [{"name": name, "description": text} for name, text in PROFILE_DESCRIPTIONS.items()],
        "switches": [
            {
                "code": s.code,
                "title": s.title,
                "description": s.description,
                "profiles": [name for name, codes in on.items() if s.code in codes],
            }
            for s in SWITCHES.values()
        ],
    }


@router.get(
    "/api/components/{kind}/{name}",
    summary="One component (elements, seeds, modifications, anomalies, sensors, goals, controllers)",
    response_model=Component,
    responses=answers(404),
)
def get_component(kind: str, name: str) -> Response:
    registry = components()
    if kind not in registry:
        raise NotFound(f"unknown component kind {kind!r}; kinds: {', '.join(registry)}")
    for item in registry[kind]:
        if item["name"] == name:
            return json_response(item)
    raise NotFound(f"unknown {kind[:-1]} {name!r}; known: {', '.join(i['name'] for i in registry[kind])}")
