"""Bad input is refused with a precise error (an unknown keyword or a value of the wrong type:
TypeError; a value out of range: a ValueError subclass), leaves the env usable, and extreme (but
valid) commands end episodes cleanly without NaN."""

import inspect
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import cablegym
from cablegym import InvalidParameterError, InvalidShapeError, UnknownChoiceError, _core
from cablegym.config import _TYPE_CHECKS, env_options
from cablegym.sb3 import CableRobotVecEnv

ENV_CLASSES = {
    "single": cablegym.CableRobotEnv,
    "vector": lambda **kw: cablegym.CableRobotVectorEnv(2, **kw),
    "sb3": lambda **kw: CableRobotVecEnv(2, **kw),
}


def twins(**kwargs) -> tuple[cablegym.CableRobotEnv, cablegym.CableRobotEnv]:
    """Two envs reset alike: one gets bad input, the other shows what it should do after."""
    pair = (cablegym.CableRobotEnv(**kwargs), cablegym.CableRobotEnv(**kwargs))
    for env in pair:
        env.reset(seed=0)
        env.step(np.full(env.action_space.shape, 0.5, dtype=np.float32))
    return pair


def assert_steps_alike(env, twin, steps: int = 5) -> None:
    rng = np.random.default_rng(0)
    for _ in range(steps):
        action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
        got, expected = env.step(action), twin.step(action)
        np.testing.assert_array_equal(got[0], expected[0])
        assert got[1:4] == expected[1:4]


@pytest.mark.parametrize(
    ("action", "bad"),
    [
        ("residual", np.zeros(4)),
        ("residual", np.zeros(2)),
        ("residual", np.zeros((1, 3))),
        ("residual", 0.0),
        ("residual_torque", np.zeros(3)),
    ],
)
def test_wrong_action_shape_names_the_expected_shape(action, bad):
    env, twin = twins(action=action)
    size = env.action_space.shape[0]
    with pytest.raises(ValueError, match=rf"\({size},\)"):
        env.step(bad)
    assert_steps_alike(env, twin)  # the refused step changed nothing


@pytest.mark.parametrize(
    ("action", "bad"),
    [
        ("residual", ["a", "b", "c"]),
        ("residual", "abc"),
        ("residual", None),
        ("residual", [0.0, None, 0.0]),
        ("residual", np.array([True, False, True])),
        ("residual", np.array([0.0, 0.0, 0.0], dtype=object)),
        ("residual_torque", np.array(["0", "0", "0", "0"])),
    ],
)
def test_an_action_that_is_not_numbers_is_a_type_error_naming_action_and_its_shape(action, bad):
    env, twin = twins(action=action)
    size = env.action_space.shape[0]
    with pytest.raises(TypeError, match=rf"^action must be a float array of shape \({size},\)"):
        env.step(bad)
    assert_steps_alike(env, twin)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_action_is_refused(value):
    env, twin = twins()
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(np.array([0.0, value, 0.0], dtype=np.float32))
    assert_steps_alike(env, twin)


@pytest.mark.parametrize("value", [1e40, -1e39])
def test_a_float64_action_beyond_float32s_range_is_refused_as_non_finite(value):
    # Finite as float64, inf once cast for the core (numpy's overflow warning is an error here).
    env, twin = twins()
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(np.array([0.0, value, 0.0]))
    envs = cablegym.CableRobotVectorEnv(2)
    with pytest.raises(ValueError, match="NaN or inf"):
        envs.step(np.array([[0.0, value, 0.0], [0.0, 0.0, 0.0]]))
    assert_steps_alike(env, twin)


def test_vector_envs_name_their_batched_action_shape():
    envs = cablegym.CableRobotVectorEnv(4)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(4, 3\)"):
        envs.step(np.zeros((3, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="NaN or inf"):
        envs.step(np.full((4, 3), np.nan, dtype=np.float32))
    assert envs.step(np.zeros((4, 3), dtype=np.float32))[0].shape == (4, 28)
    sb3_env = CableRobotVecEnv(4)
    sb3_env.reset()
    with pytest.raises(ValueError, match=r"\(4, 3\)"):
        sb3_env.step(np.zeros((4, 4), dtype=np.float32))
    assert sb3_env.step(np.zeros((4, 3), dtype=np.float32))[0].shape == (4, 28)


OWNERS = {
    "single": "CableRobotEnv.__init__",
    "vector": "CableRobotVectorEnv.__init__",
    "sb3": "CableRobotVecEnv.__init__",
}


@pytest.mark.parametrize("kind", ENV_CLASSES)
def test_unknown_keyword_is_pythons_own_type_error(kind):
    # torchrl's GymEnv passes frameskip and drops it on exactly this error.
    with pytest.raises(TypeError) as excinfo:
        ENV_CLASSES[kind](frameskip=4)
    assert str(excinfo.value) == f"{OWNERS[kind]}() got an unexpected keyword argument 'frameskip'"
    suggestion = r"unexpected keyword argument 'masss'\. Did you mean 'mass'\?$"
    with pytest.raises(TypeError, match=suggestion):
        ENV_CLASSES[kind](masss=3.0)


def test_gym_make_passes_an_unknown_keyword_on_as_a_type_error():
    with pytest.raises(TypeError, match="got an unexpected keyword argument 'frameskip'"):
        gym.make("cablegym/CableRobot-v0", frameskip=4)
    with pytest.raises(TypeError, match="got an unexpected keyword argument 'frameskip'"):
        gym.make_vec("cablegym/CableRobot-v0", 2, "vector_entry_point", frameskip=4)


def test_env_options_raises_the_same_type_errors():
    with pytest.raises(TypeError, match=r"^env_options\(\) got an unexpected keyword argument 'x'"):
        env_options(x=1)
    with pytest.raises(TypeError, match="mass must be a number or 2 numbers, got str"):
        env_options(mass="3.0")


WRONG_TYPES = [
    ("task", 3, "a str"),
    ("base", 0, "a str or None"),
    ("mass", "2.5", "a number or 2 numbers"),
    ("mass", True, "a number or 2 numbers"),
    ("tension_noise", True, "a number"),
    ("agent_dt", None, "a number"),
    ("terminate_on_slack", 1, "a bool"),
    ("residual_scale", "abc", "a number or 3 numbers"),
    ("residual_scale", [1.0, "b", 2.0], "a number or 3 numbers"),
    ("sigma_pos", {"a": 1}, "a number or 2 numbers"),
    ("mass_range", "1.5-3.5", "a number, 2 numbers or None"),  # a deprecated name
    ("cable_stiffness", None, "a number or 2 numbers"),
    ("randomize", ["full"], "a str"),
]


@pytest.mark.parametrize(("name", "value", "expected"), WRONG_TYPES)
@pytest.mark.parametrize("kind", ENV_CLASSES)
def test_wrong_type_is_a_type_error_naming_the_option(kind, name, value, expected):
    with pytest.raises(TypeError) as excinfo:
        ENV_CLASSES[kind](**{name: value})
    assert str(excinfo.value) == (f"option {name} must be {expected}, got {type(value).__name__}")


@pytest.mark.parametrize("gain", [True, (1.0, True, 1.0), "40", (1.0, "2", 3.0), 1j])
def test_run_experiments_integral_gain_of_a_wrong_type_is_a_type_error_naming_it(gain):
    """A bool is no gain (it ran as a gain of 1), as the env's integral_gain option judges it."""
    got = type(gain).__name__ if not isinstance(gain, tuple) else type(gain[1]).__name__
    message = f"^integral_gain must be a number or 3 numbers, got {got}$"
    with pytest.raises(TypeError, match=message):
        cablegym.run_experiment("step_x", "smc_integral", integral_gain=gain, episode_time=0.01)


def test_run_experiments_integral_gain_takes_numpy_numbers():
    as_floats = cablegym.run_experiment(
        "step_x", "smc_integral", integral_gain=(3.0, 2.0, 1.0), episode_time=0.2
    )
    as_numpy = cablegym.run_experiment(
        "step_x",
        "smc_integral",
        integral_gain=(np.int64(3), np.float32(2.0), 1),
        episode_time=0.2,
    )
    assert as_numpy["metrics"] == as_floats["metrics"]


def test_right_types_of_every_kind_pass_the_type_check():
    # numpy scalars and arrays are numbers too; an int is a number; np.bool_ is a bool.
    env = cablegym.CableRobotEnv(
        mass=np.float32(3.0),
        agent_dt=np.float64(0.02),
        episode_time=2,
        residual_scale=np.array([1.0, 2.0, 3.0]),
        sigma_pos=[0.002, 0.02],
        terminate_on_slack=np.bool_(True),
        base=None,
    )
    assert env.reset(seed=0)[1]["mass"] == 3.0
    assert env.core.max_steps == 100


def test_every_option_has_a_type_check():
    unchecked = [
        name
        for name, p in inspect.signature(env_options).parameters.items()
        if str(p.annotation) not in _TYPE_CHECKS and name != "reference"
    ]
    assert not unchecked, f"options whose annotation has no entry in _TYPE_CHECKS: {unchecked}"


BAD_OPTIONS = [
    ({"mass": -1.0}, InvalidParameterError),
    ({"mass": 0.0}, InvalidParameterError),
    ({"mass": float("nan")}, InvalidParameterError),
    ({"mass": (3.0, 2.0)}, InvalidParameterError),
    ({"inertia": (-0.1, 0.1)}, InvalidParameterError),
    ({"task": "square"}, UnknownChoiceError),
    ({"action": "force"}, UnknownChoiceError),
    ({"base": "lqr"}, UnknownChoiceError),
    ({"plant": "elastic_rope"}, UnknownChoiceError),
    ({"physics_dt": 0.0003}, InvalidParameterError),
    ({"control_dt": 0.003}, InvalidParameterError),
    ({"agent_dt": -0.01}, InvalidParameterError),
    ({"episode_time": float("inf")}, InvalidParameterError),
    ({"init_pose_noise": 0.5}, InvalidParameterError),
    ({"residual_scale": (1.0, 2.0)}, InvalidShapeError),
    ({"sigma_pos": (0.1, 0.2, 0.3)}, InvalidShapeError),
    ({"base": "none", "observe_base_command": True}, InvalidParameterError),  # no base command
    ({"action": "torque", "base": "smc"}, InvalidParameterError),  # torque needs base="none"
    ({"task": "custom"}, InvalidParameterError),  # without a reference
    ({"reference": np.zeros((2, 4))}, InvalidParameterError),  # not with task="circle"
    ({"task": "custom", "reference": np.zeros((2, 4))}, InvalidParameterError),  # t repeats
    ({"task": "custom", "reference": np.zeros((2, 3))}, ValueError),
]


@pytest.mark.parametrize(("kwargs", "error"), BAD_OPTIONS)
@pytest.mark.parametrize("kind", ENV_CLASSES)
def test_out_of_range_option_raises_its_error_class(kind, kwargs, error):
    env, twin = twins()
    with pytest.raises(error):
        ENV_CLASSES[kind](**kwargs)
    assert_steps_alike(env, twin)  # an existing env is unaffected


@pytest.mark.parametrize(("kwargs", "error"), BAD_OPTIONS)
def test_validate_config_refuses_what_the_env_refuses(kwargs, error):
    with pytest.raises(error):  # a reference of the wrong shape fails in env_options already
        _core.validate_config(env_options(**kwargs))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"agent_dt": 0.0105},
            r"agent_dt = 0\.0105: expected a whole multiple of control_dt = 0\.001 s",
        ),
        ({"control_dt": 0.003}, r"control_dt = 0\.003: expected a divisor of agent_dt = 0\.01 s"),
        (
            {"control_dt": 0.00125},
            r"control_dt = 0\.00125: expected a whole multiple of physics_dt = 0\.0005 s",
        ),
        (
            {"physics_dt": 0.0003},
            r"physics_dt = 0\.0003: expected a divisor of control_dt = 0\.001 s",
        ),
    ],
)
def test_a_time_step_error_names_the_step_the_user_changed_with_both_values(kwargs, message):
    """agent_dt alone, not a multiple of the default control_dt, is agent_dt's error (it was
    control_dt's, which the user never passed)."""
    with pytest.raises(InvalidParameterError, match=message):
        cablegym.CableRobotEnv(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"disturbance": "sinusoid", "disturbance_frequency": 500.0},
            r"disturbance_frequency = 500: expected below half the control rate, "
            r"0\.5/control_dt = 500 Hz",
        ),
        (
            {"disturbance": "impulse", "disturbance_duration": 0.0005},
            r"disturbance_duration = 0\.0005: expected at least control_dt = 0\.001 s",
        ),
        (
            {"init_pose_noise": (0.0, 0.0, 0.2), "workspace": (0.6, 0.7, 0.1)},
            r"init_pose_noise = \(0, 0, 0\.2\): expected half-widths at most workspace's, "
            r"\(0\.6, 0\.7, 0\.1\) \(phi exceeds it\)",
        ),
    ],
)
def test_a_disturbance_or_start_the_control_tick_or_workspace_cannot_hold_is_refused(
    kwargs, message
):
    """A 1 kHz-held sinusoid at 1000 Hz pushed nothing (sampled at its zero crossings) and one at
    999 Hz pushed as one at -1 Hz; a 0.1 ms impulse pushed for a whole 1 ms tick, or for none;
    an init_pose_noise wider than workspace ended episodes at their first step."""
    with pytest.raises(InvalidParameterError, match=message):
        cablegym.CableRobotEnv(**kwargs)


def test_the_disturbance_and_start_bounds_follow_control_dt_and_the_kind():
    cablegym.CableRobotEnv(disturbance="sinusoid", disturbance_frequency=499.0)
    # A faster tick holds a faster sinusoid; another kind leaves the frequency and length unused.
    cablegym.CableRobotEnv(disturbance="sinusoid", disturbance_frequency=500.0, control_dt=0.0005)
    cablegym.CableRobotEnv(disturbance="step", disturbance_frequency=1000.0)
    cablegym.CableRobotEnv(disturbance="step", disturbance_duration=1e-4)
    cablegym.CableRobotEnv(init_pose_noise=0.1, workspace=0.1)
    env = cablegym.CableRobotEnv(workspace=0.1)
    with pytest.raises(InvalidParameterError, match="init_pose_noise"):
        env.reset(seed=0, options={"init_pose_noise": 0.2})  # a reset's options are checked too


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"integral_gain": -1.0}, r"integral_gain = -1: expected a number in \[0, 1e4\]"),
        ({"observer_delay_action": -0.001, "observer_bandwidth": 40.0}, r"\[0, 0\.05\]"),
    ],
)
def test_a_range_error_writes_its_bounds_as_the_arguments_table_does(kwargs, message):
    """[0, 1e4] and [0, 0.05], as cablegym.option_docs writes them, not [0e0, 1e4]."""
    with pytest.raises(InvalidParameterError, match=message):
        cablegym.CableRobotEnv(**kwargs)


@pytest.mark.parametrize("width", ["sigma_pos", "sigma_phi"])
def test_a_reward_width_whose_square_underflows_is_refused(width):
    """σ = 1e-200 squared to 0, and a zero error's reward was 0/0 = NaN."""
    with pytest.raises(InvalidParameterError, match=rf"{width} = 1e-200: .*\[1e-6, 10\]"):
        cablegym.CableRobotEnv(**{width: 1e-200})
    # At the narrowest width a perfect step on the seed's plant (φ exactly 0) is rewarded 1.
    still = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])
    env = cablegym.CableRobotEnv(
        task="custom", reference=still, plant="paper", sigma_pos=1e-6, sigma_phi=1e-6
    )
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.zeros(3, np.float32))
    assert np.isfinite(reward) and info["tracking_error"][2] == 0.0


def test_a_reference_csv_with_a_bad_value_is_refused_naming_the_file(tmp_path):
    csv = tmp_path / "path.csv"
    csv.write_text("t,x,y,phi\n0,0,0,0\n1,0,a,0\n")
    with pytest.raises(ValueError, match=rf"^reference CSV {csv}: could not convert string 'a'"):
        cablegym.CableRobotEnv(task="custom", reference=str(csv))


def test_an_error_writes_a_tiny_float_in_exponent_form_and_an_integer_in_full():
    with pytest.raises(InvalidParameterError, match=r"^invalid tension_min = 1e-300: "):
        cablegym.CableRobotEnv(tension_min=1e-300)
    with pytest.raises(InvalidParameterError, match=r"^invalid episode_time = 1e-300: "):
        cablegym.CableRobotEnv(episode_time=1e-300)
    digits = "12345678901234567891"
    with pytest.raises(InvalidParameterError, match=rf"^invalid history_length = {digits}: "):
        cablegym.CableRobotEnv(history_length=12345678901234567891)


def test_validate_config_accepts_valid_configs_and_returns_nothing():
    assert _core.validate_config(env_options()) is None
    assert _core.validate_config(env_options(task="random", mass=(1.0, 4.0))) is None


def test_error_classes_are_value_errors():
    for error in (InvalidParameterError, InvalidShapeError, UnknownChoiceError):
        assert issubclass(error, ValueError)


def run_to_the_end(env, action_of, steps: int) -> tuple[bool, bool, dict, list[np.ndarray]]:
    env.reset(seed=0)
    observations = []
    for k in range(steps):
        obs, reward, terminated, truncated, info = env.step(action_of(k))
        observations.append(obs)
        assert np.isfinite(reward)
        assert np.all(np.isfinite(info["tension"])) and np.all(np.isfinite(info["tracking_error"]))
        if terminated or truncated:
            break
    return terminated, truncated, info, observations


@pytest.mark.parametrize("plant", ["rigid", "paper"])
@pytest.mark.parametrize(
    "pattern",
    [
        [-1.0, -1.0, -1.0, -1.0],
        [1.0, -1.0, 1.0, -1.0],
        [1.0, 1.0, -1.0, -1.0],
        [-1.0, -1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0, -1.0],
        "random signs",
    ],
)
def test_full_torque_commands_end_the_episode_cleanly(plant, pattern):
    env = cablegym.CableRobotEnv(action="torque", base="none", plant=plant, episode_time=10.0)
    rng = np.random.default_rng(0)
    if pattern == "random signs":
        signs = rng.choice([-1.0, 1.0], size=(1000, 4)).astype(np.float32)
    else:
        signs = np.tile(np.array(pattern, dtype=np.float32), (1000, 1))
    terminated, truncated, info, observations = run_to_the_end(env, lambda k: signs[k], 1000)
    assert terminated and not truncated
    assert info["termination_reason"] in {"workspace", "non_finite"}
    assert np.all(np.isfinite(observations))
    assert all(env.observation_space.contains(obs) for obs in observations)


def test_all_cables_winding_in_at_full_torque_stays_finite_to_the_end():
    # Four equal pulls hold the platform below home (rigid plant): the episode may run out.
    env = cablegym.CableRobotEnv(action="torque", base="none", episode_time=10.0)
    terminated, truncated, info, observations = run_to_the_end(
        env, lambda _: np.ones(4, dtype=np.float32), 1000
    )
    assert terminated or truncated
    assert info["termination_reason"] in {"", "workspace", "non_finite"}
    assert np.all(np.isfinite(observations))


# Valid torque scales (finite, >= 0) so large that the state blows up within one step; at 1e308
# N·m the torque over the drum radius (u/r) itself overflows to inf.
@pytest.mark.parametrize("torque_scale", [1e6, 1e300, 1e308])
def test_diverging_step_terminates_with_the_last_finite_state(torque_scale):
    env = cablegym.CableRobotEnv(action="torque", base="none", torque_scale=torque_scale)
    start, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.array([1, -1, 1, -1], np.float32))
    assert terminated and info["termination_reason"] == "non_finite"
    assert np.isfinite(reward)
    np.testing.assert_array_equal(obs[9:15], start[9:15])  # pose and velocity from before it
    assert np.all(np.isfinite(obs)), obs
    assert np.all(np.isfinite(info["tension"])), info["tension"]


@pytest.mark.parametrize(
    ("make", "error", "message"),
    [
        (lambda: cablegym.CableRobotVectorEnv("4"), TypeError, "num_envs must be an integer, got"),
        (lambda: cablegym.CableRobotVectorEnv(True), TypeError, "num_envs must be an integer, got"),
        (lambda: cablegym.CableRobotVectorEnv(0), ValueError, "num_envs must be an integer >= 1"),
        (lambda: CableRobotVecEnv(2, num_threads=1.5), TypeError, "num_threads must be an integer"),
        (
            lambda: CableRobotVecEnv(2, num_threads=-1),
            InvalidParameterError,
            r"invalid num_threads = -1: expected an integer in \[0, 1024\]",
        ),
        (
            lambda: CableRobotVecEnv(2, num_threads=2**64),
            InvalidParameterError,
            r"invalid num_threads = 18446744073709551616: expected an integer in \[0, 1024\]",
        ),
        (
            lambda: cablegym.CableRobotVectorEnv(2**64),
            InvalidParameterError,
            r"invalid num_envs = 18446744073709551616: expected fewer robots",
        ),
        (
            lambda: cablegym.CableRobotVectorEnv(2, num_threads=1025),
            InvalidParameterError,
            r"invalid num_threads = 1025: expected an integer in \[0, 1024\]",
        ),
        (
            lambda: cablegym.CableRobotVectorEnv(2).reset(seed="1"),
            TypeError,
            "seed must be an integer, a list",
        ),
        (
            lambda: cablegym.CableRobotVectorEnv(2).reset(seed=-1),
            ValueError,
            r"seed must be an integer in \[0",
        ),
    ],
)
def test_counts_and_seeds_of_the_wrong_type_or_range(make, error, message):
    with pytest.raises(error, match=message):
        make()


@pytest.mark.parametrize(
    ("seed", "error"),
    [
        (-1, InvalidParameterError),
        (2**64, InvalidParameterError),
        (True, TypeError),
        (np.True_, TypeError),
        ("1", TypeError),
        (1.0, TypeError),
    ],
)
def test_the_single_env_checks_a_seed_as_the_vector_env_before_reseeding(seed, error):
    env = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5))
    env.reset(seed=5, options={"task": "step_x"})  # an episode core, seeded from np_random
    state = env.np_random.bit_generator.state
    with pytest.raises(error, match=r"seed must be an integer in \[0, 2\*\*64\) or None"):
        env.reset(seed=seed)
    with pytest.raises(error, match="seed must be an integer"):
        cablegym.CableRobotVectorEnv(1).reset(seed=seed)
    assert env.np_random.bit_generator.state == state  # refused before Gymnasium reseeded


@pytest.mark.parametrize("seed", [np.int64(3), np.uint64(3)])
def test_the_single_env_takes_a_numpy_integer_seed_as_the_vector_env_does(seed):
    env = cablegym.CableRobotEnv(task="random")
    envs = cablegym.CableRobotVectorEnv(1, task="random")
    obs, _ = env.reset(seed=seed)
    np.testing.assert_array_equal(obs, envs.reset(seed=seed)[0][0])
    np.testing.assert_array_equal(obs, env.reset(seed=3)[0])


@pytest.mark.parametrize(
    ("num_envs", "options"),
    [
        # About 33 GiB for the robots themselves.
        (10**7, ""),
        # 1.5 GiB for the robots, as much again for their delay lines and history buffers.
        (400_000, "history_length=32, measurement_delay=0.05"),
    ],
)
def test_a_batch_too_large_to_allocate_names_num_envs_instead_of_aborting_python(num_envs, options):
    # Under a 3 GiB address-space limit the batch cannot be allocated; the allocator's failure
    # must come back as an error, not abort the interpreter midway through the robots.
    code = (
        "import resource\n"
        "resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))\n"
        "import cablegym\n"
        "try:\n"
        f"    cablegym.CableRobotVectorEnv(num_envs={num_envs}, num_threads=1, {options})\n"
        "except cablegym.InvalidParameterError as refused:\n"
        "    print(refused)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr[-2000:]
    assert f"num_envs = {num_envs}" in out.stdout and "fewer robots" in out.stdout
