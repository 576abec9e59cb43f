"""The keys of an `agents.train` YAML config, each declared once, and the check that refuses a
config with a key it does not know or a value it cannot train with, before any work.

A misspelt key (``total_timestep``, ``hyperparameters.learning_rat``) would otherwise be ignored
or fail only once the model is built; `check_train_config` names it, with the closest valid key.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Iterable
from typing import Any

from stable_baselines3.common.vec_env import VecNormalize

import cablegym.config
from agents.policy_format import ACTIVATIONS, ALGOS
from cablegym import _core

# key: what it is (agents/README.md's "Training configs" table is `keys_table()`, kept so by
# tests/test_train_config.py).
TRAIN_CONFIG_KEYS: dict[str, str] = {
    "algo": "ppo, sac, td3 or rppo: the --algo the config is for",
    "policy": "SB3's policy class name (MlpPolicy; MlpLstmPolicy for rppo)",
    "seed": "the run's seed (the command line's --seed replaces it)",
    "total_timesteps": "env steps to train, over all envs (a positive integer)",
    "n_envs": "robots stepped in parallel in the batched env (a positive integer)",
    "torch_threads": "torch's intra-op threads (a positive integer)",
    "init_log_std": "the Gaussian policy's initial log standard deviation (a number)",
    "action_noise_std": "sac and td3: the std of their Gaussian action noise (a number >= 0)",
    "checkpoint_every": "env steps between checkpoints (a positive integer; 0 or null: none)",
    "init_from": "a policy directory to start from (the command line's --init-from sets it)",
    "env": "cablegym options of the training env (CableRobotEnv's arguments)",
    "vecnormalize": "keyword arguments of SB3's VecNormalize",
    "hyperparameters": "keyword arguments of the algorithm's constructor",
}

# The algorithms that take Gaussian action noise (action_noise_std).
OFF_POLICY = ("sac", "td3")

# Constructor arguments train.build_model passes itself.
_SET_BY_TRAIN = {
    "policy",
    "env",
    "seed",
    "device",
    "tensorboard_log",
    "verbose",
    "_init_setup_model",
}


class TrainConfigError(ValueError):
    """An `agents.train` config with an unknown key or a value it cannot train with."""


def _unknown(where: str, names: Iterable[str], valid: Iterable[str]) -> None:
    valid = list(valid)
    for name in names:
        if name not in valid:
            close = difflib.get_close_matches(str(name), valid, n=1)
            hint = f"did you mean {close[0]!r}?" if close else f"valid: {', '.join(valid)}"
            raise TrainConfigError(f"config: unknown key '{where}{name}'; {hint}")


def _positive_int(config: dict[str, Any], key: str, zero_ok: bool = False) -> None:
    value = config.get(key)
    if value is None and key != "n_envs":
        return
    # 2.0e6 is as good a step count as 2000000 (YAML reads both).
    whole = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    ok = whole and not isinstance(value, bool) and value >= (0 if zero_ok else 1)
    if not ok:
        bound = "an integer >= 0" if zero_ok else "a positive integer"
        raise TrainConfigError(f"config: {key} = {value!r}: expected {bound}")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _mapping(config: dict[str, Any], key: str) -> dict[str, Any]:
    value = config.get(key, {})
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise TrainConfigError(f"config: {key} must be a mapping, got {type(value).__name__}")
    return value


def constructor_arguments(cls: type) -> list[str]:
    """The keyword arguments of ``cls``'s constructor, in order."""
    return [
        name
        for name, p in inspect.signature(cls.__init__).parameters.items()
        if name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    ]


def check_train_config(config: dict[str, Any], algo: str) -> None:
    """Raise `TrainConfigError` (a ValueError) naming the first key of ``config`` that
    `agents.train` does not know (at the top level, under ``hyperparameters`` for ``algo``'s
    constructor, under ``vecnormalize`` for VecNormalize's, under ``env`` for the env's
    options) or the first value it cannot train with (counts that are not positive integers; an
    env option out of its range, as the core words it)."""
    if algo not in ALGOS:
        raise TrainConfigError(f"config: algo {algo!r}: expected one of {', '.join(ALGOS)}")
    _unknown("", config, TRAIN_CONFIG_KEYS)
    for key in ("total_timesteps", "n_envs", "torch_threads"):
        _positive_int(config, key)
    _positive_int(config, "checkpoint_every", zero_ok=True)
    std = config.get("init_log_std")
    if std is not None and not _is_number(std):
        raise TrainConfigError(f"config: init_log_std = {std!r}: expected a number")
    if "action_noise_std" in config:
        noise = config["action_noise_std"]
        if algo not in OFF_POLICY:
            raise TrainConfigError(
                f"config: action_noise_std is for {' and '.join(OFF_POLICY)}, not {algo}"
            )
        if not (_is_number(noise) and noise >= 0):
            raise TrainConfigError(f"config: action_noise_std = {noise!r}: expected a number >= 0")
    hyper = _mapping(config, "hyperparameters")
    valid = [a for a in constructor_arguments(ALGOS[algo]) if a not in _SET_BY_TRAIN]
    _unknown("hyperparameters.", hyper, valid)
    kwargs = _mapping(hyper, "policy_kwargs")
    activation = kwargs.get("activation_fn")
    if activation is not None and activation not in ACTIVATIONS:
        raise TrainConfigError(
            f"config: hyperparameters.policy_kwargs.activation_fn = {activation!r}: expected one "
            f"of {', '.join(ACTIVATIONS)}"
        )
    _unknown(
        "vecnormalize.", _mapping(config, "vecnormalize"), constructor_arguments(VecNormalize)[1:]
    )
    env = _mapping(config, "env")
    _unknown("env.", env, [*cablegym.config.OPTION_NAMES, *cablegym.config.OPTION_ALIASES])
    try:
        _core.validate_config(cablegym.config.env_options(**env))
    except TypeError as err:  # a value of the wrong type, in the option's own words
        raise TrainConfigError(f"config: env: {err}") from None
    except ValueError as err:
        raise TrainConfigError(f"config: env: {err}") from None


def keys_table() -> str:
    """The Markdown table of `TRAIN_CONFIG_KEYS` (agents/README.md's)."""
    rows = [f"| `{key}` | {doc} |" for key, doc in TRAIN_CONFIG_KEYS.items()]
    return "\n".join(["| key | what it is |", "|---|---|", *rows]) + "\n"
