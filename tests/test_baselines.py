"""Stable-Baselines3 baselines train on ScoutEnv, save, and run as `sb3:PATH` controllers."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("stable_baselines3")
pytestmark = pytest.mark.rl

from scoutsim.baselines import BaselineSettings, train_baseline
from scoutsim.controllers import make_controller
from scoutsim.errors import ScoutError
from scoutsim.experiments.backends import SerialBackend
from scoutsim.experiments.runner import RunContext, run_evaluate, run_spec
from scoutsim.experiments.specs import parse_spec
from scoutsim.sim.observation import ACTIONS
from scoutsim.store.workspace import Workspace
from tests.test_cli import scout


@pytest.mark.parametrize("algo", ["ppo", "dqn"])
def test_a_trained_policy_saves_loads_and_plays_identical_operations(tmp_path, algo):
    path = train_baseline(BaselineSettings(algo=algo, timesteps=256, envs=2, max_steps=50, seed=1), tmp_path / algo)
    assert path.exists() and path.suffix == ".zip"
    controller = make_controller(f"sb3:{path}")
    spec = parse_spec(
        {
            "kind": "evaluate",
            "name": "rl",
            "goal": "find-human",
            "templates": ["EASY"],
            "worlds": 3,
            "per_world": 2,
            "controllers": [{"label": "Random", "spec": "random"}, {"label": "RL", "spec": f"sb3:{path}"}],
        }
    )
    rows = run_evaluate(spec, RunContext(Workspace(tmp_path / "ws.sqlite"), SerialBackend(), tmp_path))
    assert [r["controller"] for r in rows] == ["Random", "RL"] * 6
    assert [(r["world_seed"], r["seed"]) for r in rows[::2]] == [(r["world_seed"], r["seed"]) for r in rows[1::2]]
    again = run_evaluate(
        spec.model_copy(update={"name": "rl2"}),
        RunContext(Workspace(tmp_path / "ws2.sqlite"), SerialBackend(), tmp_path),
    )
    assert again == rows  # a deterministic policy: the same operations give the same rows
    assert controller.name.startswith("sb3:") and len(ACTIONS) == 8


def test_bad_baseline_input_is_reported(tmp_path):
    with pytest.raises(ScoutError, match="unknown algorithm"):
        train_baseline(BaselineSettings(algo="a2c", timesteps=10), tmp_path / "x")
    not_a_policy = tmp_path / "junk.zip"
    not_a_policy.write_bytes(b"not a zip")
    with pytest.raises(ScoutError, match="not a Stable-Baselines3"):
        make_controller(f"sb3:{not_a_policy}")


def test_baseline_cli_trains_and_evaluate_accepts_the_policy(tmp_path):
    env = {"SCOUT_WORKSPACE": str(tmp_path / "ws.sqlite"), "OMP_NUM_THREADS": "1"}
    trained = scout(
        "baseline",
        "train",
        "--algo",
        "ppo",
        "--timesteps",
        "128",
        "--envs",
        "2",
        "-o",
        str(tmp_path / "p.zip"),
        env=env,
    )
    assert trained.returncode == 0, trained.stderr
    evaluated = scout(
        "evaluate",
        "--controllers",
        f"random,sb3:{tmp_path / 'p.zip'}",
        "--templates",
        "EASY",
        "--worlds",
        "2",
        "--per-world",
        "1",
        "--json",
        env=env,
    )
    assert evaluated.returncode == 0, evaluated.stderr
    assert len(json.loads(evaluated.stdout)) == 2
    bad = scout("baseline", "train", "--algo", "a2c", env=env)
    assert bad.returncode == 2 and "unknown algorithm" in bad.stderr


def _baseline(**extra):
    return parse_spec(
        {
            "kind": "baseline",
            "name": "ppo",
            "goal": "find-human",
            "policy": "ppo-fh",
            "templates": ["EASY", "MEDIUM"],
            "timesteps": 128,
            "envs": 2,
            "max_steps": 30,
            "replicates": 2,
            **extra,
        }
    )


def test_a_baseline_spec_trains_its_replicates_and_an_evaluation_runs_each_on_its_share(tmp_path):
    workspace = Workspace(tmp_path / "ws.sqlite")
    logs: list[str] = []
    ctx = RunContext(workspace, SerialBackend(), tmp_path / "memories")
    ctx.log = logs.append
    record = run_spec(_baseline(), ctx)
    first, second = tmp_path / "memories" / "ppo-fh.zip", tmp_path / "memories" / "ppo-fh-r2.zip"
    assert sorted(record) == ["1", "2"] and first.is_file() and second.is_file()
    assert first.read_bytes() != second.read_bytes()  # each replicate its own seed
    stamps = (first.stat().st_mtime_ns, second.stat().st_mtime_ns)
    assert workspace.experiment("ppo")["status"] == "done"
    run_spec(_baseline(), ctx)  # served: nothing retrained
    assert (first.stat().st_mtime_ns, second.stat().st_mtime_ns) == stamps and "served" in logs[-1]
    second.unlink()  # a lost replicate is trained again, the other kept
    run_spec(_baseline(), ctx)
    assert second.is_file() and first.stat().st_mtime_ns == stamps[0]

    def evaluation(name, controllers, replicates):
        spec = parse_spec(
            {
                "kind": "evaluate",
                "name": name,
                "goal": "find-human",
                "templates": ["EASY"],
                "worlds": 4,
                "per_world": 1,
                "replicates": replicates,
                "controllers": controllers,
            }
        )
        return run_evaluate(spec, ctx)

    rows = evaluation("both", [{"label": "PPO", "spec": "sb3", "policy": "ppo-fh"}], 2)
    assert sorted((r["world_index"], r["replicate"]) for r in rows) == [(0, 1), (1, 2), (2, 1), (3, 2)]
    alone = evaluation("first", [{"label": "PPO", "spec": f"sb3:{first}"}], 1)
    kept = ("world_index", "goal_completion", "actions", "remaining_health")
    ours = [{k: r[k] for k in kept} for r in rows if r["replicate"] == 1]
    assert ours == [{k: r[k] for k in kept} for r in alone if r["world_index"] % 2 == 0]


def test_an_evaluation_names_a_missing_policy_replicate(tmp_path):
    ctx = RunContext(Workspace(tmp_path / "ws.sqlite"), SerialBackend(), tmp_path)
    spec = parse_spec(
        {
            "kind": "evaluate",
            "name": "e",
            "goal": "find-human",
            "templates": ["EASY"],
            "worlds": 2,
            "replicates": 2,
            "controllers": [{"label": "PPO", "spec": "sb3", "policy": "nothing"}],
        }
    )
    with pytest.raises(ScoutError, match=r"nothing\.zip' does not exist \(replicate 1 of 2; train it first"):
        run_evaluate(spec, ctx)


def test_a_baseline_on_an_unknown_template_is_refused(tmp_path):
    ctx = RunContext(Workspace(tmp_path / "ws.sqlite"), SerialBackend(), tmp_path)
    with pytest.raises(ScoutError, match="NOPE"):
        run_spec(_baseline(templates=["EASY", "NOPE"], replicates=1), ctx)
