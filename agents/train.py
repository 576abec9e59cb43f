"""Train a residual policy over the base controller with stable-baselines3.

    python -m agents.train --algo ppo --task random --config agents/configs/ppo.yml --seed 0

The env is `cablegym.sb3.CableRobotVecEnv` (options from the config's ``env``) under VecMonitor
and VecNormalize. The actor's last layer starts at zero, so training starts from the base
controller (PPO also starts with a small ``init_log_std``). The output directory (default
``runs/<algo>_<task>_<seed>/``) gets a policy directory (model.zip, vecnormalize.pkl, config.yml
with the full resolved configuration, command.txt), ``checkpoints/step_<N>/`` policy directories
every ``checkpoint_every`` steps, and TensorBoard logs in ``tb/``.
"""

from __future__ import annotations

import argparse
import copy
import os
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from agents.common import CONFIG_DIR, load_yaml, make_sb3_env, save_yaml, set_torch_threads
from agents.policies import ALGOS

ACTIVATIONS: dict[str, type[torch.nn.Module]] = {
    "tanh": torch.nn.Tanh,
    "relu": torch.nn.ReLU,
    "elu": torch.nn.ELU,
}
LOGGED_METRICS = ("rmse_pos_mm", "rmse_phi_mrad", "chattering", "min_tension_n", "slack_events")


class EpisodeMetrics(BaseCallback):
    """Logs the mean §10 metrics of the episodes that end (``metrics/<name>`` in TensorBoard)."""

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            metrics = info.get("episode_metrics")
            if metrics:
                for key in LOGGED_METRICS:
                    self.logger.record_mean(f"metrics/{key}", float(metrics[key]))
        return True


class TimeBudget(BaseCallback):
    """Stops training once ``seconds`` of wall time have passed since training started."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = seconds
        self.start = 0.0

    def _on_training_start(self) -> None:
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        return time.perf_counter() - self.start < self.seconds


class Checkpoints(BaseCallback):
    """Saves a policy directory under ``out/checkpoints/step_<N>/`` every ``every`` steps."""

    def __init__(self, every: int, out: Path, config: dict[str, Any], command: str) -> None:
        super().__init__()
        self.every, self.out, self.config, self.command = every, out, config, command
        self.next = every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next:
            save_policy_dir(
                self.out / "checkpoints" / f"step_{self.num_timesteps}",
                self.model,
                self.config,
                self.command,
            )
            self.next += self.every
        return True


def resolve_config(
    config: dict[str, Any], algo: str, seed: int, task: str | None, total_timesteps: int | None
) -> dict[str, Any]:
    """The configuration with the command line's choices filled in (what config.yml records)."""
    if str(config.get("algo", algo)).lower() != algo:
        raise ValueError(f"the config is for algo {config['algo']!r}, not {algo!r}")
    resolved = copy.deepcopy(config)
    resolved["algo"] = algo
    resolved["seed"] = int(seed)
    resolved.setdefault("env", {})
    if task is not None:
        resolved["env"]["task"] = task
    resolved["env"].setdefault("task", "random")
    if total_timesteps is not None:
        resolved["total_timesteps"] = int(total_timesteps)
    resolved.setdefault("vecnormalize", {})["gamma"] = resolved["hyperparameters"].get(
        "gamma", 0.99
    )
    return resolved


def build_model(
    config: dict[str, Any], env: VecNormalize, tensorboard_log: Path | None
) -> BaseAlgorithm:
    """The SB3 model of ``config`` on ``env``, its actor's last layer zeroed."""
    algo = config["algo"]
    hyper = copy.deepcopy(config["hyperparameters"])
    policy_kwargs = hyper.pop("policy_kwargs", {})
    if "activation_fn" in policy_kwargs:
        policy_kwargs["activation_fn"] = ACTIVATIONS[policy_kwargs["activation_fn"]]
    if "action_noise_std" in config:
        dim = get_action_dim(env.action_space)
        std = float(config["action_noise_std"])
        hyper["action_noise"] = NormalActionNoise(np.zeros(dim), np.full(dim, std))
    model = ALGOS[algo](
        config.get("policy", "MlpPolicy"),
        env,
        seed=config["seed"],
        device="cpu",
        tensorboard_log=None if tensorboard_log is None else str(tensorboard_log),
        policy_kwargs=policy_kwargs,
        verbose=0,
        **hyper,
    )
    zero_init_actor(model, config.get("init_log_std"))
    return model


def zero_init_actor(model: BaseAlgorithm, log_std: float | None) -> None:
    """Zero the actor's last layer (mean action 0: the base controller alone); set log std."""
    with torch.no_grad():
        if isinstance(model, PPO):
            _zero(model.policy.action_net)
            if log_std is not None:
                model.policy.log_std.fill_(log_std)
        elif isinstance(model, SAC):
            _zero(model.actor.mu)
            if log_std is not None and isinstance(model.actor.log_std, torch.nn.Linear):
                torch.nn.init.zeros_(model.actor.log_std.weight)
                torch.nn.init.constant_(model.actor.log_std.bias, log_std)
        elif isinstance(model, TD3):
            _zero([m for m in model.actor.mu if isinstance(m, torch.nn.Linear)][-1])
            model.actor_target.load_state_dict(model.actor.state_dict())


def _zero(layer: torch.nn.Module) -> None:
    for parameter in layer.parameters():
        torch.nn.init.zeros_(parameter)


def save_policy_dir(path: Path, model: BaseAlgorithm, config: dict[str, Any], command: str) -> None:
    """Write a policy directory: model.zip, vecnormalize.pkl, config.yml, command.txt.

    Each file is written under a temporary name and renamed into place, so an interrupted run
    leaves every file either complete or absent (never truncated).
    """
    env = model.get_env()
    if not isinstance(env, VecNormalize):
        raise TypeError("the model's env must be a VecNormalize to save its statistics")
    path.mkdir(parents=True, exist_ok=True)
    writers: dict[str, Any] = {
        "model.zip": model.save,
        "vecnormalize.pkl": lambda p: env.save(str(p)),
        "config.yml": lambda p: save_yaml(config, p),
        "command.txt": lambda p: p.write_text(f"{command}\nseed: {config['seed']}\n"),
    }
    for name, write in writers.items():
        temporary = path / f".{name}.partial"
        write(temporary)
        # SB3 appends ".zip" to a model path without it.
        written = temporary if temporary.exists() else temporary.with_name(temporary.name + ".zip")
        os.replace(written, path / name)


@dataclass
class TrainResult:
    """A finished training: the model (on its VecNormalize env) and its throughput."""

    model: BaseAlgorithm
    timesteps: int
    seconds: float

    @property
    def steps_per_s(self) -> float:
        return self.timesteps / max(self.seconds, 1e-9)


def train(
    config: dict[str, Any],
    out: Path,
    command: str,
    *,
    progress_bar: bool = True,
    max_seconds: float | None = None,
) -> TrainResult:
    """Train the resolved ``config`` and save it under ``out``.

    Training ends after ``total_timesteps`` or ``max_seconds`` of wall time, whichever comes
    first; ``seconds`` is the wall time of learning.
    """
    set_torch_threads(config.get("torch_threads", 1))
    out.mkdir(parents=True, exist_ok=True)
    save_yaml(config, out / "config.yml")
    venv = make_sb3_env(int(config["n_envs"]), **config["env"])
    venv.seed(config["seed"])
    env = VecNormalize(VecMonitor(venv), **config["vecnormalize"])
    model = build_model(config, env, out / "tb")
    callbacks: list[BaseCallback] = [EpisodeMetrics()]
    if config.get("checkpoint_every"):
        callbacks.append(Checkpoints(int(config["checkpoint_every"]), out, config, command))
    if max_seconds is not None:
        callbacks.append(TimeBudget(max_seconds))
    start = time.perf_counter()
    model.learn(
        int(config["total_timesteps"]),
        callback=CallbackList(callbacks),
        progress_bar=progress_bar,
        tb_log_name=config["algo"],
    )
    seconds = time.perf_counter() - start
    save_policy_dir(out, model, config, command)
    return TrainResult(model, int(model.num_timesteps), seconds)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.train",
        description="Train a residual policy over the base controller (SB3, CPU).",
    )
    parser.add_argument("--algo", choices=sorted(ALGOS), required=True, help="SB3 algorithm")
    parser.add_argument(
        "--task", default=None, help="training task, overriding the config's env.task (e.g. random)"
    )
    parser.add_argument(
        "--config", type=Path, default=None, help="YAML config (default: agents/configs/<algo>.yml)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the model and the envs")
    parser.add_argument(
        "--total-timesteps",
        type=int,
        default=None,
        help="agent steps to train, overriding the config's total_timesteps",
    )
    parser.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        help="stop after this much wall time even if steps remain",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output directory (default: runs/<algo>_<task>_<seed>)",
    )
    parser.add_argument("--no-progress-bar", action="store_true", help="hide SB3's progress bar")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    config_path = args.config or CONFIG_DIR / f"{args.algo}.yml"
    config = resolve_config(
        load_yaml(config_path), args.algo, args.seed, args.task, args.total_timesteps
    )
    out = args.out or Path("runs") / f"{args.algo}_{config['env']['task']}_{args.seed}"
    argv_used = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "-m", "agents.train", *argv_used])
    max_seconds = None if args.max_minutes is None else 60.0 * args.max_minutes
    result = train(
        config, out, command, progress_bar=not args.no_progress_bar, max_seconds=max_seconds
    )
    print(
        f"trained {result.timesteps} steps in {result.seconds:.1f} s "
        f"({result.steps_per_s:.0f} steps/s); saved to {out}"
    )


if __name__ == "__main__":
    main()
