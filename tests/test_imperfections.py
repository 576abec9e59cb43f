"""Every imperfection of the realistic plant visibly acts, and is off by default."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import cablegym
from cablegym.config import RANDOMIZE_PRESETS, env_options


def run(steps: int = 300, seed: int = 3, **kwargs: Any) -> dict[str, np.ndarray]:
    """Zero-residual SMC for ``steps`` agent steps; the per-step observations and infos."""
    env = cablegym.CableRobotEnv(**kwargs)
    obs, info = env.reset(seed=seed)
    record: dict[str, list[np.ndarray]] = {
        "obs": [],
        "tension": [],
        "torque": [],
        "error": [],
        "mass": [],
    }
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        record["obs"].append(obs)
        record["tension"].append(info["tension"])
        record["torque"].append(info["torque"])
        record["error"].append(info["tracking_error"])
        record["mass"].append(np.array(info["mass"]))
        assert not terminated
        if truncated:
            break
    return {k: np.array(v) for k, v in record.items()}


def pos_error_mm(r: dict[str, np.ndarray]) -> np.ndarray:
    return 1e3 * np.linalg.norm(r["error"][:, :2], axis=1)


def test_defaults_have_no_imperfection():
    # The seed's experiments: the env with defaults equals the Rust experiment exactly.
    metrics = run(steps=1000, task="circle")
    want = cablegym.run_experiment("circle")["metrics"]
    env_rmse = np.sqrt(np.mean(pos_error_mm(metrics)[100:] ** 2))
    assert abs(env_rmse - want["rmse_pos_mm"]) < 0.05 * want["rmse_pos_mm"]


def test_pose_noise_reaches_the_observation_and_the_controller():
    clean, noisy = run(task="step_x"), run(task="step_x", pose_noise=(0.001, 0.001, 0.002))
    # Observation block 9–11 is the measured pose / 0.5: its noise is σ / 0.5.
    jitter = np.std(np.diff(noisy["obs"][100:, 9] - clean["obs"][100:, 9])) / np.sqrt(2)
    assert 0.5 * 0.002 < jitter < 2 * 0.002
    # The controller sees it too: its torques jitter where the clean ones are smooth.
    assert (
        np.abs(np.diff(noisy["torque"], axis=0)).mean()
        > 10 * np.abs(np.diff(clean["torque"], axis=0)).mean()
    )


def test_velocity_noise_reaches_the_observation_and_the_controller():
    # Observation block 12–14 is the measured velocity / (0.5, 0.5, 1): at the reset, before
    # any control, the noisy and the clean envs differ by exactly one draw of the noise.
    sigma = (0.002, 0.002, 0.004)
    clean = cablegym.CableRobotVectorEnv(400, task="step_x")
    noisy = cablegym.CableRobotVectorEnv(400, task="step_x", velocity_noise=sigma)
    difference = (noisy.reset(seed=5)[0] - clean.reset(seed=5)[0])[:, 12:15] * [0.5, 0.5, 1.0]
    clean.close()
    noisy.close()
    np.testing.assert_allclose(difference.std(axis=0), sigma, rtol=0.15)
    assert np.abs(difference.mean(axis=0)).max() < 0.3 * min(sigma)
    # The controller sees it too: its torques jitter where the clean ones are smooth.
    clean_run, noisy_run = run(task="step_x"), run(task="step_x", velocity_noise=sigma)
    assert (
        np.abs(np.diff(noisy_run["torque"], axis=0)).mean()
        > 10 * np.abs(np.diff(clean_run["torque"], axis=0)).mean()
    )


def test_the_error_integral_observes_the_measured_error_not_the_true_one():
    # Regression: the integral block once integrated the true error, handing the policy a
    # noise-free signal under pose_noise that no sensor provides.
    integral_time = 0.5
    r = run(task="circle", pose_noise=(0.002, 0.002, 0.004), integral_time=integral_time)
    decay = np.exp(-0.01 / integral_time)
    gain = integral_time * (1 - decay)
    measured_error = r["obs"][:, 0:3] * 0.01
    z = r["obs"][:, 6:9] * 0.01
    from_measured = z[:-1] * decay + measured_error[1:] * gain
    from_true = z[:-1] * decay + r["error"][1:] * gain
    np.testing.assert_allclose(z[1:], from_measured, rtol=1e-4, atol=1e-8)
    assert np.abs(z[1:] - from_true).max() > 100 * np.abs(z[1:] - from_measured).max()


def test_tension_noise_reaches_only_the_observation():
    clean, noisy = run(task="circle"), run(task="circle", tension_noise=1.0)
    measured = noisy["obs"][:, 21:25] * 30 + 30
    assert 0.7 < np.std(measured - noisy["tension"]) < 1.3
    np.testing.assert_allclose(noisy["tension"], clean["tension"])  # the physics is untouched


def test_measurement_delay_lags_the_observed_pose():
    fresh, late = run(task="circle"), run(task="circle", measurement_delay=0.02)
    # On the circle the delayed pose trails the true one by 20 ms of motion (~25 mm/s · 0.02 s).
    lag = np.abs(late["obs"][200:, 9:11] - fresh["obs"][200:, 9:11]).max() * 0.5
    assert lag > 1e-3
    assert pos_error_mm(late)[200:].mean() > pos_error_mm(fresh)[200:].mean()


def test_measurement_delay_leaves_the_observed_tensions_current():
    # The delay is the pose sensor's; the tensions the observation reports are those of this
    # step, as `measurement_delay`'s doc says (a policy may read them for undelayed evidence).
    late = run(task="circle", measurement_delay=0.02)
    observed = late["obs"][:, 21:25] * 30 + 30
    np.testing.assert_allclose(observed, late["tension"], rtol=1e-6, atol=1e-4)
    a_step_late = np.abs(observed[2:] - late["tension"][:-2]).max()
    assert a_step_late > 100 * np.abs(observed - late["tension"]).max()


@pytest.mark.parametrize("kind", ["step", "impulse", "sinusoid"])
def test_each_disturbance_profile_pushes_the_platform(kind: str):
    calm = run(task="step_x", steps=300)
    pushed = run(
        task="step_x",
        steps=300,
        disturbance=kind,
        disturbance_wrench=(3.0, 0.0, 0.0),
        disturbance_time=1.5,
        disturbance_duration=0.2,
        disturbance_frequency=2.0,
    )
    before = slice(100, 150)  # 1.0–1.5 s: nothing yet
    np.testing.assert_allclose(pushed["error"][before], calm["error"][before], atol=1e-12)
    deviation = np.abs(pushed["error"][:, 0] - calm["error"][:, 0])
    assert deviation[150:].max() > 1e-4, kind
    if kind == "impulse":
        # It ends after 0.2 s and the SMC recovers.
        assert deviation[-20:].max() < 0.2 * deviation[150:].max()


def test_coulomb_friction_costs_tracking():
    smooth, sticky = run(task="circle"), run(task="circle", coulomb_friction=0.05)
    assert pos_error_mm(sticky)[150:].mean() > 1.2 * pos_error_mm(smooth)[150:].mean()


def test_viscous_friction_costs_tracking():
    free, damped = run(task="circle"), run(task="circle", viscous_friction=0.01)
    assert pos_error_mm(damped)[150:].mean() > 1.2 * pos_error_mm(free)[150:].mean()


def test_anchor_errors_move_the_platform_off_the_reference():
    exact, shifted = run(task="step_x"), run(task="step_x", anchor_error=0.01)
    # The controller measures the true pose, so it corrects the model error: a small but clear
    # steady offset remains where the exact geometry has none.
    assert pos_error_mm(shifted)[-50:].mean() > 5 * pos_error_mm(exact)[-50:].mean()


def test_torque_limit_caps_every_motor_torque():
    free = run(task="step_x", steps=100)
    capped = run(task="step_x", steps=100, torque_limit=0.8)
    # The 20 cm step asks for about 0.87 N·m; holding still needs 0.72 N·m.
    assert np.abs(free["torque"]).max() > 0.8
    assert np.abs(capped["torque"]).max() <= 0.8 + 1e-12


def test_torque_rate_limit_bounds_the_seed_smc_chattering():
    env = cablegym.CableRobotEnv(
        task="circle", base="smc_sign", episode_time=2.0, torque_rate_limit=2.0
    )
    env.reset(seed=0)
    for _ in range(200):
        *_, info = env.step(np.zeros(3, np.float32))
    # chattering is Σ_i |Δu_i| per 1 ms tick: at most 4 cables × 2 N·m/s × 1 ms.
    assert info["episode_metrics"]["chattering"] <= 4 * 2.0 * 1e-3 + 1e-12
    unlimited = cablegym.run_experiment("circle", "smc_sign", episode_time=2.0)["metrics"][
        "chattering"
    ]
    assert unlimited > 10 * 4 * 2.0 * 1e-3


def test_torque_rate_limit_takes_the_first_ticks_command_as_the_motors_starting_torque():
    # As the option's doc says: the episode's first tick sets the torque (there is no earlier
    # one to limit against); from the second on it moves at most torque_rate_limit·control_dt.
    env = cablegym.CableRobotEnv(base="none", action="torque", torque_rate_limit=1.0)
    env.reset(seed=0)
    *_, info = env.step(np.ones(4, np.float32))
    np.testing.assert_allclose(info["torque"], 2.1)  # torque_scale, reached at the first tick
    *_, info = env.step(-np.ones(4, np.float32))
    np.testing.assert_allclose(info["torque"], 2.1 - 10 * 1.0 * 1e-3)  # 10 ticks of 1 ms


@pytest.mark.parametrize("delta", [1.0, -1.0])
def test_payload_change_alters_the_true_mass_mid_episode(delta: float):
    r = run(task="circle", steps=500, payload_change=delta, payload_time=3.0)
    assert r["mass"][250] == pytest.approx(2.5)  # 2.5 s
    assert r["mass"][350] == pytest.approx(2.5 + delta)  # 3.5 s
    steady = run(task="circle", steps=500)
    # The load step disturbs tracking after 3 s and not before.
    np.testing.assert_allclose(r["error"][:299], steady["error"][:299], atol=1e-12)
    assert np.abs(r["error"][300:] - steady["error"][300:]).max() > 1e-4


def test_elastic_cables_differ_from_rigid_ones_and_stay_taut():
    rigid, elastic = run(task="circle", steps=500), run(task="circle", steps=500, plant="elastic")
    assert np.abs(rigid["error"] - elastic["error"]).max() > 1e-6
    assert elastic["tension"].min() > 0.0


def test_randomize_presets_fill_only_defaulted_options():
    seed = env_options(randomize="seed")
    assert seed["mass"] == (1.5, 3.5)
    full = env_options(randomize="full", anchor_error=0.001)
    assert full["anchor_error"] == 0.001  # an explicit value wins over the preset
    assert full["disturbance"] == RANDOMIZE_PRESETS["full"]["disturbance"]
    with pytest.raises(cablegym.UnknownChoiceError, match="none, seed, full"):
        env_options(randomize="everything")


def test_full_randomization_draws_each_episode_from_the_robot_stream():
    env = cablegym.CableRobotVectorEnv(8, task="random", randomize="full", plant="elastic")
    obs, info = env.reset(seed=5)
    masses = info["mass"]
    assert len(set(np.round(masses, 6))) == 8 and masses.min() >= 1.5 and masses.max() <= 3.5
    for _ in range(100):
        obs, *_ = env.step(np.zeros((8, 3), np.float32))
        assert np.all(np.isfinite(obs))


def test_simulate_starts_the_elastic_plant_in_static_balance_with_the_first_torque():
    # The distribution's holding torques at home, held: the elastic plant stays put.
    hold = np.array([20.68082411, 20.68082411, 5.0, 5.0]) * 0.035
    out = cablegym.simulate(np.tile(hold, (50, 1)), dt=0.01, plant="elastic")
    assert np.abs(out["pose"]).max() < 1e-3
    np.testing.assert_allclose(out["tension"][0], hold / 0.035, rtol=1e-3)
    # A cable given no torque starts slack: exactly zero tension.
    slack = cablegym.simulate(np.array([[0.7, 0.7, 0.0, 0.2]]), dt=0.001, plant="elastic")
    assert slack["tension"][0][2] == 0.0


def test_simulate_refuses_an_elastic_step_too_coarse_to_be_accurate():
    with pytest.raises(cablegym.InvalidParameterError, match="substeps"):
        cablegym.simulate(np.zeros((2, 4)), dt=0.05, plant="elastic", substeps=1)
    with pytest.raises(cablegym.InvalidParameterError, match=r"substeps .*\[1, 1000000\]"):
        cablegym.simulate(np.zeros((2, 4)), dt=1e-3, substeps=2_000_000)


def slack_of_a_stiff_lightly_damped_cable(**options) -> int:
    """The boundary-layer SMC's slack events over 2 s of step_x on cables
    25 times stiffer and 5 times less damped than the default: a drum mode the 1 kHz loop
    destabilises (MODEL.md §5)."""
    env = cablegym.CableRobotEnv(
        plant="elastic",
        cable_stiffness=2.5e6,
        cable_damping=10.0,
        task="step_x",
        base="smc",
        episode_time=2.0,
        **options,
    )
    env.reset(seed=0)
    events = 0
    truncated = False
    while not truncated:
        _, _, terminated, truncated, info = env.step(np.zeros(3, np.float32))
        assert not terminated
        events += info["slack_events"]
    return events


def test_a_physics_step_whose_numerical_damping_would_hide_the_drum_modes_instability_is_refused():
    """RK4 is stable to 2.8/ω; the env took steps up to 2.5/ω, where its numerical damping kept
    this cable taut at the default 0.5 ms step. The coarsest step it now takes (0.5/ω) sees the
    instability as a 4 times finer one does."""
    with pytest.raises(cablegym.InvalidParameterError, match=r"physics_dt .*<= 1\.19e-4 s"):
        slack_of_a_stiff_lightly_damped_cable()
    # A heavily damped cable's fast real root counts too: 10⁶ N·s/m ended episodes non-finite,
    # and no step physics_dt may take resolves it, so the damping is named.
    with pytest.raises(cablegym.InvalidParameterError, match=r"physics_dt = 0\.0005: .*damping"):
        cablegym.CableRobotEnv(plant="elastic", cable_damping=1000.0)
    with pytest.raises(
        cablegym.InvalidParameterError, match=r"cable_damping = 1000000: expected a drum mode the"
    ):
        cablegym.CableRobotEnv(plant="elastic", cable_damping=1e6, physics_dt=1e-6)
    # The drums' viscous friction damps the same mode (D/r² on the cable): 1.5 N·m·s/rad was
    # accepted at the default step and ended every episode non-finite at its second step.
    with pytest.raises(cablegym.InvalidParameterError, match=r"physics_dt = 0\.0005: .*viscous"):
        cablegym.CableRobotEnv(plant="elastic", viscous_friction=1.5)
    env = cablegym.CableRobotEnv(plant="elastic", viscous_friction=1.5, physics_dt=5e-5)
    env.reset(seed=0)
    for _ in range(100):
        obs, _, terminated, _, _ = env.step(np.zeros(3, np.float32))
        assert not terminated and np.isfinite(obs).all()
    # A drum light enough to make the mode that fast is named, not the default damping.
    with pytest.raises(cablegym.InvalidParameterError, match=r"^invalid motor_inertia = 1e-9: "):
        cablegym.CableRobotEnv(plant="elastic", motor_inertia=1e-9)
    coarsest = slack_of_a_stiff_lightly_damped_cable(physics_dt=1e-4)
    finer = slack_of_a_stiff_lightly_damped_cable(physics_dt=2.5e-5)
    assert coarsest > 100 and finer > 100
    assert 0.5 < coarsest / finer < 2.0
