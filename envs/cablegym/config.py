"""Keyword arguments of the environments: validation, defaults and conversion for the Rust core.

Every environment (`CableRobotEnv`, `CableRobotVectorEnv`, `cablegym.sb3.CableRobotVecEnv`) takes
the keyword arguments of :func:`env_options`, whose signature is built from `OPTION_SPECS`: the
Rust core's declaration of every option (name, kind, default, unit, valid range, doc, whether it
is drawn per episode), exported as ``_core.OPTION_SPECS``.
"""

from __future__ import annotations

import difflib
import inspect
import math
import numbers
import os
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cablegym import _core

Triple = float | Sequence[float]
Pair = float | Sequence[float]
#: Four points (x, y), one per cable: a (4, 2) array or four pairs of numbers.
Points = Sequence[Sequence[float]] | np.ndarray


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


def _is_points(value: Any) -> bool:
    """Rows of numbers (their count and shape are checked by the core)."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "fiu"
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str | bytes)
        and all(_is_numbers(row) and not _is_number(row) for row in value)
    )


# The Python types each annotation of `env_options` allows, as (check, what it expects). The
# values are then converted and range-checked by the Rust core. `reference` is checked by
# `load_reference`.
_TYPE_CHECKS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "str": (lambda v: isinstance(v, str), "a str"),
    "str | None": (lambda v: v is None or isinstance(v, str), "a str or None"),
    "float": (_is_number, "a number"),
    # A whole number; the core refuses a float that is not one.
    "int": (_is_number, "a number"),
    "bool": (lambda v: isinstance(v, bool | np.bool_), "a bool"),
    "Triple": (_is_numbers, "a number or 3 numbers"),
    "Pair": (_is_numbers, "a number or 2 numbers"),
    "Pair | None": (lambda v: v is None or _is_numbers(v), "a number, 2 numbers or None"),
    "Points": (_is_points, "4 points (x, y)"),
}


def unexpected_keyword(owner: str, name: str, valid: Sequence[str]) -> TypeError:
    """Python's own TypeError for a keyword that ``owner`` does not take, with its suggestion."""
    message = f"{owner}() got an unexpected keyword argument {name!r}"
    close = difflib.get_close_matches(name, valid, n=1)
    return TypeError(f"{message}. Did you mean {close[0]!r}?" if close else message)


RANDOMIZE_PRESETS: dict[str, dict[str, Any]] = {
    "none": {},
    # The seed's load uncertainty, |Δm| <= 1 kg about the nominal 2.5 kg.
    "seed": {"mass": (1.5, 3.5)},
    # Every imperfection at once, at magnitudes a real KNTU-sized robot could show.
    "full": {
        "mass": (1.5, 3.5),
        "inertia": (0.04, 0.06),
        "viscous_friction": (0.0, 0.002),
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
    # Where classical control breaks (docs/hard.md): elastic cables, softer and less damped
    # (damping ratio 0.19-0.27 of the drum mode, inside the stable range), more load uncertainty
    # and a larger payload change, 2-5 ms delay, a stronger wrench, and a drum motor's torque and
    # torque-rate limits.
    "hard": {
        "plant": "elastic",
        "mass": (1.5, 4.0),
        "inertia": (0.035, 0.07),
        "viscous_friction": (0.0, 0.004),
        "coulomb_friction": (0.0, 0.04),
        "cable_stiffness": (4e4, 8e4),
        "cable_damping": 40.0,
        "anchor_error": 0.008,
        "measurement_delay": (0.002, 0.005),
        "pose_noise": (0.0003, 0.0003, 0.0008),
        "tension_noise": 1.0,
        "disturbance": "step",
        "disturbance_wrench": (5.0, 5.0, 0.1),
        "disturbance_time": (1.0, 9.0),
        "payload_change": (-1.2, 1.2),
        "payload_time": (1.5, 8.5),
        "torque_limit": 2.5,
        "torque_rate_limit": 250.0,
    },
}

#: Every option's declaration (dicts with name, kind, choices, default, unit, bounds, valid,
#: per_episode, none_default, doc): the Rust core's table (`_core.OPTION_SPECS`), then
#: ``randomize``, which Python applies. `env_options`' signature, `OPTION_DEFAULTS` and the
#: Arguments table of `CableRobotEnv`'s docstring (`arguments_table`) are built from it.
OPTION_SPECS: tuple[dict[str, Any], ...] = (
    *_core.OPTION_SPECS,
    {
        "name": "randomize",
        "kind": "choice",
        "choices": list(RANDOMIZE_PRESETS),
        "default": "none",
        "unit": "",
        "bounds": None,
        "valid": None,
        "per_episode": False,
        "none_default": False,
        "doc": "domain-randomization preset, filling only the options not passed (an explicit "
        'value wins, even the default one): `"none"`, `"seed"` (mass in (1.5, 3.5) kg) or '
        '`"full"` (the imperfections above, less velocity noise, motor limits and start '
        'offsets) or `"hard"` (elastic cables, larger ranges, motor limits); see '
        "`cablegym.config.RANDOMIZE_PRESETS`",
    },
)

#: Deprecated option names and the options they now are; passing one warns.
OPTION_ALIASES: dict[str, str] = dict(_core.OPTION_ALIASES)

_ANNOTATIONS = {
    "choice": "str",
    "number": "float",
    "integer": "int",
    "bool": "bool",
    "triple": "Triple",
    "pair": "Pair",
    "range": "Pair",
    "rows": "np.ndarray | str | os.PathLike[str] | None",
    "points": "Points",
}


def _annotation(spec: dict[str, Any]) -> str:
    annotation = _ANNOTATIONS[spec["kind"]]
    if spec["none_default"] and spec["kind"] != "rows":
        return f"{annotation} | None"
    return annotation


def _signature() -> inspect.Signature:
    first, rest = inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY
    return inspect.Signature(
        [
            inspect.Parameter(
                s["name"],
                first if i == 0 else rest,
                default=s["default"],
                annotation=_annotation(s),
            )
            for i, s in enumerate(OPTION_SPECS)
        ],
        return_annotation="dict[str, Any]",
    )


_SIGNATURE = _signature()


def _check_type(name: str, annotation: Any, value: Any, none_ok: bool = False) -> None:
    """TypeError unless ``value`` has the type of ``annotation`` (or, with ``none_ok``, is
    None)."""
    check = _TYPE_CHECKS.get(f"{annotation} | None" if none_ok else str(annotation))
    if check is not None and not check[0](value):
        raise TypeError(f"option {name} must be {check[1]}, got {type(value).__name__}")


def own_options(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` as the env's own: arrays, lists, tuples and dicts copied, and a ``reference``
    CSV read once, so that what the caller changes later (an ``anchors`` array, the file) does
    not change the episodes the env starts, its pickles or its copies. Other values are kept as
    given, for validation to name what is wrong with them."""
    out = {name: _own_copy(value) for name, value in kwargs.items()}
    if isinstance(out.get("reference"), str | os.PathLike):
        out["reference"] = load_reference(out["reference"])
    return out


def _own_copy(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.copy()
    if type(value) in (list, tuple):  # a subclass (a named tuple) is kept as given
        return type(value)(_own_copy(v) for v in value)
    if isinstance(value, dict):
        return {k: _own_copy(v) for k, v in value.items()}
    return value


def resolve_aliases(kwargs: dict[str, Any], stacklevel: int = 2) -> dict[str, Any]:
    """``kwargs`` with each deprecated name replaced by its option, with a DeprecationWarning
    each. TypeError where both a deprecated name and its option are passed (which of the two
    values was meant cannot be known); a deprecated name of None sets nothing, so it may come
    with its option."""
    out = {k: v for k, v in kwargs.items() if k not in OPTION_ALIASES}
    for old, new in OPTION_ALIASES.items():
        if old in kwargs:
            value = kwargs[old]
            _check_type(old, _SIGNATURE.parameters[new].annotation, value, none_ok=True)
            if value is not None and new in kwargs:
                raise TypeError(
                    f"got both option {new} and its deprecated name {old}: pass only {new}"
                )
            warnings.warn(
                f"option {old} is deprecated: pass {new} (a number, or (lo, hi) drawn per episode)",
                DeprecationWarning,
                stacklevel=stacklevel + 1,
            )
            if value is not None:
                out[new] = value
    return out


def env_options(*args: Any, **kwargs: Any) -> dict[str, Any]:
    """The Rust core's configuration dict for these options (see `CableRobotEnv` for each).

    Binds the arguments as Python would (TypeError for an unknown keyword, in Python's words),
    checks the passed values' types (TypeError), lets the ``randomize`` preset (one of
    `RANDOMIZE_PRESETS`) fill only the options the caller did not pass, and loads ``reference``
    (rows ``[t, x, y, phi]``, an array or a CSV path with header ``t,x,y,phi``, required by and
    only allowed with ``task="custom"``). The values' ranges are the core's to check. A
    deprecated name of `OPTION_ALIASES` sets its option, with a DeprecationWarning.
    ``base=None`` stays None: the core then picks ``"none"`` for ``action="torque"`` and
    ``"smc"`` for the other actions. The signature is `OPTION_SPECS`'.
    """
    for name in kwargs:
        if name not in _SIGNATURE.parameters and name not in OPTION_ALIASES:
            raise unexpected_keyword("env_options", name, list(_SIGNATURE.parameters))
    bound = _SIGNATURE.bind(*args, **resolve_aliases(kwargs, stacklevel=2))
    passed = set(bound.arguments)
    for name, value in bound.arguments.items():
        _check_type(name, _SIGNATURE.parameters[name].annotation, value)
    randomize = bound.arguments.get("randomize", "none")
    if randomize not in RANDOMIZE_PRESETS:
        raise _core.UnknownChoiceError(
            f"unknown randomize {randomize!r}: valid choices are {', '.join(RANDOMIZE_PRESETS)}"
        )
    for key, value in RANDOMIZE_PRESETS[randomize].items():
        if key not in passed:
            bound.arguments[key] = value
    bound.apply_defaults()
    options = dict(bound.arguments)
    del options["randomize"]
    reference = options["reference"]
    options["reference"] = None if reference is None else load_reference(reference)
    return options


env_options.__signature__ = _SIGNATURE  # type: ignore[attr-defined]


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
        if name not in valid and name not in OPTION_ALIASES:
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
        try:
            rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        except ValueError as err:  # numpy's words name the row and column, not the file
            raise ValueError(f"reference CSV {path}: {err}") from None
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
    """Actions as a C-contiguous float32 array of ``shape``, finite as float32: TypeError for
    anything but numbers (a str, None, bools, objects), ValueError for the wrong shape or a
    non-finite entry."""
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
        raise TypeError(f"action must be a float array of shape {shape}, got dtype {arr.dtype}")
    if arr.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {arr.shape}")
    # Checked after the cast: a float64 beyond float32's range (1e40) is finite until then,
    # and would reach the core as inf. The overflow is this check's to report, not numpy's.
    with np.errstate(over="ignore"):
        cast = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.all(np.isfinite(cast)):
        raise ValueError("action contains NaN or inf; every entry must be finite in [-1, 1]")
    return cast


def new_core(num_envs: int, seed: int | None, num_threads: int, options: dict[str, Any]) -> Any:
    """A `_core.BatchCore`; a missing seed is drawn from the OS's entropy. TypeError for a
    count that is not an integer, ValueError for one out of range."""
    _check_integer("num_envs", num_envs)
    _check_integer("num_threads", num_threads)
    if num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    if num_envs >= 2**63:  # past any index; the core refuses what memory cannot hold
        raise _core.InvalidParameterError(f"invalid num_envs = {num_envs}: expected fewer robots")
    if not 0 <= num_threads <= _core.MAX_THREADS:
        raise _core.InvalidParameterError(
            f"invalid num_threads = {num_threads}: expected an integer in "
            f"[0, {_core.MAX_THREADS}] (0: one per core)"
        )
    return _core.BatchCore(int(num_envs), draw_seed(seed), options, int(num_threads))


def draw_seed(seed: int | None) -> int:
    """``seed`` checked to be a non-negative int, or a fresh one from the OS's entropy."""
    if seed is None:
        return int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
    _check_integer("seed", seed, "an integer in [0, 2**64) or None")
    if not 0 <= seed < 2**64:
        raise _core.InvalidParameterError(
            f"seed must be an integer in [0, 2**64) or None, got {seed!r}"
        )
    return int(seed)


def _check_integer(name: str, value: Any, expected: str = "an integer") -> None:
    if not isinstance(value, int | np.integer) or isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be {expected}, got {type(value).__name__} {value!r}")


def seed_array(seed: int | Sequence[int | None] | None, n: int) -> np.ndarray | None:
    """Per-robot seeds for the core: s + i for an int s, a list as given, None to continue. A
    None entry of a list is a placeholder 0: the caller resets that robot without a seed
    (`unseeded`), so that its stream continues."""
    if seed is None:
        return None
    if isinstance(seed, int | np.integer):
        # `seed` itself, not int(seed): True is an int but no seed.
        base = draw_seed(seed)
        if base + n - 1 >= 2**64:
            raise _core.InvalidParameterError(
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
    return np.array([0 if s is None else draw_seed(s) for s in seeds], dtype=np.uint64)


def unseeded(seed: int | Sequence[int | None] | None, n: int) -> np.ndarray | None:
    """Where a list of per-robot seeds holds None (those robots' streams continue), as a bool
    mask of shape (n,); None where there is no such entry (an int, None, or a list of ints)."""
    if seed is None or isinstance(seed, int | np.integer | str | bytes):
        return None
    entries = np.array([s is None for s in seed], dtype=bool)
    return entries if entries.any() else None


#: The keys ``CableRobotEnv.reset(options=...)`` takes: options drawn or fixed per episode that
#: leave the spaces, the clock and the reward as they are, and ``init_pose`` (the absolute
#: starting pose, instead of home plus the ``init_pose_noise`` offset). Each holds for that
#: episode only. The deprecated names of `OPTION_ALIASES` are taken too.
RESET_OPTIONS: tuple[str, ...] = (
    "mass",
    "inertia",
    "viscous_friction",
    "coulomb_friction",
    "cable_stiffness",
    "anchor_error",
    "measurement_delay",
    "init_pose",
    "init_pose_noise",
    "pose_noise",
    "velocity_noise",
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


def check_reset_options(options: Any) -> dict[str, Any]:
    """``options`` of ``CableRobotEnv.reset`` as a dict (None: empty); TypeError for another
    type, ValueError for a key that is not one of `RESET_OPTIONS`."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise TypeError(f"reset options must be a dict or None, got {type(options).__name__}")
    for key in options:
        if key not in RESET_OPTIONS and OPTION_ALIASES.get(key) not in RESET_OPTIONS:
            raise ValueError(
                f"reset options: unknown key {key!r}; valid keys are {', '.join(RESET_OPTIONS)} "
                "(each an environment option, for that episode only)"
            )
    return dict(options)


def pose_rows(name: str, value: Any, n: int) -> np.ndarray:
    """An (n, 3) float64 array of poses (one pose, shape (3,) or (1, 3), is every robot's, as a
    number is every sub-env's mass); TypeError if not numbers, InvalidShapeError for another
    count (the core checks the values)."""
    try:
        rows = np.array(value, dtype=np.float64, ndmin=2)
    except (TypeError, ValueError):
        raise TypeError(f"option {name} must be poses [x, y, phi] of numbers") from None
    if rows.shape == (1, 3):
        return np.repeat(rows, n, axis=0)
    if rows.shape != (n, 3):
        want = "(3,), one pose" if n == 1 else f"(3,), every sub-env's, or ({n}, 3), one each"
        raise _core.InvalidShapeError(
            f"{name} must have shape {want} (x, y, phi), got {np.shape(value)}"
        )
    return rows


def episode_options(env_kwargs: dict[str, Any], options: dict[str, Any]) -> dict[str, Any] | None:
    """The core configuration of an episode whose ``reset(options=...)`` overrides some of
    ``env_kwargs`` (checked by `check_reset_options`, without ``init_pose``); None when it
    overrides nothing. ``env_kwargs`` are the env's own, without deprecated names."""
    if not options:
        return None
    return env_options(**{**env_kwargs, **resolve_aliases(options, stacklevel=3)})
