"""Train RLlib's PPO on `cablegym.env.CableRobotEnv` for a few iterations.

    python -m agents.examples.rllib_ppo [--iterations 3] [--env-runners 1] [--seed 0] \\
        [--address ADDR] [--task random]

RLlib (``ray[rllib]``, the ``rllib`` extra) builds the Gymnasium env itself from
``env_config`` (the env's options) on each of ``--env-runners`` EnvRunner actors and trains its
default PPO network on the env's residual action (over the boundary-layer SMC), printing each
iteration's mean episode return and sampled steps. A sketch of the integration, not a tuned
agent: the project's policies are trained with stable-baselines3 (`agents.train`).
"""

from __future__ import annotations

import argparse
from typing import Any

from agents.common import reports_bad_input
from cablegym.env import CableRobotEnv


def make_env(env_config: dict[str, Any]) -> CableRobotEnv:
    """RLlib's env creator: a `CableRobotEnv` with the options of ``env_config``."""
    return CableRobotEnv(**dict(env_config))


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.examples.rllib_ppo", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--iterations", type=int, default=3, help="training iterations")
    parser.add_argument("--env-runners", type=int, default=1, help="EnvRunner actors")
    parser.add_argument("--seed", type=int, default=0, help="seed of the algorithm and envs")
    parser.add_argument("--task", default="random", help="the env's task (default: random)")
    parser.add_argument(
        "--episode-time", type=float, default=2.0, help="episode length, s (default: 2)"
    )
    parser.add_argument(
        "--batch", type=int, default=2000, help="agent steps per iteration (default: 2000)"
    )
    parser.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    args = parser.parse_args(argv)
    for name in ("iterations", "batch"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1")
    if args.env_runners < 0:
        parser.error("--env-runners must be at least 0")
    if not args.episode_time > 0:
        parser.error("--episode-time must be positive")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    try:
        import ray
        from ray.rllib.algorithms.ppo import PPOConfig
        from ray.tune.registry import register_env
    except ImportError:
        raise SystemExit('error: this example needs RLlib: pip install -e ".[rllib]"') from None
    from agents.ray_setup import init_ray

    init_ray(args.address)
    register_env("cablegym", make_env)
    config = (
        PPOConfig()
        .environment("cablegym", env_config={"task": args.task, "episode_time": args.episode_time})
        .env_runners(num_env_runners=args.env_runners, num_cpus_per_env_runner=1)
        .training(train_batch_size_per_learner=args.batch, minibatch_size=min(500, args.batch))
        .debugging(seed=args.seed)
    )
    algo = config.build_algo()
    try:
        for i in range(1, args.iterations + 1):
            result = algo.train()
            runners = result.get("env_runners", {})
            print(
                f"iteration {i}: episode return mean "
                f"{runners.get('episode_return_mean', float('nan')):.2f}, "
                f"{int(runners.get('num_env_steps_sampled_lifetime', 0))} env steps sampled in all"
            )
    finally:
        algo.stop()
        ray.shutdown()


if __name__ == "__main__":
    main()
