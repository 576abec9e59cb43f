"""A controller of one's own: the observation decoded to SI units, ``base="none"`` under a
residual action (the action is the whole command), and ``--policies py:MODULE:NAME``."""

import sys

import numpy as np
import pytest
from agents.baselines import BASELINES
from agents.evaluate import Scenario, evaluate
from agents.examples.task_space_pid import TaskSpacePid
from agents.own_policies import load_own_policy
from agents.policies import resolve_policies
from gymnasium.vector import AutoresetMode

import cablegym
from cablegym.observation import OBSERVATION_BLOCKS


def test_the_decoded_observation_is_the_true_state_without_sensor_noise():
    env = cablegym.CableRobotEnv(task="circle", mass=3.0)
    obs, _ = env.reset(seed=0)
    for _ in range(120):
        obs, *_, info = env.step(np.zeros(3, np.float32))
    decoded = cablegym.decode_observation(obs)
    pose, velocity, _ = env.core.state(0)
    # float32 observations of values near 0.1-30: a few parts in 10⁷.
    np.testing.assert_allclose(decoded["pose"], pose, atol=1e-7)
    np.testing.assert_allclose(decoded["velocity"], velocity, atol=1e-7)
    np.testing.assert_allclose(decoded["tracking_error"], info["tracking_error"], atol=1e-9)
    np.testing.assert_allclose(decoded["tension"], info["tension"], atol=1e-5)
    # The error rate is the reference's velocity less the velocity, and the reference's
    # acceleration the change of its velocity over the 10 ms step.
    np.testing.assert_allclose(
        decoded["error_rate"], decoded["reference_velocity"] - decoded["velocity"], atol=1e-6
    )
    following = cablegym.decode_observation(env.step(np.zeros(3, np.float32))[0])
    change = (following["reference_velocity"] - decoded["reference_velocity"]) / 0.01
    mean = 0.5 * (following["reference_acceleration"] + decoded["reference_acceleration"])
    np.testing.assert_allclose(change, mean, rtol=1e-3, atol=1e-4)
    batch = cablegym.decode_observation(np.stack([obs, obs]))
    assert batch["tension"].shape == (2, 4)
    with pytest.raises(ValueError, match="at least 25 entries"):
        cablegym.decode_observation(obs[:20])
    with pytest.raises(ValueError, match="tension_max must be a positive"):
        cablegym.decode_observation(obs, tension_max=0.0)
    with pytest.raises(TypeError, match="tension_max must be a number"):
        cablegym.decode_observation(obs, tension_max="60")


def test_the_tensions_are_observed_about_half_the_envs_tension_max():
    # A 40 kg platform on cables good for 2000 N: its tensions of several hundred newtons are
    # observed within ±1 of the middle of [0, 2000] N, and decoded with that tension_max.
    kwargs = {"mass": 40.0, "nominal_mass": 40.0, "tension_max": 2000.0, "tension_noise": 0.0}
    env = cablegym.CableRobotEnv(task="circle", **kwargs)
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        obs, *_, info = env.step(np.zeros(3, np.float32))
    assert info["tension"].max() > 100.0
    np.testing.assert_array_less(np.abs(obs[21:25]), 1.0)
    decoded = cablegym.decode_observation(obs, tension_max=2000.0)
    np.testing.assert_allclose(decoded["tension"], info["tension"], rtol=1e-6, atol=1e-3)


def test_the_decoded_blocks_are_the_docstrings_observation_table():
    """Each block's indices and scale as the env's Observation Space table states them."""
    table = cablegym.CableRobotEnv.__doc__.split("## Observation Space", 1)[1]
    for block in OBSERVATION_BLOCKS:
        first, last = block.start, block.start + block.size - 1
        row = next(line for line in table.splitlines() if line.strip().startswith(f"| {first}–"))
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        assert cells[0] == f"{first}–{last}", block.name
        scales = [float(v) for v in cells[3].split(",")]
        assert block.scale == tuple(scales * block.size if len(scales) == 1 else scales)


@pytest.mark.parametrize("mass", [2.5, 3.5])
def test_without_a_base_a_zero_residual_commands_no_acceleration(mass):
    """base="none" with action="residual": the distribution realises a zero command on the
    nominal 2.5 kg, so the exact model holds the start pose and a heavier platform sinks."""
    env = cablegym.CableRobotEnv(task="circle", base="none", mass=mass, episode_time=1.0)
    obs, _ = env.reset(seed=0, options={"init_pose": np.zeros(3)})
    for _ in range(30):
        obs, *_ = env.step(np.zeros(3, np.float32))
    y = cablegym.decode_observation(obs)["pose"][1]
    if mass == 2.5:
        assert abs(y) < 1e-9
    else:
        # (3.5 − 2.5) g / (3.5 + 0.484) of sag acceleration for 0.3 s.
        assert y == pytest.approx(-0.5 * 9.8 * 1.0 / 3.984 * 0.3**2, rel=0.05)


def test_without_a_base_the_distribution_still_plans_friction_and_tension_feedback():
    """Under a residual action base="none" plans tensions and torques, so the options that act
    on that planning are accepted; under a torque action nothing plans them."""
    for option in ({"friction_compensation": 0.02}, {"tension_feedback_gain": 50.0}):
        cablegym.CableRobotEnv(base="none", **option).reset(seed=0)
        with pytest.raises(cablegym.InvalidParameterError, match="under a torque action"):
            cablegym.CableRobotEnv(base="none", action="torque", **option)


def test_the_example_pid_tracks_like_the_classical_controllers():
    policy = TaskSpacePid()
    records = evaluate([policy], ["circle"], [1.5, 2.5], 1, 0, Scenario())
    error = {r["mass"]: r["rmse_pos_mm"] for r in records}
    assert error[2.5] < 0.1  # the exact model: what is left of the circle's start
    # A 1 kg model error: its 3.3 m/s² over K_p + K_i·T = 300 + 1000·10 1/s², 0.32 mm.
    assert 0.15 < error[1.5] < 0.6


def test_py_items_load_ones_own_policy(tmp_path, monkeypatch):
    (policy,) = resolve_policies(["py:agents.examples.task_space_pid:TaskSpacePid"])
    assert policy.name == "task_space_pid" and policy.env_kwargs["base"] == "none"
    (labelled,) = resolve_policies(["mine=py:agents.examples.task_space_pid:TaskSpacePid"])
    assert labelled.name == "mine"
    module = tmp_path / "my_controllers.py"
    module.write_text(
        "import numpy as np\n"
        "class Hold:\n"
        "    name = 'hold'\n"
        "    env_kwargs = {'base': 'none', 'task': 'circle'}\n"
        "    def predict(self, obs, state=None, episode_start=None, deterministic=True):\n"
        "        return np.zeros((len(obs), 3), np.float32), None\n"
        "not_a_policy = 3\n"
        "class Coarse(Hold):\n"
        "    env_kwargs = {'base': 'none', 'physics_dt': 0.001, 'control_dt': 0.002}\n"
        "class Rigid(Hold):\n"
        "    env_kwargs = {'base': 'none', 'plant': 'rigid'}\n"
        "class Short(Hold):\n"
        "    env_kwargs = {'base': 'none', 'action': 'torque'}\n"
        "bad_scale = type('B', (), {'name': 'b', 'env_kwargs': {'residual_scale': -1.0},\n"
        "    'predict': lambda self, obs: None})\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    for spec, message in [
        ("py:my_controllers", "expected py:MODULE:NAME"),
        ("py:no_such_module_here:X", "cannot import no_such_module_here"),
        ("py:my_controllers:Missing", "my_controllers has no Missing"),
        ("py:my_controllers:not_a_policy", "not a policy: it lacks a name"),
        ("py:my_controllers:Hold", "env_kwargs task are not a policy's options"),
        # The benchmark's own: a coarser step or tick scored as a smoother, closer controller
        # (chattering is per tick), and the condition overrode a policy's plant unannounced.
        ("py:my_controllers:Coarse", "env_kwargs control_dt, physics_dt are not a policy's"),
        ("py:my_controllers:Rigid", "env_kwargs plant are not a policy's options"),
        ("py:my_controllers:bad_scale", "residual_scale"),
        # A function that needs arguments: its TypeError escaped as a traceback.
        ("py:os:system", r"py:os:system: system is called without arguments .* failed"),
    ]:
        with pytest.raises(ValueError, match=message):
            load_own_policy(spec)
    # An error of the env or of the action check says whose policy and which cell it met.
    short = load_own_policy("py:my_controllers:Short")
    with pytest.raises(ValueError, match=r"action must have shape \(2, 4\)") as raised:
        evaluate([short], ["circle"], [2.0], 2, 0, Scenario())
    assert raised.value.__notes__ == ["running hold on circle at 2 kg"]
    sys.modules.pop("my_controllers", None)


def test_the_example_runs_at_the_control_rate_in_a_vector_env():
    """agent_dt=0.001: one action per 1 ms control tick, 1000 per simulated second."""
    policy = TaskSpacePid()
    env = cablegym.CableRobotVectorEnv(
        3,
        task="circle",
        episode_time=0.5,
        autoreset_mode=AutoresetMode.DISABLED,
        **policy.env_kwargs,
    )
    obs, _ = env.reset(seed=0)
    steps, done = 0, np.zeros(3, bool)
    while not done.all():
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        done |= terminated | truncated
        steps += 1
    assert steps == 500


def test_a_policy_trained_at_another_tick_is_refused_not_run_at_the_benchmarks():
    """A policy directory's control_dt or physics_dt (a py: policy's are refused on load) was
    dropped and the policy run at 1 kHz unannounced."""

    class Fast:
        name = "fast"
        env_kwargs = {"base": "smc", "control_dt": 0.0005}

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros((len(obs), 3), np.float32), None

    message = r"fast sets control_dt = 0\.0005; the benchmark runs every policy at control_dt"
    with pytest.raises(ValueError, match=message) as raised:
        evaluate([BASELINES["smc"], Fast()], ["circle"], [2.5], 1, 0, Scenario())
    assert not getattr(raised.value, "__notes__", None)  # refused before any cell ran
