"""Who may write: `scout serve --require-token` on loopback answers 401 to every API
route without the token and works with it; the token never appears in the log;
`--read-only` refuses every write with 403 and leaves the workspace unchanged; no
CORS header is ever sent."""

from __future__ import annotations

import re

import httpx

from tests.server.live import serve
from tests.server.test_api import ROUTES

TOKEN = "s3cret-token-for-the-test"


def _concrete(path: str) -> str:
    return path.replace("{kind}", "elements").replace("{name}", "EASY")


def test_without_the_token_every_route_is_401_and_with_it_the_session_works(tmp_path):
    with serve(tmp_path, "--require-token", env={"SCOUT_TOKEN": TOKEN}) as server:
        for method, path in sorted(ROUTES):
            for headers in ({}, {"Authorization": "Bearer wrong"}, {"Authorization": TOKEN}):
                reply = httpx.request(method, server.url + _concrete(path), headers=headers, json={}, timeout=30)
                assert reply.status_code == 401, (method, path, headers, reply.status_code)
                assert reply.json()["errors"] == [] and reply.headers["www-authenticate"] == "Bearer"
        assert httpx.get(server.url + "/openapi.json").status_code == 401
        assert httpx.get(server.url + "/").status_code == 200  # the page asks for the token
        auth = {"Authorization": f"Bearer {TOKEN}"}
        world = httpx.post(server.url + "/api/worlds/build", json={"template": "EASY"}, headers=auth, timeout=60)
        saved = httpx.post(server.url + "/api/worlds", json={"name": "w", "world": world.json()["world"]}, headers=auth)
        assert saved.status_code == 201
        assert httpx.get(server.url + "/api/worlds/w", headers=auth).json()["name"] == world.json()["world"]["name"]
        document = httpx.get(server.url + "/openapi.json", headers=auth).json()
        assert all("401" in op["responses"] for item in document["paths"].values() for op in item.values())
        preflight = httpx.options(
            server.url + "/api/worlds",
            headers={**auth, "Origin": "http://evil.example", "Access-Control-Request-Method": "POST"},
        )
        assert not any(k.lower().startswith("access-control-") for k in preflight.headers)
    assert TOKEN not in server.stderr and "/api/worlds" in server.stderr  # logged requests, never the token


def test_a_token_is_generated_and_printed_when_asked_for_and_none_is_given(tmp_path):
    with serve(tmp_path, "--require-token") as server:
        assert httpx.get(server.url + "/api/health").status_code == 401
    printed = re.search(r"API token .*?: \s*([A-Za-z0-9_-]{40,})", server.stderr, re.S)
    assert printed is not None, server.stderr


def test_read_only_refuses_every_write_and_changes_nothing(tmp_path):
    from scoutsim.store.workspace import Workspace
    from scoutsim.world import build_world, load_builtin_template

    world = build_world(load_builtin_template("EASY"), 1).to_dict()
    Workspace(tmp_path / "ws.sqlite").save("world", "kept", world)
    before = (tmp_path / "ws.sqlite").read_bytes()
    with serve(tmp_path, "--read-only") as server:
        for path, body in (
            ("/api/templates", {"name": "t", "template": load_builtin_template("EASY").to_json_dict()}),
            ("/api/worlds", {"name": "kept", "world": world, "force": True}),
            ("/api/operations/run", {"template": "EASY", "save": "op", "max_actions": 5}),
        ):
            reply = httpx.post(server.url + path, json=body, timeout=60)
            assert reply.status_code == 403, (path, reply.text)
        ran = httpx.post(server.url + "/api/operations/run", json={"world": "kept", "max_actions": 5}, timeout=60)
        assert ran.status_code == 200 and ran.json()["name"] is None  # reading and running still work
        document = httpx.get(server.url + "/openapi.json").json()
        assert "403" in document["paths"]["/api/worlds"]["post"]["responses"]
    assert (tmp_path / "ws.sqlite").read_bytes() == before
