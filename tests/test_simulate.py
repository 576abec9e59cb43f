"""cablegym.simulate (Rust) against the independent NumPy model in tests/reference_model.py."""

import math

import numpy as np
import pytest

import cablegym
import reference_model
from cablegym import InvalidParameterError, InvalidShapeError, UnknownChoiceError

PARAMS = [
    None,
    {"mass": 3.3},
    {"inertia": 0.08},
    {"motor_inertia": 5e-4},
    {"drum_radius": 0.04},
    {"viscous_friction": 0.02},
    {"gravity": False},
    {"mass": 1.7, "inertia": 0.03, "drum_radius": 0.03, "viscous_friction": 0.01},
]


def random_torques(rng: np.random.Generator, steps: int) -> np.ndarray:
    """(steps, 4) torques, N·m: the holding torques at home plus up to ±0.3 N·m of noise."""
    hold = reference_model.distribute(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)))["u"]
    return hold + rng.uniform(-0.3, 0.3, size=(steps, 4))


@pytest.mark.parametrize("plant", ["rigid", "paper"])
@pytest.mark.parametrize("params", PARAMS, ids=lambda p: "default" if p is None else "-".join(p))
def test_simulate_agrees_with_the_numpy_reference(plant, params):
    rng = np.random.default_rng(0)
    torques = random_torques(rng, 80)
    x0, v0 = rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.1, 0.1, 3)
    dt, substeps = 0.002, 4
    options = {"plant": plant, "params": params, "substeps": substeps}
    got = cablegym.simulate(torques, dt=dt, x0=x0, v0=v0, **options)
    expected = reference_model.simulate(torques, dt, x0, v0, **options)
    assert not got["diverged"]
    assert got["pose"].shape == got["velocity"].shape == (81, 3)
    assert got["tension"].shape == (80, 4)
    assert np.ptp(expected["pose"][:, :2], axis=0).max() > 1e-3  # the robot really moved
    for key in ("pose", "velocity", "tension"):
        np.testing.assert_allclose(got[key], expected[key], rtol=1e-9, atol=1e-12, err_msg=key)


def test_params_overrides_change_the_trajectory():
    # Guards the test above against overrides that are silently ignored by both sides.
    torques = random_torques(np.random.default_rng(0), 40)
    default = cablegym.simulate(torques, dt=0.002)["pose"]
    for params in PARAMS[1:]:
        assert not np.allclose(cablegym.simulate(torques, dt=0.002, params=params)["pose"], default)


@pytest.mark.parametrize("dt", [0.0005, 0.001, 0.0013, 0.01])
def test_default_substeps_are_rk4_steps_of_at_most_half_a_millisecond(dt):
    torques = random_torques(np.random.default_rng(1), 30)
    substeps = math.ceil(dt / 0.0005 - 1e-9)
    default = cablegym.simulate(torques, dt=dt)
    explicit = cablegym.simulate(torques, dt=dt, substeps=substeps)
    np.testing.assert_array_equal(default["pose"], explicit["pose"])
    expected = reference_model.simulate(torques, dt, substeps=substeps)["pose"]
    np.testing.assert_allclose(default["pose"], expected, rtol=1e-9, atol=1e-12)


def test_diverging_run_stops_at_its_last_finite_state():
    torques = np.tile([1e10, -1e10, 1e10, -1e10], (20, 1))
    out = cablegym.simulate(torques, dt=0.001)
    assert out["diverged"]
    rows = out["pose"].shape[0]
    assert rows < 21
    assert out["velocity"].shape == (rows, 3) and out["tension"].shape == (rows - 1, 4)
    for key in ("pose", "velocity", "tension"):
        assert np.all(np.isfinite(out[key])), key


@pytest.mark.parametrize("shape", [(10, 3), (10, 5), (4,), (2, 4, 1)])
def test_torques_of_the_wrong_shape_are_refused(shape):
    with pytest.raises(ValueError, match=r"\(T, 4\)"):
        cablegym.simulate(np.zeros(shape), dt=0.001)


def test_unknown_params_key_is_refused_with_the_valid_keys():
    with pytest.raises(ValueError, match="masss") as excinfo:
        cablegym.simulate(np.zeros((5, 4)), dt=0.001, params={"masss": 2.0})
    assert all(key in str(excinfo.value) for key in reference_model.DEFAULT_PARAMS)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"params": {"mass": -2.0}}, InvalidParameterError),
        ({"params": {"drum_radius": 0.0}}, InvalidParameterError),
        ({"plant": "elastic_rope"}, UnknownChoiceError),
        ({"x0": np.zeros(2)}, InvalidShapeError),
        ({"dt": -0.001}, InvalidParameterError),
        ({"substeps": 0}, InvalidParameterError),
    ],
)
def test_bad_simulate_arguments_raise_their_error_class(kwargs, error):
    with pytest.raises(error):
        cablegym.simulate(np.zeros((5, 4)), **{"dt": 0.001, **kwargs})


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": "0.001"}, "dt must be a number, got str"),
        ({"dt": True}, "dt must be a number, got bool"),
        ({"x0": "home"}, r"x0 must be 3 numbers \(x, y, phi\), got str"),
        ({"params": {"mass": "3"}}, r'params\["mass"\] must be a number, got str'),
        ({"params": {"inertia": True}}, r'params\["inertia"\] must be a number, got bool'),
        ({"params": {"gravity": 0}}, r'params\["gravity"\] must be a bool, got int'),
    ],
)
def test_simulate_arguments_of_the_wrong_type_are_a_type_error_naming_them(kwargs, message):
    # A numeric string or a bool is not a number here, and the error names the argument (not
    # pyo3's "must be real number, not str").
    with pytest.raises(TypeError, match=message):
        cablegym.simulate(np.zeros((5, 4)), **{"dt": 0.001, **kwargs})
    with pytest.raises(TypeError, match="mass must be a number, got bool"):
        cablegym.run_experiment("circle", mass=True)


def test_run_experiment_refuses_a_run_shorter_than_one_control_tick():
    """Half a tick ran none and reported infinite extreme tensions."""
    with pytest.raises(
        cablegym.InvalidParameterError, match=r"episode_time = 0\.0001: .*\[0\.001, 3600\]"
    ):
        cablegym.run_experiment("step_x", episode_time=1e-4)
    one_tick = cablegym.run_experiment("step_x", episode_time=1e-3)["metrics"]
    assert 0 < one_tick["min_tension_n"] <= one_tick["max_tension_n"] < 60
