"""The Gymnasium VectorEnv over the JAX env (`scoutsim.jax.vector.JaxVectorEnv`):
every env of the batch, over several operations each (SAME_STEP autoreset
included), gives what the numpy Gymnasium env gives in the same world from the same
start cell with the same actions."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jax")
gym = pytest.importorskip("gymnasium")

from scoutsim.compose import simulation
from scoutsim.errors import ScoutError
from scoutsim.gym.env import ScoutEnv
from scoutsim.jax.vector import JaxVectorEnv
from scoutsim.world.builder import build_world

ENVS = 6
STEPS = 400
WORLDS = 8
MAX_STEPS = 60
"""Short operations, so each env runs several and the autoreset is crossed often."""


class Mirror:
    """The numpy Gymnasium env of one batch slot, put in the world and start cell the
    JAX env drew."""

    def __init__(self, template: str, goal: str) -> None:
        self.env = ScoutEnv(template, goal, max_steps=MAX_STEPS)
        self.template = template

    def start(self, world_seed: int, position: int) -> np.ndarray:
        env = self.env
        env.world = build_world(env.template, world_seed, env.config.rules)
        start = divmod(position, env.world.width)
        env._sim = simulation(env.config, env.world, 0, start=start, rewards=env.rewards)
        env._steps = 0
        return env._observation()


def _slots(vector: JaxVectorEnv) -> tuple[np.ndarray, np.ndarray]:
    state = vector._state
    return np.asarray(state.world), np.asarray(state.position)


@pytest.mark.parametrize("template,goal", [("EASY", "find-human"), ("HARD", "map-water")])
def test_every_slot_matches_the_numpy_env_across_autoresets(template, goal):
    vector = JaxVectorEnv(ENVS, template, goal, seed=3, worlds=WORLDS, max_steps=MAX_STEPS)
    assert vector.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    observations, infos = vector.reset(seed=11)
    assert observations.shape == (ENVS, 102) and vector.observation_space.contains(observations)
    mirrors = [Mirror(template, goal) for _ in range(ENVS)]
    worlds, positions = _slots(vector)
    for i, mirror in enumerate(mirrors):
        np.testing.assert_allclose(observations[i], mirror.start(3 + int(worlds[i]), int(positions[i])), atol=1e-5)
    rng = np.random.default_rng(5)
    ended_operations = 0
    for _ in range(STEPS):
        actions = np.array([rng.choice(np.flatnonzero(mask)) for mask in infos["action_mask"]])
        observations, rewards, terminated, truncated, infos = vector.step(actions)
        worlds, positions = _slots(vector)
        for i, mirror in enumerate(mirrors):
            mine, reward, ended, cut, info = mirror.env.step(int(actions[i]))
            assert (terminated[i], truncated[i]) == (ended, cut), i
            assert rewards[i] == pytest.approx(reward, abs=1e-5)
            if ended or cut:  # the slot restarted: its ending is in final_obs/final_info
                ended_operations += 1
                assert infos["_final_obs"][i]
                np.testing.assert_allclose(infos["final_obs"][i], mine, atol=1e-5)
                assert infos["final_info"]["end_reason"][i] == info.get("end_reason", "")
                assert infos["final_info"]["energy"][i] == pytest.approx(info["energy"], abs=2e-3)
                mine = mirror.start(3 + int(worlds[i]), int(positions[i]))
            else:
                assert infos["energy"][i] == pytest.approx(info["energy"], abs=2e-3)
                assert (infos["action_mask"][i] == info["action_mask"].astype(bool)).all()
            np.testing.assert_allclose(observations[i], mine, atol=1e-5)
    assert ended_operations >= 2 * ENVS  # every slot went through autoresets


def test_bad_use_is_a_clear_error():
    with pytest.raises(ScoutError, match="num_envs must be a positive integer"):
        JaxVectorEnv(0, worlds=2)
    vector = JaxVectorEnv(2, worlds=2)
    with pytest.raises(ScoutError, match="call reset"):
        vector.step(np.zeros(2, dtype=int))
    vector.reset(seed=0)
    with pytest.raises(ScoutError, match=r"actions must have shape \(2,\)"):
        vector.step(np.zeros(3, dtype=int))
