"""The web API (scoutsim.server.app), route by route, as the UI and scripts call it.

Every route in /openapi.json has a test here that checks what it answers, not only
its status; the bad requests (oversized grids, unknown components, malformed JSON,
path-like names, oversized bodies) have their own tests, each of which also checks
that what was saved before is still there, byte for byte, and that nothing was
written outside the test's folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
import pytest
from pydantic import Field

with warnings.catch_warnings():  # starlette's notice about httpx2; the test client still uses httpx
    warnings.filterwarnings("ignore", message=".*httpx2.*")
    from fastapi.testclient import TestClient

from scoutsim.server.app import DEFAULT_MAX_OPERATION_ACTIONS, ServerSettings, create_app
from scoutsim.server.settings import TEAM_WORK_FACTOR
from scoutsim.sim.team import MAX_AGENTS
from scoutsim.world import build_world, load_builtin_template
from scoutsim.world.components import ANOMALIES, MODIFICATIONS, SEEDS
from scoutsim.world.modifications import TerrainModification
from scoutsim.world.template import BUILTIN_TEMPLATES, MAX_CELLS, MAX_SIDE, parse_template, template_schema
from tests.server.contract import watch

SENSORS = ["elevation", "water", "temperature", "decibel"]

# Every operation of the OpenAPI document; a route added to the app fails
# test_openapi_lists_exactly_the_tested_routes until it is tested here.
ROUTES = {
    ("get", "/api/health"),
    ("get", "/api/components"),
    ("get", "/api/components/{kind}/{name}"),
    ("get", "/api/templates/schema"),
    ("get", "/api/templates"),
    ("post", "/api/templates"),
    ("get", "/api/templates/{name}"),
    ("post", "/api/templates/validate"),
    ("post", "/api/worlds/random"),
    ("post", "/api/worlds/build"),
    ("get", "/api/worlds"),
    ("post", "/api/worlds"),
    ("get", "/api/worlds/{name}"),
    ("get", "/api/memories"),
    ("post", "/api/operations/run"),
    ("get", "/api/operations"),
    ("get", "/api/operations/{name}"),
    ("get", "/api/operations/{name}/knowledge"),
    ("get", "/api/experiments"),
    ("get", "/api/experiments/{name}"),
    ("get", "/api/experiments/{name}/report"),
}


# ---------------- helpers ----------------


def make_client(tmp_path: Path, **settings) -> TestClient:
    app = create_app(ServerSettings(workspace=tmp_path / "ws.sqlite", memories=tmp_path / "memories", **settings))
    return watch(TestClient(app, raise_server_exceptions=False))  # every status seen must be documented


@pytest.fixture
def client(tmp_path):
    with make_client(tmp_path) as c:
        yield c


def ok(response, status: int = 200):
    """The JSON body of a response that must have `status`."""
    assert response.status_code == status, (
        f"{response.request.method} {response.request.url}: {response.status_code} {response.text[:500]}"
    )
    return response.json()


def refused(response, status: int) -> dict:
    """The JSON error body of a refused request: {"detail": str, "errors": [...]}."""
    assert response.status_code == status, (
        f"{response.request.method} {response.request.url}: {response.status_code} {response.text[:500]}"
    )
    body = response.json()
    assert isinstance(body["detail"], str) and body["detail"]
    return body


def as_json(value):
    """`value` as it comes back from JSON (tuples become lists, and so on)."""
    return json.loads(json.dumps(value))


def easy() -> dict:
    return load_builtin_template("EASY").to_json_dict()


SQLITE_SIDECARS = ("-wal", "-shm", "-journal")


def files_under(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*")}


# ---------------- the document ----------------


def test_openapi_lists_exactly_the_tested_routes(client):
    document = ok(client.get("/openapi.json"))
    listed = {(method, path) for path, item in document["paths"].items() for method in item}
    assert listed == ROUTES
    assert document["info"]["title"] == "SCOUt"


# ---------------- meta and UI ----------------


def test_health_names_the_version_and_workspace(client, tmp_path):
    from scoutsim import __version__

    assert ok(client.get("/api/health")) == {
        "status": "ok",
        "version": __version__,
        "workspace": str(tmp_path / "ws.sqlite"),
    }


def test_index_is_html_and_plotly_is_javascript(client):
    page = client.get("/")
    assert page.status_code == 200
    assert page.headers["content-type"].startswith("text/html")
    assert "<html" in page.text.lower()
    script = client.get("/vendor/plotly.min.js")
    assert script.status_code == 200
    assert script.headers["content-type"].startswith("text/javascript")
    assert len(script.content) > 100_000 and b"plotly" in script.content[:2000].lower()
    assert client.get("/static/index.html").text == page.text


# ---------------- components ----------------


def test_components_list_every_registered_component_with_its_schema(client):
    from scoutsim.agent.sensors import SENSORS as SENSOR_REGISTRY
    from scoutsim.controllers.base import CONTROLLERS
    from scoutsim.sim.goals import GOALS
    from scoutsim.world.elements import ELEMENTS

    body = ok(client.get("/api/components"))
    for kind, registry in (("seeds", SEEDS), ("modifications", MODIFICATIONS), ("anomalies", ANOMALIES)):
        assert [c["name"] for c in body[kind]] == registry.names(), kind
        for item in body[kind]:
            cls = registry.get(item["name"])
            assert item["kind"] == kind
            assert item["schema"] == as_json(cls.model_json_schema(by_alias=True))
            assert item["schema"]["type"] == "object" and item["schema"]["title"] == cls.__name__
            assert item["description"] == (cls.__doc__ or "").strip()
    assert {m["name"]: m["elements"] for m in body["modifications"]} == {
        n: list(c.elements) for n, c in MODIFICATIONS.items()
    }
    assert [e["name"] for e in body["elements"]] == list(ELEMENTS)
    assert {e["name"] for e in body["elements"] if e["has_seed"]} == set(SEEDS.names()) & set(ELEMENTS)
    assert [s["name"] for s in body["sensors"]] == list(SENSOR_REGISTRY) == SENSORS
    assert [g["name"] for g in body["goals"]] == list(GOALS)
    served = {c["name"]: c["served"] for c in body["controllers"]}
    assert set(served) == set(CONTROLLERS)
    assert served["policy"] is False and served["sb3"] is False
    assert all(served[n] for n in ("random", "heuristic", "heuristic-fh", "heuristic-mw", "scout"))
    assert body["limits"] == {
        "max_side": MAX_SIDE,
        "max_cells": MAX_CELLS,
        "max_world_cells": MAX_CELLS,
        "max_operation_actions": DEFAULT_MAX_OPERATION_ACTIONS,
        "max_agents": MAX_AGENTS,
        "max_team_actions": TEAM_WORK_FACTOR * DEFAULT_MAX_OPERATION_ACTIONS,
    }
    assert body["builtin_templates"] == list(BUILTIN_TEMPLATES)


def test_each_component_is_served_on_its_own(client):
    listing = ok(client.get("/api/components"))
    for kind in ("elements", "seeds", "modifications", "anomalies", "sensors", "goals", "controllers"):
        for item in listing[kind]:
            assert ok(client.get(f"/api/components/{kind}/{item['name']}")) == item
    pool = ok(client.get("/api/components/modifications/Water Pool Modification"))
    assert pool["elements"] == ["Water Depth"]
    assert pool["schema"]["properties"]["Coverage"]


def test_a_registered_modification_appears_in_components_and_schema_and_nothing_else_changes(client):
    name = "Test Crater Modification"
    components_before = ok(client.get("/api/components"))
    schema_before = ok(client.get("/api/templates/schema"))

    @MODIFICATIONS.register(name)
    class TestCrater(TerrainModification):
        """A one-cell crater in the corner."""

        elements: ClassVar[tuple[str, ...]] = ("Elevation",)
        kind: Literal["Test Crater Modification"] = Field(name, alias="terrain-modification")
        depth: float = Field(5.0, alias="Depth", gt=0, le=100)

        def modify(self, layers, modified, scale, rng) -> None:
            layers["Elevation"][0, 0] -= self.depth
            modified[0, 0] = True

    try:
        components_after = ok(client.get("/api/components"))
        schema_after = ok(client.get("/api/templates/schema"))

        # components: one more modification, last, and nothing else
        new = components_after["modifications"][-1]
        assert new["name"] == name and new["elements"] == ["Elevation"]
        assert new["description"] == "A one-cell crater in the corner."
        assert new["schema"] == as_json(TestCrater.model_json_schema(by_alias=True))
        assert new["schema"]["properties"]["Depth"]["maximum"] == 100
        assert {**components_after, "modifications": components_after["modifications"][:-1]} == components_before
        assert ok(client.get(f"/api/components/modifications/{name}")) == new

        # template schema: one more $def, one more branch of the union, one more mapping entry
        assert set(schema_after["$defs"]) == set(schema_before["$defs"]) | {"TestCrater"}
        items = schema_after["properties"]["terrain-modifications"]["items"]
        assert {"$ref": "#/$defs/TestCrater"} in items["oneOf"]
        assert items["discriminator"]["mapping"][name] == "#/$defs/TestCrater"
        stripped = json.loads(json.dumps(schema_after))
        del stripped["$defs"]["TestCrater"]
        stripped_items = stripped["properties"]["terrain-modifications"]["items"]
        stripped_items["oneOf"].remove({"$ref": "#/$defs/TestCrater"})
        del stripped_items["discriminator"]["mapping"][name]
        assert stripped == schema_before

        # and templates may use it at once
        data = {**easy(), "terrain-modifications": [{"terrain-modification": name, "Depth": 7}]}
        checked = ok(client.post("/api/templates/validate", json={"template": data}))
        assert checked["template"]["terrain-modifications"] == [{"terrain-modification": name, "Depth": 7.0}]
        deep = ok(client.post("/api/worlds/build", json={"template": data, "seed": 4}))["world"]
        shallow_template = {**data, "terrain-modifications": [{"terrain-modification": name, "Depth": 2}]}
        shallow = ok(client.post("/api/worlds/build", json={"template": shallow_template, "seed": 4}))["world"]
        assert shallow["layers"]["Elevation"][0][0] - deep["layers"]["Elevation"][0][0] == pytest.approx(5.0)
        deep["layers"]["Elevation"][0][0] = shallow["layers"]["Elevation"][0][0]
        assert deep == shallow
    finally:
        MODIFICATIONS.unregister(name)
    assert ok(client.get("/api/components")) == components_before
    assert ok(client.get("/api/templates/schema")) == schema_before


# ---------------- templates ----------------


def test_template_schema_is_the_kernels_and_accepts_the_builtins(client):
    import jsonschema

    schema = ok(client.get("/api/templates/schema"))
    assert schema == as_json(template_schema())
    for name in BUILTIN_TEMPLATES:
        jsonschema.validate(ok(client.get(f"/api/templates/{name}")), schema)


def test_templates_list_builtins_and_get_fills_every_default(client):
    listing = ok(client.get("/api/templates"))
    assert listing == [
        {
            "name": n,
            "source": "built-in",
            "summary": {"size": f"{load_builtin_template(n).height}x{load_builtin_template(n).width}"},
        }
        for n in BUILTIN_TEMPLATES
    ]
    assert [t["summary"]["size"] for t in listing] == ["8x8", "10x10", "12x12"]
    for name in BUILTIN_TEMPLATES:
        assert ok(client.get(f"/api/templates/{name}")) == as_json(load_builtin_template(name).to_json_dict())
    assert ok(client.get("/api/templates/easy")) == ok(client.get("/api/templates/EASY"))
    refused(client.get("/api/templates/NoSuchTemplate"), 404)


def test_validate_accepts_a_template_and_returns_it_with_defaults(client):
    minimal = {"name": "tiny", "height": 3, "width": 5, "elements": ["Elevation"]}
    body = ok(client.post("/api/templates/validate", json={"template": minimal}))
    assert body["valid"] is True
    assert body["template"] == as_json(parse_template(minimal).to_json_dict())
    assert body["template"]["scale"] == {"value": 10.0, "unit": "ft"}
    assert ok(client.post("/api/templates/validate", json={"template": easy()}))["template"] == as_json(easy())


def test_validate_names_the_field_of_each_error(client):
    data = easy()
    data["terrain-modifications"][0]["Coverage"] = {"value": 150, "unit": "%"}
    body = refused(client.post("/api/templates/validate", json={"template": data}), 422)
    [error] = body["errors"]
    assert error["field"] == "template.terrain-modifications.0.Coverage"
    assert "100" in error["message"]
    assert "Coverage" in body["detail"]

    data = {**easy(), "height": 0, "width": "wide"}
    fields = {
        e["field"] for e in refused(client.post("/api/templates/validate", json={"template": data}), 422)["errors"]
    }
    assert fields == {"template.height", "template.width"}

    data = easy()
    data["terrain-modifications"][0]["terrain-modification"] = "Nope Modification"
    [error] = refused(client.post("/api/templates/validate", json={"template": data}), 422)["errors"]
    assert error["field"] == "template.terrain-modifications.0"
    assert "Nope Modification" in error["message"]


def test_a_built_in_name_cannot_be_taken_by_a_saved_template(client):
    for name in ("easy", "HARD"):
        body = refused(client.post("/api/templates", json={"name": name, "template": easy()}), 409)
        assert "built-in" in body["detail"]
    assert [t["name"] for t in ok(client.get("/api/templates")) if t["source"] == "workspace"] == []


def test_unknown_routes_and_methods_answer_in_the_error_shape(client):
    assert refused(client.get("/api/nothing-here"), 404) == {"detail": "Not Found", "errors": []}
    assert refused(client.delete("/api/worlds"), 405) == {"detail": "Method Not Allowed", "errors": []}


def test_saved_templates_round_trip_and_are_listed_and_usable(client):
    data = easy()
    data["name"] = "mine"
    data["height"] = 9
    assert ok(client.post("/api/templates", json={"template": data}), 201) == {"saved": "mine", "kind": "template"}
    other = {**data, "width": 11}
    assert ok(client.post("/api/templates", json={"name": "wide-one", "template": other}), 201)["saved"] == "wide-one"

    assert ok(client.get("/api/templates/mine")) == as_json(parse_template(data).to_json_dict())
    assert ok(client.get("/api/templates/wide-one"))["width"] == 11
    saved = [t for t in ok(client.get("/api/templates")) if t["source"] == "workspace"]
    assert [(t["name"], t["summary"]) for t in saved] == [
        ("mine", {"size": "9x8", "modifications": ["Water Pool Modification"]}),
        ("wide-one", {"size": "9x11", "modifications": ["Water Pool Modification"]}),
    ]
    built = ok(client.post("/api/worlds/build", json={"template": "mine", "seed": 2}))
    assert built["world"] == as_json(build_world(parse_template(data), 2).to_dict())


def test_saving_a_template_over_an_existing_name_needs_force(client):
    first = {**easy(), "name": "keep"}
    ok(client.post("/api/templates", json={"template": first}), 201)
    before = client.get("/api/templates/keep").content
    listed_before = ok(client.get("/api/templates"))

    second = {**first, "height": 12}
    body = refused(client.post("/api/templates", json={"template": second}), 409)
    assert "keep" in body["detail"] and "force" in body["detail"]
    assert client.get("/api/templates/keep").content == before
    assert ok(client.get("/api/templates")) == listed_before

    ok(client.post("/api/templates", json={"template": second, "force": True}), 201)
    assert ok(client.get("/api/templates/keep"))["height"] == 12


# ---------------- worlds ----------------


def test_building_easy_seed_3_is_the_kernels_world(client):
    expected = as_json(build_world(load_builtin_template("EASY"), 3).to_dict())
    body = ok(client.post("/api/worlds/build", json={"template": "EASY", "seed": 3}))
    assert body["world"] == expected
    assert body["template"] == as_json(easy())
    # the same world from the template object, and by a lower-case name
    assert ok(client.post("/api/worlds/build", json={"template": easy(), "seed": 3}))["world"] == expected
    assert ok(client.post("/api/worlds/build", json={"template": "easy", "seed": 3}))["world"] == expected
    assert ok(client.post("/api/worlds/build", json={"template": "EASY", "seed": 4}))["world"] != expected
    assert ok(client.post("/api/worlds/build", json={"template": "EASY"}))["world"] == as_json(
        build_world(load_builtin_template("EASY"), 0).to_dict()
    )
    refused(client.post("/api/worlds/build", json={"template": "NoSuchTemplate"}), 404)


def test_random_worlds_have_the_asked_name_and_size_and_are_a_function_of_the_seed(client):
    from scoutsim.world.random_template import random_template

    request = {"name": "Valley", "height": 12, "width": 20, "seed": 5}
    first = client.post("/api/worlds/random", json=request)
    body = ok(first)
    assert (body["template"]["name"], body["template"]["height"], body["template"]["width"]) == ("Valley", 12, 20)
    world = body["world"]
    assert (world["name"], world["height"], world["width"], world["seed"]) == ("Valley", 12, 20, 5)
    for layer in world["layers"].values():
        assert np.asarray(layer).shape == (12, 20)
    assert any(a["anomaly"] == "Human" for a in world["anomalies"])
    assert client.post("/api/worlds/random", json=request).content == first.content
    assert body["world"] == as_json(build_world(random_template("Valley", 12, 20, 5), 5).to_dict())
    assert body["template"] == as_json(random_template("Valley", 12, 20, 5).to_json_dict())
    other = ok(client.post("/api/worlds/random", json={**request, "seed": 6}))
    assert other["world"]["layers"] != world["layers"]
    default = ok(client.post("/api/worlds/random", json={}))
    assert (default["world"]["name"], default["world"]["height"], default["world"]["width"]) == ("Random", 16, 16)


def test_saved_worlds_round_trip_and_are_listed(client):
    world = ok(client.post("/api/worlds/build", json={"template": "MEDIUM", "seed": 8}))["world"]
    assert ok(client.post("/api/worlds", json={"name": "w8", "world": world}), 201) == {"saved": "w8", "kind": "world"}
    assert ok(client.get("/api/worlds/w8")) == world
    [entry] = ok(client.get("/api/worlds"))
    assert (entry["kind"], entry["name"], entry["summary"]) == (
        "world",
        "w8",
        {"template": "MEDIUM", "seed": 8, "size": "10x10"},
    )
    refused(client.get("/api/worlds/w9"), 404)

    before = client.get("/api/worlds/w8").content
    another = ok(client.post("/api/worlds/build", json={"template": "MEDIUM", "seed": 9}))["world"]
    assert "force" in refused(client.post("/api/worlds", json={"name": "w8", "world": another}), 409)["detail"]
    assert client.get("/api/worlds/w8").content == before
    ok(client.post("/api/worlds", json={"name": "w8", "world": another, "force": True}), 201)
    assert ok(client.get("/api/worlds/w8")) == another

    bad = {**world, "layers": {**world["layers"], "Elevation": [[1.0]]}}
    assert "Elevation" in refused(client.post("/api/worlds", json={"name": "bad", "world": bad}), 422)["detail"]
    assert [w["name"] for w in ok(client.get("/api/worlds"))] == ["w8"]


@pytest.mark.parametrize("layers", [None, [], "layers", 3], ids=["null", "list", "string", "number"])
def test_a_world_whose_layers_are_not_an_object_is_422(client, layers):
    world = ok(client.post("/api/worlds/build", json={"template": "EASY", "seed": 1}))["world"]
    response = client.post("/api/worlds", json={"name": "bad-layers", "world": {**world, "layers": layers}})
    assert response.status_code == 422, response.text[:300]
    assert "layers: must be an object of element name to layer" in response.json()["detail"]
    assert response.json()["errors"][0]["field"] == "world.layers"


# ---------------- operations ----------------


def scout_cli(*args: str) -> dict:
    result = subprocess.run(
        [sys.executable, "-m", "scoutsim.cli", "run", *args, "--json"],
        capture_output=True,
        text=True,
        env=os.environ.copy(),
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


@pytest.mark.parametrize(
    "request_body, cli_args",
    [
        ({"template": "EASY", "seed": 3}, ["--template", "EASY", "--seed", "3"]),
        (
            {
                "template": "MEDIUM",
                "seed": 5,
                "goal": "map-water",
                "controller": "heuristic-fh",
                "variation": 1,
                "sensors": ["elevation", "water"],
            },
            [
                "--template",
                "MEDIUM",
                "--seed",
                "5",
                "--goal",
                "map-water",
                "--controller",
                "heuristic-fh",
                "--variation",
                "1",
                "--sensors",
                "elevation,water",
            ],
        ),
    ],
    ids=["easy-random", "medium-heuristic-fh"],
)
def test_an_operation_is_the_same_as_the_clis(client, request_body, cli_args):
    body = ok(client.post("/api/operations/run", json=request_body))
    cli = scout_cli(*cli_args)
    assert body["summary"] == {k: cli[k] for k in body["summary"]}
    assert set(body["summary"]) >= {"goal_completion", "actions", "remaining_health", "remaining_energy", "end_reason"}
    log = body["log"]
    assert (log["template"], log["seed"], log["goal"], log["controller"], log["sensors"]) == (
        cli["template"],
        cli["seed"],
        cli["goal"],
        cli["controller"],
        cli["sensors"],
    )
    assert log["summary"] == body["summary"]
    assert len(log["events"]) == body["summary"]["actions"]
    assert body["name"] is None
    assert log["world"] == as_json(
        build_world(load_builtin_template(request_body["template"]), request_body["seed"]).to_dict()
    )
    assert ok(client.get("/api/operations")) == []  # not saved


def replay_masks(request_body: dict):
    """Run the operation of `request_body` with the kernel directly, as run_operation
    does, and return its element order, the known mask after each event, the actions
    and the final internal map."""
    from scoutsim.agent import default_agent, resolve_sensors
    from scoutsim.controllers import ControllerContext, make_controller
    from scoutsim.sim import Simulation, get_goal
    from scoutsim.sim.rewards import variation

    seed = request_body["seed"]
    world = build_world(load_builtin_template(request_body["template"]), seed)
    agent = default_agent(resolve_sensors(",".join(SENSORS)))
    goal = get_goal(request_body.get("goal", "find-human"))
    sim = Simulation(world, agent, goal, seed=seed, rewards=variation(2), max_actions=DEFAULT_MAX_OPERATION_ACTIONS)
    context = ControllerContext(goal.name, tuple(s.name for s in agent.sensors))
    controller = make_controller(request_body.get("controller", "random"), context)
    sim.reset()
    controller.setup(world.height, world.width, sim.controller_rng)
    masks, actions = [], []
    while sim.end is None:
        action = controller.select_action(sim.valid_actions(), sim.state())
        sim.step(action)
        actions.append(action)
        masks.append(sim.known_mask().copy())
    return list(sim.element_types), masks, actions, sim.internal_map


@pytest.mark.parametrize(
    "request_body",
    [
        {"template": "EASY", "seed": 3},
        {"template": "HARD", "seed": 11, "goal": "map-water", "controller": "heuristic-mw"},
    ],
    ids=["easy-random", "hard-heuristic-mw"],
)
def test_knowledge_is_the_internal_map_replayed_event_by_event(client, request_body):
    body = ok(client.post("/api/operations/run", json=request_body))
    knowledge, events = body["knowledge"], body["log"]["events"]
    elements, masks, actions, internal = replay_masks(request_body)
    assert [e["action"] for e in events] == actions
    assert knowledge["events"] == len(events) == len(masks)
    assert knowledge["elements"] == elements
    last = len(events) - 1
    for e, element in enumerate(elements):
        first = np.asarray(knowledge["first_known"][element])
        assert first.shape == (body["log"]["world"]["height"], body["log"]["world"]["width"])
        assert ((first == -1) | ((first >= 0) & (first < len(events)))).all()
        # known after the last event: exactly the cells the internal map holds
        assert np.array_equal((first >= 0) & (first <= last), ~np.isnan(internal[element]))
        # and after every event, exactly what the agent knew then
        for k, mask in enumerate(masks):
            assert np.array_equal((first >= 0) & (first <= k), mask[e]), (element, k)
    # each scan reveals (at least) the cell it was made on
    names = {"elevation": "Elevation", "water": "Water Depth", "temperature": "Temperature", "decibel": "Decibel"}
    scans = [(k, ev) for k, ev in enumerate(events) if ev["action"].startswith("scan:")]
    assert scans, "the operation scanned nothing"
    for k, event in scans:
        cell = knowledge["first_known"][names[event["action"][5:]]][event["row"]][event["col"]]
        assert 0 <= cell <= k
    k, event = scans[0]
    assert knowledge["first_known"][names[event["action"][5:]]][event["row"]][event["col"]] == k


def test_saved_operations_are_listed_fetchable_and_replayable(client):
    run = ok(client.post("/api/operations/run", json={"template": "EASY", "seed": 3, "save": "op-3"}))
    assert run["name"] == "op-3"
    [entry] = ok(client.get("/api/operations"))
    assert entry["name"] == "op-3" and entry["kind"] == "operation"
    assert entry["summary"] == {
        "template": "EASY",
        "seed": 3,
        "goal": "find-human",
        "controller": "random",
        **run["summary"],
    }
    assert ok(client.get("/api/operations/op-3")) == run["log"]
    assert ok(client.get("/api/operations/op-3/knowledge")) == run["knowledge"]
    refused(client.get("/api/operations/op-4"), 404)
    refused(client.get("/api/operations/op-4/knowledge"), 404)

    before = client.get("/api/operations/op-3").content
    again = {"template": "EASY", "seed": 4, "save": "op-3"}
    assert "force" in refused(client.post("/api/operations/run", json=again), 409)["detail"]
    assert client.get("/api/operations/op-3").content == before
    replaced = ok(client.post("/api/operations/run", json={**again, "force": True}))
    assert ok(client.get("/api/operations/op-3")) == replaced["log"] != run["log"]


def test_an_operation_in_a_saved_world(client):
    world = ok(client.post("/api/worlds/build", json={"template": "HARD", "seed": 2}))["world"]
    ok(client.post("/api/worlds", json={"name": "hard-2", "world": world}), 201)
    in_saved = ok(client.post("/api/operations/run", json={"world": "hard-2", "seed": 9, "save": "in-saved"}))
    from_template = ok(client.post("/api/operations/run", json={"template": "HARD", "seed": 2}))
    assert in_saved["log"]["world"] == world
    assert in_saved["log"]["seed"] == 9 and in_saved["log"]["world_seed"] == 2
    assert ok(client.get("/api/operations/in-saved/knowledge")) == in_saved["knowledge"]
    assert from_template["log"]["world"] == world
    refused(client.post("/api/operations/run", json={"world": "nowhere"}), 404)
    refused(client.post("/api/operations/run", json={"world": "hard-2", "template": "EASY"}), 422)
    refused(client.post("/api/operations/run", json={}), 422)


def test_max_actions_stops_an_operation_and_is_capped(tmp_path):
    with make_client(tmp_path, max_operation_actions=50) as client:
        short = ok(client.post("/api/operations/run", json={"template": "HARD", "seed": 1, "max_actions": 3}))
        assert short["summary"]["actions"] == 3 and short["summary"]["end_reason"] == "action-cap"
        assert short["knowledge"]["events"] == 3
        body = refused(client.post("/api/operations/run", json={"template": "HARD", "max_actions": 51}), 422)
        assert "50" in body["detail"]
        capped = ok(
            client.post(
                "/api/operations/run",
                json={"template": "HARD", "seed": 1, "controller": "heuristic-mw", "goal": "map-water"},
            )
        )
        assert capped["summary"]["actions"] <= 50


def make_memory(folder: Path, name: str = "m") -> Path:
    """A small real memory file: the state-action-rewards of two random EASY operations."""
    from scoutsim.agent import default_agent, resolve_sensors
    from scoutsim.controllers import make_controller
    from scoutsim.controllers.scout.memory import encode_sars
    from scoutsim.controllers.scout.memory_file import MemoryFile
    from scoutsim.sim import Simulation, get_goal, run_operation

    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.scoutmem"
    memory = MemoryFile(path)
    agent = default_agent(resolve_sensors(",".join(SENSORS)))
    sensors = tuple(s.name for s in agent.sensors)
    for seed in range(2):
        world = build_world(load_builtin_template("EASY"), seed)
        result = run_operation(Simulation(world, agent, get_goal("find-human"), seed=seed), make_controller("random"))
        memory.append(
            [
                (
                    encode_sars(result.state_action_rewards(), sensors),
                    {"goal": "find-human", "template": "EASY", "sensors": sensors},
                )
            ]
        )
    return path


def test_memories_lists_memory_and_weights_files(client, tmp_path):
    assert ok(client.get("/api/memories")) == []
    memories = tmp_path / "memories"
    path = make_memory(memories, "m")
    (memories / "w.weights.json").write_text("{}")
    (memories / "notes.txt").write_text("not a memory")
    (memories / ".hidden.scoutmem").write_text("bad name")
    (memories / "folder.scoutmem").mkdir()
    assert ok(client.get("/api/memories")) == [
        {"name": "m", "kind": "memory", "bytes": path.stat().st_size},
        {"name": "w", "kind": "weights", "bytes": 2},
    ]


def test_the_scout_controller_runs_a_memory_from_the_memories_folder(client, tmp_path):
    from scoutsim.agent import default_agent, resolve_sensors
    from scoutsim.controllers import ControllerContext, make_controller
    from scoutsim.sim import Simulation, get_goal, run_operation
    from scoutsim.sim.rewards import variation

    request = {"template": "EASY", "seed": 3, "controller": "scout"}
    assert "memory" in refused(client.post("/api/operations/run", json=request), 422)["detail"]
    body = refused(client.post("/api/operations/run", json={**request, "memory": "m"}), 404)
    assert "'m'" in body["detail"]

    path = make_memory(tmp_path / "memories", "m")
    run = ok(client.post("/api/operations/run", json={**request, "memory": "m", "save": "scouted"}))
    assert run["log"]["controller"] == "scout:m"
    assert ok(client.get("/api/operations"))[0]["summary"]["controller"] == "scout:m"
    # the same operation with the kernel directly
    agent = default_agent(resolve_sensors(",".join(SENSORS)))
    goal = get_goal("find-human")
    sim = Simulation(
        build_world(load_builtin_template("EASY"), 3),
        agent,
        goal,
        seed=3,
        rewards=variation(2),
        max_actions=DEFAULT_MAX_OPERATION_ACTIONS,
    )
    controller = make_controller(f"scout:{path}", ControllerContext(goal.name, tuple(s.name for s in agent.sensors)))
    assert run["summary"] == as_json(run_operation(sim, controller).summary)
    assert ok(client.get("/api/operations/scouted/knowledge")) == run["knowledge"]

    refused(client.post("/api/operations/run", json={**request, "memory": "m", "weights": "w"}), 404)
    refused(client.post("/api/operations/run", json={"template": "EASY", "memory": "m"}), 422)


@pytest.mark.parametrize(
    "controller", ["policy", "policy:tests.policies:AlwaysScan", "sb3", "sb3:/tmp/model.zip", "no-such-controller"]
)
def test_controllers_that_load_code_or_files_are_not_served(client, controller):
    body = refused(client.post("/api/operations/run", json={"template": "EASY", "controller": controller}), 422)
    assert "not served" in body["detail"]
    assert body["errors"] == [{"field": "body.controller", "message": "unknown controller"}]
    assert ok(client.get("/api/operations")) == []


def test_bad_goals_and_sensors_are_422(client):
    assert (
        "goal"
        in refused(client.post("/api/operations/run", json={"template": "EASY", "goal": "find-cat"}), 422)["detail"]
    )
    assert (
        "sensor"
        in refused(client.post("/api/operations/run", json={"template": "EASY", "sensors": ["sonar"]}), 422)["detail"]
    )
    refused(client.post("/api/operations/run", json={"template": "EASY", "sensors": []}), 422)
    refused(client.post("/api/operations/run", json={"template": "EASY", "variation": 3}), 422)


# ---------------- experiments ----------------

MEASURES = ("goal_completion", "actions", "remaining_health", "remaining_energy")


def evaluation_rows() -> list[list[dict]]:
    """Two stored units of hand-made evaluation rows (the shape run_batch writes)."""

    def row(controller, template, index, completion, actions, health, energy):
        return {
            "controller": controller,
            "goal": "find-human",
            "template": template,
            "world_index": index,
            "operation_index": 0,
            "world_seed": 100 + index,
            "seed": 200 + index,
            "goal_completion": completion,
            "actions": actions,
            "remaining_health": health,
            "remaining_energy": energy,
            "end_reason": "goal" if completion else "energy",
        }

    return [
        [
            row("Random", "HARD", 0, 0.0, 90, 50.0, 0.0),
            row("Random", "EASY", 0, 100.0, 10, 100.0, 80.0),
            row("Heuristic", "EASY", 0, 100.0, 6, 100.0, 90.0),
        ],
        [
            row("Random", "EASY", 1, 0.0, 30, 70.0, 20.0),
            row("Heuristic", "EASY", 1, 100.0, 8, 90.0, 85.5),
            row("Heuristic", "HARD", 0, 100.0, 40, 25.0, 10.0),
            row("Random", "HARD", 1, 0.0, 60, 0.0, 30.0),
        ],
    ]


def store_experiments(workspace_path: Path) -> None:
    from scoutsim.store.workspace import Workspace

    workspace = Workspace(workspace_path)
    spec = {"kind": "evaluate", "name": "hand", "description": "hand-made rows", "goal": "find-human"}
    assert workspace.begin_experiment("hand", "evaluate", spec, "identity-1", force=False) == "new"
    for unit, rows in enumerate(evaluation_rows()):
        workspace.store_unit("hand", unit, rows)
    workspace.finish_experiment("hand", {"operations": 7})
    workspace.begin_experiment("half", "evaluate", {"kind": "evaluate", "name": "half"}, "identity-2", force=False)
    workspace.store_unit("half", 0, evaluation_rows()[0])
    workspace.begin_experiment("training", "train", {"kind": "train", "name": "training"}, "identity-3", force=False)
    workspace.set_data("training", "curves", [{"iteration": 1, "memory_sars": 10}])
    workspace.begin_experiment("tuning", "tune", {"kind": "tune", "name": "tuning"}, "identity-4", force=False)
    workspace.set_data("tuning", "ga", {"generation": 2, "history": []})


def test_experiments_are_listed_with_their_status(client, tmp_path):
    assert ok(client.get("/api/experiments")) == []
    store_experiments(tmp_path / "ws.sqlite")
    listing = ok(client.get("/api/experiments"))
    assert [(e["name"], e["kind"], e["status"], e["description"]) for e in listing] == [
        ("hand", "evaluate", "done", "hand-made rows"),
        ("half", "evaluate", "running", ""),
        ("training", "train", "running", ""),
        ("tuning", "tune", "running", ""),
    ]
    assert listing[0]["finished"] is not None and listing[1]["finished"] is None


def test_an_evaluation_table_is_the_average_of_its_rows(client, tmp_path):
    store_experiments(tmp_path / "ws.sqlite")
    body = ok(client.get("/api/experiments/hand"))
    assert (body["name"], body["kind"], body["status"], body["summary"]) == (
        "hand",
        "evaluate",
        "done",
        {"operations": 7},
    )
    assert body["spec"]["description"] == "hand-made rows"
    assert body["operations"] == 7
    rows = [r for unit in evaluation_rows() for r in unit]
    expected = []
    for template in ("EASY", "HARD"):  # difficulty order, then first-seen controller order
        for controller in ("Random", "Heuristic"):
            group = [r for r in rows if (r["controller"], r["template"]) == (controller, template)]
            expected.append(
                {
                    "controller": controller,
                    "template": template,
                    "operations": len(group),
                    **{m: sum(r[m] for r in group) / len(group) for m in MEASURES},
                }
            )
    assert len(body["table"]) == len(expected)
    intervals = [{k: r.pop(k) for k in list(r) if k.endswith("_ci95")} for r in body["table"]]
    for got, want in zip(body["table"], expected):
        assert got == pytest.approx(want)
    for row, interval in zip(body["table"], intervals):
        assert set(interval) == {f"{m}_ci95" for m in MEASURES}
        assert all(interval[f"{m}_ci95"][0] <= row[m] <= interval[f"{m}_ci95"][1] for m in MEASURES)
    assert intervals[3]["goal_completion_ci95"] == [100.0, 100.0]  # one operation: no spread
    # hand-checked figures for two cells of the table
    assert body["table"][0] == {
        "controller": "Random",
        "template": "EASY",
        "operations": 2,
        "goal_completion": 50.0,
        "actions": 20.0,
        "remaining_health": 85.0,
        "remaining_energy": 50.0,
    }
    assert body["table"][3] == {
        "controller": "Heuristic",
        "template": "HARD",
        "operations": 1,
        "goal_completion": 100.0,
        "actions": 40.0,
        "remaining_health": 25.0,
        "remaining_energy": 10.0,
    }
    overall = {o["controller"]: o for o in body["overall"]}
    overall_intervals = {c: {k: o.pop(k) for k in list(o) if k.endswith("_ci95")} for c, o in overall.items()}
    low, high = overall_intervals["Random"]["goal_completion_ci95"]
    assert low <= overall["Random"]["goal_completion"] <= high and low < high  # the overall rows carry intervals too
    assert overall["Random"] == pytest.approx(
        {
            "controller": "Random",
            "template": "all",
            "operations": 4,
            "goal_completion": 25.0,
            "actions": 47.5,
            "remaining_health": 55.0,
            "remaining_energy": 32.5,
        }
    )
    assert overall["Heuristic"]["operations"] == 3
    assert overall["Heuristic"]["remaining_energy"] == pytest.approx((90.0 + 85.5 + 10.0) / 3)

    half = ok(client.get("/api/experiments/half"))
    assert half["status"] == "running" and half["operations"] == 3
    training = ok(client.get("/api/experiments/training"))
    assert training["curves"] == [{"iteration": 1, "replicates": 1, "memory_sars": 10}]  # the mean over 1 replicate
    assert training["replicates"] == 1 and training["replicate_curves"] == {"1": [{"iteration": 1, "memory_sars": 10}]}
    assert ok(client.get("/api/experiments/tuning"))["ga"] == {"generation": 2, "history": []}
    refused(client.get("/api/experiments/absent"), 404)


def test_a_real_evaluation_is_served_with_its_averages(client, tmp_path):
    from scoutsim.experiments.backends import SerialBackend
    from scoutsim.experiments.runner import RunContext, run_spec
    from scoutsim.experiments.specs import parse_spec
    from scoutsim.store.workspace import Workspace

    ctx = RunContext(Workspace(tmp_path / "ws.sqlite"), SerialBackend(), tmp_path / "memories")
    spec = parse_spec(
        {
            "kind": "evaluate",
            "name": "tiny-eval",
            "goal": "find-human",
            "worlds": 1,
            "per_world": 2,
            "templates": ["EASY", "MEDIUM"],
            "controllers": [{"label": "Random", "spec": "random"}, {"label": "HFH", "spec": "heuristic-fh"}],
        }
    )
    rows = run_spec(spec, ctx)
    body = ok(client.get("/api/experiments/tiny-eval"))
    assert body["operations"] == len(rows) == 8
    for entry in body["table"]:
        group = [r for r in rows if (r["controller"], r["template"]) == (entry["controller"], entry["template"])]
        assert entry["operations"] == len(group) == 2
        for m in MEASURES:
            assert entry[m] == pytest.approx(sum(r[m] for r in group) / len(group))
    assert [(e["controller"], e["template"]) for e in body["table"]] == [
        ("Random", "EASY"),
        ("HFH", "EASY"),
        ("Random", "MEDIUM"),
        ("HFH", "MEDIUM"),
    ]


def test_an_experiment_report_is_an_html_page_once_it_has_finished(client, tmp_path):
    store_experiments(tmp_path / "ws.sqlite")
    page = client.get("/api/experiments/hand/report")
    assert page.status_code == 200, page.text[:500]
    assert page.headers["content-type"].startswith("text/html")
    assert "hand" in page.text and "SCOUt: hand" in page.text
    assert page.text.count("<img") == 2 and "data:image/png;base64," in page.text
    assert "Heuristic" in page.text and "Random" in page.text
    assert "has not finished" in refused(client.get("/api/experiments/half/report"), 409)["detail"]
    refused(client.get("/api/experiments/absent/report"), 404)
    assert not list(tmp_path.glob("scout-report-*"))


# ---------------- bad requests ----------------


@pytest.fixture
def saved(client, tmp_path):
    """A saved template, world and operation, with their bytes as served, and a
    snapshot of the files around the test's folder."""
    template = {**easy(), "name": "keep-template"}
    ok(client.post("/api/templates", json={"template": template}), 201)
    world = ok(client.post("/api/worlds/build", json={"template": "EASY", "seed": 1}))["world"]
    ok(client.post("/api/worlds", json={"name": "keep-world", "world": world}), 201)
    ok(client.post("/api/operations/run", json={"template": "EASY", "seed": 1, "save": "keep-operation"}))
    return snapshot(client, tmp_path)


def snapshot(client, tmp_path) -> dict:
    served = {
        path: client.get(path).content
        for path in (
            "/api/templates/keep-template",
            "/api/worlds/keep-world",
            "/api/operations/keep-operation",
            "/api/templates",
            "/api/worlds",
            "/api/operations",
            "/api/memories",
            "/api/experiments",
        )
    }
    outside = files_under(tmp_path.parent) - files_under(tmp_path) - {tmp_path}
    # an earlier test's SQLite sidecars come and go as its closed connections are collected: not this test's writes
    outside = {p for p in outside if not p.name.endswith(SQLITE_SIDECARS)}
    return {"served": served, "outside": outside}


def assert_unchanged(client, tmp_path, before: dict) -> None:
    after = snapshot(client, tmp_path)
    for path, content in before["served"].items():
        assert after["served"][path] == content, path
    assert after["outside"] == before["outside"]
    assert not [p for p in tmp_path.parent.rglob("*") if "evil" in p.name]
    inside = {p.relative_to(tmp_path).as_posix() for p in files_under(tmp_path)}
    assert inside <= {"ws.sqlite", "ws.sqlite-wal", "ws.sqlite-shm", "memories"}, inside


def test_oversized_grids_are_refused(client, tmp_path, saved):
    body = refused(client.post("/api/worlds/random", json={"height": MAX_SIDE + 1, "width": 10}), 422)
    assert str(MAX_SIDE) in body["detail"] and body["errors"][0]["field"] == "body.height"
    body = refused(client.post("/api/worlds/random", json={"height": 10, "width": MAX_SIDE + 1}), 422)
    assert str(MAX_SIDE) in body["detail"] and body["errors"][0]["field"] == "body.width"
    refused(client.post("/api/worlds/random", json={"height": 0}), 422)
    assert MAX_SIDE * MAX_SIDE <= MAX_CELLS  # so the per-side cap is the one a request meets

    big = {**easy(), "height": MAX_SIDE + 1}
    for path, body in (
        ("/api/worlds/build", {"template": big}),
        ("/api/templates/validate", {"template": big}),
        ("/api/templates", {"name": "big", "template": big}),
        ("/api/operations/run", {"template": big, "save": "big"}),
    ):
        reply = refused(client.post(path, json=body), 422)
        assert str(MAX_SIDE) in reply["detail"], path
        assert any(e["field"].endswith("height") for e in reply["errors"]), (path, reply["errors"])
    world = json.loads(saved["served"]["/api/worlds/keep-world"])
    tall = {
        **world,
        "height": MAX_SIDE + 1,
        "layers": {k: [v[r % len(v)] for r in range(MAX_SIDE + 1)] for k, v in world["layers"].items()},
    }
    reply = refused(client.post("/api/worlds", json={"name": "tall", "world": tall}), 422)
    assert f"height: {MAX_SIDE + 1} is outside 1 to {MAX_SIDE}" in reply["detail"]
    assert reply["errors"][0]["field"] == "world.height"
    assert_unchanged(client, tmp_path, saved)


def test_unknown_components_are_named(client, tmp_path, saved):
    data = easy()
    data["terrain-modifications"][0]["terrain-modification"] = "Lava Modification"
    for path, body in (
        ("/api/templates/validate", {"template": data}),
        ("/api/worlds/build", {"template": data}),
        ("/api/templates", {"name": "keep-template", "template": data, "force": True}),
        ("/api/operations/run", {"template": data, "save": "lava"}),
    ):
        reply = refused(client.post(path, json=body), 422)
        assert "Lava Modification" in reply["detail"], path
        assert "Water Pool Modification" in reply["detail"]  # the known ones are listed
    data = easy()
    data["anomalies"][0]["anomaly"] = "Dragon"
    assert "Dragon" in refused(client.post("/api/worlds/build", json={"template": data}), 422)["detail"]
    data = {**easy(), "elements": [*easy()["elements"], "Lava"]}
    assert "Lava" in refused(client.post("/api/templates/validate", json={"template": data}), 422)["detail"]

    body = refused(client.get("/api/components/modifications/Nope"), 404)
    assert "Nope" in body["detail"] and "Water Pool Modification" in body["detail"]
    assert "kinds" in refused(client.get("/api/components/widgets/Nope"), 404)["detail"]
    assert_unchanged(client, tmp_path, saved)


@pytest.mark.parametrize(
    "path",
    [
        "/api/templates/validate",
        "/api/templates",
        "/api/worlds/random",
        "/api/worlds/build",
        "/api/worlds",
        "/api/operations/run",
    ],
)
def test_malformed_json_is_400(client, tmp_path, saved, path):
    for text in (b'{"template": ', b"{'name': 'x'}", b"not json at all", b'{"name": "keep-world", "world": {]}'):
        body = refused(client.post(path, content=text, headers={"content-type": "application/json"}), 400)
        assert "malformed JSON" in body["detail"]
    assert_unchanged(client, tmp_path, saved)


def test_names_that_look_like_paths_are_refused(client, tmp_path, saved):
    world = json.loads(saved["served"]["/api/worlds/keep-world"])
    template = {**easy(), "name": "../evil"}
    for path, body in (
        ("/api/templates", {"name": "../evil", "template": easy(), "force": True}),
        ("/api/templates", {"template": template, "force": True}),
        ("/api/templates", {"name": "..", "template": easy()}),
        ("/api/worlds", {"name": "../evil", "world": world, "force": True}),
        ("/api/worlds", {"name": "/tmp/evil", "world": world}),
        ("/api/worlds", {"name": "keep-world/../../evil", "world": world, "force": True}),
        ("/api/operations/run", {"template": "EASY", "save": "../evil", "force": True}),
        ("/api/operations/run", {"template": "../evil"}),
        ("/api/operations/run", {"world": "../evil"}),
        ("/api/operations/run", {"template": "EASY", "controller": "scout", "memory": "../evil"}),
        ("/api/operations/run", {"template": "EASY", "controller": "scout", "memory": "../../ws"}),
        ("/api/worlds/build", {"template": "../keep-template"}),
    ):
        response = client.post(path, json=body)
        assert 400 <= response.status_code < 500, (path, body, response.status_code, response.text[:300])
        assert "invalid name" in response.json()["detail"], (path, body)
    for path in (
        "/api/worlds/..evil",
        "/api/templates/..evil",
        "/api/operations/..evil",
        "/api/operations/..evil/knowledge",
        "/api/experiments/..evil",
        "/api/experiments/..evil/report",
        "/api/worlds/%2E%2E%2Fevil",
        "/api/worlds/..%2Fevil",
        "/api/templates/..%2F..%2Fevil",
        "/api/worlds/../evil",
        "/api/worlds/.hidden",
    ):
        response = client.get(path)
        assert 400 <= response.status_code < 500, (path, response.status_code, response.text[:300])
    assert_unchanged(client, tmp_path, saved)


def test_a_body_over_the_limit_is_413(tmp_path):
    limit, world_limit = 16 * 1024, 48 * 1024  # saving a world has a limit of its own
    with make_client(tmp_path, max_body_bytes=limit, max_world_body_bytes=world_limit) as client:
        template = {**easy(), "name": "keep-template"}
        ok(client.post("/api/templates", json={"template": template}), 201)
        world = ok(client.post("/api/worlds/build", json={"template": "EASY", "seed": 1}))["world"]
        assert len(json.dumps({"name": "keep-world", "world": world})) < limit
        ok(client.post("/api/worlds", json={"name": "keep-world", "world": world}), 201)
        ok(client.post("/api/operations/run", json={"template": "EASY", "seed": 1, "save": "keep-operation"}))
        before = snapshot(client, tmp_path)

        padded = {**template, "padding": "x" * (2 * limit)}
        body = refused(client.post("/api/templates", json={"template": padded, "force": True}), 413)
        assert str(limit) in body["detail"]
        big_world = {"name": "keep-world", "world": {**world, "name": "y" * (2 * world_limit)}, "force": True}
        assert str(world_limit) in refused(client.post("/api/worlds", json=big_world), 413)["detail"]

        def chunks():  # no Content-Length: the limit is counted as the body arrives
            text = json.dumps(big_world).encode()
            for start in range(0, len(text), 4096):
                yield text[start : start + 4096]

        response = client.post("/api/worlds", content=chunks(), headers={"content-type": "application/json"})
        assert "content-length" not in {k.lower() for k in response.request.headers}
        assert response.status_code == 413, response.text[:300]
        assert str(world_limit) in response.json()["detail"]
        assert_unchanged(client, tmp_path, before)

        # a world over the general limit but within its own is saved
        roomy = {"name": "roomy", "world": {**world, "name": "y" * (2 * limit)}}
        assert limit < len(json.dumps(roomy)) < world_limit
        ok(client.post("/api/worlds", json=roomy), 201)
        assert ok(client.get("/api/worlds/roomy"))["name"] == "y" * (2 * limit)


@pytest.mark.parametrize("scale", [6.103515625e-05, 1e-300])
def test_an_operation_at_a_tiny_scale_runs_its_sensors_over_the_whole_grid(client, scale):
    """A sensor's range at a scale of a fraction of a foot is millions of cells (or
    no finite number): the scan covers the grid, and the answer is no 500."""
    template = {
        "name": "tiny-scale",
        "height": 8,
        "width": 8,
        "scale": scale,
        "elements": ["Elevation", "Water Depth"],
    }
    body = {"template": template, "goal": "map-water", "sensors": ["elevation", "water"], "seed": 1}
    reply = client.post("/api/operations/run", json=body)
    assert reply.status_code == 200, reply.text
    events, summary = reply.json()["log"]["events"], reply.json()["summary"]
    water = next(i for i, e in enumerate(events) if e["action"] == "scan:water")
    assert summary["goal_completion"] == 100.0 and summary["actions"] == water + 1  # one water scan maps it all


def test_a_run_without_sensors_uses_the_default_sensors_its_world_measures(client):
    dry = {**easy(), "name": "dry", "elements": ["Elevation", "Temperature"], "terrain-modifications": []}
    dry["seeds"] = {k: v for k, v in dry["seeds"].items() if k in dry["elements"]}
    ran = ok(client.post("/api/operations/run", json={"template": dry, "seed": 2, "max_actions": 20}))
    assert ran["log"]["sensors"] == ["elevation", "temperature"]  # no water, no decibel: the world has neither
    named = refused(client.post("/api/operations/run", json={"template": dry, "seed": 2, "sensors": ["decibel"]}), 422)
    assert "decibel" in named["detail"]
