"""The team study (docs/teams.md): team columns in evaluations, their rows, the
claims' `scale`, and `scout reproduce --study teams --quick` end to end."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from importlib import resources

import pytest

from scoutsim import cli
from scoutsim.compose import AgentConfig, TeamConfig
from scoutsim.controllers.base import make_controller
from scoutsim.experiments.batch import TeamSource, plan_operations, run_batch
from scoutsim.experiments.claims import Paired, parse_claim
from scoutsim.experiments.findings import Pairing, decide_claim
from scoutsim.experiments.records import ResultRow
from scoutsim.experiments.specs import resolve_spec
from scoutsim.reports.study import build_study_report
from scoutsim.store.workspace import Workspace


def test_a_team_column_of_one_gives_the_single_agent_rows_and_a_team_of_four_its_own():
    plan = plan_operations(3, "evaluate", "find-human", ("EASY", "HARD"), 4, 2)
    config = AgentConfig.of(goal="find-human")
    one = TeamSource(lambda context: make_controller("heuristic-fh", context), TeamConfig(agents=1))
    four = TeamSource(lambda context: make_controller("frontier", context), TeamConfig(agents=4, communication="full"))
    rows = run_batch(plan, ["heuristic-fh", one, four], config, labels=["single", "team of 1", "team of 4"])
    single = [r for r in rows if r.controller == "single"]
    team = [r for r in rows if r.controller == "team of 1"]
    assert [replace(r, controller="x", agents=0, steps=None, coverage=None) for r in team] == [
        replace(r, controller="x") for r in single
    ]
    assert all(r.agents == 1 and r.steps == r.actions for r in team)
    fours = [r for r in rows if r.controller == "team of 4"]
    assert all(r.agents == 4 and r.steps is not None and r.actions <= 4 * r.steps for r in fours)
    assert all(0.0 <= (r.coverage or 0.0) <= 100.0 for r in fours)


def test_a_team_row_keeps_its_team_fields_and_a_single_row_is_stored_as_before():
    single = ResultRow("A", "find-human", "EASY", 0, 1, 11, 12, 100.0, 7, 90.0, 80.0, "goal")
    assert set(single.to_dict()) == {
        "controller", "goal", "template", "world_index", "operation_index", "world_seed", "seed",
        "goal_completion", "actions", "remaining_health", "remaining_energy", "end_reason", "rules",
    }  # fmt: skip
    team = replace(single, agents=4, steps=3, coverage=41.5)
    stored = team.to_dict()
    assert stored["agents"] == 4 and stored["steps"] == 3 and stored["coverage"] == 41.5
    assert ResultRow.from_dict(stored) == team and ResultRow.from_dict(single.to_dict()) == single


def test_a_paired_claim_with_a_scale_compares_a_with_a_multiple_of_b():
    claim = parse_claim(
        {"id": "x", "section": "teams", "text": "t", "paired": ["e", "A", "B"], "measure": "steps", "scale": 0.5,
         "direction": -1}
    )  # fmt: skip
    assert isinstance(claim.comparison, Paired) and claim.comparison.scale == 0.5
    a = [
        ResultRow("A", "find-human", "EASY", w, 0, w, w, 100.0, 8, 1.0, 1.0, "goal", agents=4, steps=4)
        for w in range(50)
    ]
    b = [
        ResultRow("B", "find-human", "EASY", w, 0, w, w, 100.0, 10, 1.0, 1.0, "goal", agents=1, steps=10)
        for w in range(50)
    ]
    pairing = Pairing.of({(r.template, r.world_index, 0): r for r in a}, {(r.template, r.world_index, 0): r for r in b})
    assert pairing.values("steps", 0.5) == [4 - 5.0] * 50

    class Results:
        def rows(self, name):
            return a + b

        def has(self, name, evaluation=True):
            return True

        def stored_name(self, name, evaluation=True):
            return name

    finding = decide_claim(claim, Results(), "thesis")  # type: ignore[arg-type]
    assert finding.verdict == "reproduced" and finding.difference is not None and finding.difference.mean == -1.0
    assert "0.5 × B" in finding.statistic
    with pytest.raises(ValueError, match="scale is for a paired comparison"):
        parse_claim({"id": "y", "section": "s", "text": "t", "curve": ["tr", "level"], "scale": 2})
    with pytest.raises(ValueError, match="scale is a number"):
        parse_claim({"id": "z", "section": "s", "text": "t", "paired": ["e", "A", "B"], "scale": 0})


def test_team_specs_read_and_leave_existing_identities_alone():
    spec = resolve_spec("teams-coverage-wide")
    teams = {c.label: c.team for c in spec.controllers}
    assert teams["Frontier x8 range:16"] is not None and teams["Frontier x8 range:16"].communication == "range:16"
    assert spec.templates == ("WIDE-256",)
    thesis = resolve_spec("experiment-1-find-human").identity()
    assert '"team"' not in thesis and '"energy"' not in thesis and '"health"' not in thesis


def small_spec(name: str, worlds: int, per_world: int, folder) -> str:
    """The shipped team spec `name` at a small budget, named as the quick study names
    it, without its learned column (its policy is trained by the study)."""
    text = (resources.files("scoutsim.data") / "specs" / f"{name}.toml").read_text(encoding="utf-8")
    head, *columns = text.split("[[controllers]]")
    head = re.sub(r"worlds = \d+", f"worlds = {worlds}", head)
    head = re.sub(r"per_world = \d+", f"per_world = {per_world}", head)
    head = head.replace(f'name = "{name}"', f'name = "{name}-quick"').replace("replicates = 3\n", "")
    kept = "".join("[[controllers]]" + c for c in columns if "jaxppo" not in c)
    path = folder / f"{name}.toml"
    path.write_text(head + kept, encoding="utf-8")
    return str(path)


@pytest.mark.slow
def test_the_team_study_report_decides_its_claims_and_plots_the_speed_up(tmp_path):
    workspace = tmp_path / "ws.sqlite"
    specs = [
        small_spec("teams-find-human", 7, 2, tmp_path),
        small_spec("teams-map-water", 7, 2, tmp_path),
        small_spec("teams-coverage-wide", 2, 1, tmp_path),
    ]
    with pytest.raises(SystemExit) as done:
        cli.main(["--workspace", str(workspace), "experiment", "run", *specs, "--workers", "2"])
    assert done.value.code == 0
    names = ["teams-find-human-quick", "teams-map-water-quick", "teams-coverage-wide-quick"]
    page = build_study_report(
        Workspace(workspace), names, {"thesis": "-quick"}, tmp_path / "report", "teams", {"scale": "test"},
        study="teams",
    )  # fmt: skip
    found = {f["id"]: f for f in json.loads((tmp_path / "report" / "findings.json").read_text())["findings"]}
    assert found["fh-4-full-half-steps"]["statistic"] == "Frontier x4 full − 0.5 × Frontier x1 (paired)"
    assert found["fh-4-full-half-steps"]["operations"] == 42 and found["fh-4-full-half-steps"]["verdict"] != "too few"
    assert found["wide-8-fourfold-coverage"]["verdict"] == "too few"  # 2 operations
    assert found["fh-ppo-beats-heuristics-4"]["verdict"] == "inconclusive"  # no PPO column here
    for finding in found.values():
        assert "verdict_adjusted" in finding and "p_value" in finding
    text = page.read_text()
    assert "Teams: every column on identical operations" in text and "teams-speedup-quick.png" in text
    assert "Frontier x8 range:3" in text and (tmp_path / "report" / "teams-speedup-quick.png").stat().st_size > 1000


def test_a_team_baseline_is_the_jax_ppo_and_leaves_other_baselines_identities_alone():
    from scoutsim.experiments.specs import BaselineSpec

    team = resolve_spec("baseline-jaxppo-team-fh")
    assert isinstance(team, BaselineSpec) and team.agents == 4 and team.communication == "full"
    assert '"agents": 4' in team.identity()
    assert '"agents"' not in resolve_spec("baseline-jaxppo-fh").identity()
    with pytest.raises(ValueError, match="a team baseline is the jax backend's ppo"):
        BaselineSpec(name="x", goal="find-human", policy="p", agents=2, backend="sb3")
    with pytest.raises(ValueError, match="unknown communication model"):
        BaselineSpec(name="x", goal="find-human", policy="p", agents=2, backend="jax", communication="radio")
