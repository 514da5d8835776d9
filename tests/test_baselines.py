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
from scoutsim.experiments.runner import RunContext, run_evaluate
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
