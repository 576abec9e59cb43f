"""The robot's model in Rust, for controllers and analysis written in Python: the cable
kinematics and the tension distribution that every base controller uses (MODEL.md §2, §7).

``params`` overrides the KNTU robot's parameters as in `cablegym.simulate`: ``mass`` (kg),
``inertia`` (kg·m²), ``motor_inertia`` (kg·m²), ``drum_radius`` (m), ``viscous_friction``
(N·m·s/rad), ``gravity`` (bool), ``cable_stiffness`` (N), ``cable_damping`` (N·s/m),
``anchors`` and ``attachments`` (4 points (x, y), m: the env's options of the same names).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from cablegym import _core
from cablegym.config import _is_number


def check_real(name: str, value: Any) -> None:
    """A TypeError unless ``value`` is a real number (a bool or a numeric string is not)."""
    if not _is_number(value):
        raise TypeError(f"{name} must be a number, got {type(value).__name__}")


def vec3_arg(name: str, v: npt.ArrayLike) -> np.ndarray:
    """``v`` as the 3 numbers (x, y, φ) of argument ``name``: a TypeError for what is not
    numbers, `InvalidShapeError` for any other count (the core then checks their values)."""
    if v is None or isinstance(v, (str, bytes)):
        raise TypeError(f"{name} must be 3 numbers (x, y, phi), got {type(v).__name__}")
    try:
        a = np.ascontiguousarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be 3 numbers (x, y, phi), got {v!r}") from None
    if a.shape != (3,):
        raise _core.InvalidShapeError(f"{name} must have shape (3,), got {a.shape}")
    return a


def kinematics(pose: npt.ArrayLike, params: dict[str, Any] | None = None) -> dict[str, Any]:
    """The four cable lengths (m, shape (4,)) and the Jacobian J (shape (4, 3), with
    L̇ = J Ẋ) at ``pose`` = (x, y, φ) in m, m, rad. InvalidShapeError for a pose that is not 3
    numbers, InvalidParameterError for one beyond ±10⁶ (or not finite) or a parameter out of
    range."""
    return _core.kinematics(vec3_arg("pose", pose), params)


def distribute_tensions(
    pose: npt.ArrayLike,
    velocity: npt.ArrayLike,
    acceleration: npt.ArrayLike,
    *,
    params: dict[str, Any] | None = None,
    tension_min: float | None = None,
    tension_max: float | None = None,
) -> dict[str, Any]:
    """The motor torques (N·m, (4,), positive winds in) that give the task-space
    ``acceleration`` (m/s², m/s², rad/s²) at ``pose`` and ``velocity`` on the rigid model of
    ``params`` (gravity and the drums' inertia included), with the slackest cable at
    ``tension_min`` (N, default 5): ``{"torque", "tension" (N, (4,)), "feasible"}``, feasible
    False where the tensions had to be clipped to [tension_min, tension_max] (``tension_max``
    N, default the KNTU robot's 60; the wrench is then not delivered exactly). Both bounds are
    judged as the env's options of the same names. Pose,
    velocity and acceleration are each 3 numbers within ±10⁶. The base controllers realise
    their commands this way at 1 kHz; with ``action="torque"`` a controller of one's own may
    too."""
    for name, bound in (("tension_min", tension_min), ("tension_max", tension_max)):
        if bound is not None:
            check_real(name, bound)
    return _core.distribute(
        vec3_arg("pose", pose),
        vec3_arg("velocity", velocity),
        vec3_arg("acceleration", acceleration),
        params,
        tension_min,
        tension_max,
    )
