"""Independent NumPy reference of the KNTU planar cable robot (MODEL.md §2–§4 and §7).

Written from MODEL.md alone so that the Rust simulator can be checked against it. Every
function is vectorized over a batch of N robots: poses and velocities are (N, 3) arrays
``[x (m), y (m), phi (rad)]`` and ``[xdot (m/s), ydot (m/s), phidot (rad/s)]``; per-cable
quantities are (N, 4) in cable order 1..4 of the MODEL §2 table.

Sign conventions (MODEL §4): ``Ldot = J Xdot``; a motor torque ``u_i > 0`` (N·m) winds
cable i in; a tension ``tau_i > 0`` (N) pulls the platform towards anchor A_i.
"""

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

G = 9.8
"""Gravitational acceleration (m/s²), along −y."""

ANCHORS: FloatArray = np.array([[-1.05, 1.12], [1.05, 1.12], [-1.05, -1.12], [1.05, -1.12]])
"""Frame anchors A_i (m), world frame."""

ATTACHMENTS: FloatArray = np.array([[-0.155, 0.0], [0.155, 0.0], [-0.155, 0.0], [0.155, 0.0]])
"""Platform attachment points B_i (m), platform frame."""

DEFAULT_PARAMS: dict[str, float | bool] = {
    "mass": 2.5,  # kg
    "inertia": 0.05,  # kg·m², platform I_z about P
    "motor_inertia": 2.43e-4,  # kg·m², drum-side I_m
    "drum_radius": 0.035,  # m
    "viscous_friction": 0.0,  # N·m·s/rad, drum-side D
    "gravity": True,
}

Params = Mapping[str, float | bool]

_PLANTS = ("rigid", "paper")


def _params(params: Params | None) -> dict[str, float | bool]:
    merged = dict(DEFAULT_PARAMS)
    if params is not None:
        # A misspelt key would otherwise silently fall back to the default.
        unknown = set(params) - set(DEFAULT_PARAMS)
        if unknown:
            raise KeyError(f"unknown parameter(s): {sorted(unknown)}")
        merged.update(params)
    return merged


def _batch(a: ArrayLike, width: int, name: str) -> FloatArray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape (N, {width}), got {arr.shape}")
    return arr


def _rotated_attachments(phi: FloatArray) -> FloatArray:
    """R(phi) B_i in the world frame (m), shape (N, 4, 2)."""
    c = np.cos(phi)[:, None]
    s = np.sin(phi)[:, None]
    bx = ATTACHMENTS[None, :, 0]
    by = ATTACHMENTS[None, :, 1]
    return np.stack([c * bx - s * by, s * bx + c * by], axis=-1)


def _geometry(X: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Return (R B_i, d_i, L_i, u_i) with shapes (N,4,2), (N,4,2), (N,4), (N,4,2)."""
    rb = _rotated_attachments(X[:, 2])
    d = ANCHORS[None, :, :] - X[:, None, :2] - rb
    length = np.linalg.norm(d, axis=-1)
    return rb, d, length, d / length[..., None]


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """z component of the planar cross product a × b over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def cable_lengths(X: ArrayLike) -> FloatArray:
    """Cable lengths L_i = |A_i − p − R B_i| (m), shape (N, 4), for poses X (N, 3)."""
    return _geometry(_batch(X, 3, "X"))[2]


def jacobian(X: ArrayLike) -> FloatArray:
    """Jacobian J (N, 4, 3) with L̇ = J Ẋ; row i is −[û_iᵀ, (R B_i) × û_i].

    Columns 0–1 are dimensionless (m/m), column 2 is in m/rad.
    """
    rb, _, _, u = _geometry(_batch(X, 3, "X"))
    return -np.concatenate([u, _cross(rb, u)[..., None]], axis=-1)


def jdot_xdot(X: ArrayLike, V: ArrayLike) -> FloatArray:
    """The product J̇(X, Ẋ) Ẋ (m/s²), shape (N, 4).

    From L̈ = d/dt(û·ḋ) = (|ḋ|² − L̇²)/L + û·d̈ with d̈ = −(p̈ + φ̈ E R B) + φ̇² R B
    (E² = −I): the acceleration-free part is the MODEL §4 expression.
    """
    X = _batch(X, 3, "X")
    V = _batch(V, 3, "V")
    rb, _, length, u = _geometry(X)
    phidot = V[:, 2][:, None]
    e_rb = np.stack([-rb[..., 1], rb[..., 0]], axis=-1)  # E R B_i
    d_dot = -(V[:, None, :2] + phidot[..., None] * e_rb)
    l_dot = np.sum(u * d_dot, axis=-1)
    return (np.sum(d_dot * d_dot, axis=-1) - l_dot**2) / length + phidot**2 * np.sum(
        u * rb, axis=-1
    )


def _plant_terms(X: FloatArray, V: FloatArray, plant: str) -> tuple[FloatArray, FloatArray]:
    """J and J̇Ẋ as seen by the chosen plant."""
    if plant == "rigid":
        return jacobian(X), jdot_xdot(X, V)
    if plant == "paper":
        # The seed's small-motion model (eqs. (7)–(8)): J frozen at home, J̇ = 0.
        j0 = jacobian(np.zeros((1, 3)))
        return np.broadcast_to(j0, (X.shape[0], 4, 3)), np.zeros((X.shape[0], 4))
    raise ValueError(f"plant must be one of {_PLANTS}, got {plant!r}")


def _mass_and_gravity(p: Mapping[str, float | bool]) -> tuple[FloatArray, FloatArray]:
    """M = diag(m, m, I_z) (kg, kg, kg·m²) and G = [0, m g, 0] (N)."""
    m = float(p["mass"])
    mass = np.diag([m, m, float(p["inertia"])])
    grav = np.array([0.0, m * G if p["gravity"] else 0.0, 0.0])
    return mass, grav


def _tension(
    J: FloatArray,
    jdx: FloatArray,
    V: FloatArray,
    acc: FloatArray,
    u: FloatArray,
    p: Mapping[str, float | bool],
) -> FloatArray:
    """τ = (I_m (J Ẍ + J̇Ẋ) + D J Ẋ)/r² + u/r (N), the drum locked to the cable."""
    im = float(p["motor_inertia"])
    r = float(p["drum_radius"])
    damp = float(p["viscous_friction"])
    l_ddot = np.einsum("nij,nj->ni", J, acc) + jdx
    l_dot = np.einsum("nij,nj->ni", J, V)
    return (im * l_ddot + damp * l_dot) / r**2 + u / r


def forward_dynamics(
    X: ArrayLike,
    V: ArrayLike,
    u: ArrayLike,
    params: Params | None = None,
    plant: str = "rigid",
) -> tuple[FloatArray, FloatArray]:
    """Platform acceleration Ẍ (N, 3) and cable tensions τ (N, 4) in N.

    Solves (M + (I_m/r²) JᵀJ) Ẍ = −G − Jᵀ[(I_m J̇Ẋ + D J Ẋ)/r² + u/r] for motor torques
    u (N, 4) in N·m (positive winds in). τ may come out negative: the rigid model then no
    longer holds (a slack event), which callers detect from the returned tension.
    """
    X = _batch(X, 3, "X")
    V = _batch(V, 3, "V")
    u = _batch(u, 4, "u")
    p = _params(params)
    J, jdx = _plant_terms(X, V, plant)
    mass, grav = _mass_and_gravity(p)
    im = float(p["motor_inertia"])
    r = float(p["drum_radius"])
    damp = float(p["viscous_friction"])
    jt = np.swapaxes(J, 1, 2)
    m_eff = mass + (im / r**2) * (jt @ J)
    drive = (im * jdx + damp * np.einsum("nij,nj->ni", J, V)) / r**2 + u / r
    rhs = -grav - np.einsum("nij,ni->nj", J, drive)
    acc = np.linalg.solve(m_eff, rhs[..., None])[..., 0]
    return acc, _tension(J, jdx, V, acc, u, p)


def rk4_step(
    X: ArrayLike,
    V: ArrayLike,
    u: ArrayLike,
    dt: float,
    params: Params | None = None,
    plant: str = "rigid",
) -> tuple[FloatArray, FloatArray]:
    """One classic RK4 step of length dt (s) on the state (X, Ẋ) with u (N·m) held."""
    X = _batch(X, 3, "X")
    V = _batch(V, 3, "V")

    def accel(x: FloatArray, v: FloatArray) -> FloatArray:
        return forward_dynamics(x, v, u, params, plant)[0]

    k1x, k1v = V, accel(X, V)
    k2x, k2v = V + 0.5 * dt * k1v, accel(X + 0.5 * dt * k1x, V + 0.5 * dt * k1v)
    k3x, k3v = V + 0.5 * dt * k2v, accel(X + 0.5 * dt * k2x, V + 0.5 * dt * k2v)
    k4x, k4v = V + dt * k3v, accel(X + dt * k3x, V + dt * k3v)
    x_new = X + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    v_new = V + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return x_new, v_new


def simulate(
    torques: ArrayLike,
    dt: float,
    x0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    plant: str = "rigid",
    params: Params | None = None,
    substeps: int = 1,
) -> dict[str, FloatArray]:
    """Simulate ONE robot under torques (T, 4) in N·m, each held for dt (s).

    Each interval is integrated with ``substeps`` equal RK4 steps. Returns ``pose`` and
    ``velocity`` (T+1, 3) including the initial state, and ``tension`` (T, 4) in N where
    tension[k] is evaluated at the start of interval k with torques[k].
    """
    torques = _batch(torques, 4, "torques")
    if substeps < 1:
        raise ValueError("substeps must be >= 1")
    x = np.zeros((1, 3)) if x0 is None else np.asarray(x0, dtype=np.float64).reshape(1, 3)
    v = np.zeros((1, 3)) if v0 is None else np.asarray(v0, dtype=np.float64).reshape(1, 3)
    steps = torques.shape[0]
    pose = np.empty((steps + 1, 3))
    velocity = np.empty((steps + 1, 3))
    tension = np.empty((steps, 4))
    pose[0], velocity[0] = x[0], v[0]
    h = dt / substeps
    for k in range(steps):
        uk = torques[k : k + 1]
        tension[k] = forward_dynamics(x, v, uk, params, plant)[1][0]
        for _ in range(substeps):
            x, v = rk4_step(x, v, uk, h, params, plant)
        pose[k + 1], velocity[k + 1] = x[0], v[0]
    return {"pose": pose, "velocity": velocity, "tension": tension}


def energy(X: ArrayLike, V: ArrayLike, params: Params | None = None) -> FloatArray:
    """Mechanical energy ½ ẊᵀM_eff Ẋ + m g y (J), shape (N,), rigid-plant J(X).

    M_eff = M + (I_m/r²) JᵀJ counts the drums' kinetic energy ½ I_m |q̇|² with q̇ = J Ẋ / r.
    The potential term is dropped when gravity is off.
    """
    X = _batch(X, 3, "X")
    V = _batch(V, 3, "V")
    p = _params(params)
    mass, grav = _mass_and_gravity(p)
    J = jacobian(X)
    l_dot = np.einsum("nij,nj->ni", J, V)
    refl = float(p["motor_inertia"]) / float(p["drum_radius"]) ** 2
    kinetic = 0.5 * np.einsum("ni,ij,nj->n", V, mass, V) + 0.5 * refl * np.sum(l_dot**2, axis=1)
    return kinetic + grav[1] * X[:, 1]


def null_vector(X: ArrayLike) -> FloatArray:
    """Unit null vector n (N, 4) of Jᵀ, signed so that sum(n) > 0.

    Uses the generalized cross product of Jᵀ's three rows: n_i = (−1)^i det(Jᵀ without
    column i). Expanding a 4×4 determinant whose first row repeats a row of Jᵀ shows Jᵀn = 0;
    the closed form avoids an SVD, whose singular-vector sign is arbitrary.
    """
    jt = np.swapaxes(jacobian(X), 1, 2)
    cols = [[c for c in range(4) if c != i] for i in range(4)]
    n = np.stack([(-1.0) ** i * np.linalg.det(jt[:, :, cols[i]]) for i in range(4)], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n * np.where(n.sum(axis=1) < 0.0, -1.0, 1.0)[:, None]


def distribute(
    X: ArrayLike,
    V: ArrayLike,
    acc_cmd: ArrayLike,
    params: Params | None = None,
    tau_min: float = 5.0,
    tau_max: float = 60.0,
) -> dict[str, FloatArray | BoolArray]:
    """Tension distribution of MODEL §7 with model params, rigid-plant J(X).

    The platform needs the wrench W = M Ẍ_cmd + G (N, N, N·m) from −Jᵀτ = W. The
    minimum-norm part τ_p = −(Jᵀ)⁺W = −J (JᵀJ)⁻¹ W is shifted along n by
    λ = maxᵢ (τ_min − τ_p,i)/n_i so that the slackest cable sits exactly at τ_min (N).
    ``feasible`` is λ ≤ minᵢ (τ_max − τ_p,i)/n_i and n > 0 (outside the wrench-closure
    workspace no λ keeps every cable taut). Infeasible rows are returned unsaturated:
    saturation is a controller choice, not part of the model.

    Returns ``u`` (N·m), the motor torques under which the rigid plant yields Ẍ = Ẍ_cmd
    with tensions ``tension`` (N): u = r τ − (I_m (J Ẍ_cmd + J̇Ẋ) + D J Ẋ)/r.
    """
    X = _batch(X, 3, "X")
    V = _batch(V, 3, "V")
    acc_cmd = _batch(acc_cmd, 3, "acc_cmd")
    p = _params(params)
    mass, grav = _mass_and_gravity(p)
    J = jacobian(X)
    jdx = jdot_xdot(X, V)
    jt = np.swapaxes(J, 1, 2)
    wrench = acc_cmd @ mass.T + grav
    tau_p = -np.einsum("nij,nj->ni", J, np.linalg.solve(jt @ J, wrench[..., None])[..., 0])
    n = null_vector(X)
    lam = np.max((tau_min - tau_p) / n, axis=1)
    lam_max = np.min((tau_max - tau_p) / n, axis=1)
    feasible = (lam <= lam_max) & np.all(n > 0.0, axis=1)
    tension = tau_p + lam[:, None] * n
    r = float(p["drum_radius"])
    # _tension is linear in u with slope 1/r, so this inverts it exactly.
    u = r * (tension - _tension(J, jdx, V, acc_cmd, np.zeros_like(tension), p))
    return {"u": u, "tension": tension, "feasible": feasible}
