"""Training throughput: agent-steps/s of `agents.train`'s loop and where its wall time goes.

    python -m agents.bench [--algos ppo,sac] [--ppo-envs 16,64,256] [--ppo-batch 1024,4096] \\
        [--ppo-steps 65536] [--sac-envs 8,32] [--sac-batch 256,1024] [--sac-steps 1024] \\
        [--torch-threads N] [--env-seconds 1.0] [--out FILE]

For each algorithm and each (n_envs, batch_size), it trains the algorithm's config
(``--ppo-config``, default the reference `agents/configs/ppo_realistic_basecmd_lin.yml`,
`ppo_integral_basecmd_lin`'s;
``--sac-config``, default `agents/configs/sac.yml`) with those two values, no checkpoints and
the given number of steps (PPO: rounded up to whole rollouts of n_envs × n_steps), through
`agents.train.train` itself. While it trains, the methods that the loop's parts run through are
timed (`instrumented`, no profiler):

* **env**: ``VecMonitor.step_wait`` (the Rust ``CableRobotVecEnv`` step and VecMonitor's
  episode bookkeeping);
* **normalise**: ``VecNormalize.step_wait`` less the env inside it (observation and reward
  normalisation, running statistics);
* **inference**: the policy's forward passes in rollouts (PPO: ``ActorCriticPolicy.forward``
  and ``predict_values``; SAC: ``SACPolicy.predict``, which includes its tensor conversion);
* **gradient updates**: the algorithm's ``train()`` (PPO's epochs over the rollout; SAC's
  gradient steps, replay sampling included);
* **other**: the rest of ``model.learn`` (rollout buffer or replay buffer writes, tensor
  conversions, callbacks, logging).

The shares are of ``model.learn``'s wall time (`agents.train.TrainResult.seconds`) and sum to 1.
Beside each, the env alone (`cablegym.bench.rate` on a `CableRobotVecEnv` with the config's env
options and n_envs, zero actions) gives the env-only figure at the same settings, and the ratio
of the two. Prints a markdown table; ``--out FILE`` also writes it, with the command, to FILE.

    python -m agents.bench --compare agents/configs/ppo_realistic_basecmd_lin.yml,CFG2 \
        [--ppo-steps N] [--out FILE]

instead trains each PPO config as written (its own n_envs, n_steps, batch size, epochs and torch
threads) for ``--ppo-steps`` steps (rounded up to its whole rollouts), one after another in the
same run, and adds a table of each config's rate over the first's.
"""

from __future__ import annotations

import argparse
import copy
import shlex
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.common import (
    CONFIG_DIR,
    load_yaml,
    make_sb3_env,
    output_file,
    positive_int_list,
    reports_bad_input,
)
from agents.train import resolve_config, train
from cablegym.bench import rate

PARTS = ("env", "normalise", "inference", "gradient updates", "other")
DEFAULT_CONFIGS = {
    "ppo": CONFIG_DIR / "ppo_realistic_basecmd_lin.yml",
    "sac": CONFIG_DIR / "sac.yml",
}
DEFAULT_ENVS = {"ppo": [16, 64, 256], "sac": [8, 32]}
DEFAULT_BATCHES = {"ppo": [1024, 4096], "sac": [256, 1024]}
DEFAULT_STEPS = {"ppo": 65536, "sac": 1024}


class Timings:
    """Seconds accumulated per timed method (by name)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    def wrap(self, name: str, method: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - start

        return timed

    def get(self, name: str) -> float:
        return self.seconds.get(name, 0.0)


@contextmanager
def instrumented() -> Iterator[Timings]:
    """Time the methods that env stepping, normalisation, inference and gradient updates run
    through (class attributes replaced for the duration, then put back)."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    from stable_baselines3.sac.policies import SACPolicy

    timings = Timings()
    targets = [
        (VecMonitor, "step_wait", "env"),
        (VecNormalize, "step_wait", "vecnormalize"),
        (ActorCriticPolicy, "forward", "inference"),
        (ActorCriticPolicy, "predict_values", "inference"),
        (SACPolicy, "predict", "inference"),
        (PPO, "train", "gradient updates"),
        (SAC, "train", "gradient updates"),
    ]
    saved = [(cls, attr, cls.__dict__.get(attr)) for cls, attr, _ in targets]
    try:
        for cls, attr, name in targets:
            setattr(cls, attr, timings.wrap(name, getattr(cls, attr)))
        yield timings
    finally:
        for cls, attr, original in saved:
            if original is None:
                delattr(cls, attr)
            else:
                setattr(cls, attr, original)


@dataclass(frozen=True)
class Row:
    """One measured setting."""

    algo: str
    n_envs: int
    batch_size: int
    steps: int
    seconds: float
    torch_threads: int
    env_only: float
    shares: dict[str, float]

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.seconds


def shares_of(timings: Timings, learn_seconds: float) -> dict[str, float]:
    """Each part's share of ``learn_seconds`` (other: the remainder)."""
    env = timings.get("env")
    parts = {
        "env": env,
        "normalise": timings.get("vecnormalize") - env,
        "inference": timings.get("inference"),
        "gradient updates": timings.get("gradient updates"),
    }
    parts["other"] = learn_seconds - sum(parts.values())
    return {k: v / learn_seconds for k, v in parts.items()}


def bench_config(
    base: dict[str, Any], algo: str, n_envs: int, batch_size: int, steps: int, threads: int | None
) -> dict[str, Any]:
    """``base`` resolved for ``algo`` with ``n_envs`` and ``batch_size``, no checkpoints, and
    ``steps`` (PPO: rounded up to whole rollouts)."""
    config = copy.deepcopy(base)
    config.pop("checkpoint_every", None)
    config.pop("init_from", None)
    config["n_envs"] = n_envs
    config["hyperparameters"]["batch_size"] = batch_size
    if threads is not None:
        config["torch_threads"] = threads
    if algo == "ppo":
        rollout = n_envs * int(config["hyperparameters"]["n_steps"])
        steps = -(-steps // rollout) * rollout
    return resolve_config(config, algo, seed=0, task=None, total_timesteps=steps)


def measure(config: dict[str, Any], env_seconds: float) -> Row:
    """Train ``config`` under `instrumented`, then time its env alone."""
    with tempfile.TemporaryDirectory(prefix="cablegym-bench-") as tmp:
        with instrumented() as timings:
            result = train(config, Path(tmp), "agents.bench", progress_bar=False)
    learn = result.seconds
    env = make_sb3_env(int(config["n_envs"]), **config["env"])
    env.seed(0)
    env.reset()
    actions = np.zeros((env.num_envs, *env.action_space.shape), dtype=np.float32)

    def step() -> None:
        env.step_async(actions)
        env.step_wait()

    env_only = rate(step, env.num_envs, env_seconds)
    return Row(
        config["algo"],
        int(config["n_envs"]),
        int(config["hyperparameters"]["batch_size"]),
        result.timesteps,
        learn,
        int(config.get("torch_threads", 1)),
        env_only,
        shares_of(timings, learn),
    )


def markdown(rows: list[Row]) -> str:
    lines = [
        "| algo | n_envs | batch | torch threads | steps | train steps/s | env-only steps/s "
        + "| env-only / train | "
        + " | ".join(f"{p} share" for p in PARTS)
        + " |",
        "|---|---|---|---|---|---|---|---|" + "---|" * len(PARTS),
    ]
    for r in rows:
        shares = " | ".join(f"{r.shares[p]:.3f}" for p in PARTS)
        lines.append(
            f"| {r.algo} | {r.n_envs} | {r.batch_size} | {r.torch_threads} | {r.steps} "
            f"| {r.steps_per_s:,.0f} | {r.env_only:,.0f} | {r.env_only / r.steps_per_s:.1f} "
            f"| {shares} |"
        )
    return "\n".join(lines) + "\n"


def comparison(names: list[str], rows: list[Row], configs: list[dict[str, Any]]) -> str:
    """Each compared config's settings, its training rate and that rate over the first's."""
    lines = [
        "| config | n_envs | n_steps | batch | epochs | torch threads | train steps/s "
        "| × the first | env-only steps/s | train / env-only |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, row, config in zip(names, rows, configs, strict=True):
        hyper = config["hyperparameters"]
        lines.append(
            f"| {name} | {row.n_envs} | {hyper['n_steps']} | {row.batch_size} "
            f"| {hyper['n_epochs']} | {row.torch_threads} | {row.steps_per_s:,.0f} "
            f"| {row.steps_per_s / rows[0].steps_per_s:.1f} | {row.env_only:,.0f} "
            f"| {row.steps_per_s / row.env_only:.2f} |"
        )
    return "\n".join(lines) + "\n"


def _paths(text: str) -> list[Path]:
    paths = [Path(v.strip()) for v in text.split(",") if v.strip()]
    missing = [str(p) for p in paths if not p.is_file()]
    if not paths or missing:
        raise argparse.ArgumentTypeError(
            f"--compare: expected comma-separated PPO config files, got {text!r}"
            + (f" (no such file: {', '.join(missing)})" if missing else "")
        )
    # Checked before the first config trains: a SAC config has no rollouts to compare.
    others = [str(p) for p in paths if load_yaml(p).get("algo") != "ppo"]
    if others:
        raise argparse.ArgumentTypeError(
            f"--compare: not PPO configs (algo: ppo): {', '.join(others)}"
        )
    return paths


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.bench",
        description="End-to-end training throughput of agents.train (PPO, SAC) with the share "
        "of wall time in env stepping, inference, normalisation and gradient updates.",
    )
    parser.add_argument(
        "--algos",
        default="ppo,sac",
        help="comma-separated, from ppo and sac (default: %(default)s)",
    )
    for algo in ("ppo", "sac"):
        parser.add_argument(
            f"--{algo}-config",
            type=Path,
            default=DEFAULT_CONFIGS[algo],
            help=f"{algo.upper()} config (default: {DEFAULT_CONFIGS[algo].name})",
        )
        parser.add_argument(
            f"--{algo}-envs",
            type=positive_int_list,
            default=DEFAULT_ENVS[algo],
            help=f"comma-separated n_envs (default: {','.join(map(str, DEFAULT_ENVS[algo]))})",
        )
        parser.add_argument(
            f"--{algo}-batch",
            type=positive_int_list,
            default=DEFAULT_BATCHES[algo],
            help="comma-separated batch sizes (default: "
            f"{','.join(map(str, DEFAULT_BATCHES[algo]))})",
        )
        parser.add_argument(
            f"--{algo}-steps",
            type=int,
            default=DEFAULT_STEPS[algo],
            help=f"agent steps per setting (default: {DEFAULT_STEPS[algo]}"
            + ("; rounded up to whole rollouts)" if algo == "ppo" else ")"),
        )
    parser.add_argument(
        "--torch-threads",
        type=int,
        default=None,
        help="torch threads for every setting (default: each config's torch_threads)",
    )
    parser.add_argument(
        "--env-seconds",
        type=float,
        default=1.0,
        help="seconds per env-only measurement (default: %(default)s)",
    )
    parser.add_argument(
        "--compare",
        type=_paths,
        default=None,
        metavar="CFG,CFG",
        help="train each PPO config as written (its own n_envs, batch, epochs) for --ppo-steps "
        "and compare their rates with the first's, instead of the n_envs × batch grid",
    )
    parser.add_argument("--out", type=output_file, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    args.algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    unknown = [a for a in args.algos if a not in DEFAULT_CONFIGS]
    if unknown or not args.algos:
        parser.error(f"--algos: choose from ppo, sac (got {', '.join(unknown) or 'none'})")
    for algo in ("ppo", "sac"):
        if getattr(args, f"{algo}_steps") < 1:
            parser.error(f"--{algo}-steps must be at least 1")
    if args.torch_threads is not None and args.torch_threads < 1:
        parser.error("--torch-threads must be at least 1")
    if not args.env_seconds > 0:
        parser.error("--env-seconds must be positive")
    return args


def compare(paths: list[Path], steps: int, threads: int | None, env_seconds: float) -> str:
    """`comparison` of the PPO configs at ``paths``, each trained as written for ``steps``."""
    rows, configs = [], []
    for path in paths:
        base = load_yaml(path)
        config = bench_config(
            base,
            "ppo",
            int(base["n_envs"]),
            int(base["hyperparameters"]["batch_size"]),
            steps,
            threads,
        )
        print(f"{path.name}: {config['total_timesteps']} steps")
        rows.append(measure(config, env_seconds))
        configs.append(config)
    return markdown(rows) + "\n" + comparison([p.name for p in paths], rows, configs)


def grid(args: argparse.Namespace) -> list[Row]:
    """One `measure` per algorithm, n_envs and batch size of the command line."""
    rows = []
    for algo in args.algos:
        base = load_yaml(getattr(args, f"{algo}_config"))
        for n_envs in getattr(args, f"{algo}_envs"):
            for batch in getattr(args, f"{algo}_batch"):
                config = bench_config(
                    base, algo, n_envs, batch, getattr(args, f"{algo}_steps"), args.torch_threads
                )
                print(f"{algo} n_envs {n_envs} batch {batch}: {config['total_timesteps']} steps")
                rows.append(measure(config, args.env_seconds))
    return rows


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    command = shlex.join(
        ["python", "-m", "agents.bench", *(sys.argv[1:] if argv is None else argv)]
    )
    if args.compare is not None:
        table = compare(args.compare, args.ppo_steps, args.torch_threads, args.env_seconds)
    else:
        table = markdown(grid(args))
    print(table)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(f"Command: `{command}`\n\n{table}")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
