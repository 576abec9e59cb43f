"""Property tests (hypothesis): any keyword arguments, seeds, batch sizes and actions give either a
clear exception or finite, in-bounds observations and finite rewards, for `CableRobotEnv`,
`CableRobotVectorEnv` and `cablegym.sb3.CableRobotVecEnv`.

Each option of `cablegym.config.env_options` draws from plausible values, from values that must
be refused (NaN, ±inf, negatives, wrong types and shapes) and from any float; options added later
get the generic values of their default's type. "Clear" means a ValueError or TypeError (the
core's errors subclass ValueError), or Gymnasium's own `gymnasium.error.Error` for seeds it
refuses, with a message; a Rust panic (`pyo3_runtime.PanicException`) or any other exception
fails the test.

By default each property runs a fixed (derandomized) set of examples, so that a run is repeatable
and takes seconds, plus the `@example`s of the defects found so far.
``CABLEGYM_PROPERTY_EXAMPLES=5000 pytest tests/test_properties.py`` explores with that many fresh
random examples instead.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

import cablegym
from cablegym import _core
from cablegym.config import OPTION_DEFAULTS, RANDOMIZE_PRESETS
from cablegym.core_io import new_info_rows
from cablegym.sb3 import CableRobotVecEnv

CLEAR_ERRORS = (ValueError, TypeError, gym.error.Error)
OBS_BOUND = np.float32(_core.OBS_BOUND)

CHOICES: dict[str, list[str]] = {
    "task": ["step_x", "step_phi", "circle", "random", "custom"],
    "plant": ["rigid", "paper", "elastic"],
    "base": ["smc", "smc_sign", "pid", "smc_integral", "none"],
    "action": ["residual", "residual_torque", "torque", "residual_rate"],
    "disturbance": ["none", "step", "impulse", "sinusoid"],
    "randomize": list(RANDOMIZE_PRESETS),
}

REFERENCE = np.array([[0.0, 0.0, 0.0, 0.0], [0.3, 0.05, -0.03, 0.05], [0.6, 0.0, 0.02, 0.0]])

# Values a user could mean, per option: the training presets' magnitudes and a little beyond.
PLAUSIBLE: dict[str, list[Any]] = {
    "reference": [
        REFERENCE,
        REFERENCE[:1],
        REFERENCE * [10.0, 1.0, 2.0, 1.0],
        REFERENCE + [5.0, 0.0, 0.0, 0.0],
        REFERENCE[::-1],  # decreasing times: refused
        np.zeros((2, 3)),  # wrong shape: refused
        np.where(REFERENCE == 0.3, np.nan, REFERENCE),  # NaN time: refused
    ],
    "agent_dt": [0.01, 0.02, 0.005, 0.004, 0.0015],
    "control_dt": [0.001, 0.002, 0.0005, 0.0025, 0.003],
    "physics_dt": [0.0005, 0.00025, 0.001, 0.0002, 0.0004],
    "episode_time": [10.0, 0.05, 0.01, 0.2, 1e6],
    "residual_scale": [5.0, (5.0, 5.0, 5.0), (0.0, 50.0, 1.0), 500.0],
    "residual_rate": [5.0, 0.0, 1.0, 50.0],
    "action_filter_time": [0.0, 0.01, 0.05, 1.0],
    "residual_torque_scale": [0.2, 0.0, 2.0, 20.0],
    "torque_scale": [2.1, 0.0, 5.0, 50.0],
    "mass": [2.5, 1.5, 3.5, 0.2, 20.0, (1.5, 3.5), (2.5, 2.5), (0.5, 10.0)],
    "inertia": [(0.05, 0.05), (0.04, 0.06), 0.01, (0.01, 1.0)],
    "viscous_friction": [(0.0, 0.0), (0.0, 0.002), 0.01, (0.0, 0.5)],
    "init_pose_noise": [0.0, (0.01, 0.01, 0.05), 0.1, 0.3],
    "pose_noise": [0.0, (0.0002, 0.0002, 0.0005), 0.01, 0.1],
    "tension_noise": [0.0, 0.5, 5.0, 100.0],
    "integral_time": [1.0, 0.1, 0.05, 10.0],
    "sigma_pos": [(0.001, 0.01), 0.01, (0.0001, 1.0)],
    "sigma_phi": [(0.002, 0.02), 0.02, (0.0001, 1.0)],
    "tension_weight": [1.0, 0.0, 10.0],
    "smooth_weight": [0.01, 0.0, 1.0],
    "chatter_weight": [0.0, 1.0, 30.0],
    "action_weight": [0.0, 0.1, 10.0],
    "terminate_on_slack": [False, True],
    "reward_relative_to_base": [False, True],
    "random_max_frequency": [0.3, 0.06, 1.0, 2.0],
    "observe_base_command": [False, True],
    "history_length": [0, 1, 4, 32, 8.0],
    "workspace": [(0.6, 0.7, 0.6), 0.05, (0.3, 0.3, 0.2)],
    "metrics_window_start": [1.0, 0.0, -1.0, 100.0],
    "cable_stiffness": [1e5, (8e4, 1.2e5), 2e4, 1e6],
    "cable_damping": [50.0, 0.0, 10.0, 200.0],
    "coulomb_friction": [0.0, (0.0, 0.02), 0.1],
    "anchor_error": [0.0, 0.005, 0.05],
    "measurement_delay": [0.0, (0.0, 0.002), 0.01, 0.05],
    "torque_limit": [float("inf"), 2.1, 0.5, 10.0],
    "torque_rate_limit": [float("inf"), 100.0, 10.0],
    "disturbance_wrench": [(0.0, 0.0, 0.0), (2.0, 2.0, 0.05), 20.0, (-5.0, 0.0, 0.5)],
    "disturbance_time": [1.0, (0.0, 0.1), 0.02, (1.0, 9.0)],
    "disturbance_duration": [0.1, 0.01, 1.0],
    "disturbance_frequency": [1.0, 0.1, 10.0],
    "payload_change": [0.0, (-0.5, 0.5), 1.0, -1.0],
    "payload_time": [(2.0, 8.0), 0.0, (0.0, 0.05), 0.02],
}

# Values no option takes: every option must refuse each with a clear exception (or, for a few,
# accept it: NaN is refused everywhere, but 0 or -1 is fine for some options).
BAD_VALUES: list[Any] = [
    float("nan"),
    float("inf"),
    float("-inf"),
    -1.0,
    0.0,
    "bogus",
    None,
    [],
    (1.0, 2.0, 3.0, 4.0),
    {"a": 1},
    object(),
]

any_float = st.floats(allow_nan=True, allow_infinity=True)


def plausible_values(name: str) -> st.SearchStrategy[Any]:
    """Values a user could mean for option `name` (a few of them refused, as marked above)."""
    if name in CHOICES:
        return st.sampled_from([*CHOICES[name], "Circle", ""])
    return st.sampled_from(PLAUSIBLE.get(name, [OPTION_DEFAULTS[name]]))


def odd_values(name: str) -> st.SearchStrategy[Any]:
    """Values that must be refused, and arbitrary ones of the option's kind."""
    if name in CHOICES:
        arbitrary = st.text(max_size=6)
    else:
        arbitrary = st.one_of(any_float, st.tuples(any_float, any_float), st.lists(any_float))
    return st.one_of(st.sampled_from(BAD_VALUES), arbitrary)


def pairs(values: Any, max_size: int) -> st.SearchStrategy[list[tuple[str, Any]]]:
    names = st.sampled_from(sorted(OPTION_DEFAULTS))
    return st.lists(names.flatmap(lambda n: st.tuples(st.just(n), values(n))), max_size=max_size)


# Up to four plausible options, sometimes one odd one, sometimes a custom reference task.
env_kwargs = st.builds(
    lambda plausible, odd, custom: dict(plausible + odd + custom),
    pairs(plausible_values, 4),
    st.one_of(st.just([]), st.just([]), pairs(odd_values, 1)),
    st.one_of(
        st.just([]),
        st.just([]),
        plausible_values("reference").map(lambda ref: [("task", "custom"), ("reference", ref)]),
    ),
)

# Each step's action: in the box, on its edges, finite but far outside (clipped by the core),
# or non-finite (refused with ValueError).
ACTION_KINDS = ["uniform", "uniform", "uniform", "edge", "huge", "nan", "inf"]
step_kinds = st.lists(st.sampled_from(ACTION_KINDS), min_size=1, max_size=25)
seeds = st.one_of(st.integers(0, 2**63), st.sampled_from([0, 2**64 - 1, -1, 2**64, None]))
batch_sizes = st.sampled_from([*range(1, 9)] * 3 + [0, -1])  # 0 and -1: refused

EXPLORE_EXAMPLES = int(os.environ.get("CABLEGYM_PROPERTY_EXAMPLES", "0"))
PROPERTY_SETTINGS = settings(
    max_examples=EXPLORE_EXAMPLES or 300,
    derandomize=not EXPLORE_EXAMPLES,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)

# Defects found by these properties (and by the fuzzers), as examples that always run.
SEED_PAST_UINT64 = 2**64  # OverflowError from config.seed_array, not a ValueError
HUGE_MASS = {"mass": 1.35e154}  # accepted; the true tensions overflow: NaN observations
FAST_INTEGRAL = {"integral_time": 1e-300}  # accepted; the leaky integral blows up: NaN
HUGE_SMOOTH_WEIGHT = {"smooth_weight": 1e39}  # accepted; the f32 reward overflows to -inf
# Accepted; the measurement-delay buffer of delay/control_dt states overflows: a Rust panic.
DELAY_OF_MANY_TICKS = {
    "agent_dt": 1e-300,
    "control_dt": 1e-300,
    "physics_dt": 1e-300,
    "measurement_delay": 0.05,
}


def make_action(kind: str, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    a = rng.uniform(-1.0, 1.0, shape).astype(np.float32)
    if kind == "edge":
        a = np.sign(a).astype(np.float32)
    elif kind == "huge":
        a *= np.float32(1e30)
    elif kind in ("nan", "inf"):
        a.flat[rng.integers(a.size)] = np.nan if kind == "nan" else -np.inf
    return a


def assert_clear(error: BaseException) -> None:
    """A refusal a caller can handle: a ValueError or TypeError (or Gymnasium's), with a message."""
    assert isinstance(error, CLEAR_ERRORS), f"{type(error).__mro__}: {error}"
    assert str(error), f"{type(error).__name__} without a message"


def assert_sane(obs: np.ndarray, reward: Any, where: str) -> None:
    obs = np.asarray(obs)
    assert obs.dtype == np.float32, where
    bad = ~(np.isfinite(obs) & (np.abs(obs) <= OBS_BOUND))
    assert not bad.any(), f"{where}: observation entries {np.argwhere(bad).tolist()} = {obs[bad]}"
    if reward is not None:
        assert np.all(np.isfinite(reward)), f"{where}: reward {reward}"


def step_or_refuse(step: Any, action: np.ndarray, kind: str) -> tuple | None:
    """The step's outputs, or None when a non-finite action was (rightly) refused."""
    if kind in ("nan", "inf"):
        with pytest.raises(ValueError, match="NaN or inf"):
            step(action)
        return None
    return step(action)


def construct(make: Any) -> Any:
    """The environment, or None after a clear refusal of its arguments."""
    try:
        return make()
    except Exception as e:  # noqa: BLE001 -- any exception is examined, not swallowed
        assert_clear(e)
        event("arguments refused")
        return None


def reset_or_refuse(reset: Any, **kwargs: Any) -> tuple | None:
    try:
        out = reset(**kwargs)
    except Exception as e:  # noqa: BLE001 -- any exception is examined, not swallowed
        assert_clear(e)
        event("seed refused")
        return None
    event("stepped")
    return out


@PROPERTY_SETTINGS
@given(kwargs=env_kwargs, seed=seeds, kinds=step_kinds, action_seed=st.integers(0, 2**32))
@example(kwargs={}, seed=SEED_PAST_UINT64, kinds=["uniform"], action_seed=0)
@example(kwargs=HUGE_MASS, seed=0, kinds=["uniform"], action_seed=0)
@example(kwargs=FAST_INTEGRAL, seed=0, kinds=["uniform"] * 4, action_seed=0)
@example(kwargs=HUGE_SMOOTH_WEIGHT, seed=0, kinds=["edge"], action_seed=0)
@example(kwargs=DELAY_OF_MANY_TICKS, seed=0, kinds=["uniform"], action_seed=0)
def test_single_env_refuses_clearly_or_stays_finite(kwargs, seed, kinds, action_seed):
    env = construct(lambda: cablegym.CableRobotEnv(**kwargs))
    if env is None:
        return
    rng = np.random.default_rng(action_seed)
    reset = reset_or_refuse(env.reset, seed=seed)
    if reset is None:
        return
    assert_sane(reset[0], None, "reset")
    for k, kind in enumerate(kinds):
        out = step_or_refuse(env.step, make_action(kind, env.action_space.shape, rng), kind)
        if out is None:
            continue
        obs, reward, terminated, truncated, _ = out
        assert_sane(obs, reward, f"step {k}")
        if terminated or truncated:
            obs, _ = env.reset()
            assert_sane(obs, None, f"reset after step {k}")


@PROPERTY_SETTINGS
@given(
    kwargs=env_kwargs,
    n=batch_sizes,
    seed=seeds,
    kinds=step_kinds,
    action_seed=st.integers(0, 2**32),
    mode=st.sampled_from(list(AutoresetMode)),
    masks=st.lists(st.integers(0, 255), max_size=3),
)
@example(
    kwargs={},
    n=2,
    seed=SEED_PAST_UINT64,
    kinds=["uniform"],
    action_seed=0,
    mode=AutoresetMode.NEXT_STEP,
    masks=[],
)
@example(
    kwargs=HUGE_MASS,
    n=2,
    seed=0,
    kinds=["uniform"],
    action_seed=0,
    mode=AutoresetMode.SAME_STEP,
    masks=[],
)
def test_vector_env_refuses_clearly_or_stays_finite(
    kwargs, n, seed, kinds, action_seed, mode, masks
):
    envs = construct(lambda: cablegym.CableRobotVectorEnv(n, autoreset_mode=mode, **kwargs))
    if envs is None:
        return
    rng = np.random.default_rng(action_seed)
    reset = reset_or_refuse(envs.reset, seed=seed)
    if reset is None:
        return
    assert_sane(reset[0], None, "reset")
    pending_masks = list(masks)
    for k, kind in enumerate(kinds):
        out = step_or_refuse(envs.step, make_action(kind, envs.action_space.shape, rng), kind)
        if out is None:
            continue
        obs, reward, terminated, truncated, info = out
        assert_sane(obs, reward, f"step {k}")
        if "final_obs" in info:
            for final in info["final_obs"][info["_final_obs"]]:
                assert_sane(final, None, f"final_obs of step {k}")
        done = terminated | truncated
        bits = pending_masks.pop() if pending_masks else 0
        mask = np.array([(bits >> i) & 1 == 1 for i in range(envs.num_envs)])
        if mode == AutoresetMode.DISABLED:
            mask |= done
        if mask.any():
            obs, _ = envs.reset(options={"reset_mask": mask})
            assert_sane(obs, None, f"masked reset after step {k}")


@PROPERTY_SETTINGS
@given(
    kwargs=env_kwargs,
    n=batch_sizes,
    seed=seeds,
    kinds=step_kinds,
    action_seed=st.integers(0, 2**32),
)
# SB3's VecEnv.seed(s) gives sub-env i the seed s + i: past 2**64 - 1 for i >= 1.
@example(kwargs={}, n=2, seed=2**64 - 1, kinds=["uniform"], action_seed=0)
@example(kwargs=HUGE_MASS, n=2, seed=0, kinds=["uniform"], action_seed=0)
def test_sb3_vec_env_refuses_clearly_or_stays_finite(kwargs, n, seed, kinds, action_seed):
    envs = construct(lambda: CableRobotVecEnv(n, **kwargs))
    if envs is None:
        return
    rng = np.random.default_rng(action_seed)

    def seed_and_reset() -> np.ndarray:
        envs.seed(seed)
        return envs.reset()

    obs = reset_or_refuse(seed_and_reset)
    if obs is None:
        return
    assert_sane(obs, None, "reset")
    shape = (envs.num_envs, *envs.action_space.shape)
    for k, kind in enumerate(kinds):
        out = step_or_refuse(envs.step, make_action(kind, shape, rng), kind)
        if out is None:
            continue
        obs, reward, dones, infos = out
        assert_sane(obs, reward, f"step {k}")
        for i in np.flatnonzero(dones):
            assert_sane(infos[i]["terminal_observation"], None, f"terminal_observation {k}")


def test_a_wrongly_typed_option_is_named_in_its_error():
    """A value of the wrong type is refused with a message that says which option it was for."""
    unnamed = {}
    for name in sorted(OPTION_DEFAULTS):
        with pytest.raises(CLEAR_ERRORS) as refused:
            cablegym.CableRobotEnv(**{name: {"not": "an option value"}})
        if name not in str(refused.value):
            unnamed[name] = f"{type(refused.value).__name__}: {refused.value}"
    assert not unnamed, f"errors that do not name their option: {unnamed}"


def test_stepping_on_after_a_non_finite_end_does_not_panic():
    """Stepping again after the state diverged, without the reset Gymnasium asks for, is refused
    (a RuntimeError, "reset first"), not a panic in Rust; the raw core, which has no such guard,
    goes on with finite outputs."""
    # Overflowing torques diverge at once, with the rate limiter holding the last ones.
    env = cablegym.CableRobotEnv(
        base="none", action="torque", torque_scale=1e308, torque_rate_limit=1e300
    )
    env.reset(seed=0)
    action = np.ones(env.action_space.shape, dtype=np.float32)
    *_, info = env.step(action)
    assert info["termination_reason"] == "non_finite"
    with pytest.raises(RuntimeError, match="reset"):
        env.step(action)
    core = env.core
    obs = np.empty((1, core.obs_dim), dtype=np.float32)
    reward, terminated, truncated = np.empty(1, np.float32), np.empty(1, bool), np.empty(1, bool)
    rows = new_info_rows(1)
    core.step(
        action[None, :], "disabled", obs, np.empty_like(obs), reward, terminated, truncated, rows
    )
    assert_sane(obs[0], float(reward[0]), "the core's step after the end")


SNAPSHOT_ENV = CableRobotVecEnv(2, task="random", randomize="full")


@PROPERTY_SETTINGS
@given(
    flips=st.lists(st.tuples(st.integers(0, 2**20), st.integers(1, 255)), max_size=4),
    keep=st.integers(0, 2**20),
    junk=st.binary(max_size=64),
)
def test_restoring_a_damaged_snapshot_refuses_clearly_and_changes_nothing(flips, keep, junk):
    """Bit flips, truncation or trailing bytes in a snapshot: a clear error, the env untouched."""
    good = SNAPSHOT_ENV.snapshot()
    damaged = bytearray(good[: max(len(good) - keep, 0)] if keep % 2 else good)
    for position, mask in flips:
        if damaged:
            damaged[position % len(damaged)] ^= mask
    damaged += junk
    if bytes(damaged) == good:
        return
    with pytest.raises(CLEAR_ERRORS) as error:
        SNAPSHOT_ENV.restore(bytes(damaged))
    assert_clear(error.value)
    assert SNAPSHOT_ENV.snapshot() == good
