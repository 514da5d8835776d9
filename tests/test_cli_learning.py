"""`scout train`, `scout evaluate` and `scout memory info` as a user runs them."""

from __future__ import annotations

import csv
import json

from tests.test_cli import scout


def test_train_then_evaluate_then_inspect(tmp_path):
    env = {"SCOUT_WORKSPACE": str(tmp_path / "ws.sqlite")}
    memory = tmp_path / "fh.scoutmem"
    trained = scout("train", "--goal", "find-human", "--iterations", "2", "--templates", "EASY",
                    "--test-operations", "3", "--memory", str(memory), "--json", env=env)
    assert trained.returncode == 0, trained.stderr
    curves = json.loads(trained.stdout)
    assert [row["iteration"] for row in curves] == [1, 2]
    for row in curves:
        assert row["difference_goal_completion"] == row["scout_goal_completion"] - row["random_goal_completion"]
    assert (tmp_path / "fh-curves.csv").exists() and (tmp_path / "fh-curves.png").read_bytes()[:4] == b"\x89PNG"
    with open(tmp_path / "fh-curves.csv") as handle:
        assert len(list(csv.DictReader(handle))) == 2

    info = json.loads(scout("memory", "info", str(memory), "--json").stdout)
    assert info["sars"] == curves[-1]["memory_sars"] > 0
    assert info["goals"] == {"find-human": info["sars"]}
    assert set(info["templates"]) == {"EASY"}
    assert info["progress"]["training"]["iterations_done"] == 2
    assert "SARs" in scout("memory", "info", str(memory)).stdout

    out_csv = tmp_path / "rows.csv"
    evaluated = scout("evaluate", "--goal", "find-human", "--controllers", f"random,heuristic,scout:{memory}",
                      "--templates", "EASY,MEDIUM", "--worlds", "3", "--per-world", "2", "--seed", "4",
                      "--json", "--out", str(out_csv), "--name", "first", env=env)
    assert evaluated.returncode == 0, evaluated.stderr
    table = json.loads(evaluated.stdout)
    assert {(r["controller"], r["template"]) for r in table} == {
        (c, t) for c in ("random", "heuristic", f"scout:{memory}") for t in ("EASY", "MEDIUM")}
    for r in table:
        assert r["operations"] == 6
        assert set(r) == {"controller", "template", "operations", "goal_completion", "actions",
                          "remaining_health", "remaining_energy"}
    with open(out_csv) as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 3 * 2 * 3 * 2
    for key in ("controller", "template", "world_index", "operation_index", "seed", "goal_completion", "actions",
                "remaining_health", "remaining_energy"):
        assert key in rows[0]
    # identical operations: every controller saw the same (world, start seed) list
    by_controller = {}
    for row in rows:
        by_controller.setdefault(row["controller"], []).append((row["template"], row["world_seed"], row["seed"]))
    assert len({tuple(v) for v in by_controller.values()}) == 1
    # the averages are the rows' averages
    easy_random = [float(r["goal_completion"]) for r in rows if r["controller"] == "random" and r["template"] == "EASY"]
    assert [t for t in table if t["controller"] == "random" and t["template"] == "EASY"][0]["goal_completion"] == \
        sum(easy_random) / len(easy_random)
    # stored in the workspace's results store
    from scoutsim.store.workspace import Workspace

    stored = Workspace(tmp_path / "ws.sqlite").experiment_rows("first")
    assert len(stored) == len(rows)
    assert [(r["controller"], r["seed"], r["actions"]) for r in stored] == \
        [(r["controller"], int(r["seed"]), int(r["actions"])) for r in rows]
    again = scout("evaluate", "--controllers", "random", "--worlds", "1", "--per-world", "1", "--name", "first", env=env)
    assert again.returncode == 2 and "another spec" in again.stderr


def test_evaluate_is_reproducible_and_seeded(tmp_path):
    env = {"SCOUT_WORKSPACE": str(tmp_path / "ws.sqlite")}
    args = ["evaluate", "--goal", "map-water", "--controllers", "random,heuristic", "--templates", "HARD",
            "--worlds", "2", "--per-world", "2", "--json"]
    first = scout(*args, "--seed", "1", env=env)
    second = scout(*args, "--seed", "1", env=env)
    other = scout(*args, "--seed", "2", env=env)
    assert first.returncode == second.returncode == other.returncode == 0
    assert first.stdout == second.stdout
    assert first.stdout != other.stdout


def test_evaluate_with_fewer_sensors_works_for_every_controller(tmp_path):
    env = {"SCOUT_WORKSPACE": str(tmp_path / "ws.sqlite")}
    memory = tmp_path / "m.scoutmem"
    assert scout("train", "--iterations", "1", "--templates", "EASY", "--test-operations", "1",
                 "--memory", str(memory), env=env).returncode == 0
    result = scout("evaluate", "--controllers", f"random,heuristic,scout:{memory}", "--templates", "EASY",
                   "--worlds", "2", "--per-world", "1", "--sensors", "elevation,decibel", "--json", env=env)
    assert result.returncode == 0, result.stderr
    assert len(json.loads(result.stdout)) == 3


def test_learning_commands_report_bad_input(tmp_path):
    env = {"SCOUT_WORKSPACE": str(tmp_path / "ws.sqlite")}
    cases = [
        (["evaluate", "--controllers", "random,scout"], "needs a memory file"),
        (["evaluate", "--controllers", f"scout:{tmp_path / 'none.scoutmem'}"], "does not exist"),
        (["evaluate", "--controllers", "wizard"], "unknown controller"),
        (["evaluate", "--goal", "find-cat"], "unknown goal"),
        (["evaluate", "--sensors", "sonar"], "unknown sensor"),
        (["train", "--goal", "everything", "--memory", str(tmp_path / "x.scoutmem")], "unknown training goal"),
        (["memory", "info", str(tmp_path / "none.scoutmem")], "does not exist"),
    ]
    for args, message in cases:
        result = scout(*args, env=env)
        assert result.returncode == 2, (args, result.stderr)
        assert message in result.stderr, (args, result.stderr)
        assert "Traceback" not in result.stderr
