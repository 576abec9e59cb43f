"""Where Python meets the Rust core: its errors cross process boundaries, a misused output array
is a ValueError rather than a panic, a simulation that blows up to huge but finite values ends
as diverged without NaN, and errors name the arguments the user passed."""

import pickle
import subprocess
import sys

import numpy as np
import pytest

import cablegym
from cablegym import InvalidParameterError, InvalidShapeError, UnknownChoiceError, _core
from cablegym.sb3 import CableRobotVecEnv


@pytest.mark.parametrize("error", [InvalidParameterError, InvalidShapeError, UnknownChoiceError])
def test_core_errors_survive_pickling_as_their_own_class(error):
    # multiprocessing (gymnasium's AsyncVectorEnv, SB3's SubprocVecEnv, Ray) pickles a worker's
    # exception to hand it back; a class pickle cannot find by its __module__ breaks that.
    back = pickle.loads(pickle.dumps(error("invalid mass = -1")))
    assert type(back) is error and str(back) == "invalid mass = -1"


def test_an_async_vector_envs_worker_error_reaches_the_caller():
    script = """
import gymnasium as gym
import cablegym
envs = gym.make_vec("cablegym/CableRobot-v0", num_envs=2, vectorization_mode="async")
envs.reset(seed=0)
try:
    envs.reset(options={"mass": -1.0})
except cablegym.InvalidParameterError as e:
    print("raised:", e)
envs.close(terminate=True)
"""
    # Run apart, with a timeout: a worker whose error cannot come back leaves the caller waiting.
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert "raised: invalid mass" in done.stdout, done.stderr


def batch_core_arrays(core):
    n, d = 1, core.obs_dim
    return {
        "obs": np.zeros((n, d), np.float32),
        "final_obs": np.zeros((n, d), np.float32),
        "reward": np.zeros(n, np.float32),
        "terminated": np.zeros(n, bool),
        "truncated": np.zeros(n, bool),
        "info": np.zeros((n, _core.INFO_DIM)),
    }


def test_a_read_only_or_shared_output_array_is_a_value_error_naming_it():
    core = cablegym.CableRobotEnv().core
    out = batch_core_arrays(core)
    read_only = out["obs"].copy()
    read_only.setflags(write=False)
    with pytest.raises(ValueError, match="obs must be a writeable array"):
        core.reset(read_only, out["info"])
    core.reset(out["obs"], out["info"])
    actions = np.zeros((1, 3), np.float32)
    with pytest.raises(ValueError, match="final_obs must be a writeable array"):
        core.step(actions, "next_step", out["obs"], out["obs"], *[out[k] for k in list(out)[2:]])
    # The refused calls left the core usable.
    core.step(actions, "next_step", *out.values())
    assert np.all(np.isfinite(out["obs"]))


@pytest.mark.parametrize(
    "name, bad, message",
    [
        (
            "obs",
            np.zeros((1, 1)),
            r"dtype float32 with 2 dimensions, got an array of dtype float64",
        ),
        ("reward", [0.0], r"dtype float32 with 1 dimension, got list"),
        (
            "terminated",
            np.zeros(1, np.int8),
            r"dtype bool with 1 dimension, got an array of dtype int8",
        ),
        (
            "info",
            np.zeros(3),
            r"dtype float64 with 2 dimensions, got an array of dtype float64 and shape \(3,\)",
        ),
    ],
)
def test_a_core_array_of_the_wrong_dtype_or_rank_is_a_type_error_naming_both(name, bad, message):
    # pyo3's own conversion error reads "'ndarray' object cannot be cast as 'ndarray'".
    core = cablegym.CableRobotEnv().core
    out = batch_core_arrays(core)
    core.reset(out["obs"], out["info"])
    out[name] = bad
    with pytest.raises(TypeError, match=f"^{name} must be a numpy array of {message}"):
        core.step(np.zeros((1, 3), np.float32), "next_step", *out.values())
    fresh = batch_core_arrays(core)
    with pytest.raises(TypeError, match="seeds must be a numpy array of dtype uint64"):
        core.reset(fresh["obs"], fresh["info"], seeds=np.zeros(1, np.int64))


def test_a_state_blown_up_to_huge_finite_values_ends_as_diverged_without_nan():
    # Torques a million times the motors' on a 0.2 kg platform drive the state to ~1e147 within
    # a step: finite, yet the tensions computed from it are NaN unless the step counts as
    # diverged.
    envs = cablegym.CableRobotVectorEnv(
        num_envs=16,
        action="torque",
        torque_scale=1e6,
        inertia=1e-3,
        mass=0.2,
        physics_dt=0.005,
        control_dt=0.005,
        autoreset_mode="same_step",
    )
    envs.reset(seed=0)
    rng = np.random.default_rng(5)
    reasons = set()
    for _ in range(20):
        obs, reward, terminated, _, info = envs.step(rng.uniform(-1, 1, (16, 4)).astype(np.float32))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        # A diverged step scores the penalty P = 4 and the action's own terms, nothing more.
        assert np.all(np.abs(reward) < 5.0)
        final = info["final_info"]
        ended = info["_final_info"]
        assert np.all(np.isfinite(final["tension"][ended]))
        assert np.all(np.isfinite(final["tracking_error"][ended]))
        reasons |= set(final["termination_reason"][ended])
    assert reasons == {"non_finite"}


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (
            lambda: cablegym.run_experiment("step_x", episode_time=1e12),
            InvalidParameterError,
            r"invalid episode_time = 1000000000000: expected a number in \[0.001, 3600\]",
        ),
        (
            lambda: cablegym.run_experiment("step_x", base="none"),
            UnknownChoiceError,
            'unknown base "none"',
        ),
        (
            lambda: cablegym.CableRobotEnv(mass=0.001),
            InvalidParameterError,
            r"invalid mass = 0.001: expected a number in \[0.1, 1000\]",
        ),
    ],
)
def test_an_error_names_the_argument_the_user_passed(call, error, message):
    with pytest.raises(error, match=message):
        call()


@pytest.mark.parametrize("index", [-1, 2])
def test_a_sub_env_index_out_of_range_is_an_index_error_naming_the_valid_ones(index):
    envs = CableRobotVecEnv(2)
    envs.reset()
    # A negative index too: pyo3's conversion to an unsigned index would raise OverflowError.
    with pytest.raises(IndexError, match=r"valid indices are 0\.\.1"):
        envs.episode_metrics(index)
    with pytest.raises(IndexError, match=r"valid indices are 0\.\.1"):
        envs._core.state(index)


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("mass", 10**400, r"invalid mass = inf: expected a number in \[0.1, 1000\]"),
        ("mass", (1.5, -(10**400)), r"invalid mass = -inf"),
        ("episode_time", 10**400, r"invalid episode_time = inf: expected a number in \(0, 1e6\]"),
        ("history_length", 10**400, r"invalid history_length = inf: expected an integer in"),
    ],
)
def test_an_int_beyond_a_floats_range_is_judged_against_the_options_range(option, value, message):
    # float() of such an int raises OverflowError, which names neither the option nor its range.
    with pytest.raises(InvalidParameterError, match=message):
        cablegym.CableRobotEnv(**{option: value})
