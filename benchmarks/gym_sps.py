"""Random-policy steps per second of ScoutEnv, single process and in a vector env,
beside MiniGrid's MiniGrid-Empty-8x8-v0 measured in the same run (when minigrid is
installed). The random policy samples the action space (invalid actions included,
as a library's random agent would).

Prints a table; the last line is a JSON object with the same figures.
Usage: python3 benchmarks/gym_sps.py [--steps 20000] [--envs 8] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym

import scoutsim.gym  # noqa: F401  (registers SCOUt ids)


def single(env_id: str, steps: int, repeats: int, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(0)
    best = 0.0
    for _ in range(repeats):
        env.reset(seed=0)
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
        best = max(best, steps / (time.perf_counter() - start))
    env.close()
    return best


def vector(env_id: str, steps: int, count: int, repeats: int) -> float:
    envs = gym.vector.SyncVectorEnv([lambda: gym.make(env_id) for _ in range(count)])
    envs.action_space.seed(0)
    best = 0.0
    for _ in range(repeats):
        envs.reset(seed=0)
        start = time.perf_counter()
        for _ in range(steps // count):
            envs.step(envs.action_space.sample())
        best = max(best, (steps // count) * count / (time.perf_counter() - start))
    envs.close()
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--envs", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    figures = {}
    for env_id in ("SCOUt/FindHuman-EASY-v0", "SCOUt/FindHuman-HARD-v0", "SCOUt/MapWater-HARD-v0"):
        figures[env_id] = {
            "single_sps": single(env_id, args.steps, args.repeats),
            "sync_vector_sps": vector(env_id, args.steps, args.envs, args.repeats),
        }
    try:
        import minigrid

        minigrid.register_minigrid_envs() if hasattr(minigrid, "register_minigrid_envs") else None
        figures["MiniGrid-Empty-8x8-v0"] = {
            "single_sps": single("MiniGrid-Empty-8x8-v0", args.steps, args.repeats),
            "sync_vector_sps": vector("MiniGrid-Empty-8x8-v0", args.steps, args.envs, args.repeats),
        }
    except ImportError:
        print("(minigrid is not installed: pip install minigrid to measure it beside SCOUt)")
    print(f"random-policy steps per second (best of {args.repeats}, {args.steps} steps; vector: {args.envs} envs)")
    print(f"{'environment':<28}{'single':>12}{'sync vector':>14}")
    for env_id, row in figures.items():
        print(f"{env_id:<28}{row['single_sps']:>12.0f}{row['sync_vector_sps']:>14.0f}")
    if "MiniGrid-Empty-8x8-v0" in figures:
        ratio = figures["SCOUt/FindHuman-EASY-v0"]["single_sps"] / figures["MiniGrid-Empty-8x8-v0"]["single_sps"]
        print(f"SCOUt/FindHuman-EASY-v0 single / MiniGrid-Empty-8x8-v0 single = {ratio:.2f}")
        figures["ratio_easy_to_minigrid"] = ratio
    print(json.dumps({"benchmark": "gym_sps", **figures}))


if __name__ == "__main__":
    main()
