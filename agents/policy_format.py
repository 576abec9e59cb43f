"""The policy format that loads without running code, and SB3's own format, which unpickles.

A policy in the safe format is a directory with three files:

``policy.safetensors``
    the SB3 policy's ``state_dict`` (tensor name to float32 tensor) in the safetensors format:
    a JSON header and raw tensor bytes.
``vecnormalize.json``
    the VecNormalize statistics and options the policy was trained under (``obs_rms`` and
    ``ret_rms`` with their mean, var and count; ``clip_obs``, ``clip_reward``, ``epsilon``,
    ``gamma``, ``norm_obs``, ``norm_reward``), float64 values written so that they read back
    exactly, as strict JSON (a clip of null: none).
``config.yml``
    the resolved training configuration (`agents.train`): ``algo``, ``policy``,
    ``hyperparameters.policy_kwargs`` and ``env`` say which network to build and on which
    observation and action spaces.

A recurrent policy (``algo: rppo``, sb3-contrib's ``RecurrentPPO`` with ``MlpLstmPolicy``) is
stored the same way: its LSTMs' weights are tensors of its ``state_dict``; its state (the LSTMs'
hidden and cell states) lives with whoever runs it, as with SB3's ``predict(obs, state,
episode_start)``.

`load_safe` reads them with ``safetensors``, ``json`` and ``yaml.safe_load``, parsers that build
tensors, numbers, strings, lists and mappings and never call into Python objects; the network is
built by SB3's policy class from the config and filled with ``load_state_dict(strict=True)``.
Nothing in these files can make the loader run code.

SB3's own files do: ``model.zip`` holds cloudpickled objects that ``BaseAlgorithm.load`` unpickles,
and ``vecnormalize.pkl`` is read with ``pickle.load``; a crafted file runs whatever it was
made to run when loaded. `load_sb3` reads them, for directories one trusts (one's own training
runs); the command-line programs call it only under ``--trust-pickle``.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.vec_env import VecNormalize

from agents.common import load_yaml, make_sb3_env, save_yaml

ALGOS: dict[str, type[BaseAlgorithm]] = {
    "ppo": PPO,
    "sac": SAC,
    "td3": TD3,
    "rppo": RecurrentPPO,
}
# The algorithms whose policies carry a state from step to step (an LSTM's).
RECURRENT_ALGOS = ("rppo",)
# The policy a config gets when it names none.
DEFAULT_POLICIES = {"rppo": "MlpLstmPolicy"}
ACTIVATIONS: dict[str, type[torch.nn.Module]] = {
    "tanh": torch.nn.Tanh,
    "relu": torch.nn.ReLU,
    "elu": torch.nn.ELU,
}
WEIGHTS_FILE = "policy.safetensors"
STATS_FILE = "vecnormalize.json"
CONFIG_FILE = "config.yml"
SAFE_FILES = (WEIGHTS_FILE, STATS_FILE, CONFIG_FILE)
PICKLE_FILES = ("model.zip", "vecnormalize.pkl")
SB3_FILES = (*PICKLE_FILES, CONFIG_FILE)


def destination_problem(path: Path) -> str | None:
    """Why ``path`` cannot receive a policy copied there (it is a file, or it already holds a
    policy, whose files a copy would replace but for SB3's), or None."""
    if path.exists() and not path.is_dir():
        return f"{path} is a file, not a directory"
    held = [f for f in (WEIGHTS_FILE, STATS_FILE, *PICKLE_FILES) if (path / f).is_file()]
    if held:
        return f"{path} already holds a policy ({', '.join(held)}); remove it or choose another"
    return None


STATS_FORMAT = "cablegym-vecnormalize/1"
WEIGHTS_FORMAT = "cablegym-policy/1"
PICKLE_RISK = (
    "SB3's model.zip and vecnormalize.pkl are unpickled when loaded (cloudpickle, pickle.load), "
    "and a crafted file runs arbitrary code on this machine as it loads"
)


class UnsafePolicyError(ValueError):
    """A policy directory that holds only SB3's pickled files, refused without --trust-pickle."""


@dataclass
class ObsNormalizer:
    """VecNormalize's statistics, frozen: what a trained policy's observations are scaled by.

    `normalize` computes what ``VecNormalize.normalize_obs`` does (``clip((obs - mean) /
    sqrt(var + epsilon), -clip_obs, clip_obs)`` in float64, then float32), bit for bit; the other
    fields are kept so that a policy exported and loaded again carries its whole statistics.
    """

    obs_mean: np.ndarray
    obs_var: np.ndarray
    obs_count: float
    ret_mean: float
    ret_var: float
    ret_count: float
    clip_obs: float
    clip_reward: float
    epsilon: float
    gamma: float
    norm_obs: bool
    norm_reward: bool

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """The normalised observation, as the policy saw it in training."""
        if not self.norm_obs:
            return np.array(obs, copy=True)
        scaled = (obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(np.float32)

    @classmethod
    def from_vecnormalize(cls, vecnormalize: VecNormalize) -> ObsNormalizer:
        """The statistics of a (loaded or training) VecNormalize with a Box observation."""
        obs_rms, ret_rms = vecnormalize.obs_rms, vecnormalize.ret_rms
        if isinstance(obs_rms, dict):
            raise ValueError("dict observations are not supported")
        return cls(
            obs_mean=np.asarray(obs_rms.mean, dtype=np.float64).copy(),
            obs_var=np.asarray(obs_rms.var, dtype=np.float64).copy(),
            obs_count=float(obs_rms.count),
            ret_mean=float(np.asarray(ret_rms.mean)),
            ret_var=float(np.asarray(ret_rms.var)),
            ret_count=float(ret_rms.count),
            clip_obs=float(vecnormalize.clip_obs),
            clip_reward=float(vecnormalize.clip_reward),
            epsilon=float(vecnormalize.epsilon),
            gamma=float(vecnormalize.gamma),
            norm_obs=bool(vecnormalize.norm_obs),
            norm_reward=bool(vecnormalize.norm_reward),
        )

    def to_json(self) -> dict[str, Any]:
        """A JSON mapping (Python's float repr reads back to the same float64)."""
        return {
            "format": STATS_FORMAT,
            "obs_rms": {
                "mean": [float(v) for v in self.obs_mean],
                "var": [float(v) for v in self.obs_var],
                "count": self.obs_count,
            },
            "ret_rms": {"mean": self.ret_mean, "var": self.ret_var, "count": self.ret_count},
            # An infinite clip (no clipping) is null: JSON has no infinity.
            "clip_obs": None if np.isinf(self.clip_obs) else self.clip_obs,
            "clip_reward": None if np.isinf(self.clip_reward) else self.clip_reward,
            "epsilon": self.epsilon,
            "gamma": self.gamma,
            "norm_obs": self.norm_obs,
            "norm_reward": self.norm_reward,
        }

    @classmethod
    def from_json(cls, data: Any, source: Path | str = STATS_FILE) -> ObsNormalizer:
        """The statistics of `to_json`'s mapping; ValueError names what is wrong: a missing or
        unknown key, a value that is not a finite JSON number (NaN, a string), a negative
        variance or count, a clip or epsilon that is not positive. A clip of null is none
        (infinite)."""
        if not isinstance(data, dict) or data.get("format") != STATS_FORMAT:
            raise ValueError(f"{source}: not a {STATS_FORMAT!r} file (its 'format' key)")
        for where, expected in STATS_KEYS.items():
            mapping = data if where is None else data.get(where)
            if not isinstance(mapping, dict):
                raise ValueError(f"{source}: {where} must be a mapping")
            extra, absent = sorted(set(mapping) - expected), sorted(expected - set(mapping))
            named = where or "the file"
            if extra:
                raise ValueError(f"{source}: {named} has unknown keys {extra}")
            if absent:
                raise ValueError(f"{source}: {named} lacks {absent}")
        obs, ret = data["obs_rms"], data["ret_rms"]
        mean = _finite_numbers(obs["mean"], source, "obs_rms.mean")
        var = _finite_numbers(obs["var"], source, "obs_rms.var")
        if mean.ndim != 1 or mean.shape != var.shape:
            raise ValueError(f"{source}: obs_rms mean and var must be lists of one length")
        flags = {k: data[k] for k in ("norm_obs", "norm_reward")}
        if not all(isinstance(v, bool) for v in flags.values()):
            raise ValueError(f"{source}: norm_obs and norm_reward must be true or false")
        numbers = {
            "obs_count": _finite_number(obs["count"], source, "obs_rms.count"),
            "ret_mean": _finite_number(ret["mean"], source, "ret_rms.mean"),
            "ret_var": _finite_number(ret["var"], source, "ret_rms.var"),
            "ret_count": _finite_number(ret["count"], source, "ret_rms.count"),
            "epsilon": _finite_number(data["epsilon"], source, "epsilon"),
            "gamma": _finite_number(data["gamma"], source, "gamma"),
            # A clip of null is infinite (VecNormalize's clip_obs=inf: no clipping).
            **{
                k: math.inf if data[k] is None else _finite_number(data[k], source, k)
                for k in ("clip_obs", "clip_reward")
            },
        }
        negative = [
            name
            for name, value in (
                ("obs_rms.var", var.min(initial=0.0)),
                ("obs_rms.count", numbers["obs_count"]),
                ("ret_rms.var", numbers["ret_var"]),
                ("ret_rms.count", numbers["ret_count"]),
            )
            if value < 0
        ]
        if negative:
            raise ValueError(f"{source}: {negative[0]} must not be negative")
        for name in ("clip_obs", "clip_reward", "epsilon"):
            if not numbers[name] > 0:
                raise ValueError(f"{source}: {name} must be positive, not {numbers[name]}")
        return cls(obs_mean=mean, obs_var=var, **flags, **numbers)


# The keys of `ObsNormalizer.to_json`'s mapping, by nested mapping (None: the top level).
STATS_KEYS: dict[str | None, set[str]] = {
    None: {
        "format",
        "obs_rms",
        "ret_rms",
        "clip_obs",
        "clip_reward",
        "epsilon",
        "gamma",
        "norm_obs",
        "norm_reward",
    },
    "obs_rms": {"mean", "var", "count"},
    "ret_rms": {"mean", "var", "count"},
}


def _finite_number(value: Any, source: Path | str, name: str) -> float:
    """``value`` as a float, or a ValueError naming ``name`` in ``source``: a JSON number (not
    a bool or a string) that is finite as a float (an integer of 400 digits is not)."""
    number = isinstance(value, int | float) and not isinstance(value, bool)
    try:
        finite = number and math.isfinite(float(value))
    except OverflowError:
        finite = False
    if not finite:
        raise ValueError(f"{source}: {name} must be a finite number, not {value!r}")
    return float(value)


def _finite_numbers(values: Any, source: Path | str, name: str) -> np.ndarray:
    """``values`` (a list of JSON numbers) as a float64 array, or a ValueError naming ``name``."""
    if not isinstance(values, list):
        raise ValueError(f"{source}: {name} must be a list of numbers")
    return np.array([_finite_number(v, source, name) for v in values], dtype=np.float64)


def policy_kwargs_of(config: dict[str, Any]) -> dict[str, Any]:
    """The config's ``hyperparameters.policy_kwargs`` as SB3 takes them (activation classes)."""
    kwargs = dict(config.get("hyperparameters", {}).get("policy_kwargs", {}))
    if "activation_fn" in kwargs:
        name = kwargs["activation_fn"]
        if name not in ACTIVATIONS:
            raise ValueError(f"activation_fn must be one of {', '.join(ACTIVATIONS)}, not {name!r}")
        kwargs["activation_fn"] = ACTIVATIONS[name]
    return kwargs


def algo_of(config: dict[str, Any], source: Path | str = CONFIG_FILE) -> str:
    """The config's ``algo``, checked."""
    algo = str(config.get("algo", "")).lower()
    if algo not in ALGOS:
        raise ValueError(f"{source}: algo must be one of {', '.join(ALGOS)}")
    return algo


def policy_name(config: dict[str, Any]) -> str:
    """The config's ``policy``: ``MlpPolicy`` (``MlpLstmPolicy`` for ``rppo``) when it names
    none."""
    algo = str(config.get("algo", "")).lower()
    return str(config.get("policy", DEFAULT_POLICIES.get(algo, "MlpPolicy")))


def env_spaces(config: dict[str, Any]) -> tuple[spaces.Space, spaces.Space]:
    """The observation and action spaces of the config's training env."""
    env = make_sb3_env(1, **dict(config.get("env", {})))
    try:
        return env.observation_space, env.action_space
    finally:
        env.close()


def build_policy(
    config: dict[str, Any], observation_space: spaces.Space, action_space: spaces.Space
) -> BasePolicy:
    """The (untrained) SB3 policy network that the config's algorithm builds, on the CPU.

    It is built as the algorithm's ``_setup_model`` builds it (its ``policy`` alias, the config's
    policy_kwargs, ``use_sde`` where the algorithm has it), so that the trained model's
    ``state_dict`` fits it exactly.
    """
    algo = algo_of(config)
    cls = ALGOS[algo]
    name = policy_name(config)
    if name not in cls.policy_aliases:
        raise ValueError(f"policy must be one of {', '.join(cls.policy_aliases)}, not {name!r}")
    kwargs = policy_kwargs_of(config)
    if algo in ("ppo", "sac", "rppo"):
        kwargs["use_sde"] = bool(config.get("hyperparameters", {}).get("use_sde", False))
    policy = cls.policy_aliases[name](observation_space, action_space, lambda _: 0.0, **kwargs)
    policy = policy.to("cpu")
    policy.set_training_mode(False)
    return policy


def _write_atomically(path: Path, write: Any) -> None:
    temporary = path.with_name(f".{path.name}.partial")
    write(temporary)
    os.replace(temporary, path)


def save_safe(
    path: Path | str, policy: BasePolicy, normalizer: ObsNormalizer, config: dict[str, Any]
) -> None:
    """Write ``policy``'s weights, ``normalizer`` and ``config`` in the safe format into
    directory ``path`` (each file written whole under a temporary name, then renamed)."""
    from safetensors.torch import save_file

    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().to("cpu").contiguous().clone() for k, v in policy.state_dict().items()}
    metadata = {"format": WEIGHTS_FORMAT, "algo": algo_of(config)}
    _write_atomically(path / WEIGHTS_FILE, lambda p: save_file(tensors, str(p), metadata))
    # Strict JSON (no NaN or Infinity), which any JSON reader takes.
    stats = json.dumps(normalizer.to_json(), indent=1, allow_nan=False) + "\n"
    _write_atomically(path / STATS_FILE, lambda p: p.write_text(stats))
    _write_atomically(path / CONFIG_FILE, lambda p: save_yaml(config, p))


def missing(path: Path, files: tuple[str, ...]) -> list[str]:
    """The ``files`` that directory ``path`` lacks."""
    return [f for f in files if not (path / f).is_file()]


def load_safe(path: Path | str) -> tuple[BasePolicy, ObsNormalizer, dict[str, Any]]:
    """The policy, its statistics and its config from a safe-format directory (no unpickling)."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    path = Path(path)
    absent = missing(path, SAFE_FILES)
    if absent:
        raise FileNotFoundError(f"{path} is not a policy directory: missing {', '.join(absent)}")
    config = load_yaml(path / CONFIG_FILE)
    algo_of(config, path / CONFIG_FILE)
    try:
        stats = json.loads((path / STATS_FILE).read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path / STATS_FILE}: not JSON ({err})") from None
    normalizer = ObsNormalizer.from_json(stats, path / STATS_FILE)
    try:
        weights = load_file(str(path / WEIGHTS_FILE), device="cpu")
    except (SafetensorError, OSError) as err:
        raise ValueError(f"{path / WEIGHTS_FILE}: not a safetensors file ({err})") from None
    for name, tensor in weights.items():
        if tensor.is_floating_point() and not bool(tensor.isfinite().all()):
            raise ValueError(f"{path / WEIGHTS_FILE}: {name} holds non-finite values")
    try:
        observation_space, action_space = env_spaces(config)
    except TypeError as err:  # an unknown or mistyped env option
        raise ValueError(f"{path / CONFIG_FILE}: env: {err}") from None
    if observation_space.shape != normalizer.obs_mean.shape:
        raise ValueError(
            f"{path / STATS_FILE}: statistics of shape {normalizer.obs_mean.shape}, the "
            f"config's env observes {observation_space.shape}"
        )
    try:
        policy = build_policy(config, observation_space, action_space)
    except TypeError as err:  # an unknown or mistyped policy_kwargs entry
        raise ValueError(f"{path / CONFIG_FILE}: {err}") from None
    try:
        policy.load_state_dict(weights, strict=True)
    except RuntimeError as err:
        message = f"{path / WEIGHTS_FILE} does not fit the config's network: {err}"
        raise ValueError(message) from None
    return policy, normalizer, config


def load_sb3(path: Path | str) -> tuple[BaseAlgorithm, VecNormalize, dict[str, Any]]:
    """The SB3 model, its VecNormalize (frozen: ``training`` and ``norm_reward`` off) and its
    config from model.zip, vecnormalize.pkl and config.yml.

    This UNPICKLES both files (see the module's docstring): call it only on a directory one
    trusts.
    """
    path = Path(path)
    absent = missing(path, SB3_FILES)
    if absent:
        raise FileNotFoundError(f"{path} is not a policy directory: missing {', '.join(absent)}")
    config = load_yaml(path / CONFIG_FILE)
    algo = algo_of(config, path / CONFIG_FILE)
    model = ALGOS[algo].load(path / "model.zip", device="cpu")
    env = make_sb3_env(1, **dict(config.get("env", {})))
    vecnormalize = VecNormalize.load(str(path / "vecnormalize.pkl"), env)
    vecnormalize.training = False
    vecnormalize.norm_reward = False
    return model, vecnormalize, config
