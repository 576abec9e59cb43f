"""A zero residual turns the environment into the seed's experiments (cablegym.run_experiment)."""

import numpy as np
import pytest

import cablegym

DURATION = {"step_x": 5.0, "step_phi": 5.0, "circle": 10.0}  # the experiments' default lengths


def run_zero_residual(task: str, base: str, mass: float, plant: str = "rigid"):
    """The env driven by zero residuals to truncation: (last info, summed infeasible ticks, poses
    after every step)."""
    env = cablegym.CableRobotEnv(
        task=task, base=base, mass=mass, plant=plant, episode_time=DURATION[task]
    )
    env.reset(seed=0)
    infeasible, poses = 0, []
    zero = np.zeros(3, dtype=np.float32)
    while True:
        _, _, terminated, truncated, info = env.step(zero)
        infeasible += info["infeasible_ticks"]
        poses.append(env.core.state(0)[0])
        if terminated or truncated:
            break
    assert truncated and not terminated
    return info, infeasible, np.array(poses)


def assert_metrics_equal(got: dict, expected: dict) -> None:
    assert got.keys() == expected.keys()
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-9, abs=1e-9), name


@pytest.mark.parametrize("mass", [1.5, 2.5, 3.5])
@pytest.mark.parametrize("task", ["step_x", "step_phi", "circle"])
def test_zero_residual_reproduces_the_smc_experiment(task, mass):
    info, infeasible, _ = run_zero_residual(task, "smc", mass)
    expected = cablegym.run_experiment(task, "smc", mass)
    assert info["mass"] == mass
    assert_metrics_equal(info["episode_metrics"], expected["metrics"])
    assert infeasible == expected["infeasible_ticks"]


@pytest.mark.parametrize("base", ["pid", "smc_sign"])
def test_zero_residual_reproduces_the_other_controllers_experiments(base):
    info, infeasible, _ = run_zero_residual("step_x", base, 3.5)
    expected = cablegym.run_experiment("step_x", base, 3.5)
    assert_metrics_equal(info["episode_metrics"], expected["metrics"])
    assert infeasible == expected["infeasible_ticks"]


def test_zero_residual_reproduces_the_paper_plant_experiment():
    info, _, _ = run_zero_residual("circle", "smc", 1.5, plant="paper")
    expected = cablegym.run_experiment("circle", "smc", 1.5, plant="paper")
    assert_metrics_equal(info["episode_metrics"], expected["metrics"])


def test_zero_residual_follows_the_experiments_trajectory():
    _, _, poses = run_zero_residual("circle", "smc", 3.5)
    trace = cablegym.run_experiment("circle", "smc", 3.5, trace=True)
    # trace["pose"][k] is the pose at the start of 1 ms tick k; an agent step is 10 ticks.
    ticks = 10 * np.arange(1, len(poses))
    np.testing.assert_allclose(poses[:-1], trace["pose"][ticks], rtol=0, atol=1e-12)


def test_episode_metrics_differ_between_controllers():
    # Guards the comparisons above against metrics that do not depend on the run.
    smc = run_zero_residual("step_x", "smc", 3.5)[0]["episode_metrics"]
    pid = run_zero_residual("step_x", "pid", 3.5)[0]["episode_metrics"]
    assert smc["rmse_pos_mm"] != pid["rmse_pos_mm"]
