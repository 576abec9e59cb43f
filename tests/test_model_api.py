"""`cablegym.kinematics` and `cablegym.distribute_tensions`: the Rust model's kinematics and
tension distribution, checked against finite differences and against the plant itself."""

import numpy as np
import pytest

import cablegym

POSES = [np.zeros(3), np.array([0.1, -0.05, 0.2]), np.array([-0.2, 0.15, -0.3])]


@pytest.mark.parametrize("pose", POSES)
def test_the_jacobian_is_the_derivative_of_the_cable_lengths(pose):
    jacobian = cablegym.kinematics(pose)["jacobian"]
    h = 1e-6
    for k in range(3):
        step = np.eye(3)[k] * h
        up = cablegym.kinematics(pose + step)["lengths"]
        down = cablegym.kinematics(pose - step)["lengths"]
        np.testing.assert_allclose(jacobian[:, k], (up - down) / (2 * h), atol=1e-8)


def test_at_home_the_four_cables_are_equal_and_hold_the_weight_above_the_floor():
    home = cablegym.kinematics(np.zeros(3))
    np.testing.assert_allclose(home["lengths"], 1.43367535, atol=1e-8)
    held = cablegym.distribute_tensions(np.zeros(3), np.zeros(3), np.zeros(3))
    tension = held["tension"]
    assert held["feasible"] and tension.min() == pytest.approx(5.0)
    # −Jᵀτ = M Ẍ + G: at rest the cables carry the weight m g = 24.5 N and nothing else.
    np.testing.assert_allclose(-home["jacobian"].T @ tension, [0.0, 2.5 * 9.8, 0.0], atol=1e-9)
    flat = cablegym.distribute_tensions(
        np.zeros(3), np.zeros(3), np.zeros(3), params={"gravity": False}, tension_min=7.0
    )
    np.testing.assert_allclose(flat["tension"], 7.0)


@pytest.mark.parametrize("pose", POSES)
def test_the_distributed_torques_give_the_commanded_acceleration_on_the_plant(pose):
    """Applied to the rigid plant of the same parameters for 0.1 ms, the torques accelerate it
    as commanded (the drums' inertia and the velocity terms included)."""
    velocity = np.array([0.2, -0.1, 0.3])
    command = np.array([1.5, -2.0, 4.0])
    torque = cablegym.distribute_tensions(pose, velocity, command)["torque"]
    dt = 1e-4
    run = cablegym.simulate(torque[None, :], dt=dt, x0=pose, v0=velocity, substeps=1)
    acceleration = (run["velocity"][1] - velocity) / dt
    np.testing.assert_allclose(acceleration, command, rtol=2e-3, atol=2e-3)


def test_bad_poses_and_parameters_name_themselves():
    with pytest.raises(cablegym.InvalidShapeError, match="pose must have shape"):
        cablegym.kinematics([0.0, 0.0])
    with pytest.raises(cablegym.InvalidParameterError, match="pose"):
        cablegym.kinematics([np.nan, 0.0, 0.0])
    with pytest.raises(cablegym.InvalidParameterError, match=r"velocity = .*\[-1e6, 1e6\]"):
        cablegym.distribute_tensions(np.zeros(3), [1e300, 0.0, 0.0], np.zeros(3))
    with pytest.raises(
        cablegym.InvalidParameterError, match=r"tension_min = 80: .*below tension_max = 60 N"
    ):
        cablegym.distribute_tensions(np.zeros(3), np.zeros(3), np.zeros(3), tension_min=80.0)
    with pytest.raises(cablegym.UnknownChoiceError, match="unknown params key"):
        cablegym.kinematics(np.zeros(3), params={"mas": 2.0})
    # A batch of poses or none at all is named as the argument it is, not as numpy's conversion
    # would put it ("'ndarray' object cannot be cast as 'ndarray'").
    with pytest.raises(
        cablegym.InvalidShapeError, match=r"pose must have shape \(3,\), got \(1, 3\)"
    ):
        cablegym.kinematics([[0.0, 0.0, 0.0]])
    with pytest.raises(TypeError, match="acceleration must be 3 numbers .*got NoneType"):
        cablegym.distribute_tensions(np.zeros(3), np.zeros(3), None)


def test_tension_max_caps_the_distributed_tensions_and_says_the_wrench_was_not_met():
    # 5 m/s² up at home plans the upper cables at 28.7 N under the KNTU robot's 60 N.
    free = cablegym.distribute_tensions(np.zeros(3), np.zeros(3), [0.0, 5.0, 0.0])
    capped = cablegym.distribute_tensions(
        np.zeros(3), np.zeros(3), [0.0, 5.0, 0.0], tension_max=20.0
    )
    assert free["feasible"] and free["tension"].max() > 25.0
    assert not capped["feasible"] and capped["tension"].max() == pytest.approx(20.0)
    with pytest.raises(
        cablegym.InvalidParameterError,
        match="tension_max = 3: expected a ceiling above tension_min = 5 N",
    ):
        cablegym.distribute_tensions(np.zeros(3), np.zeros(3), np.zeros(3), tension_max=3.0)
    with pytest.raises(
        cablegym.InvalidParameterError, match="tension_min = 8: .*below tension_max = 6 N"
    ):
        cablegym.distribute_tensions(
            np.zeros(3), np.zeros(3), np.zeros(3), tension_min=8.0, tension_max=6.0
        )


@pytest.mark.parametrize(
    ("bounds", "message"),
    [
        ({"tension_min": 1e-300}, r"tension_min = 1e-300: expected a number in \[0\.001, 1e6\)"),
        ({"tension_max": 1e-4}, r"tension_max = 0\.0001: expected a number in \(0\.001, 1e6\]"),
    ],
)
def test_distribute_tensions_judges_its_bounds_as_the_envs_options_of_the_same_names(
    bounds, message
):
    """A floor below rounding error planned cables pushing (-9e-16 N): the env refuses it."""
    with pytest.raises(cablegym.InvalidParameterError, match=message):
        cablegym.distribute_tensions(np.zeros(3), np.zeros(3), np.zeros(3), **bounds)
    with pytest.raises(cablegym.InvalidParameterError, match=message):
        cablegym.CableRobotEnv(**bounds)
