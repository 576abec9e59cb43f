"""Keyword arguments of the environments: validation, defaults and conversion for the Rust core.

Every environment (`CableRobotEnv`, `CableRobotVectorEnv`, `cablegym.sb3.CableRobotVecEnv`) takes
the keyword arguments of :func:`env_options`; its signature is the single source of their names
and defaults.
"""

from __future__ import annotations

import inspect
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cablegym import _core

Triple = float | Sequence[float]
Pair = float | Sequence[float]


def env_options(
    task: str = "circle",
    *,
    reference: np.ndarray | str | os.PathLike[str] | None = None,
    plant: str = "rigid",
    base: str = "smc",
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
    ``randomize`` applies a preset of `RANDOMIZE_PRESETS` to every option left at its default.
    """
    options = dict(locals())
    if not isinstance(randomize, str):
        raise TypeError(f"randomize must be a str, got {type(randomize).__name__}")
    if randomize not in RANDOMIZE_PRESETS:
        raise _core.UnknownChoiceError(
            f"unknown randomize {randomize!r}: valid choices are {', '.join(RANDOMIZE_PRESETS)}"
        )
    del options["randomize"]
    for key, value in RANDOMIZE_PRESETS[randomize].items():
        if options[key] == OPTION_DEFAULTS[key]:
            options[key] = value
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


def check_option_names(kwargs: dict[str, Any], extra: Sequence[str] = ()) -> None:
    """Raise ValueError naming any keyword that is not an environment option."""
    valid = (*OPTION_NAMES, *extra)
    unknown = sorted(set(kwargs) - set(valid))
    if unknown:
        raise ValueError(
            f"unknown keyword argument(s) {', '.join(unknown)}; valid ones are {', '.join(valid)}"
        )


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
    """A `_core.BatchCore`; a missing seed is drawn from the OS's entropy."""
    if not isinstance(num_envs, int | np.integer) or num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    if not isinstance(num_threads, int | np.integer) or num_threads < 0:
        raise ValueError(
            f"num_threads must be an integer >= 0 (0: one per core), got {num_threads!r}"
        )
    return _core.BatchCore(int(num_envs), draw_seed(seed), options, int(num_threads))


def draw_seed(seed: int | None) -> int:
    """``seed`` checked to be a non-negative int, or a fresh one from the OS's entropy."""
    if seed is None:
        return int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
    if not isinstance(seed, int | np.integer) or not 0 <= seed < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64) or None, got {seed!r}")
    return int(seed)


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
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed list must have length num_envs={n}, got {len(seeds)}")
    return np.array([draw_seed(s) for s in seeds], dtype=np.uint64)
