"""The keys of an `agents.train` YAML config, each declared once, and the check that refuses a
config with a key it does not know or a value it cannot train with, before any work.

A misspelt key (``total_timestep``, ``hyperparameters.learning_rat``) would otherwise be ignored
or fail only once the model is built; `check_train_config` names it, with the closest valid key.
"""

from __future__ import annotations

import difflib
import inspect
import math
from collections.abc import Callable, Iterable
from typing import Any, NamedTuple

from stable_baselines3.common.vec_env import VecNormalize

import cablegym.config
from agents.common import MAX_SEED
from agents.policy_format import ACTIVATIONS, ALGOS, policy_name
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


def _is_int(value: Any, lo: int) -> bool:
    # 2.0e6 is as good a step count as 2000000 (YAML reads both).
    whole = isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    return whole and not isinstance(value, bool) and value >= lo


def _is_real(value: Any, lo: float = -math.inf, hi: float = math.inf, open_lo: bool = False):
    if not _is_number(value) or not math.isfinite(value):
        return False
    return (value > lo if open_lo else value >= lo) and value <= hi


# A scheduled hyperparameter written "lin_<start>": a linear decay from start to 0.
LINEAR_PREFIX = "lin_"


def linear_start(value: Any) -> float | None:
    """The start of a ``"lin_<start>"`` schedule, a positive finite number; None for anything
    else (`agents.train.schedule` builds the decay from it)."""
    if not (isinstance(value, str) and value.startswith(LINEAR_PREFIX)):
        return None
    try:
        start = float(value[len(LINEAR_PREFIX) :])
    except ValueError:
        return None
    return start if _is_real(start, 0.0, open_lo=True) else None


def _is_schedule(value: Any) -> bool:
    """A number >= 0 (0 freezes the optimiser, as fine-tuning checks do) or ``"lin_<start>"``
    with start positive (`agents.train.schedule`)."""
    return linear_start(value) is not None or _is_real(value, 0.0)


def _is_net_arch(value: Any) -> bool:
    """A list of layer widths, or a mapping of network names (pi, vf, qf) to such lists."""
    if isinstance(value, dict):
        return all(isinstance(k, str) and _is_net_arch(v) for k, v in value.items())
    return isinstance(value, list) and all(_is_int(w, 1) for w in value)


class Rule(NamedTuple):
    """What a config value must be: ``ok`` says whether it is, ``expected`` in words;
    ``integer``: counts (one, or in a list or mapping), which a whole float (64.0) also gives
    and `counts_as_ints` makes ints."""

    ok: Callable[[Any], bool]
    expected: str
    integer: bool = False


_POSITIVE_INT = Rule(lambda v: _is_int(v, 1), "a positive integer", integer=True)
_BOOL = Rule(lambda v: isinstance(v, bool), "true or false")
_UNIT = Rule(lambda v: _is_real(v, 0.0, 1.0), "a number in [0, 1]")
_NON_NEGATIVE = Rule(lambda v: _is_real(v, 0.0), "a number >= 0")
_POSITIVE = Rule(lambda v: _is_real(v, 0.0, open_lo=True), "a number > 0")
# VecNormalize's clips may be infinite: no clipping.
_CLIP = Rule(lambda v: _is_number(v) and v > 0, "a number > 0 (.inf: no clipping)")
_SCHEDULE = Rule(_is_schedule, "a number >= 0 or 'lin_<start>' with start > 0")

# The values of the algorithms' constructor arguments, VecNormalize's and the policies'
# keywords that a config sets most: what each must be (the others SB3 judges itself).
VALUE_RULES: dict[str, dict[str, Rule]] = {
    "hyperparameters": {
        "learning_rate": _SCHEDULE,
        "clip_range": _SCHEDULE,
        "n_steps": _POSITIVE_INT,
        "batch_size": _POSITIVE_INT,
        "n_epochs": _POSITIVE_INT,
        "buffer_size": _POSITIVE_INT,
        "learning_starts": Rule(lambda v: _is_int(v, 0), "an integer >= 0", integer=True),
        "gradient_steps": Rule(
            lambda v: v == -1 or _is_int(v, 1), "a positive integer or -1", integer=True
        ),
        "policy_delay": _POSITIVE_INT,
        "stats_window_size": _POSITIVE_INT,
        "train_freq": Rule(
            lambda v: (
                _is_int(v, 1)
                or (
                    isinstance(v, list)
                    and len(v) == 2
                    and _is_int(v[0], 1)
                    and v[1] in ("step", "episode")
                )
            ),
            "a positive integer or [N, 'step' or 'episode']",
            integer=True,
        ),
        "gamma": _UNIT,
        "gae_lambda": _UNIT,
        "tau": _UNIT,
        "vf_coef": _NON_NEGATIVE,
        "max_grad_norm": _POSITIVE,
        "target_kl": Rule(
            lambda v: v is None or _is_real(v, 0.0, open_lo=True),
            "null or a number > 0",
        ),
        "ent_coef": Rule(
            lambda v: _is_real(v, 0.0) or (isinstance(v, str) and v.startswith("auto")),
            "a number >= 0 (or, for sac, 'auto' or 'auto_<start>')",
        ),
        "normalize_advantage": _BOOL,
        "use_sde": _BOOL,
        "target_policy_noise": _NON_NEGATIVE,
        "target_noise_clip": _NON_NEGATIVE,
    },
    "vecnormalize": {
        "norm_obs": _BOOL,
        "norm_reward": _BOOL,
        "clip_obs": _CLIP,
        "clip_reward": _CLIP,
        "gamma": _UNIT,
        "epsilon": _POSITIVE,
    },
    "hyperparameters.policy_kwargs": {
        "net_arch": Rule(
            _is_net_arch, "a list of layer widths or a mapping of such lists", integer=True
        ),
        "log_std_init": Rule(_is_real, "a finite number"),
        "ortho_init": _BOOL,
        "lstm_hidden_size": _POSITIVE_INT,
        "n_lstm_layers": _POSITIVE_INT,
        "shared_lstm": _BOOL,
        "enable_critic_lstm": _BOOL,
        "n_critics": _POSITIVE_INT,
    },
}


def _check_values(where: str, section: dict[str, Any]) -> None:
    for key, rule in VALUE_RULES[where].items():
        if key in section and not rule.ok(section[key]):
            raise TrainConfigError(
                f"config: {where}.{key} = {section[key]!r}: expected {rule.expected}"
            )


# The top-level counts (`_positive_int`'s), which a whole float also gives.
TOP_LEVEL_COUNTS = ("total_timesteps", "n_envs", "torch_threads", "checkpoint_every", "seed")


def _whole(value: Any) -> Any:
    """A whole float as an int (64.0 -> 64), in lists and mappings too; anything else as is."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, list):
        return [_whole(v) for v in value]
    if isinstance(value, dict):
        return {k: _whole(v) for k, v in value.items()}
    return value


def counts_as_ints(config: dict[str, Any]) -> None:
    """Make every count of a checked ``config`` an int in place (SB3 slices with them: a
    batch_size of 64.0 failed after the run's files were written)."""
    for key in TOP_LEVEL_COUNTS:
        if config.get(key) is not None:
            config[key] = _whole(config[key])
    hyper = config.get("hyperparameters") or {}
    sections = {
        "hyperparameters": hyper,
        "vecnormalize": config.get("vecnormalize") or {},
        "hyperparameters.policy_kwargs": hyper.get("policy_kwargs") or {},
    }
    for where, section in sections.items():
        for key, rule in VALUE_RULES[where].items():
            if rule.integer and key in section:
                section[key] = _whole(section[key])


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
    if not _is_int(value, 0 if zero_ok else 1):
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


def check_seed(seed: Any, where: str = "config: ") -> None:
    """TrainConfigError unless ``seed`` is a run's seed, an integer in [0, `MAX_SEED`].
    ``where`` starts the message."""
    if not (_is_int(seed, 0) and seed <= MAX_SEED):
        raise TrainConfigError(f"{where}seed = {seed!r}: expected an integer in [0, 2**32 - 1]")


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
    if config.get("seed") is not None:
        check_seed(config["seed"])
    std = config.get("init_log_std")
    if std is not None and not _is_real(std):
        raise TrainConfigError(f"config: init_log_std = {std!r}: expected a finite number")
    init_from = config.get("init_from")
    if init_from is not None and not isinstance(init_from, str):
        raise TrainConfigError(
            f"config: init_from = {init_from!r}: expected a policy directory's path or null"
        )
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
    _check_values("hyperparameters", hyper)
    kwargs = _mapping(hyper, "policy_kwargs")
    policy = ALGOS[algo].policy_aliases.get(policy_name(config | {"algo": algo}))
    if policy is not None:  # an unknown policy name is build_policy's to name
        # The first three are the spaces and the learning-rate schedule, which SB3 passes.
        _unknown("hyperparameters.policy_kwargs.", kwargs, constructor_arguments(policy)[3:])
    _check_values("hyperparameters.policy_kwargs", kwargs)
    activation = kwargs.get("activation_fn")
    if activation is not None and activation not in ACTIVATIONS:
        raise TrainConfigError(
            f"config: hyperparameters.policy_kwargs.activation_fn = {activation!r}: expected one "
            f"of {', '.join(ACTIVATIONS)}"
        )
    vecnormalize = _mapping(config, "vecnormalize")
    _unknown("vecnormalize.", vecnormalize, constructor_arguments(VecNormalize)[1:])
    _check_values("vecnormalize", vecnormalize)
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
