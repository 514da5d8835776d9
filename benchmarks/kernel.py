"""Kernel speed: worlds built per second per template, and random-controller actions
per second (state computation included), single process.

With --agents 1,8, also team operations (docs/teams.md) of those sizes: µs per
agent-step (one agent's action in a team step; each operation's reset and
controllers included, its simulations built beforehand, as for the single agent) of random teams
on a world of --team-side cells a side (a random template, seed 1; the thesis's
worlds hold too few cells for 8 agents), and one team step's cost against one
agent's (`team_step_ratio`: n × µs per agent-step at n over µs at 1).

With --sizes, also square random-template worlds of those sides (`scout template
random`), each side in a fresh process: ms per world build, ms of the first
operations' set-up (the world's tables), µs per random action over whole
operations after it (each operation's own set-up included) — the figure the
incremental state statistics keep flat as the world grows — and peak memory.

Prints a table and, as its last line, one JSON object with the same figures
(`us_per_action`, `ms_per_build`, `ms_first_setup`, `peak_mb` keyed by size when
--sizes is given).
Usage: python3 benchmarks/kernel.py [--worlds N] [--operations N] [--repeats R] [--sizes 12,256,1024,2048]
       [--agents 1,8 [--team-side 64] [--communication none]]
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import subprocess
import sys
import time

from scoutsim.agent import default_agent
from scoutsim.controllers import make_controller
from scoutsim.sim import Simulation, get_goal, run_operation
from scoutsim.world import build_world, load_builtin_template

TEMPLATES = ("EASY", "MEDIUM", "HARD")


def best_of(repeats: int, work) -> tuple[float, int]:
    """Fastest of `repeats` runs of `work()` -> (seconds, units); the minimum is the
    figure least disturbed by other load on a shared machine."""
    best = None
    for _ in range(repeats):
        start = time.perf_counter()
        units = work()
        elapsed = time.perf_counter() - start
        if best is None or elapsed < best[0]:
            best = (elapsed, units)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--worlds", type=int, default=500, help="worlds built per template and repeat")
    parser.add_argument("--operations", type=int, default=300, help="random operations per template and repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats; the fastest is reported")
    parser.add_argument("--sizes", default="", help="comma-separated world sides to measure (random templates)")
    parser.add_argument("--agents", default="", help="comma-separated team sizes to measure (e.g. 1,8)")
    parser.add_argument("--team-side", type=int, default=64, help="side of the team benchmark's world (cells)")
    parser.add_argument("--communication", default="none", help="the teams' communication: none, full, range:R")
    parser.add_argument("--one-size", type=int, default=0, help=argparse.SUPPRESS)  # one side, in this process
    args = parser.parse_args()
    if args.one_size:
        print(json.dumps(one_size(args.one_size, args.operations, min(args.repeats, 3))))
        return
    sizes = [int(x) for x in args.sizes.split(",") if x.strip()] if args.sizes else []
    from scoutsim.world.template import MAX_SIDE

    too_big = [side for side in sizes if not 1 <= side <= MAX_SIDE]
    if too_big:
        parser.error(f"--sizes: sides must be 1-{MAX_SIDE} (got {too_big})")

    agent = default_agent()
    if args.agents:
        teams = [int(x) for x in args.agents.split(",") if x.strip()]
        if not teams or any(not 1 <= n <= 64 for n in teams):
            parser.error("--agents: team sizes must be 1-64")
        team_benchmark(teams, args.team_side, args.communication, args.operations, args.repeats)
        return
    figures: dict[str, dict[str, float]] = {}
    for name in TEMPLATES:
        template = load_builtin_template(name)

        def build() -> int:
            for seed in range(args.worlds):
                build_world(template, seed)
            return args.worlds

        build_seconds, worlds = best_of(args.repeats, build)
        pool = [build_world(template, seed) for seed in range(args.operations)]

        def operate() -> int:
            actions = 0
            for index, world in enumerate(pool):
                goal = get_goal("find-human" if index % 2 == 0 else "map-water")
                sim = Simulation(world, agent, goal, seed=index)
                actions += run_operation(sim, make_controller("random")).end.actions
            return actions

        operate()  # warm the per-grid mask caches, as any real batch does
        op_seconds, actions = best_of(args.repeats, operate)
        figures[name] = {
            "worlds_per_s": worlds / build_seconds,
            "ms_per_world": build_seconds / worlds * 1e3,
            "actions_per_s": actions / op_seconds,
            "us_per_action": op_seconds / actions * 1e6,
            "actions_measured": actions,
        }

    print(f"scoutsim kernel benchmark (python {platform.python_version()}, single process, best of {args.repeats})")
    print(f"{'template':<9}{'worlds/s':>11}{'ms/world':>10}{'actions/s':>12}{'us/action':>11}")
    for name, f in figures.items():
        print(
            f"{name:<9}{f['worlds_per_s']:>11.0f}{f['ms_per_world']:>10.3f}"
            f"{f['actions_per_s']:>12.0f}{f['us_per_action']:>11.2f}"
        )
    print("(us/action covers a whole random operation: simulation set-up, valid actions, state, step, rewards)")
    result: dict[str, object] = {"benchmark": "kernel", "templates": figures}
    if sizes:
        by_size = {side: size_figures(side, args.operations, args.repeats) for side in sizes}
        print(f"{'side':>6}{'cells':>10}{'ms/build':>10}{'ms/1st':>9}{'us/action':>11}{'actions':>9}{'peak MB':>9}")
        for side, f in by_size.items():
            print(
                f"{side:>6}{side * side:>10}{f['ms_per_build']:>10.1f}{f['ms_first_setup']:>9.1f}"
                f"{f['us_per_action']:>11.2f}{f['actions']:>9}{f['peak_mb']:>9.0f}"
            )
        print(
            "(random template of each side, seed 1, each side in its own process: ms/1st = the first two"
            " operations' set-up, which builds the world's tables; us/action = whole random operations after it,"
            " each operation's own set-up included; peak MB = that process's peak resident memory)"
        )
        result["us_per_action"] = {str(side): f["us_per_action"] for side, f in by_size.items()}
        result["ms_per_build"] = {str(side): f["ms_per_build"] for side, f in by_size.items()}
        result["ms_first_setup"] = {str(side): f["ms_first_setup"] for side, f in by_size.items()}
        result["peak_mb"] = {str(side): f["peak_mb"] for side, f in by_size.items()}
    print(json.dumps(result))


def team_benchmark(teams: list[int], side: int, communication: str, operations: int, repeats: int) -> None:
    """µs per agent-step of random teams of each size on one world, and each size's
    team step against one agent's step."""
    from scoutsim.sim.team import TeamSimulation, run_team_operation
    from scoutsim.world.random_template import random_template

    agent = default_agent()
    world = build_world(random_template(f"random-{side}", side, side, seed=1), 1)
    per_step: dict[int, float] = {}
    steps: dict[int, int] = {}
    for n in teams:
        pool = [
            TeamSimulation(
                world, [agent] * n, get_goal("find-human" if i % 2 == 0 else "map-water"), seed=i,
                communication=communication,
            )
            for i in range(max(1, operations // n))
        ]  # fmt: skip

        def operate(pool: list = pool, n: int = n) -> int:
            total = 0
            for team in pool:  # each run resets its team: the operation's own set-up is timed, the tables' is not
                result = run_team_operation(team, [make_controller("random") for _ in range(n)])
                total += sum(len(events) for events in result.events)
            return total

        operate()
        seconds, agent_steps = best_of(repeats, operate)
        per_step[n] = seconds / agent_steps * 1e6
        steps[n] = agent_steps

    sims = [
        Simulation(world, agent, get_goal("find-human" if i % 2 == 0 else "map-water"), seed=i)
        for i in range(operations)
    ]

    def alone() -> int:
        return sum(run_operation(sim, make_controller("random")).end.actions for sim in sims)

    alone()
    seconds, actions = best_of(repeats, alone)
    single = seconds / actions * 1e6
    print(f"scoutsim team benchmark: random teams on a {side}x{side} world, communication {communication}")
    print(f"(the single-agent operation, run_operation, on the same world: {single:.2f} us/action)")
    print(f"{'agents':>7}{'us/agent-step':>15}{'agent-steps':>13}{'step vs 1 agent':>17}")
    base = per_step.get(1)
    for n in teams:
        ratio = "" if base is None else f"{n * per_step[n] / base:.2f}x"
        print(f"{n:>7}{per_step[n]:>15.2f}{steps[n]:>13}{ratio:>17}")
    print("(one team step = every agent's action; its cost against one agent's step: n x us/agent-step over us at 1)")
    result: dict[str, object] = {
        "benchmark": "kernel-teams",
        "side": side,
        "communication": communication,
        "us_per_agent_step": {str(n): per_step[n] for n in teams},
        "us_per_action_single": single,
    }
    if base is not None:
        result["team_step_ratio"] = {str(n): n * per_step[n] / base for n in teams}
    print(json.dumps(result))


def size_figures(side: int, operations: int, repeats: int) -> dict[str, float]:
    """The figures of one side, measured in a fresh process (so its peak memory is
    its own): see `one_size`."""
    command = [sys.executable, __file__, "--one-size", str(side), "--operations", str(operations)]
    command += ["--repeats", str(repeats)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"side {side}: the measuring process failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _peak_mb() -> float:
    """This process image's peak resident memory: VmHWM where /proc has it (getrusage's
    ru_maxrss can carry over the forked parent's), else ru_maxrss."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def one_size(side: int, operations: int, repeats: int) -> dict[str, float]:
    """ms per build of a square random-template world of `side` cells a side; the
    first operation's set-up on it (the world's tables); µs per action of whole
    random operations once the tables exist (set-up of each operation included);
    and the process's peak resident memory."""
    from scoutsim.world.random_template import random_template

    agent = default_agent()
    template = random_template(f"random-{side}", side, side, seed=1)
    build_world(random_template("warm", 16, 16, seed=1), 1)  # compiled builder loaded before timing
    build_seconds, _ = best_of(repeats, lambda: (build_world(template, 1), 1)[1])
    world = build_world(template, 1)
    start = time.perf_counter()
    Simulation(world, agent, get_goal("find-human"), seed=0)
    Simulation(world, agent, get_goal("map-water"), seed=0)
    first = time.perf_counter() - start

    def operate() -> int:
        actions = 0
        for index in range(operations):
            goal = get_goal("find-human" if index % 2 == 0 else "map-water")
            actions += run_operation(Simulation(world, agent, goal, seed=index), make_controller("random")).end.actions
        return actions

    operate()
    seconds, actions = best_of(repeats, operate)
    peak_mb = _peak_mb()
    return {
        "ms_per_build": build_seconds * 1e3,
        "ms_first_setup": first * 1e3,
        "us_per_action": seconds / actions * 1e6,
        "actions": actions,
        "peak_mb": peak_mb,
    }


if __name__ == "__main__":
    main()
