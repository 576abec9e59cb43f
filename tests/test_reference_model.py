"""Self-checks of the NumPy reference model against MODEL.md and the seed's printed numbers."""

import itertools

import numpy as np
import pytest

from reference_model import (
    DEFAULT_PARAMS,
    G,
    cable_lengths,
    distribute,
    energy,
    forward_dynamics,
    jacobian,
    jdot_xdot,
    null_vector,
    simulate,
)

HOME = np.zeros((1, 3))


def random_states(seed: int, n: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Poses with |x|, |y|, |phi| <= 0.3 and velocities of order 1 m/s, 1 rad/s."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-0.3, 0.3, size=(n, 3))
    V = rng.uniform(-1.0, 1.0, size=(n, 3))
    return X, V


def pose_grid() -> np.ndarray:
    axis = np.linspace(-0.3, 0.3, 7)
    return np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)


def test_home_jacobian_reproduces_seed_eq3() -> None:
    # Seed eq. (3) is 143.4·J with the phi column in cm (1736/143.4 = 12.11 cm moment arm),
    # row 4's third entry corrected to +1736 (MODEL §6.1).
    seed = np.array(
        [
            [89.5, -112.0, 1736.0],
            [-89.5, -112.0, -1736.0],
            [89.5, 112.0, -1736.0],
            [-89.5, 112.0, 1736.0],
        ]
    )
    scaled = jacobian(HOME)[0] * 143.4 * np.array([1.0, 1.0, 100.0])
    # Half a unit in the last printed digit: 89.5 has one decimal, 112 and 1736 none.
    half_ulp = np.array([0.05, 0.5, 0.5])
    assert np.all(np.abs(scaled - seed) <= half_ulp)


def test_home_cable_lengths() -> None:
    np.testing.assert_allclose(cable_lengths(HOME)[0], np.full(4, 1.434), atol=5e-4)


def test_reflected_inertia_at_home_matches_model_section3() -> None:
    # ½ vᵀM_eff v for unit velocities along each axis exposes diag(M_eff) (no gravity at y=0).
    extra = 2.0 * energy(HOME.repeat(3, axis=0), np.eye(3)) - np.array([2.5, 2.5, 0.05])
    np.testing.assert_allclose(extra, [0.309, 0.484, 0.01163], atol=5e-4)


def test_jacobian_matches_finite_differences() -> None:
    X, _ = random_states(1)
    h = 1e-6
    J = jacobian(X)
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        fd = (cable_lengths(X + step) - cable_lengths(X - step)) / (2.0 * h)
        np.testing.assert_allclose(J[:, :, k], fd, atol=1e-8)


def test_jdot_xdot_matches_finite_differences() -> None:
    X, V = random_states(2)
    h = 1e-6

    def jv(shift: float) -> np.ndarray:
        return np.einsum("nij,nj->ni", jacobian(X + shift * V), V)

    fd = (jv(h) - jv(-h)) / (2.0 * h)
    np.testing.assert_allclose(jdot_xdot(X, V), fd, atol=1e-7)


def test_null_vector_spans_null_space_and_is_positive() -> None:
    X = pose_grid()
    n = null_vector(X)
    np.testing.assert_allclose(np.einsum("nij,ni->nj", jacobian(X), n), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-12)
    assert np.all(n > 0.0)
    np.testing.assert_allclose(null_vector(HOME)[0], np.full(4, 0.5), atol=1e-12)


@pytest.mark.parametrize(
    ("gravity", "x0", "v0"),
    [
        # Horizontal table: the platform coasts and spins inside the workspace.
        (False, [0.1, -0.05, 0.1], [0.15, -0.1, 0.5]),
        # Vertical plane: thrown up, it falls through the frame; checks the m g y term's sign.
        (True, [0.1, 0.2, 0.1], [0.5, 3.0, 2.0]),
    ],
)
def test_energy_is_conserved_without_torque(
    gravity: bool, x0: list[float], v0: list[float]
) -> None:
    params = {"gravity": gravity, "viscous_friction": 0.0}
    traj = simulate(np.zeros((2000, 4)), 1e-3, x0, v0, params=params)
    e = energy(traj["pose"], traj["velocity"], params)
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-6
    # The run must actually exchange energy between platform, drums and gravity.
    assert np.ptp(traj["pose"][:, 2]) > 0.5


def test_rk4_is_fourth_order() -> None:
    x0 = np.array([[0.05, -0.1, 0.1]])
    v0 = np.array([[0.4, 0.3, -1.0]])
    hold = distribute(x0, np.zeros((1, 3)), np.zeros((1, 3)))["u"]
    torques = np.tile(hold + np.array([0.05, -0.03, 0.02, -0.04]), (10, 1))
    ref = simulate(torques, 0.05, x0, v0, substeps=512)

    def error(substeps: int) -> float:
        traj = simulate(torques, 0.05, x0, v0, substeps=substeps)
        return float(
            max(
                np.abs(traj["pose"][-1] - ref["pose"][-1]).max(),
                np.abs(traj["velocity"][-1] - ref["velocity"][-1]).max(),
            )
        )

    errors = [error(s) for s in (4, 8, 16)]
    for coarse, fine in itertools.pairwise(errors):
        assert 14.0 <= coarse / fine <= 18.0


def test_simulate_records_tension_at_interval_start() -> None:
    rng = np.random.default_rng(3)
    torques = rng.uniform(0.2, 0.8, size=(20, 4))
    traj = simulate(torques, 0.01, [0.1, 0.0, 0.05], [0.2, -0.1, 0.3], substeps=3)
    assert traj["pose"].shape == (21, 3)
    assert traj["velocity"].shape == (21, 3)
    assert traj["tension"].shape == (20, 4)
    np.testing.assert_array_equal(traj["pose"][0], [0.1, 0.0, 0.05])
    _, tension = forward_dynamics(traj["pose"][:-1], traj["velocity"][:-1], torques)
    np.testing.assert_allclose(traj["tension"], tension, rtol=1e-12)


def test_free_fall_matches_corrected_seed_eq20() -> None:
    # MODEL §6.2: a_y = −m g/(m + 0.484) from rest at home with no torque.
    acc, _ = forward_dynamics(HOME, HOME, np.zeros((1, 4)))
    m = DEFAULT_PARAMS["mass"]
    np.testing.assert_allclose(acc[0], [0.0, -m * G / (m + 0.484), 0.0], atol=5e-3)
    assert acc[0, 1] == pytest.approx(-8.21, abs=5e-3)


def test_paper_plant_ignores_pose_and_velocity() -> None:
    # With J frozen at J(0), J̇ = 0 and D = 0, the acceleration depends on u only.
    X, V = random_states(4, n=8)
    u = np.random.default_rng(5).uniform(-1.0, 1.0, size=(8, 4))
    acc_paper, _ = forward_dynamics(X, V, u, plant="paper")
    acc_home, _ = forward_dynamics(np.zeros_like(X), np.zeros_like(V), u)
    np.testing.assert_allclose(acc_paper, acc_home, rtol=1e-12, atol=1e-12)
    acc_rigid, _ = forward_dynamics(X, V, u)
    assert np.max(np.abs(acc_rigid - acc_paper)) > 1e-2


def test_home_hold_tensions_match_erratum5() -> None:
    out = distribute(HOME, HOME, HOME)
    tension = out["tension"][0]
    n = null_vector(HOME)[0]
    minimum_norm = tension - (tension @ n) * n
    np.testing.assert_allclose(minimum_norm, [7.84, 7.84, -7.84, -7.84], atol=5e-3)
    np.testing.assert_allclose(tension[2:], 5.0, atol=1e-12)
    assert out["feasible"][0]


@pytest.mark.parametrize(
    "params",
    [
        None,
        {"mass": 3.5, "inertia": 0.07, "viscous_friction": 0.01},
        {"gravity": False},
    ],
)
def test_distribute_is_consistent_with_forward_dynamics(params: dict | None) -> None:
    X, V = random_states(6)
    acc_cmd = np.random.default_rng(7).uniform(-2.0, 2.0, size=(X.shape[0], 3))
    out = distribute(X, V, acc_cmd, params, tau_min=5.0, tau_max=60.0)
    np.testing.assert_allclose(out["tension"].min(axis=1), 5.0, atol=1e-10)
    acc, tension = forward_dynamics(X, V, out["u"], params)
    np.testing.assert_allclose(acc, acc_cmd, atol=1e-9)
    np.testing.assert_allclose(tension, out["tension"], atol=1e-9)


def test_distribute_flags_infeasible_commands() -> None:
    X, V = random_states(8)
    acc_cmd = np.random.default_rng(9).uniform(-40.0, 40.0, size=(X.shape[0], 3))
    out = distribute(X, V, acc_cmd, tau_max=60.0)
    within = out["tension"].max(axis=1) <= 60.0
    np.testing.assert_array_equal(out["feasible"], within)
    assert within.any() and not within.all()


def test_hold_still_on_pose_grid() -> None:
    X = pose_grid()
    rest = np.zeros_like(X)
    out = distribute(X, rest, rest)
    acc, tension = forward_dynamics(X, rest, out["u"])
    np.testing.assert_allclose(acc, 0.0, atol=1e-10)
    assert np.all(tension >= 5.0 - 1e-9)
    # Rotated against the nearer upper anchor at the box corners one cable needs ~61 N, so
    # holding is within the 60 N limit only for |phi| <= 0.2 rad.
    central = np.abs(X[:, 2]) <= 0.2 + 1e-9
    assert np.all(out["feasible"][central])
    assert not np.all(out["feasible"])
