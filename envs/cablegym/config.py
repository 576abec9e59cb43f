"""Keyword arguments of the environments: validation, defaults and conversion for the Rust core.

Every environment (`CableRobotEnv`, `CableRobotVectorEnv`, `cablegym.sb3.CableRobotVecEnv`) takes
the keyword arguments of :func:`env_options`; its signature is the single source of their names
and defaults.
"""

from __future__ import annotations

import difflib
import functools
import inspect
import math
import numbers
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cablegym import _core

Triple = float | Sequence[float]
Pair = float | Sequence[float]


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _is_numbers(value: Any) -> bool:
    """A number, or a sequence or array of numbers (their count is checked by the core)."""
    if _is_number(value):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "fiu"
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str | bytes)
        and all(_is_number(v) for v in value)
    )


# The Python types each annotation of `env_options` allows, as (check, what it expects). The
# values are then converted and range-checked by the Rust core. `reference` is checked by
# `load_reference`.
_TYPE_CHECKS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "str": (lambda v: isinstance(v, str), "a str"),
    "str | None": (lambda v: v is None or isinstance(v, str), "a str or None"),
    "float": (_is_number, "a number"),
    "bool": (lambda v: isinstance(v, bool | np.bool_), "a bool"),
    "Triple": (_is_numbers, "a number or 3 numbers"),
    "Pair": (_is_numbers, "a number or 2 numbers"),
    "Pair | None": (lambda v: v is None or _is_numbers(v), "a number, 2 numbers or None"),
}

# Options whose explicit value keeps a preset from filling a preset's option: an explicit
# `mass` (a fixed true mass) is not overridden by a preset's `mass_range`.
_PRESET_BLOCKED_BY: dict[str, tuple[str, ...]] = {"mass_range": ("mass", "mass_range")}


def unexpected_keyword(owner: str, name: str, valid: Sequence[str]) -> TypeError:
    """Python's own TypeError for a keyword that ``owner`` does not take, with its suggestion."""
    message = f"{owner}() got an unexpected keyword argument {name!r}"
    close = difflib.get_close_matches(name, valid, n=1)
    return TypeError(f"{message}. Did you mean {close[0]!r}?" if close else message)


def _explicit_beats_preset(declaration: Callable[..., dict[str, Any]]) -> Any:
    """`env_options` around its declaration: binds the arguments as Python would (TypeError for
    an unknown keyword), checks the passed values' types (TypeError), then lets the `randomize`
    preset fill only the options the caller did not pass."""
    signature = inspect.signature(declaration)

    @functools.wraps(declaration)
    def env_options(*args: Any, **kwargs: Any) -> dict[str, Any]:
        for name in kwargs:
            if name not in signature.parameters:
                raise unexpected_keyword("env_options", name, list(signature.parameters))
        bound = signature.bind(*args, **kwargs)
        passed = set(bound.arguments)
        for name, value in bound.arguments.items():
            check = _TYPE_CHECKS.get(str(signature.parameters[name].annotation))
            if check is not None and not check[0](value):
                raise TypeError(f"option {name} must be {check[1]}, got {type(value).__name__}")
        randomize = bound.arguments.get("randomize", "none")
        if randomize not in RANDOMIZE_PRESETS:
            raise _core.UnknownChoiceError(
                f"unknown randomize {randomize!r}: valid choices are {', '.join(RANDOMIZE_PRESETS)}"
            )
        for key, value in RANDOMIZE_PRESETS[randomize].items():
            if passed.isdisjoint(_PRESET_BLOCKED_BY.get(key, (key,))):
                bound.arguments[key] = value
        return declaration(*bound.args, **bound.kwargs)

    return env_options


@_explicit_beats_preset
def env_options(
    task: str = "circle",
    *,
    reference: np.ndarray | str | os.PathLike[str] | None = None,
    plant: str = "rigid",
    base: str | None = None,
    integral_gain: Triple = (40.0, 40.0, 40.0),
    action: str = "residual",
    agent_dt: float = 0.01,
    control_dt: float = 0.001,
    physics_dt: float = 0.0005,
    episode_time: float = 10.0,
    residual_scale: Triple = (5.0, 5.0, 5.0),
    residual_rate: float = 5.0,
    action_filter_time: float = 0.0,
    residual_torque_scale: float = 0.2,
    torque_scale: float = 2.1,
    mass: float = 2.5,
    mass_range: Pair | None = None,
    inertia_range: Pair = (0.05, 0.05),
    friction_range: Pair = (0.0, 0.0),
    init_pose_noise: Triple = (0.0, 0.0, 0.0),
    pose_noise: Triple = (0.0, 0.0, 0.0),
    tension_noise: float = 0.0,
    integral_time: float = 1.0,
    sigma_pos: Pair = (0.001, 0.01),
    sigma_phi: Pair = (0.002, 0.02),
    tension_weight: float = 1.0,
    smooth_weight: float = 0.01,
    chatter_weight: float = 0.0,
    action_weight: float = 0.0,
    slack_weight: float = 0.0,
    tension_min: float = 5.0,
    pretension: float = 0.0,
    tension_feedback_gain: float = 0.0,
    tension_feedback_time: float = 0.5,
    terminate_on_slack: bool = False,
    observe_base_command: bool = False,
    workspace: Triple = (0.6, 0.7, 0.6),
    metrics_window_start: float = 1.0,
    cable_stiffness: Pair = 1e5,
    cable_damping: float = 50.0,
    coulomb_friction: Pair = 0.0,
    anchor_error: float = 0.0,
    measurement_delay: Pair = 0.0,
    torque_limit: float = float("inf"),
    torque_rate_limit: float = float("inf"),
    disturbance: str = "none",
    disturbance_wrench: Triple = (0.0, 0.0, 0.0),
    disturbance_time: Pair = 1.0,
    disturbance_duration: float = 0.1,
    disturbance_frequency: float = 1.0,
    payload_change: Pair = 0.0,
    payload_time: Pair = (2.0, 8.0),
    randomize: str = "none",
) -> dict[str, Any]:
    """The Rust core's configuration dict for these options (see `CableRobotEnv` for each).

    ``mass`` is the true mass when ``mass_range`` is None; otherwise the mass is drawn uniformly
    from ``mass_range`` at every reset. ``reference`` (rows ``[t, x, y, phi]``, an array or a CSV
    path with header ``t,x,y,phi``) is required by, and only allowed with, ``task="custom"``.
    ``randomize`` applies a preset of `RANDOMIZE_PRESETS` to every option the caller did not
    pass (an explicit ``mass`` also keeps the preset's ``mass_range`` out). ``base=None`` is
    ``"none"`` for ``action="torque"`` and ``"smc"`` otherwise. Raises TypeError for an unknown
    keyword or a value of the wrong type.
    """
    options = dict(locals())
    del options["randomize"]
    if base is None:
        options["base"] = "none" if action == "torque" else "smc"
    mass, mass_range = options.pop("mass"), options["mass_range"]
    options["mass_range"] = (mass, mass) if mass_range is None else mass_range
    options["reference"] = None if reference is None else load_reference(reference)
    return options


RANDOMIZE_PRESETS: dict[str, dict[str, Any]] = {
    "none": {},
    # The seed's load uncertainty, |Δm| <= 1 kg about the nominal 2.5 kg.
    "seed": {"mass_range": (1.5, 3.5)},
    # Every imperfection at once, at magnitudes a real KNTU-sized robot could show.
    "full": {
        "mass_range": (1.5, 3.5),
        "inertia_range": (0.04, 0.06),
        "friction_range": (0.0, 0.002),
        "coulomb_friction": (0.0, 0.02),
        "cable_stiffness": (8e4, 1.2e5),
        "anchor_error": 0.005,
        "measurement_delay": (0.0, 0.002),
        "pose_noise": (0.0002, 0.0002, 0.0005),
        "tension_noise": 0.5,
        "disturbance": "step",
        "disturbance_wrench": (2.0, 2.0, 0.05),
        "disturbance_time": (1.0, 9.0),
        "payload_change": (-0.5, 0.5),
        "payload_time": (2.0, 8.0),
    },
}


OPTION_NAMES: tuple[str, ...] = tuple(inspect.signature(env_options).parameters)
OPTION_DEFAULTS: dict[str, Any] = {
    k: p.default for k, p in inspect.signature(env_options).parameters.items()
}


def check_option_names(kwargs: dict[str, Any], owner: str, extra: Sequence[str] = ()) -> None:
    """Raise Python's own TypeError (``owner() got an unexpected keyword argument 'x'``) for the
    first keyword that is not an environment option: clients such as torchrl's ``GymEnv`` rely on
    it to learn which options an environment lacks."""
    valid = (*OPTION_NAMES, *extra)
    for name in kwargs:
        if name not in valid:
            raise unexpected_keyword(owner, name, valid)


def load_reference(reference: np.ndarray | str | os.PathLike[str]) -> np.ndarray:
    """Rows ``[t, x, y, phi]`` (s, m, m, rad) as a float64 (K, 4) array, from an array or CSV."""
    if isinstance(reference, str | os.PathLike):
        path = Path(reference)
        if not path.is_file():
            raise ValueError(f"reference: no CSV file at {path}")
        with path.open() as f:
            header = [h.strip() for h in f.readline().split(",")]
        if header != ["t", "x", "y", "phi"]:
            raise ValueError(f"reference CSV {path} must start with the header t,x,y,phi")
        rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    else:
        try:
            rows = np.asarray(reference, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise ValueError(f"reference must be rows [t, x, y, phi] of numbers: {err}") from None
    if rows.ndim != 2 or rows.shape[1] != 4 or rows.shape[0] == 0:
        raise ValueError(
            f"reference must have shape (K, 4) with rows [t, x, y, phi], got {rows.shape}"
        )
    return np.ascontiguousarray(rows, dtype=np.float64)


def validate_action(actions: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Actions as a C-contiguous float32 array of ``shape``, finite; ValueError otherwise."""
    if (
        type(actions) is np.ndarray
        and actions.dtype == np.float32
        and actions.shape == shape
        and actions.flags.c_contiguous
    ):
        # The common case, checked without temporaries (this is on every step's path).
        if not all(map(math.isfinite, actions.ravel().tolist())):
            raise ValueError("action contains NaN or inf; every entry must be finite in [-1, 1]")
        return actions
    arr = np.asarray(actions)
    if arr.dtype.kind not in "fiu":
        raise ValueError(f"action must be a float array of shape {shape}, got dtype {arr.dtype}")
    if arr.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("action contains NaN or inf; every entry must be finite in [-1, 1]")
    return np.ascontiguousarray(arr, dtype=np.float32)


def new_core(num_envs: int, seed: int | None, num_threads: int, options: dict[str, Any]) -> Any:
    """A `_core.BatchCore`; a missing seed is drawn from the OS's entropy. TypeError for a
    count that is not an integer, ValueError for one out of range."""
    _check_integer("num_envs", num_envs)
    _check_integer("num_threads", num_threads)
    if num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    if num_threads < 0:
        raise ValueError(
            f"num_threads must be an integer >= 0 (0: one per core), got {num_threads!r}"
        )
    return _core.BatchCore(int(num_envs), draw_seed(seed), options, int(num_threads))


def draw_seed(seed: int | None) -> int:
    """``seed`` checked to be a non-negative int, or a fresh one from the OS's entropy."""
    if seed is None:
        return int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
    _check_integer("seed", seed, "an integer in [0, 2**64) or None")
    if not 0 <= seed < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64) or None, got {seed!r}")
    return int(seed)


def _check_integer(name: str, value: Any, expected: str = "an integer") -> None:
    if not isinstance(value, int | np.integer) or isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be {expected}, got {type(value).__name__} {value!r}")


def seed_array(seed: int | Sequence[int | None] | None, n: int) -> np.ndarray | None:
    """Per-robot seeds for the core: s + i for an int s, a list as given, None to continue."""
    if seed is None:
        return None
    if isinstance(seed, int | np.integer):
        base = draw_seed(int(seed))
        if base + n - 1 >= 2**64:
            raise ValueError(
                f"seed + num_envs - 1 must be < 2**64 (sub-env i gets seed + i), got {seed}"
            )
        return np.arange(n, dtype=np.uint64) + np.uint64(base)
    if isinstance(seed, str | bytes) or not isinstance(seed, Sequence | np.ndarray):
        raise TypeError(
            f"seed must be an integer, a list of num_envs={n} integers or None, "
            f"got {type(seed).__name__} {seed!r}"
        )
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed list must have length num_envs={n}, got {len(seeds)}")
    return np.array([draw_seed(s) for s in seeds], dtype=np.uint64)


#: The keys ``CableRobotEnv.reset(options=...)`` takes: options drawn or fixed per episode that
#: leave the spaces, the clock and the reward as they are. Each holds for that episode only.
RESET_OPTIONS: tuple[str, ...] = (
    "mass",
    "mass_range",
    "inertia_range",
    "friction_range",
    "coulomb_friction",
    "cable_stiffness",
    "anchor_error",
    "measurement_delay",
    "init_pose_noise",
    "pose_noise",
    "tension_noise",
    "disturbance",
    "disturbance_wrench",
    "disturbance_time",
    "disturbance_duration",
    "disturbance_frequency",
    "payload_change",
    "payload_time",
    "task",
    "reference",
)


def episode_options(env_kwargs: dict[str, Any], options: Any) -> dict[str, Any] | None:
    """The core configuration of an episode whose ``reset(options=...)`` overrides some of
    ``env_kwargs`` (None when it overrides nothing). An explicit ``mass`` replaces the env's
    ``mass_range``. Raises ValueError for a key that is not one of `RESET_OPTIONS`."""
    if options is None:
        return None
    if not isinstance(options, dict):
        raise TypeError(f"reset options must be a dict or None, got {type(options).__name__}")
    for key in options:
        if key not in RESET_OPTIONS:
            raise ValueError(
                f"reset options: unknown key {key!r}; valid keys are {', '.join(RESET_OPTIONS)} "
                "(each an environment option, for that episode only)"
            )
    if not options:
        return None
    kwargs = {**env_kwargs, **options}
    if "mass" in options and "mass_range" not in options:
        kwargs["mass_range"] = None
    return env_options(**kwargs)
