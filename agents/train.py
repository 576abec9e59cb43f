"""Train a residual policy over the base controller with stable-baselines3.

    python -m agents.train --algo ppo --task random --config agents/configs/ppo.yml --seed 0

``--algo`` is ``ppo``, ``sac``, ``td3`` or ``rppo`` (sb3-contrib's ``RecurrentPPO`` with
``MlpLstmPolicy``: an LSTM policy, whose state carries what the episode so far says about the
plant). The env is `cablegym.sb3.CableRobotVecEnv` (options from the config's ``env``) under
VecMonitor and VecNormalize. The actor's last layer starts at zero, so training starts from the base
controller (PPO also starts with a small ``init_log_std``). The output directory (default
``runs/<algo>_<task>_<seed>/``) gets a policy directory (the safe format of
`agents.policy_format`: policy.safetensors, vecnormalize.json, config.yml with the resolved
configuration; SB3's model.zip and vecnormalize.pkl, which resuming reads; command.txt;
numerics.json, the libraries and CPU kernels it trained on, on which bit-for-bit retraining
depends; timing.json, its step count and wall time),
``checkpoints/step_<N>/`` every ``checkpoint_every`` steps (policy directories that also hold
what resuming needs), and TensorBoard logs in ``tb/``.

    python -m agents.train --resume runs/ppo_random_0 --trust-pickle

continues an interrupted run from its latest complete checkpoint, exactly as it would have gone.
``--stop-after STEPS`` trains only a run's first STEPS steps, with the schedules of the whole
run: it ends where the whole run's checkpoint at that step stands (tests/test_provenance.py
retrains a shipped policy's command this way and compares the weights bit for bit).

    python -m agents.train --algo ppo --config agents/configs/ppo_realistic_tuned_chatter.yml \
        --seed 3 --init-from runs/ppo_random_0 --trust-pickle

fine-tunes a trained run under a (possibly different) config: a new run whose network,
optimiser state and normalisation statistics start from that run's model.zip and
vecnormalize.pkl, recorded as ``init_from`` in its config.yml. Those two files unpickle, which
runs any code a crafted file holds, hence ``--trust-pickle``: give it only a run of one's own
(resuming reads a checkpoint's pickles too, and a config's ``init_from`` as ``--init-from`` does).

The config's ``learning_rate`` and ``clip_range`` are numbers or, as in rl-baselines3-zoo,
``"lin_<start>"``: a linear decay from start to 0 over ``total_timesteps`` (with a
``--max-minutes`` budget, set total_timesteps to what the budget reaches).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import pickle
import random
import re
import shlex
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from agents.common import (
    CONFIG_DIR,
    load_yaml,
    make_sb3_env,
    numerics,
    output_dir,
    reports_bad_input,
    save_yaml,
    set_torch_threads,
)
from agents.policy_format import (
    ACTIVATIONS,
    ALGOS,
    PICKLE_RISK,
    WEIGHTS_FILE,
    ObsNormalizer,
    UnsafePolicyError,
    policy_name,
    save_safe,
)
from agents.train_config import check_seed, check_train_config, counts_as_ints, linear_start
from cablegym.sb3 import CableRobotVecEnv

# Hyperparameters SB3 takes as a function of the remaining progress; the config may write them
# as rl-baselines3-zoo does, "lin_<start>": from start at the first step to 0 at total_timesteps.
SCHEDULED_HYPERPARAMETERS = ("learning_rate", "clip_range")
LOGGED_METRICS = (
    "rmse_pos_mm",
    "rmse_phi_mrad",
    "chattering",
    "min_tension_n",
    "slack_events",
    "slack_time_s",
)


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


class StepBudget(BaseCallback):
    """Stops training at the first rollout that starts at or after step ``steps``.

    The schedules still run over the config's total_timesteps, so the model holds what the
    unbounded run holds as that rollout starts (its checkpoint there). SB3 stops only from
    ``_on_step``, one env step into the next rollout; the VecNormalize statistics of the
    rollout's start are kept here and put back by `train`.
    """

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps
        self.stats: tuple[Any, Any] | None = None

    def _on_step(self) -> bool:
        return self.stats is None

    def _on_rollout_start(self) -> None:
        if self.stats is None and self.num_timesteps >= self.steps:
            venv = self.model.get_vec_normalize_env()
            if venv is not None:
                self.stats = (copy.deepcopy(venv.obs_rms), copy.deepcopy(venv.ret_rms))
            else:
                self.stats = (None, None)


class Checkpoints(BaseCallback):
    """Saves a resumable checkpoint under ``out/checkpoints/step_<N>/`` every ``every`` steps.

    It saves as a rollout starts, when the model, its envs and every random stream sit between
    two iterations, so that `train` resumed from it continues exactly as this run would have.
    Each checkpoint also records the run's wall time of learning so far (``TIMING_FILE``,
    counting the time before a resume), from which `agents.time_to_quality` reads how long a
    run took to reach a checkpoint.
    """

    def __init__(
        self,
        every: int,
        out: Path,
        config: dict[str, Any],
        command: str,
        next_step: int | None = None,
        seconds_before: float = 0.0,
    ) -> None:
        super().__init__()
        self.every, self.out, self.config, self.command = every, out, config, command
        self.next = every if next_step is None else next_step
        self.seconds_before = seconds_before
        self.start = 0.0

    def _on_training_start(self) -> None:
        self.start = time.perf_counter()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        if self.num_timesteps < self.next:
            return
        while self.next <= self.num_timesteps:
            self.next += self.every
        save_checkpoint(
            self.out / "checkpoints" / f"step_{self.num_timesteps}",
            self.model,
            self.config,
            self.command,
            next_checkpoint=self.next,
            train_seconds=self.seconds_before + time.perf_counter() - self.start,
        )


def resolve_config(
    config: dict[str, Any], algo: str, seed: int, task: str | None, total_timesteps: int | None
) -> dict[str, Any]:
    """The configuration with the command line's choices filled in (what config.yml records),
    after `check_train_config` (a TrainConfigError, a ValueError, for an unknown key or a value
    it cannot train with)."""
    if str(config.get("algo", algo)).lower() != algo:
        raise ValueError(f"the config is for algo {config['algo']!r}, not {algo!r}")
    check_train_config(config, algo)
    check_seed(seed, where="")  # the seed the run takes: the command line's, or the config's
    resolved = copy.deepcopy(config)
    resolved["algo"] = algo
    resolved["seed"] = seed
    counts_as_ints(resolved)
    # A section whose entries are all commented out reads as null: the same as left out.
    for section in ("env", "hyperparameters", "vecnormalize"):
        if resolved.get(section) is None:
            resolved[section] = {}
    if task is not None:
        resolved["env"]["task"] = task
    resolved["env"].setdefault("task", "random")
    if total_timesteps is not None:
        resolved["total_timesteps"] = int(total_timesteps)
    resolved["vecnormalize"]["gamma"] = resolved["hyperparameters"].get("gamma", 0.99)
    return resolved


def build_model(
    config: dict[str, Any], env: VecNormalize, tensorboard_log: Path | None
) -> BaseAlgorithm:
    """The SB3 model of ``config`` on ``env``, its actor's last layer zeroed."""
    algo = config["algo"]
    hyper = copy.deepcopy(config["hyperparameters"])
    for name in SCHEDULED_HYPERPARAMETERS:
        if name in hyper:
            hyper[name] = schedule(name, hyper[name])
    if isinstance(hyper.get("train_freq"), list):  # YAML's [4, episode]; SB3 takes a tuple
        hyper["train_freq"] = tuple(hyper["train_freq"])
    policy_kwargs = hyper.pop("policy_kwargs", {})
    if "activation_fn" in policy_kwargs:
        policy_kwargs["activation_fn"] = ACTIVATIONS[policy_kwargs["activation_fn"]]
    if "action_noise_std" in config:
        dim = get_action_dim(env.action_space)
        std = float(config["action_noise_std"])
        hyper["action_noise"] = NormalActionNoise(np.zeros(dim), np.full(dim, std))
    model = ALGOS[algo](
        policy_name(config),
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


def schedule(name: str, value: Any) -> float | LinearSchedule:
    """The hyperparameter ``name`` as SB3 takes it: a number stays, ``"lin_<start>"`` becomes a
    linear decay from start to 0 over the run's total_timesteps."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    start = linear_start(value)
    if start is not None:
        return LinearSchedule(start, 0.0, 1.0)
    raise ValueError(
        f"hyperparameters.{name}: expected a number or 'lin_<start>' with start a positive "
        f"number (linear decay to 0 over total_timesteps), got {value!r}"
    )


def build_from_policy_dir(
    config: dict[str, Any], init_from: Path, monitor: VecMonitor, tensorboard_log: Path
) -> BaseAlgorithm:
    """The model of ``config`` on ``monitor`` with the weights, optimiser state and VecNormalize
    statistics of the policy directory ``init_from`` (the config's VecNormalize options apply)."""
    source_algo = str(load_yaml(init_from / "config.yml").get("algo", "")).lower()
    if source_algo != config["algo"]:
        raise ValueError(
            f"init_from: {init_from} holds a {source_algo!r} policy, the config trains "
            f"{config['algo']!r}"
        )
    with open(init_from / "vecnormalize.pkl", "rb") as f:
        env: VecNormalize = pickle.load(f)
    for space, theirs, ours in (
        ("observation", env.observation_space, monitor.observation_space),
        ("action", env.action_space, monitor.action_space),
    ):
        if theirs.shape != ours.shape:
            raise ValueError(
                f"init_from: {init_from} was trained on {space} shape {theirs.shape}, this "
                f"config's env has {ours.shape}"
            )
    env.set_venv(monitor)
    env.training = True
    for option, value in config["vecnormalize"].items():
        setattr(env, option, value)
    model = build_model(config, env, tensorboard_log)
    model.set_parameters(str(init_from / "model.zip"), exact_match=True, device="cpu")
    return model


def zero_init_actor(model: BaseAlgorithm, log_std: float | None) -> None:
    """Zero the actor's last layer (mean action 0: the base controller alone); set log std."""
    with torch.no_grad():
        if isinstance(model, PPO | RecurrentPPO):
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


POLICY_FILES = ("model.zip", "vecnormalize.pkl", "config.yml", "command.txt")
RESUME_FILE = "resume.pkl"
REPLAY_BUFFER_FILE = "replay_buffer.pkl"
# The step count and the run's wall time of learning up to a checkpoint or final model (JSON).
TIMING_FILE = "timing.json"
# The libraries and CPU kernels a model was trained on (`agents.common.numerics`, JSON).
NUMERICS_FILE = "numerics.json"
# What a saved model's directory records of the run beside its weights, which a copy of the
# policy keeps (`agents.select --copy-to`, `agents.export`).
RUN_RECORD_FILES = ("command.txt", TIMING_FILE, NUMERICS_FILE)


def save_policy_dir(path: Path, model: BaseAlgorithm, config: dict[str, Any], command: str) -> None:
    """Write a policy directory: model.zip, vecnormalize.pkl, config.yml, command.txt, then the
    safe format's policy.safetensors and vecnormalize.json (`agents.policy_format.save_safe`).

    Each file is written under a temporary name and renamed into place, so an interrupted run
    leaves every file either complete or absent (never truncated).
    """
    vecnormalize, _, _ = env_stack(model)
    path.mkdir(parents=True, exist_ok=True)
    writers: dict[str, Any] = {
        "model.zip": model.save,
        "vecnormalize.pkl": lambda p: vecnormalize.save(str(p)),
        "config.yml": lambda p: save_yaml(config, p),
        "command.txt": lambda p: p.write_text(f"{command}\nseed: {config['seed']}\n"),
        NUMERICS_FILE: lambda p: p.write_text(json.dumps(numerics(), indent=1) + "\n"),
    }
    for name, write in writers.items():
        temporary = path / f".{name}.partial"
        write(temporary)
        # SB3 appends ".zip" to a model path without it.
        written = temporary if temporary.exists() else temporary.with_name(temporary.name + ".zip")
        os.replace(written, path / name)
    save_safe(path, model.policy, ObsNormalizer.from_vecnormalize(vecnormalize), config)


def save_checkpoint(
    path: Path,
    model: BaseAlgorithm,
    config: dict[str, Any],
    command: str,
    *,
    next_checkpoint: int,
    train_seconds: float = 0.0,
) -> None:
    """Write a resumable checkpoint: a policy directory plus resume.pkl (the envs' full state,
    VecNormalize's running returns, VecMonitor's counters, every random generator's state, the
    step of the next checkpoint, the wall time of learning so far) and, for SAC/TD3, the replay
    buffer; ``TIMING_FILE`` holds the step count and ``train_seconds`` as JSON.

    The directory is written as ``.step_<N>.partial`` and renamed into place, so a checkpoint
    either exists complete or not at all. Older checkpoints keep their policy files (for
    evaluation) but lose their replay buffer, which only the latest one needs.
    """
    partial = path.with_name(f".{path.name}.partial")
    shutil.rmtree(partial, ignore_errors=True)
    save_policy_dir(partial, model, config, command)
    # A checkpoint copied out of its run says which step of that command it is.
    step = int(model.num_timesteps)
    with open(partial / "command.txt", "a") as f:
        f.write(f"step: {step}  # this checkpoint: the first command with --stop-after {step}\n")
    if isinstance(model, OffPolicyAlgorithm):
        model.save_replay_buffer(partial / REPLAY_BUFFER_FILE)
    with open(partial / RESUME_FILE, "wb") as f:
        pickle.dump(resume_state(model, next_checkpoint, train_seconds), f)
    write_timing(partial, int(model.num_timesteps), train_seconds)
    shutil.rmtree(path, ignore_errors=True)
    os.replace(partial, path)
    for older in path.parent.glob("step_*"):
        if older != path:
            (older / REPLAY_BUFFER_FILE).unlink(missing_ok=True)
            (older / RESUME_FILE).unlink(missing_ok=True)


def env_stack(model: BaseAlgorithm) -> tuple[VecNormalize, VecMonitor, CableRobotVecEnv]:
    """The VecNormalize, VecMonitor and CableRobotVecEnv that `train` stacks under a model."""
    vecnormalize = model.get_env()
    monitor = getattr(vecnormalize, "venv", None)
    base = getattr(monitor, "venv", None)
    if not (
        isinstance(vecnormalize, VecNormalize)
        and isinstance(monitor, VecMonitor)
        and isinstance(base, CableRobotVecEnv)
    ):
        raise TypeError(
            "the model's env must be VecNormalize(VecMonitor(CableRobotVecEnv)), as train builds"
        )
    return vecnormalize, monitor, base


def write_timing(path: Path, timesteps: int, train_seconds: float) -> None:
    """Record in policy directory ``path`` its step count and the run's wall time of learning
    up to it (``TIMING_FILE``)."""
    timing = {"num_timesteps": int(timesteps), "train_seconds": float(train_seconds)}
    (path / TIMING_FILE).write_text(json.dumps(timing) + "\n")


def read_timing(path: Path) -> dict[str, float] | None:
    """What `write_timing` recorded in ``path`` (None for a directory written without it)."""
    file = path / TIMING_FILE
    return json.loads(file.read_text()) if file.is_file() else None


def resume_state(
    model: BaseAlgorithm, next_checkpoint: int, train_seconds: float = 0.0
) -> dict[str, Any]:
    """What a checkpoint needs beyond SB3's files to continue exactly (see `restore_state`)."""
    vecnormalize, monitor, base = env_stack(model)
    state: dict[str, Any] = {
        "num_timesteps": int(model.num_timesteps),
        "next_checkpoint": int(next_checkpoint),
        "train_seconds": float(train_seconds),
        "env": base.snapshot(),
        "vecnormalize_returns": vecnormalize.returns.copy(),
        "monitor": {
            "episode_returns": monitor.episode_returns.copy(),
            "episode_lengths": monitor.episode_lengths.copy(),
            "episode_count": monitor.episode_count,
        },
        "rng": {
            "python": random.getstate(),
            # SB3 draws minibatches and action noise from NumPy's legacy global generator.
            "numpy": np.random.get_state(),  # noqa: NPY002
            "torch": torch.get_rng_state(),
            "action_space": model.action_space.np_random.bit_generator.state,
        },
    }
    if isinstance(model, RecurrentPPO):
        # The LSTMs' states at the rollout's start, which RecurrentPPO's load sets to zero.
        state["lstm_states"] = copy.deepcopy(model._last_lstm_states)
    return state


def restore_state(model: BaseAlgorithm, state: dict[str, Any]) -> None:
    """Put back what `resume_state` saved, after SB3 has loaded the model (which reseeds)."""
    vecnormalize, monitor, base = env_stack(model)
    if int(model.num_timesteps) != state["num_timesteps"]:
        raise ValueError(
            f"the checkpoint's model is at step {model.num_timesteps}, its resume state at "
            f"{state['num_timesteps']}: the checkpoint is inconsistent"
        )
    base.restore(state["env"])
    vecnormalize.returns = state["vecnormalize_returns"].copy()
    monitor.episode_returns = state["monitor"]["episode_returns"].copy()
    monitor.episode_lengths = state["monitor"]["episode_lengths"].copy()
    monitor.episode_count = state["monitor"]["episode_count"]
    rng = state["rng"]
    random.setstate(rng["python"])
    np.random.set_state(rng["numpy"])  # noqa: NPY002 (SB3's global generator)
    torch.set_rng_state(rng["torch"])
    model.action_space.np_random.bit_generator.state = rng["action_space"]
    if isinstance(model, RecurrentPPO):
        model._last_lstm_states = copy.deepcopy(state["lstm_states"])


def latest_checkpoint(out: Path) -> Path:
    """The resumable checkpoint of ``out`` with the most steps (partial ones are ignored)."""
    found = []
    for path in (out / "checkpoints").glob("step_*"):
        match = re.fullmatch(r"step_(\d+)", path.name)
        files = (RESUME_FILE, *POLICY_FILES)
        if match and all((path / name).is_file() for name in files):
            found.append((int(match.group(1)), path))
    if not found:
        raise FileNotFoundError(
            f"no resumable checkpoint under {out / 'checkpoints'} (a run saves one every "
            "checkpoint_every steps; the first may not have been reached)"
        )
    return max(found)[1]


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
    resume_from: Path | None = None,
    stop_after: int | None = None,
    trust_pickle: bool = False,
    verbose: bool = False,
) -> TrainResult:
    """Train the resolved ``config`` and save it under ``out``.

    Training ends after ``total_timesteps`` or ``max_seconds`` of wall time, whichever comes
    first; ``seconds`` is the wall time of learning. ``stop_after`` ends it at the first rollout
    that starts at or after that step, with the schedules of the whole run (`StepBudget`).
    With ``resume_from`` (a checkpoint written by a run of the same ``config``), it continues
    from there with the checkpoint's step count, envs and random state, as the interrupted run
    would have. A new run whose config names
    ``init_from`` (a policy directory of the same algorithm, observation and action spaces)
    starts from its network, optimiser state and VecNormalize statistics, not a zeroed actor.
    Both read SB3's pickles, and are refused (`UnsafePolicyError`, before anything is written)
    unless ``trust_pickle``. A new run refuses an ``out`` that holds a run's model or checkpoints
    (ValueError, `refuse_a_runs_directory`). ``verbose`` prints SB3's table of the rollout and
    training statistics after each iteration (TensorBoard's ``tb/`` has them either way).
    """
    refuse_untrusted_pickles(config, resume_from, trust_pickle)
    if resume_from is None:
        refuse_a_runs_directory(out)
    set_torch_threads(config.get("torch_threads", 1))
    out.mkdir(parents=True, exist_ok=True)
    venv = make_sb3_env(int(config["n_envs"]), **config["env"])
    monitor = VecMonitor(venv)
    next_checkpoint = None
    seconds_before = 0.0
    if resume_from is None:
        save_yaml(config, out / "config.yml")
        venv.seed(config["seed"])
        if config.get("init_from") is None:
            env = VecNormalize(monitor, **config["vecnormalize"])
            model = build_model(config, env, out / "tb")
        else:
            model = build_from_policy_dir(config, Path(config["init_from"]), monitor, out / "tb")
    else:
        with open(resume_from / RESUME_FILE, "rb") as f:
            state = pickle.load(f)
        env = VecNormalize.load(str(resume_from / "vecnormalize.pkl"), monitor)
        # force_reset=False keeps the saved last observations: no reset, no new episode.
        model = ALGOS[config["algo"]].load(
            resume_from / "model.zip", env=env, device="cpu", force_reset=False
        )
        if isinstance(model, OffPolicyAlgorithm):
            model.load_replay_buffer(resume_from / REPLAY_BUFFER_FILE)
        restore_state(model, state)
        next_checkpoint = state["next_checkpoint"]
        seconds_before = float(state.get("train_seconds", 0.0))
    callbacks: list[BaseCallback] = [EpisodeMetrics()]
    if config.get("checkpoint_every"):
        every = int(config["checkpoint_every"])
        callbacks.append(Checkpoints(every, out, config, command, next_checkpoint, seconds_before))
    if max_seconds is not None:
        callbacks.append(TimeBudget(max_seconds))
    budget = None if stop_after is None else StepBudget(stop_after)
    if budget is not None:
        callbacks.append(budget)
    model.verbose = int(verbose)  # SB3 sets its logger's output from it as learning starts
    start_step = int(model.num_timesteps)
    start = time.perf_counter()
    model.learn(
        # Without a reset, SB3 counts total_timesteps from the current step.
        int(config["total_timesteps"]) - start_step,
        callback=CallbackList(callbacks),
        progress_bar=progress_bar,
        tb_log_name=config["algo"],
        reset_num_timesteps=resume_from is None,
    )
    seconds = time.perf_counter() - start
    end_step = int(model.num_timesteps)
    if budget is not None and budget.stats is not None:
        venv = model.get_vec_normalize_env()
        if venv is not None:
            venv.obs_rms, venv.ret_rms = budget.stats
        end_step -= model.n_envs  # the step into the next rollout that stopped it
    save_policy_dir(out, model, config, command)
    write_timing(out, end_step, seconds_before + seconds)
    return TrainResult(model, end_step - start_step, seconds)


def refuse_a_runs_directory(out: Path) -> None:
    """ValueError where ``out`` holds a run's model or checkpoints: a new run's would sit beside
    them, and `agents.select` would judge them as the new run's. (What a start killed before its
    first checkpoint leaves, config.yml and tb/, the new run writes over.)"""
    checkpoints = list((out / "checkpoints").glob("step_*")) if out.is_dir() else []
    if not (checkpoints or (out / "model.zip").is_file() or (out / WEIGHTS_FILE).is_file()):
        return
    advice = (
        f"continue it with --resume {out} --trust-pickle, or pass another --out"
        if checkpoints
        else "pass another --out, or remove it"
    )
    raise ValueError(f"{out} holds a run's model or checkpoints: a new run needs its own; {advice}")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.train",
        description="Train a residual policy over the base controller (SB3, CPU).",
        epilog="Resume an interrupted run of your own with: python -m agents.train --resume "
        "runs/<run> --trust-pickle",
    )
    parser.add_argument(
        "--algo",
        choices=sorted(ALGOS),
        default=None,
        help="SB3 algorithm (rppo: sb3-contrib's RecurrentPPO, an LSTM policy)",
    )
    parser.add_argument(
        "--task", default=None, help="training task, overriding the config's env.task (e.g. random)"
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="YAML config (default: agents/configs/<algo>.yml; rppo has none, so it needs one)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the model and the envs (default: the config's seed, else 0)",
    )
    parser.add_argument(
        "--total-timesteps",
        type=int,
        default=None,
        help="agent steps to train, overriding the config's total_timesteps",
    )
    parser.add_argument(
        "--checkpoint-every",
        type=int,
        default=None,
        metavar="STEPS",
        help="save a checkpoint every STEPS agent steps (0: none), overriding the config's "
        "checkpoint_every (the run's config.yml records it)",
    )
    parser.add_argument(
        "--stop-after",
        type=int,
        default=None,
        metavar="STEPS",
        help="train only the run's first STEPS agent steps (to the first rollout that starts at "
        "or after STEPS): a prefix of the full run, whose learning-rate and clip-range schedules "
        "still run over the config's total_timesteps; it ends with the weights and statistics of "
        "the full run's checkpoint at that step",
    )
    parser.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        help="stop after this much wall time (of this invocation) even if steps remain",
    )
    parser.add_argument(
        "--out",
        type=output_dir,
        default=None,
        help="output directory (default: runs/<algo>_<task>_<seed>)",
    )
    parser.add_argument(
        "--resume",
        type=Path,
        default=None,
        metavar="DIR",
        help="continue the run in DIR (its config.yml) from its latest checkpoint; it unpickles "
        "the checkpoint, so needs --trust-pickle",
    )
    parser.add_argument(
        "--init-from",
        type=Path,
        default=None,
        metavar="DIR",
        help="start from the run DIR's model.zip and vecnormalize.pkl (fine-tuning: weights, "
        "optimiser state, statistics) instead of a zeroed actor; needs --trust-pickle",
    )
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help=f"let --init-from, --resume or the config's init_from unpickle the run's files. "
        f"RISK: {PICKLE_RISK}; use it only for a run you trained yourself",
    )
    parser.add_argument("--no-progress-bar", action="store_true", help="hide SB3's progress bar")
    parser.add_argument(
        "--verbose",
        action="store_true",
        help="print SB3's rollout and training statistics after each iteration (ep_rew_mean, "
        "losses; tb/ holds them either way)",
    )
    args = parser.parse_args(argv)
    if args.resume is not None:
        clashing = [
            flag
            for flag, value in (
                ("--algo", args.algo),
                ("--task", args.task),
                ("--config", args.config),
                ("--seed", args.seed),
                ("--total-timesteps", args.total_timesteps),
                ("--checkpoint-every", args.checkpoint_every),
                ("--out", args.out),
                ("--init-from", args.init_from),
            )
            if value is not None
        ]
        if clashing:
            parser.error(
                f"{', '.join(clashing)}: --resume continues the run's own config.yml and directory"
            )
        if not args.trust_pickle:
            parser.error(
                f"--resume reads {args.resume}'s checkpoint ({RESUME_FILE}, model.zip, "
                f"vecnormalize.pkl): {PICKLE_RISK}; pass --trust-pickle if it is a run of your own"
            )
    elif args.algo is None:
        parser.error("--algo is required (unless --resume DIR)")
    elif args.config is None and not (CONFIG_DIR / f"{args.algo}.yml").is_file():
        shipped = sorted(p.name for p in CONFIG_DIR.glob(f"{args.algo}_*.yml"))
        parser.error(
            f"--config is required for --algo {args.algo}: there is no default "
            f"{CONFIG_DIR / (args.algo + '.yml')}"
            + (f"; its configs: {', '.join(shipped)}" if shipped else "")
        )
    if args.stop_after is not None and args.stop_after < 1:
        parser.error(f"--stop-after must be at least 1, not {args.stop_after}")
    if args.total_timesteps is not None and args.total_timesteps < 1:
        parser.error(f"--total-timesteps must be at least 1, not {args.total_timesteps}")
    if args.max_minutes is not None and not args.max_minutes > 0:
        parser.error(f"--max-minutes must be positive, not {args.max_minutes}")
    if args.init_from is not None:
        missing = [name for name in POLICY_FILES if not (args.init_from / name).is_file()]
        if missing:
            parser.error(f"--init-from: {args.init_from} is no policy directory (no {missing[0]})")
        if not args.trust_pickle:
            parser.error(
                f"--init-from reads {args.init_from}'s model.zip and vecnormalize.pkl: "
                f"{PICKLE_RISK}; pass --trust-pickle if it is a run of your own"
            )
    return args


def refuse_untrusted_pickles(
    config: dict[str, Any], resume_from: Path | None, trust_pickle: bool
) -> None:
    """Raise `UnsafePolicyError` where training would unpickle files (resuming from a
    checkpoint, or a config's ``init_from``) and ``trust_pickle`` is not set."""
    if trust_pickle:
        return
    if resume_from is not None:
        reads = f"resuming reads {resume_from}'s {RESUME_FILE}, vecnormalize.pkl and model.zip"
    elif config.get("init_from") is not None:
        reads = f"init_from: {config['init_from']} is read from its model.zip and vecnormalize.pkl"
    else:
        return
    raise UnsafePolicyError(
        f"{reads}: {PICKLE_RISK}; pass --trust-pickle (trust_pickle=True) if it is a run of "
        "your own"
    )


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    argv_used = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "-m", "agents.train", *argv_used])
    max_seconds = None if args.max_minutes is None else 60.0 * args.max_minutes
    resume_from = None
    if args.resume is not None:
        out = args.resume
        config = load_yaml(out / "config.yml")
        resume_from = latest_checkpoint(out)
        # A finished run, or one resumed past where it should stop, has nothing left to train:
        # resuming it would overwrite its final model.
        total = int(config["total_timesteps"])
        end = min(total, args.stop_after or total)
        final = read_timing(out)
        done = max(
            int(resume_from.name.removeprefix("step_")),
            int(final["num_timesteps"]) if final else 0,
        )
        if done >= end:
            limit = f"--stop-after {args.stop_after}" if args.stop_after else "total_timesteps"
            raise ValueError(
                f"--resume {out}: it has trained {done} steps, at or past its {limit} ({end}); "
                "nothing is left to train"
            )
        # command.txt starts with the command that began the run (later lines: resumptions).
        first_command = (resume_from / "command.txt").read_text().splitlines()[0]
        command = f"{first_command}\n{command}  # from {resume_from.name}"
        print(f"resuming {out} from {resume_from.name}")
    else:
        config_path = args.config or CONFIG_DIR / f"{args.algo}.yml"
        given = load_yaml(config_path)
        if args.checkpoint_every is not None:
            # Before the config's check, which judges it as it judges the config's own.
            given = {**given, "checkpoint_every": args.checkpoint_every}
        # The command line's --seed, else the config's seed (a shipped run's config.yml), else 0.
        seed = args.seed if args.seed is not None else given.get("seed")
        config = resolve_config(
            given, args.algo, 0 if seed is None else seed, args.task, args.total_timesteps
        )
        if args.init_from is not None:
            config["init_from"] = str(args.init_from)
        out = args.out or Path("runs") / f"{args.algo}_{config['env']['task']}_{config['seed']}"
    result = train(
        config,
        out,
        command,
        progress_bar=not args.no_progress_bar,
        max_seconds=max_seconds,
        resume_from=resume_from,
        stop_after=args.stop_after,
        trust_pickle=args.trust_pickle,
        verbose=args.verbose,
    )
    print(
        f"trained {result.timesteps} steps in {result.seconds:.1f} s "
        f"({result.steps_per_s:.0f} steps/s); saved to {out}"
    )


if __name__ == "__main__":
    main()
