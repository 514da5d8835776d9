"""schemathesis hooks for the suite's run against `scout serve`
(tests/server/test_fuzz_live.py; loaded through SCHEMATHESIS_HOOKS).

`before_call` repairs a body the document allows (a positive one) for the rules JSON
Schema cannot state, just before it is sent, in every phase (`map_body` would miss
the coverage phase, which applies no map hook), so that the server refusing a
schema-valid request is a finding, not something to excuse:

- a world: each layer is height rows of width values, each anomaly's cells lie in
  the grid (sides kept to `MAX_WORLD_SIDE`, so bodies stay small);
- a template: a seed or a modification names an element that is listed (the
  document states it for five of the six elements), and a template that is built
  (a build or a run) is at most `MAX_TEMPLATE_SIDE` per side and leaves room for its
  anomalies (and, run, a cell an agent can start on) — what is known only by building
  it, which is done here with the same library (modifications, then anomalies, are
  dropped until it builds);
- an operation: its goal has what it needs in the world (a Human for find-human, a
  Water Depth layer for map-water), its sensors measure elements the world has, and
  in a saved world it runs under that world's rules (read from the server);
- a random world, a template: no more cells than the server's `max_world_cells` (a
  saved template over it is replaced by a built-in one when built or run);
- a team: no more agents than its world has free start cells (found with the same
  library) or than `max_world_cells` allows for its world (agents × cells),
  `max_actions` within `max_team_actions` for its agents, and its controllers one
  for all or one per agent (a scout among them kept).

A body the document does not allow (a negative one) is left exactly as generated:
the server must refuse it. The document and the limits are read from
`SCOUT_FUZZ_URL`."""

from __future__ import annotations

import contextlib
import copy
import os
from typing import Any

import httpx
import schemathesis
from jsonschema import Draft202012Validator

from scoutsim.compose import OperationConfig
from scoutsim.errors import ScoutError
from scoutsim.rules import Rules
from scoutsim.server.routes.operations import free_starts
from scoutsim.world import World, build_world
from scoutsim.world.template import BUILTIN_TEMPLATES, load_builtin_template, parse_template

URL = os.environ["SCOUT_FUZZ_URL"]
MAX_WORLD_SIDE = 12
MAX_TEMPLATE_SIDE = 24

DOCUMENT = httpx.get(URL + "/openapi.json", timeout=30).json()
COMPONENTS = httpx.get(URL + "/api/components", timeout=30).json()
MAX_CELLS = COMPONENTS["limits"]["max_world_cells"]
MAX_TEAM_ACTIONS = COMPONENTS["limits"]["max_team_actions"]
LAYERS = DOCUMENT["components"]["schemas"]["WorldFile"]["properties"]["layers"]["properties"]
RANGES = {
    name: (s["anyOf"][0]["items"]["items"]["minimum"], s["anyOf"][0]["items"]["items"]["maximum"])
    for name, s in LAYERS.items()
}
SENSOR_ELEMENTS = {item["name"]: item["element_type"] for item in COMPONENTS["sensors"]}
MODIFICATION_ELEMENTS = {item["name"]: list(item.get("elements", [])) for item in COMPONENTS["modifications"]}


def _validator(path: str) -> Draft202012Validator:
    schema = DOCUMENT["paths"][path]["post"]["requestBody"]["content"]["application/json"]["schema"]
    return Draft202012Validator({**schema, "components": DOCUMENT["components"]})


def _world(body: dict[str, Any]) -> None:
    world = body["world"]
    world["height"] = min(world["height"], MAX_WORLD_SIDE)
    world["width"] = min(world["width"], MAX_WORLD_SIDE)
    height, width = int(world["height"]), int(world["width"])  # JSON Schema's integers include 700.0
    for element, layer in world["layers"].items():
        low, high = RANGES[element]
        first = layer[0][0] if isinstance(layer, list) and layer and layer[0] else low
        world["layers"][element] = [[min(max(float(first), low), high)] * width for _ in range(height)]
    for anomaly in world.get("anomalies", []):
        anomaly["cells"] = [[min(r, height - 1), min(c, width - 1)] for r, c in anomaly["cells"]]


def _listed(template: dict[str, Any], element: str) -> None:
    elements = template.setdefault("elements", [])
    if element not in elements:
        elements.append(element)


def _template(template: dict[str, Any]) -> None:
    height, width = template.get("height"), template.get("width")
    if isinstance(height, (int, float)) and isinstance(width, (int, float)):
        while height * width > MAX_CELLS:  # saved, it could never be built on this server
            height, width = max(1, int(height) // 2), max(1, int(width) // 2)
        template["height"], template["width"] = height, width
    for element in template.get("seeds", {}):
        _listed(template, element)
    for modification in template.get("terrain-modifications", []):
        for element in MODIFICATION_ELEMENTS.get(modification.get("terrain-modification"), []):
            _listed(template, element)


def _builds(template: dict[str, Any], seed: int, rules: Any) -> Any:
    """The world of `template`, or None when the library refuses to build it."""
    try:
        return build_world(parse_template(template), seed, Rules.coerce(rules))
    except ScoutError:
        return None


def _buildable(template: dict[str, Any], seed: Any, rules: Any, needs: str | None = None) -> None:
    """Cut `template` down until it builds, and its world has what the goal `needs`
    (a Human, or a Water Depth layer)."""
    for side in ("height", "width"):
        template[side] = max(1, min(int(template[side]), MAX_TEMPLATE_SIDE))
    _template(template)
    if needs == "Human" and not template.get("anomalies"):
        template["anomalies"] = [{"anomaly": "Human"}]
    keep = 1 if needs == "Human" else 0

    def ok() -> bool:
        world = _builds(template, int(seed), rules)
        if world is None:
            return False
        if needs is None:
            return True
        if world.anomaly_mask().all():
            return False  # no cell an agent can start on
        return bool(world.anomalies) if needs == "Human" else needs in world.layers

    while not ok() and template.get("terrain-modifications"):
        template["terrain-modifications"].pop()
    while not ok() and len(template.get("anomalies", [])) > keep:
        template["anomalies"].pop()
    if not ok():  # the scale is all that is left: ten feet a cell builds any template of this size
        template["scale"] = {"value": 10.0, "unit": "ft"}
    if not ok():  # a grid too small for a human and a start cell beside it
        template["height"], template["width"] = max(template["height"], 4), max(template["width"], 4)


def _operation(body: dict[str, Any]) -> None:
    _place(body)
    if isinstance(body.get("team"), dict):
        _team(body, body["team"])


def _run_world(body: dict[str, Any]) -> Any:
    """The world the (repaired) operation runs in, or None where the server refuses its place."""
    rules = body.get("rules", "thesis")
    seed = int(body.get("seed", 0))
    if isinstance(body.get("world"), str):
        saved = httpx.get(f"{URL}/api/worlds/{body['world']}", timeout=30)
        return World.from_dict(saved.json()) if saved.status_code == 200 else None
    template = body.get("template")
    if isinstance(template, str):
        if template.upper() in BUILTIN_TEMPLATES:
            return _built(load_builtin_template(template), seed, rules)
        saved = httpx.get(f"{URL}/api/templates/{template}", timeout=30)
        if saved.status_code != 200:
            return None
        template = saved.json()
    try:
        return _built(parse_template(template), seed, rules)
    except ScoutError:
        return None


def _built(template: Any, seed: int, rules: Any) -> Any:
    try:
        return build_world(template, seed, Rules.coerce(rules))
    except ScoutError:
        return None


def _team(body: dict[str, Any], team: dict[str, Any]) -> None:
    world = _run_world(body)  # None: the server refuses the place (404, or the template), as for one agent
    config = None
    with contextlib.suppress(ScoutError, ValueError):
        config = OperationConfig.of(
            goal=body.get("goal", "find-human"), seed=int(body.get("seed", 0)), rules=body.get("rules", "thesis")
        )
    agents = int(team.get("agents", 1))
    if world is not None and config is not None:
        cells = world.height * world.width
        agents = max(1, min(agents, free_starts(config, world) or 1, MAX_CELLS // cells))
        team["agents"] = agents
    if body.get("max_actions") is not None:
        body["max_actions"] = max(1, min(int(body["max_actions"]), MAX_TEAM_ACTIONS // agents))
    # the controllers are checked before the world is read: paired even when it is not there
    controllers = team.get("controllers")
    if isinstance(controllers, list) and len(controllers) not in (1, agents):
        kept = controllers[:agents] if len(controllers) > agents else controllers[:1]
        if "scout" in controllers and "scout" not in kept:
            kept[0] = "scout"
        team["controllers"] = kept


def _place(body: dict[str, Any]) -> None:
    goal = body.get("goal", "find-human")
    if isinstance(body.get("world"), str):
        saved = httpx.get(f"{URL}/api/worlds/{body['world']}", timeout=30)
        if saved.status_code != 200:
            return  # no such world: a 404, which is what the name asks for
        world = saved.json()
        recorded = world.get("rules") or {}
        body["rules"] = {"profile": recorded.get("profile", "thesis"), **recorded.get("overrides", {})}
        layers = set(world["layers"])
        humans = any(a["anomaly"] == "Human" for a in world.get("anomalies", []))
        if (goal == "find-human" and not humans) or (goal == "map-water" and "Water Depth" not in layers):
            body["goal"] = "find-human" if humans else "map-water"
        sensors = [s for s in body.get("sensors", []) if SENSOR_ELEMENTS[s] in layers]
        if ("Water Depth" not in layers and not humans) or ("sensors" in body and not sensors):
            body.pop("world")  # nothing runs in it: a built-in template instead
            body["template"] = "EASY"
        elif "sensors" in body:
            body["sensors"] = sensors
        return
    _by_name(body)
    template = body.get("template")
    if isinstance(template, dict):
        needs = "Human" if goal == "find-human" else "Water Depth"
        if goal == "map-water":
            _listed(template, "Water Depth")
        for sensor in body.get("sensors", []):
            _listed(template, SENSOR_ELEMENTS[sensor])
        _buildable(template, body.get("seed", 0), body.get("rules", "thesis"), needs)


def _by_name(body: dict[str, Any]) -> None:
    """A saved template too big for this server (saved before its limit, or by hand)
    is replaced by a built-in one."""
    name = body.get("template")
    if isinstance(name, str):
        saved = httpx.get(f"{URL}/api/templates/{name}", timeout=30)
        if saved.status_code == 200 and saved.json()["height"] * saved.json()["width"] > MAX_CELLS:
            body["template"] = "EASY"


def _build(body: dict[str, Any]) -> None:
    _by_name(body)
    if isinstance(body.get("template"), dict):
        _buildable(body["template"], body.get("seed", 0), body.get("rules", "thesis"))  # (seed 0: the default)


def _random(body: dict[str, Any]) -> None:
    height, width = body.get("height", 16), body.get("width", 16)
    while height * width > MAX_CELLS:
        height, width = max(1, height // 2), max(1, width // 2)
    body["height"], body["width"] = height, width


REPAIRS = {
    "/api/worlds": _world,
    "/api/templates/validate": lambda body: _template(body["template"]),
    "/api/templates": lambda body: _template(body["template"]),
    "/api/worlds/build": _build,
    "/api/worlds/random": _random,
    "/api/operations/run": _operation,
}
VALIDATORS = {path: _validator(path) for path in REPAIRS}


@schemathesis.hook
def before_call(context: Any, case: Any, kwargs: dict[str, Any]) -> None:
    path = getattr(case.operation, "path", None)
    body = case.body
    if path not in REPAIRS or not isinstance(body, dict) or not VALIDATORS[path].is_valid(body):
        return  # another route, or a body the document does not allow: sent as generated
    repaired = copy.deepcopy(body)
    REPAIRS[path](repaired)
    if VALIDATORS[path].is_valid(repaired):
        case.body = repaired
