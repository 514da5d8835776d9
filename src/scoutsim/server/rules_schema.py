"""The rules the server checks, stated in the OpenAPI document's schemas, so that a
request the document allows is one the server accepts:

* a template: each quantity's unit is one of the field's accepted spellings; every
  modification and anomaly names its type; a seed only for a listed element and each
  modification's elements listed (for all but one element: `GENERATOR_RULES`);
  saved without a `name`, the template's own name is a workspace name;
* a rule set: a profile name, or a table of a profile and switch codes → on/off;
* an operation: a template or a world, never both (`if`/`then`, `dependentSchemas`); a registered goal,
  served controller and sensors; a memory (and weights) for `scout` only, and a
  memory always for it (the body's controller, or one of a team's `controllers`);
  `max_actions` no higher than this server's cap; a team's served controllers.

Read by `openapi.document`; the registries are read when the document is made."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from scoutsim.agent.sensors import SENSORS
from scoutsim.controllers.base import served_controllers
from scoutsim.rules.rules import _OFF, _ON, FLAG_PADDING, SWITCHES, profiles
from scoutsim.server.schemas import NAME_SCHEMA
from scoutsim.sim.goals import GOALS
from scoutsim.world.components import ANOMALIES, MODIFICATIONS, SEEDS
from scoutsim.world.template import MAX_CELLS

if TYPE_CHECKING:
    from scoutsim.server.settings import ServerSettings

PREFIX = "Template."
"""The document's components of the template format (`openapi.template_schemas`)."""
RULES_REF = "#/components/schemas/RuleSet"


def _walk(node: Any):
    if isinstance(node, dict):
        yield node
        for value in node.values():
            yield from _walk(value)
    elif isinstance(node, list):
        for value in node:
            yield from _walk(value)


def _units(schemas: dict[str, Any]) -> None:
    """A quantity's `unit` is one of the field's `x-units-accepted`."""
    for name, schema in schemas.items():
        if name != "Template" and not name.startswith(PREFIX):
            continue
        for node in _walk(schema):
            accepted = node.get("x-units-accepted")
            for option in node.get("anyOf", []) if accepted else []:
                unit = option.get("properties", {}).get("unit")
                if unit is not None:
                    unit["enum"] = _spellings(node.get("x-unit", ""), accepted)


def _spellings(unit: str, accepted: list[str]) -> list[str]:
    """The field's unit and its other spellings, one per case-folded form (the server
    reads them in any case; a generated client cannot hold "dB" and "db" as two
    members of one enum)."""
    chosen: dict[str, str] = {}
    for spelling in [unit, *accepted]:
        chosen.setdefault(spelling.casefold(), spelling)
    return list(chosen.values())


def _tags(schemas: dict[str, Any]) -> None:
    """A modification or anomaly names its type (the server refuses one without)."""

    for registry, tag in ((MODIFICATIONS, "terrain-modification"), (ANOMALIES, "anomaly")):
        for _, cls in registry.items():
            schema = schemas.get(PREFIX + cls.__name__)
            if schema is not None and tag in schema.get("properties", {}):
                required = schema.setdefault("required", [])
                if tag not in required:
                    required.insert(0, tag)


GENERATOR_RULES = 5
"""How many of the element rules the document states. Each is a choice of two (the
element listed, or neither its seed nor a modification needing it); schemathesis
4.32's generator (jsonschema_rs's canonical form) gives up on a schema of more than
2**5 such combinations, and would then generate no template at all. The elements
left out (the last in registry order: Longitude) keep the rule in the server only."""


def _needs(schemas: dict[str, Any]) -> None:
    """A seed only for a listed element; a modification only with its elements: per
    element, it is listed, or neither seeded nor needed (`GENERATOR_RULES` of them)."""

    kinds = [kind for kind, _ in MODIFICATIONS.items()]
    names = list(SEEDS.names())
    needed = [e for e in names if any(e in cls.elements for _, cls in MODIFICATIONS.items())]
    rules = []
    for element in (needed + [e for e in names if e not in needed])[:GENERATOR_RULES]:
        absent: dict[str, Any] = {
            "elements": {"items": {"enum": [e for e in names if e != element]}},
            "seeds": {"properties": {element: {"not": {}}}},  # (false: the generator reads no boolean schema)
        }
        allowed = [kind for kind, cls in MODIFICATIONS.items() if element not in cls.elements]
        if len(allowed) < len(kinds):
            absent["terrain-modifications"] = {"items": {"properties": {"terrain-modification": {"enum": allowed}}}}
        listed = {"properties": {"elements": {"contains": {"const": element}}}}
        rules.append({"anyOf": [listed, {"properties": absent}]})
    schemas["Template"]["allOf"] = rules


def _words(words: set[str]) -> str:
    """A pattern for `words` as `scoutsim.rules` reads them: any ASCII case, padded
    with spaces or tabs. It ends with `(?![\\s\\S])` (nothing follows), not `$`, which
    Python's regexes also match before a final newline."""
    pad = "[" + FLAG_PADDING.replace("\t", "\\t") + "]*"
    spelled = ("".join(f"[{c.lower()}{c.upper()}]" if c.isalpha() else c for c in w) for w in sorted(words))
    return f"^{pad}(?:{'|'.join(spelled)}){pad}(?![\\s\\S])"


def rule_set_schema() -> dict[str, Any]:
    """A rule set as the API takes it: a profile's name, or {"profile": ..., CODE: on/off}."""

    names = list(profiles())
    flags = {"anyOf": [{"type": "string", "pattern": _words(_ON | _OFF)}, {"type": "boolean"}]}
    off = {"anyOf": [{"type": "string", "pattern": _words(_OFF)}, {"type": "boolean", "enum": [False]}]}
    table = {
        "type": "object",
        "properties": {
            "profile": {"type": "string", "enum": names},
            **{code: flags if SWITCHES.get(code).built else off for code in SWITCHES.names()},
        },
        "additionalProperties": False,
    }
    return {
        "anyOf": [{"type": "string", "enum": names}, table],
        "description": 'A profile ("thesis", "scout-2018"), or a table {"profile": ..., "W6": "off"}',
    }


def _rules(schemas: dict[str, Any]) -> None:
    schemas["RuleSet"] = rule_set_schema()
    for name in ("BuildWorldRequest", "RunOperationRequest"):
        rules = schemas[name]["properties"]["rules"]
        schemas[name]["properties"]["rules"] = {"$ref": RULES_REF, "default": rules.get("default", "thesis")}


def _saved_template(schemas: dict[str, Any]) -> None:
    """Saved without a `name`, a template is saved under its own, a workspace name."""
    schemas["SaveTemplateRequest"]["if"] = {"required": ["name"], "properties": {"name": {"type": "string"}}}
    schemas["SaveTemplateRequest"]["else"] = {"properties": {"template": {"properties": {"name": NAME_SCHEMA}}}}


def _operation(schemas: dict[str, Any], settings: ServerSettings) -> None:

    request = schemas["RunOperationRequest"]
    fields = request["properties"]
    for place in ("template", "world"):  # given, it is not null
        fields[place]["anyOf"] = [option for option in fields[place]["anyOf"] if option.get("type") != "null"]
        fields[place].pop("default", None)
    fields["goal"]["enum"] = list(GOALS.names())
    controllers = served_controllers()
    fields["controller"]["enum"] = controllers
    fields["sensors"]["items"]["enum"] = list(SENSORS.names())
    fields["sensors"]["uniqueItems"] = True
    fields["sensors"]["maxItems"] = len(SENSORS.names())
    fields["max_actions"]["anyOf"] = [
        {"type": "integer", "minimum": 1, "maximum": settings.max_operation_actions},
        {"type": "null"},
    ]
    team = schemas["TeamRequest"]["properties"]
    team["controllers"]["anyOf"][0]["items"]["enum"] = controllers
    team["budget"]["anyOf"] = [{"type": "integer", "minimum": 1, "maximum": MAX_CELLS}, {"type": "null"}]
    nothing: dict[str, Any] = {"type": "null"}
    # scout runs when it is the body's controller and the team (if any) names none of its
    # own, or when it is one of the team's controllers
    no_team_controllers: dict[str, Any] = {
        "anyOf": [
            {"type": "null"},
            {"not": {"required": ["controllers"]}},
            {"properties": {"controllers": {"type": "null"}}},
        ]
    }
    scout: dict[str, Any] = {
        "anyOf": [
            {"properties": {"controller": {"const": "scout"}, "team": no_team_controllers}, "required": ["controller"]},
            {
                "properties": {
                    "team": {
                        "type": "object",
                        "required": ["controllers"],
                        "properties": {"controllers": {"type": "array", "contains": {"const": "scout"}}},
                    }
                },
                "required": ["team"],
            },
        ]
    }
    # (no top-level oneOf: a generated client would then type the body as Any)
    request["dependentSchemas"] = {"template": {"not": {"required": ["world"]}}}
    either: dict[str, Any] = {"if": {"not": {"required": ["template"]}}, "then": {"required": ["world"]}}
    memory: dict[str, Any] = {
        "if": scout,
        "then": {"required": ["memory"], "properties": {"memory": {"type": "string"}}},
        "else": {"properties": {"memory": nothing, "weights": nothing}},
    }
    request["allOf"] = [either, memory] if "scout" in controllers else [either]


def state_rules(schemas: dict[str, Any], settings: ServerSettings) -> None:
    """Every rule above, in the document's `schemas` (changed in place)."""
    _units(schemas)
    _tags(schemas)
    _needs(schemas)
    _rules(schemas)
    _saved_template(schemas)
    _operation(schemas, settings)
