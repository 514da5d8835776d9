"""Rule sets through the HTTP API: the run and build requests take one, the
components list them, and a bad one is a 422 naming the field."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from scoutsim.server import ServerSettings, create_app


@pytest.fixture()
def client(tmp_path):
    return TestClient(create_app(ServerSettings(workspace=tmp_path / "ws.sqlite", memories=tmp_path / "memories")))


def test_an_operation_runs_under_the_rule_set_it_is_given(client):
    thesis = client.post("/api/operations/run", json={"template": "HARD", "seed": 3, "controller": "random"})
    old = client.post(
        "/api/operations/run", json={"template": "HARD", "seed": 3, "controller": "random", "rules": "scout-2018"}
    )
    assert thesis.status_code == old.status_code == 200
    assert thesis.json()["log"]["rules"]["label"] == "thesis"
    assert old.json()["log"]["rules"]["label"] == "scout-2018"
    assert old.json()["log"]["world"]["rules"]["label"] == "scout-2018"
    table = client.post(
        "/api/operations/run", json={"template": "HARD", "rules": {"profile": "scout-2018", "W6": "off"}}
    )
    assert table.json()["log"]["rules"]["label"] == "scout-2018 with W6=off"


def test_a_bad_rule_set_is_a_422_naming_the_field(client):
    for rules, text in (
        ("scout-2019", "unknown rule set"),
        ({"profile": "thesis", "Q1": "on"}, "unknown rule switch"),
        ({"W1": "sometimes"}, "on or off"),
    ):
        reply = client.post("/api/operations/run", json={"template": "EASY", "rules": rules})
        assert reply.status_code == 422 and text in reply.json()["detail"]
        assert reply.json()["errors"][0]["field"] == "body.rules"


def test_worlds_build_under_a_rule_set_and_the_components_list_the_rule_sets(client):
    built = client.post("/api/worlds/build", json={"template": "HARD", "seed": 2, "rules": "scout-2018"}).json()
    assert built["world"]["rules"]["on"][:3] == ["W1", "W2", "W3"]
    listed = client.get("/api/components").json()["rule_sets"]
    assert [p["name"] for p in listed["profiles"]] == ["thesis", "scout-2018"]
    assert len(listed["switches"]) == 25 and all(s["profiles"] == ["scout-2018"] for s in listed["switches"])
