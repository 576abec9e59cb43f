"""Open-loop simulation (for model validation) and the seed's closed-loop experiments."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from cablegym import _core
from cablegym.model import check_real, vec3_arg


def simulate(
    torques: np.ndarray,
    *,
    dt: float,
    x0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    plant: str = "rigid",
    params: dict[str, Any] | None = None,
    substeps: int | None = None,
) -> dict[str, np.ndarray]:
    """Apply motor torques open loop and return the trajectory.

    Args:
        torques: (T, 4) motor torques, N·m (positive winds the cable in), each held for ``dt``.
        dt: interval, s.
        x0, v0: initial pose [x, y, φ] (m, m, rad) and velocity; default home at rest.
        plant: ``"rigid"`` (exact kinematics), ``"paper"`` (the seed's constant Jacobian) or
            ``"elastic"`` (spring–damper cables; each starts stretched to carry ``u_i(0)/r``).
        params: overrides of ``mass`` (kg), ``inertia`` (kg·m²), ``motor_inertia`` (kg·m²),
            ``drum_radius`` (m), ``viscous_friction`` (N·m·s/rad), ``gravity`` (bool),
            ``cable_stiffness`` (EA, N), ``cable_damping`` (N·s/m), ``anchors`` and
            ``attachments`` (4 points (x, y), m; the env's options of the same names).
        substeps: RK4 steps per interval, at most 10⁶ (default: steps of at most 0.5 ms, and for
            the elastic plant at most 0.3/ω of its stiffest mode; a step over 0.5/ω, where RK4's
            numerical damping stops being negligible, is an error).

    Returns:
        ``{"pose": (T+1, 3), "velocity": (T+1, 3), "tension": (T, 4), "diverged": bool}``;
        ``tension[k]`` is at the start of interval k. A diverging run (a state component
        non-finite or beyond 10⁶) stops at its last state within that bound (fewer rows) with
        ``diverged`` True.
    """
    u = np.asarray(torques, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] != 4:
        raise ValueError(f"torques must have shape (T, 4), got {u.shape}")
    check_real("dt", dt)
    vec = [None if v is None else vec3_arg(name, v) for name, v in (("x0", x0), ("v0", v0))]
    return _core.simulate(
        np.ascontiguousarray(u), float(dt), vec[0], vec[1], plant, params, substeps
    )


class _Default(str):
    """A default that is its value and yet tells itself from the same value passed."""


# run_experiment's base when none is passed: "smc", but not the caller's "smc".
_DEFAULT_BASE = _Default("smc")


def run_experiment(
    task: str,
    base: str = _DEFAULT_BASE,
    mass: float = 2.5,
    *,
    plant: str = "rigid",
    episode_time: float | None = None,
    trace: bool = False,
    integral_gain: float | tuple[float, float, float] | None = None,
    **deprecated: Any,
) -> dict[str, Any]:
    """Run one of the seed's experiments (``"step_x"``, ``"step_phi"``, ``"circle"``) in Rust.

    The arguments are the env's options of the same names: ``base`` is the controller,
    ``"smc"`` (boundary layer), ``"smc_sign"`` (the seed's), ``"pid"`` or ``"smc_integral"``
    (boundary layer with integral action; ``integral_gain`` sets its Λ_I, 1/s², one number or
    one per axis x, y, φ, each in [0, 1e4], default the env's 40); it assumes 2.5 kg whatever
    the true ``mass`` (kg). ``episode_time`` (s, in [0.001, 3600]: at least one 1 ms control
    tick) defaults to the experiment's length. Returns
    ``{"metrics": {...}, "infeasible_ticks", "diverged"}`` and, with ``trace``, the time series
    ``time``, ``pose``, ``reference``, ``tension`` and ``torque`` (one row per 1 ms control
    tick). The old keywords ``controller`` (``base``) and ``duration`` (``episode_time``) still
    work, with a DeprecationWarning; beside the new name they are a TypeError.
    """
    for old, value in deprecated.items():
        if old not in _RUN_EXPERIMENT_ALIASES:
            raise TypeError(f"run_experiment() got an unexpected keyword argument {old!r}")
        new = _RUN_EXPERIMENT_ALIASES[old]
        # Both names given: which value was meant cannot be known.
        given = base is not _DEFAULT_BASE if new == "base" else episode_time is not None
        if given:
            raise TypeError(
                f"run_experiment() got both {new} and its deprecated name {old}: pass only {new}"
            )
        warnings.warn(
            f"run_experiment's {old} is deprecated: pass {new}", DeprecationWarning, stacklevel=2
        )
        if new == "base":
            base = value
        else:
            episode_time = value
    check_real("mass", mass)
    if episode_time is not None:
        check_real("episode_time", episode_time)
    return _core.run_experiment(task, base, mass, plant, episode_time, trace, integral_gain)


_RUN_EXPERIMENT_ALIASES = {"controller": "base", "duration": "episode_time"}
