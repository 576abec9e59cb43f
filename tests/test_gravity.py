"""The env's ``gravity`` option: the horizontal-table variant of MODEL.md §1, for the plant and
the base controller's model alike."""

import numpy as np
import pytest

import cablegym

HOME = np.array([[0.0, 0.0, 0.0, 0.0], [30.0, 0.0, 0.0, 0.0]])


def holding_home(gravity: bool, plant: str = "rigid") -> dict:
    """The last info of the SMC holding the home pose for 1.5 s."""
    env = cablegym.CableRobotEnv(
        task="custom", reference=HOME, gravity=gravity, plant=plant, episode_time=2.0
    )
    env.reset(seed=0)
    for _ in range(150):
        *_, info = env.step(np.zeros(3, np.float32))
    return info


@pytest.mark.parametrize("plant", ["rigid", "elastic"])
def test_without_gravity_the_four_cables_hold_the_home_pose_at_the_tension_floor(plant):
    """At home the cables are symmetric and, without weight, no wrench is needed: the
    distribution sets every cable to its floor (5 N). With gravity the two upper cables carry
    the weight."""
    flat = holding_home(False, plant)
    np.testing.assert_allclose(flat["tension"], 5.0, atol=1e-3 if plant == "elastic" else 1e-9)
    vertical = holding_home(True, plant)
    upper, lower = vertical["tension"][:2], vertical["tension"][2:]
    assert upper.min() > lower.max() + 10.0
    # The upper cables' vertical components carry m g = 24.5 N.
    assert 20.0 < upper.mean() < 22.0


@pytest.mark.parametrize(
    ("gravity", "drop"), [(True, 0.5 * 9.8 * 2.5 / (2.5 + 0.484) * 0.2**2), (False, 0.0)]
)
def test_with_zero_motor_torques_the_platform_falls_only_under_gravity(gravity, drop):
    """0.2 s of zero torques from rest: free fall of m g against the platform's mass and the
    drums' reflected inertia (MODEL.md §3, 0.484 kg in y at home), or no motion at all."""
    env = cablegym.CableRobotEnv(action="torque", gravity=gravity, episode_time=1.0)
    env.reset(seed=0)
    for _ in range(20):
        obs, *_ = env.step(np.zeros(4, np.float32))
    pose = obs[9:12] * 0.5  # the observation's measured pose, scaled by 1/0.5
    np.testing.assert_allclose(pose, [0.0, -drop, 0.0], atol=2e-3 * drop + 1e-12)


def test_the_smc_tracks_the_circle_on_the_horizontal_table():
    """The controllers model the plant's gravity: without it they track as well as with it."""
    errors = {}
    for gravity in (True, False):
        env = cablegym.CableRobotEnv(task="circle", gravity=gravity, mass=3.0)
        env.reset(seed=0)
        done = False
        while not done:
            *_, terminated, truncated, info = env.step(np.zeros(3, np.float32))
            done = terminated or truncated
        errors[gravity] = env.episode_metrics()["rmse_pos_mm"]
    assert errors[False] < 1.0
    # Without gravity the 0.5 kg model error no longer shows as a weight the SMC must reject.
    assert errors[False] < errors[True]
