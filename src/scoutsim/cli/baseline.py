"""`scout baseline`: deep-RL baselines (Stable-Baselines3, the rl extra)."""

from __future__ import annotations

from pathlib import Path

import typer

from scoutsim.baselines import BaselineSettings
from scoutsim.cli import common, options, present
from scoutsim.compose import defaults

group = typer.Typer(help="Deep-RL baselines (Stable-Baselines3, the rl extra).", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    app.add_typer(group, name="baseline")


@group.command("train", cls=options.RegistryHelp)
def baseline_train(
    algo: str = options.field(BaselineSettings, "algo", "--algo", help="ppo or dqn."),
    goal: str = options.default(defaults.GOAL, "--goal", "-g", help=f"{options.GOALS}."),
    template: str = options.default(defaults.TEMPLATE, "--template", "-t", help="Template of the training worlds."),
    sensors: str = options.default(defaults.SENSORS, "--sensors", help="Comma-separated sensors."),
    timesteps: int = options.field(
        BaselineSettings, "timesteps", "--timesteps", min=1, help="Environment steps to train for."
    ),
    seed: int = options.default(defaults.SEED, "--seed", "-s", min=0, help="Seed of the envs and the learner."),
    max_steps: int = options.field(
        BaselineSettings, "max_steps", "--max-steps", min=1, help="Episode step cap (truncation)."
    ),
    envs: int = options.field(BaselineSettings, "envs", "--envs", min=1, help="Parallel envs for PPO."),
    step_offset: float = options.field(
        BaselineSettings,
        "step_reward_offset",
        "--step-offset",
        help="Subtracted from each step's reward (0: the thesis's).",
    ),
    long_term_weight: float = options.field(
        BaselineSettings, "long_term_weight", "--long-term-weight", min=0, help="Weight of the final long-term reward."
    ),
    output: Path = typer.Option(Path("policy.zip"), "--output", "-o", help="Where to save the policy."),
) -> None:
    """Train a PPO or DQN policy on ScoutEnv; evaluate it with --controllers sb3:PATH."""
    from scoutsim.agent.sensors import resolve_sensors
    from scoutsim.baselines import train_baseline
    from scoutsim.progress import ProgressReporter
    from scoutsim.sim.goals import get_goal

    get_goal(goal)
    resolve_sensors(sensors)
    settings = BaselineSettings(
        algo=algo.lower(),
        goal=goal,
        template=template,
        sensors=sensors,
        timesteps=timesteps,
        seed=seed,
        max_steps=max_steps,
        envs=envs,
        step_reward_offset=step_offset,
        long_term_weight=long_term_weight,
    )
    with common.interruptible(), ProgressReporter(present.err, unit="step") as bar:
        bar.start(timesteps, 0, f"{algo} on {template} {goal}")
        last = [0]

        def progress(done: int, total: int) -> None:
            if done - last[0] >= max(1, total // 200) or done >= total:
                bar.advance(done - last[0])
                last[0] = done

        saved = train_baseline(settings, output, progress)
    typer.echo(f"policy {saved}; evaluate it with: scout evaluate --controllers random,heuristic,sb3:{saved}")
