"""`scout run --agents N --communication M` (docs/teams.md): one summary with the
team's goal completion and a per-agent list; --agents 1 gives the single-agent
result; bad team options are one line naming the option, status 2."""

from __future__ import annotations

import json

import pytest

from scoutsim import cli
from scoutsim.compose import OperationConfig, build_operation, build_team_operation
from scoutsim.errors import Invalid


def scout(capsys, *args: str) -> tuple[int, str, str]:
    try:
        cli.main(list(args))
        code = 0
    except SystemExit as stop:
        code = int(stop.code or 0)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_a_team_run_prints_the_teams_completion_and_every_agent(capsys, tmp_path):
    log = tmp_path / "team.json"
    code, out, err = scout(
        capsys, "run", "--template", "HARD", "--seed", "7", "--agents", "4", "--communication", "full",
        "--json", "--log", str(log),
    )  # fmt: skip
    assert code == 0, err
    summary = json.loads(out)
    assert summary["team"] == {"agents": 4, "communication": "full", "budget": None}
    assert len(summary["agents"]) == 4 and [a["agent"] for a in summary["agents"]] == [0, 1, 2, 3]
    assert summary["actions"] == sum(a["actions"] for a in summary["agents"])
    assert 0.0 <= summary["goal_completion"] <= 100.0 and summary["steps"] >= max(
        a["actions"] for a in summary["agents"]
    )
    written = json.loads(log.read_text())
    assert written["team"]["agents"] == 4 and len(written["agents"]) == 4
    assert [len(a["events"]) for a in written["agents"]] == [a["actions"] for a in summary["agents"]]
    assert len({tuple(a["start"]) for a in written["agents"]}) == 4


def test_agents_1_gives_the_single_agent_result(capsys):
    for seed in ("3", "7"):
        code, out, _ = scout(capsys, "run", "--template", "HARD", "--seed", seed, "-c", "heuristic-fh", "--json")
        code_team, out_team, _ = scout(
            capsys, "run", "--template", "HARD", "--seed", seed, "-c", "heuristic-fh", "--agents", "1", "--json"
        )
        assert code == code_team == 0
        single, team = json.loads(out), json.loads(out_team)
        for key in (
            "goal_completion",
            "actions",
            "remaining_health",
            "remaining_energy",
            "end_reason",
            "long_term_reward",
        ):
            assert team[key] == single[key], key
        assert team["agents"][0]["actions"] == single["actions"]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--agents", "0"], "--agents"),
        (["--agents", "65"], "--agents"),
        (["--agents", "2", "--communication", "shout"], "--communication: unknown communication model 'shout'"),
        (["--agents", "2", "--communication", "range:0.5"], "--communication: communication range must be"),
        (["--agents", "2", "--message-budget", "0"], "--message-budget"),
        (["--agents", "3", "-c", "random,heuristic-fh"], "--controller: 2 controllers for 3 agents"),
        (["--agents", "64", "--template", "EASY"], "more agents (64) than free start cells"),
    ],
)
def test_bad_team_options_are_one_line_naming_the_option(capsys, options, message):
    code, out, err = scout(capsys, "run", "--seed", "1", *options)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], err


def test_the_composition_layer_takes_a_team_and_names_a_bad_field():
    config = OperationConfig.of(template="MEDIUM", seed=4, controller="heuristic-fh", team={"agents": 1})
    single = build_operation(OperationConfig.of(template="MEDIUM", seed=4, controller="heuristic-fh")).run()
    team = build_team_operation(config).run()
    assert team.agent_result(0).summary == single.summary
    mixed = OperationConfig.of(
        template="MEDIUM", seed=4, team={"agents": 2, "members": [{"controller": "random", "sensors": "elevation,water"},
                                                                  {"energy": 150, "start": [0, 0]}]},
    )  # fmt: skip
    operation = build_team_operation(mixed)
    assert operation.team.sims[0].element_types == ("Elevation", "Water Depth")
    assert operation.team.sims[1].agent.energy == 150 and operation.team.sims[1].start == (0, 0)
    assert operation.specs == ["random", "random"]
    with pytest.raises(Invalid, match=r"team: members: 1 members for 2 agents"):
        OperationConfig.of(team={"agents": 2, "members": [{}]})
    with pytest.raises(Invalid, match=r"team\.communication: unknown communication model"):
        OperationConfig.of(team={"agents": 2, "communication": "radio"})
    with pytest.raises(Invalid, match=r"team\.controllers: unknown controller 'wizard'"):
        OperationConfig.of(team={"agents": 2, "controllers": ["wizard"]})
