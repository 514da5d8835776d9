"""Random-policy steps per second of ScoutEnv, single process and in a vector env,
beside MiniGrid's MiniGrid-Empty-8x8-v0 measured in the same run (when minigrid is
installed). The random policy samples the action space (invalid actions included,
as a library's random agent would). The JAX env (`scoutsim.jax`, when JAX is
installed) is measured the same way at several batch sizes: one jitted call runs a
`lax.scan` of steps over a `vmap`ped batch, random actions and `auto_reset` included,
on the default device (CPU here). With JAX and optax, the compiled baselines'
training throughput is measured too: environment steps per second of a whole
training run (rollouts and updates) of PPO (`scoutsim.jax.ppo`, its default
settings) on FindHuman-EASY, after the first iteration's compile, and the compile
time; and of DQN (`scoutsim.jax.dqn`) where it is there.

The JAX team env (`scoutsim.jax.team`) is measured at 4 agents x 1,024 team
operations by default, random actions for every agent, per communication model:
agent-steps per second (team env steps x 4), `jax_team_agent_steps_per_s` being
the figure without communication.

Prints a table; the last line is a JSON object with the same figures
(`jax_steps_per_s` keyed by batch size, `training` keyed by algorithm,
`jax_team_agent_steps_per_s` and `jax_team_by_communication`).
Usage: python3 benchmarks/gym_sps.py [--steps 20000] [--envs 8] [--repeats 3]
       [--jax-batches 1,64,1024,4096] [--train-steps 1000000]
       [--team-agents 4] [--team-envs 1024]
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


def jax_batched(template: str, goal: str, batch: int, steps: int, repeats: int) -> float:
    """Random-policy env steps per second of the JAX env at `batch` operations in
    parallel, about `steps` env steps per timed call (best of `repeats`, compiled first)."""
    import jax

    from scoutsim.jax import auto_reset, make_params_for, reset, step

    params = make_params_for(template, goal, worlds=256)
    length = max(1, steps // batch)
    batch_reset = jax.vmap(reset, in_axes=(0, None))
    batch_step = jax.vmap(step, in_axes=(0, 0, None))
    batch_auto_reset = jax.vmap(auto_reset, in_axes=(0, None, 0, 0))

    def one(carry, _):
        key, state = carry
        key, action_key, reset_key = jax.random.split(key, 3)
        actions = jax.random.randint(action_key, (batch,), 0, 8)
        state, timestep = batch_step(state, actions, params)
        state, timestep = batch_auto_reset(jax.random.split(reset_key, batch), params, state, timestep)
        return (key, state), timestep.reward.sum()

    @jax.jit
    def run(key, state):
        (key, state), rewards = jax.lax.scan(one, (key, state), length=length)
        return key, state, rewards.sum()

    key = jax.random.key(0)
    state, _ = batch_reset(jax.random.split(key, batch), params)
    key, state, total = run(key, state)
    total.block_until_ready()
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        key, state, total = run(key, state)
        total.block_until_ready()
        best = max(best, length * batch / (time.perf_counter() - start))
    return best


def jax_team(template: str, goal: str, agents: int, batch: int, steps: int, repeats: int, communication: str) -> float:
    """Random-policy agent-steps per second (team env steps x `agents`) of the JAX team
    env (`scoutsim.jax.team`) at `batch` team operations in parallel: one jitted
    `lax.scan` of `step_auto_reset` over a `vmap`ped batch, random actions of all eight
    (invalid ones included), about `steps` agent-steps per timed call (best of `repeats`)."""
    import jax

    from scoutsim.jax import make_params_for
    from scoutsim.jax.team import make_team, reset, step_auto_reset

    tp = make_team(make_params_for(template, goal, worlds=256), agents, communication)
    length = max(1, steps // (batch * agents))
    batch_step = jax.vmap(step_auto_reset, in_axes=(0, 0, 0, None))

    def one(carry, _):
        key, state = carry
        key, action_key, reset_key = jax.random.split(key, 3)
        actions = jax.random.randint(action_key, (batch, agents), 0, 8)
        state, timestep = batch_step(jax.random.split(reset_key, batch), state, actions, tp)
        return (key, state), timestep.reward.sum()

    @jax.jit
    def run(key, state):
        (key, state), rewards = jax.lax.scan(one, (key, state), length=length)
        return key, state, rewards.sum()

    key = jax.random.key(0)
    state, _ = jax.jit(jax.vmap(reset, in_axes=(0, None)))(jax.random.split(key, batch), tp)
    key, state, total = run(key, state)
    total.block_until_ready()
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        key, state, total = run(key, state)
        total.block_until_ready()
        best = max(best, length * batch * agents / (time.perf_counter() - start))
    return best


def jax_team_figures(agents: int, batch: int, steps: int, repeats: int) -> dict[str, float]:
    """`jax_team` of FindHuman-EASY per communication model, keyed by the model."""
    try:
        import jax  # noqa: F401
    except ImportError:
        return {}
    return {
        model: jax_team("EASY", "find-human", agents, batch, max(steps, 50 * batch * agents), repeats, model)
        for model in ("none", "full", "range:3")
    }


def jax_figures(batches: list[int], steps: int, repeats: int) -> dict[str, float]:
    """`jax_batched` of FindHuman-EASY per batch size, keyed by the size (as text, for JSON)."""
    try:
        import jax
    except ImportError:
        print("(JAX is not installed: pip install -e '.[jax]' to measure the JAX env)")
        return {}
    print(f"JAX env on {jax.devices()[0].platform}")
    return {str(batch): jax_batched("EASY", "find-human", batch, max(steps, 50 * batch), repeats) for batch in batches}


def training_figures(steps: int) -> dict[str, dict[str, float]]:
    """Training throughput of each compiled baseline there is, `steps` env steps each."""
    if steps <= 0:
        return {}
    try:
        import importlib

        import optax  # noqa: F401
    except ImportError:
        print("(optax is not installed: pip install -e '.[jax]' to measure the compiled baselines)")
        return {}
    out = {}
    for algo in ("ppo", "dqn"):
        try:
            module = importlib.import_module(f"scoutsim.jax.{algo}")
        except ImportError:
            continue
        settings = getattr(module, f"{algo.upper()}Settings")(template="EASY", goal="find-human", timesteps=steps)
        _, summary = module.train(settings)
        out[algo] = {key: float(summary[key]) for key in ("steps", "seconds", "compile_seconds", "steps_per_s")}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--envs", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--jax-batches", default="1,64,1024,4096", help="batch sizes of the JAX env ('' to skip it)")
    parser.add_argument(
        "--train-steps", type=int, default=1_000_000, help="env steps of each compiled baseline's training (0: skip)"
    )
    parser.add_argument("--team-agents", type=int, default=4, help="agents per team of the JAX team env")
    parser.add_argument(
        "--team-envs", type=int, default=1024, help="team operations in parallel (0: skip the team env)"
    )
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
    jax_sps = jax_figures([int(b) for b in args.jax_batches.split(",") if b], args.steps, args.repeats)
    if jax_sps:
        single_easy = figures["SCOUt/FindHuman-EASY-v0"]["single_sps"]
        print(f"{'JAX FindHuman-EASY, batch':<28}{'steps/s':>12}{'x single':>14}")
        for batch, sps in jax_sps.items():
            print(f"{batch:<28}{sps:>12.0f}{sps / single_easy:>14.1f}")
        figures["jax_to_single_easy"] = max(jax_sps.values()) / single_easy
    team = jax_team_figures(args.team_agents, args.team_envs, args.steps, args.repeats) if args.team_envs else {}
    if team:
        print(f"{'JAX team, EASY FH':<28}{'agent-steps/s':>14}  ({args.team_agents} agents x {args.team_envs} envs)")
        for model, sps in team.items():
            print(f"{model:<28}{sps:>14.0f}")
    training = training_figures(args.train_steps)
    if training:
        print(f"{'compiled training, EASY FH':<28}{'steps/s':>12}{'compile s':>14}")
        for algo, row in training.items():
            print(f"{algo:<28}{row['steps_per_s']:>12.0f}{row['compile_seconds']:>14.1f}")
    team_figure = {"jax_team_agent_steps_per_s": team["none"], "jax_team_by_communication": team} if team else {}
    print(
        json.dumps({"benchmark": "gym_sps", **figures, "training": training, "jax_steps_per_s": jax_sps, **team_figure})
    )


if __name__ == "__main__":
    main()
