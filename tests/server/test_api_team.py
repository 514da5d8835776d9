"""Team operations in the web API (docs/server.md "Teams"): `POST /api/operations/run`
with a `team`, its reply (the team's summary, log and knowledge, merged and per
agent), each bad team refused with a 422 naming its field, and a saved team log read
back and replayed."""

from __future__ import annotations

import numpy as np
import pytest

from scoutsim.compose.replay import team_knowledge
from scoutsim.server.settings import TEAM_WORK_FACTOR
from scoutsim.sim.team import MAX_AGENTS
from tests.server.test_api import make_client, ok, refused

MEASURES = ("goal_completion", "actions", "remaining_health", "remaining_energy", "end_reason", "long_term_reward")


@pytest.fixture
def client(tmp_path):
    with make_client(tmp_path) as c:
        yield c


def grids(knowledge: dict) -> dict[str, np.ndarray]:
    return {element: np.asarray(grid) for element, grid in knowledge["first_known"].items()}


def test_a_team_run_answers_the_teams_summary_log_and_knowledge(client):
    body = {"template": "EASY", "seed": 2, "controller": "heuristic", "team": {"agents": 4, "communication": "none"}}
    run = ok(client.post("/api/operations/run", json=body))
    summary, log, knowledge = run["summary"], run["log"], run["knowledge"]
    assert run["name"] is None
    assert log["format"] == "scoutsim.operation" and log["team"] == {
        "agents": 4,
        "communication": "none",
        "budget": None,
    }
    assert len(log["agents"]) == len(log["starts"]) == len(summary["agents"]) == 4
    assert len({tuple(start) for start in log["starts"]}) == 4  # each agent on a cell of its own
    assert [a["start"] for a in log["agents"]] == log["starts"]
    assert summary["actions"] == sum(len(a["events"]) for a in log["agents"])
    assert summary["steps"] == max(len(a["events"]) for a in log["agents"]) == knowledge["events"]
    assert log["world"]["height"] == 8 and log["controllers"] == ["heuristic"] * 4

    # each agent's knowledge is the replay's; the team's is the earliest step of any agent
    agents = knowledge["agents"]
    assert [a["agent"] for a in agents] == [0, 1, 2, 3]
    assert [a["events"] for a in agents] == [len(a["events"]) for a in log["agents"]]
    replayed = team_knowledge(log)
    assert [a["first_known"] for a in agents] == [a["first_known"] for a in replayed["agents"]]
    merged = grids(knowledge)
    for element, first in merged.items():
        each = np.stack([grids(a)[element] for a in agents])
        known = each >= 0
        earliest = np.where(known, each, np.iinfo(np.int64).max).min(axis=0)
        assert np.array_equal(first, np.where(known.any(axis=0), earliest, -1)), element
    # without communication, the agents' maps differ and each is a part of the team's
    assert any(not np.array_equal(grids(agents[0])[e], grids(agents[1])[e]) for e in merged)
    assert (merged["Elevation"] >= 0).sum() > max((grids(a)["Elevation"] >= 0).sum() for a in agents)
    # each agent's scan cell is known to it from that step
    for a, logged in zip(agents, log["agents"]):
        scans = [(k, e) for k, e in enumerate(logged["events"]) if e["action"] == "scan:elevation"]
        for k, event in scans:
            assert 0 <= grids(a)["Elevation"][event["row"], event["col"]] <= k


def test_full_communication_gives_every_agent_the_teams_map(client):
    body = {"template": "MEDIUM", "seed": 1, "controller": "heuristic", "team": {"agents": 3, "communication": "full"}}
    knowledge = ok(client.post("/api/operations/run", json=body))["knowledge"]
    merged = grids(knowledge)
    for agent in knowledge["agents"]:
        for element, first in grids(agent).items():
            assert np.array_equal(first, merged[element]), (agent["agent"], element)


def test_a_team_of_one_has_the_single_operations_numbers(client):
    body = {"template": "MEDIUM", "seed": 5, "controller": "heuristic", "max_actions": 300}
    single = ok(client.post("/api/operations/run", json=body))
    team = ok(client.post("/api/operations/run", json={**body, "team": {"agents": 1}}))
    assert {k: team["summary"][k] for k in MEASURES} == {k: single["summary"][k] for k in MEASURES}
    assert team["summary"]["steps"] == single["summary"]["actions"]
    assert team["log"]["agents"][0]["events"] == single["log"]["events"]
    assert team["log"]["starts"] == [single["log"]["start"]]
    assert team["knowledge"]["agents"][0]["first_known"] == single["knowledge"]["first_known"]
    assert team["knowledge"]["first_known"] == single["knowledge"]["first_known"]


def test_without_a_team_the_reply_is_the_single_operations(client):
    body = {"template": "EASY", "seed": 3, "controller": "random"}
    plain = client.post("/api/operations/run", json=body)
    null = client.post("/api/operations/run", json={**body, "team": None})
    assert plain.status_code == null.status_code == 200
    assert plain.content == null.content
    assert "team" not in plain.json()["log"] and "agents" not in plain.json()["knowledge"]


@pytest.mark.parametrize(
    ("team", "extra", "field", "words"),
    [
        ({"agents": 0}, {}, "body.team.agents", "greater than or equal to 1"),
        ({"agents": MAX_AGENTS + 1}, {}, "body.team.agents", f"less than or equal to {MAX_AGENTS}"),
        ({"agents": 27}, {}, "body.team.agents", "free start cells"),
        ({"communication": "radio"}, {}, "body.team.communication", "unknown communication 'radio'"),
        ({"communication": "range:0.5"}, {}, "body.team.communication", "below 1 cell"),
        ({"communication": "range:0"}, {}, "body.team.communication", "below 1 cell"),
        ({"communication": "range:"}, {}, "body.team.communication", "unknown communication"),
        ({"budget": 0}, {}, "body.team.budget", "greater than or equal to 1"),
        ({"agents": 3, "controllers": ["random", "heuristic"]}, {}, "body.team.controllers", "2 controllers for 3"),
        ({"agents": 2, "controllers": []}, {}, "body.team.controllers", "at least 1"),
        ({"agents": 2, "controllers": ["nope"]}, {}, "body.team.controllers.0", "not served"),
        ({"agents": 2, "controllers": ["random", "scout"]}, {}, "body.memory", "needs a memory"),
        ({"agents": 9}, {"max_actions": 5000}, "body.max_actions", "team limit of 40000"),
        ({"agents": 2, "colour": "red"}, {}, "body.team.colour", "Extra inputs"),
    ],
)
def test_a_bad_team_is_refused_naming_its_field(client, team, extra, field, words):
    body = {"template": "EASY", "seed": 0, "team": team, **extra}
    answer = refused(client.post("/api/operations/run", json=body), 422)
    assert [e["field"] for e in answer["errors"]] == [field], answer
    assert words in answer["detail"] and "\n" not in answer["detail"], answer
    assert field in answer["detail"] or field == "body.memory", answer


def test_a_team_is_held_to_the_servers_work_and_world_limits(tmp_path):
    with make_client(tmp_path, max_operation_actions=20, max_world_cells=200) as client:
        limits = ok(client.get("/api/components"))["limits"]
        assert limits["max_agents"] == MAX_AGENTS and limits["max_team_actions"] == TEAM_WORK_FACTOR * 20
        # not given, max_actions is the server's cap, or what the team's work allows
        run = ok(client.post("/api/operations/run", json={"template": "EASY", "controller": "random", "team": {}}))
        assert run["summary"]["steps"] <= 20
        three = {"template": "EASY", "controller": "random", "seed": 1, "team": {"agents": 3}}
        run = ok(client.post("/api/operations/run", json=three))
        assert run["summary"]["steps"] <= 20 and run["summary"]["actions"] <= 3 * 20
        # 64 cells an agent: 3 agents are 192 cells, 4 are over 200
        answer = refused(client.post("/api/operations/run", json={**three, "team": {"agents": 4}}), 422)
        assert (
            answer["errors"][0]["field"] == "body.team.agents" and "over this server's limit of 200" in answer["detail"]
        )
        capped = refused(client.post("/api/operations/run", json={**three, "max_actions": 21}), 422)
        assert capped["errors"][0]["field"] == "body.max_actions"
        ok(client.post("/api/operations/run", json={**three, "max_actions": 20}))


def test_a_saved_team_log_is_listed_read_back_and_replayed(client, tmp_path):
    body = {
        "template": "EASY",
        "seed": 4,
        "controller": "heuristic",
        "team": {"agents": 4, "communication": "range:3", "budget": 5, "controllers": ["heuristic", "random"] * 2},
        "save": "team-4",
    }
    run = ok(client.post("/api/operations/run", json=body))
    assert run["name"] == "team-4"
    assert run["log"]["controllers"] == ["heuristic", "random"] * 2
    assert run["log"]["team"] == {"agents": 4, "communication": "range:3", "budget": 5}
    [entry] = ok(client.get("/api/operations"))
    assert entry["name"] == "team-4"
    assert entry["summary"]["agents"] == 4 and entry["summary"]["steps"] == run["summary"]["steps"]
    assert entry["summary"]["controller"] == "heuristic,random"
    assert ok(client.get("/api/operations/team-4")) == run["log"]
    assert ok(client.get("/api/operations/team-4/knowledge")) == run["knowledge"]

    # read by a fresh server (nothing kept in memory), the knowledge is replayed from the log
    from scoutsim.server import knowledge as kept

    kept._kept.clear()
    assert ok(client.get("/api/operations/team-4/knowledge")) == run["knowledge"]


def test_a_team_log_that_does_not_replay_is_refused(client):
    run = ok(client.post("/api/operations/run", json={"template": "EASY", "seed": 1, "team": {"agents": 2}}))
    log = run["log"]
    moved = next(e for e in log["agents"][1]["events"] if not e["action"].startswith("scan:"))
    moved["row"] = (moved["row"] + 1) % 8
    with pytest.raises(Exception, match="does not replay in its world: agent 1"):
        team_knowledge(log)
    log["starts"] = log["starts"][:1]
    with pytest.raises(Exception, match="'starts' must be 2 cells"):
        team_knowledge(log)
