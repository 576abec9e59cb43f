"""The single environment's API: env checkers, registration, pickling and rendering."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import cablegym
from cablegym.rendering import PLATFORM_COLOR

TASKS = ["step_x", "step_phi", "circle", "random", "custom"]
# (action, base): "torque" is the whole command, so it needs base="none".
ACTION_MODES = [("residual", "smc"), ("residual_torque", "smc"), ("torque", "none")]
# Rows [t, x, y, phi] (s, m, m, rad) for task="custom".
REFERENCE = np.array([[0.0, 0.0, 0.0, 0.0], [0.3, 0.05, 0.02, 0.05], [0.6, 0.1, 0.0, 0.0]])


def task_kwargs(task: str, action: str, base: str) -> dict:
    kwargs = {"task": task, "action": action, "base": base, "episode_time": 0.3}
    if task == "custom":
        kwargs["reference"] = REFERENCE
    return kwargs


def rollout(env: gym.Env, seed: int, steps: int, action_seed: int = 0) -> list[tuple]:
    """(obs, reward, terminated, truncated, info) of ``steps`` random steps after a seeded reset."""
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
        out.append(env.step(action))
        if out[-1][2] or out[-1][3]:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
    return out


def assert_same_rollouts(a: list[tuple], b: list[tuple]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for key in u:
                    np.testing.assert_array_equal(u[key], v[key], err_msg=key)
            else:
                np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize(("action", "base"), ACTION_MODES)
# The checker renders in every mode; on a machine without a display "human" says it shows nothing.
@pytest.mark.filterwarnings("ignore:.*render_mode='human' shows nothing")
def test_gymnasium_env_checker_passes(task, action, base):
    # Made through gym.make so that the env has a spec and the checker tries every render mode.
    env = gym.make("cablegym/CableRobot-v0", **task_kwargs(task, action, base))
    gym_check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize(("action", "base"), ACTION_MODES)
def test_sb3_env_checker_passes(task, action, base):
    sb3_check_env(cablegym.CableRobotEnv(**task_kwargs(task, action, base)))


@pytest.mark.parametrize(("action", "base"), ACTION_MODES)
def test_spaces_follow_the_action_mode(action, base):
    env = cablegym.CableRobotEnv(action=action, base=base)
    size = 3 if action == "residual" else 4
    assert env.action_space.shape == (size,)
    assert env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, -1.0)
    np.testing.assert_array_equal(env.action_space.high, 1.0)
    assert env.observation_space.shape == (25 + size,)
    assert env.observation_space.dtype == np.float32


@pytest.mark.parametrize("base", ["smc", "smc_integral", "pid"])
@pytest.mark.parametrize("mass", [1.5, 3.5])
def test_observe_base_command_appends_the_laws_command_and_nothing_else_changes(base, mass):
    options = {"task": "random", "plant": "elastic", "randomize": "full", "base": base}
    options |= {"mass": mass, "payload_change": 0.0}
    plain = cablegym.CableRobotEnv(**options)
    observed = cablegym.CableRobotEnv(**options, observe_base_command=True)
    assert observed.observation_space.shape == (plain.observation_space.shape[0] + 3,)
    a, _ = plain.reset(seed=4)
    b, _ = observed.reset(seed=4)
    np.testing.assert_array_equal(b, np.concatenate([a, np.zeros(3, np.float32)]))
    rng = np.random.default_rng(0)
    lift = []
    for _ in range(200):
        action = rng.uniform(-0.2, 0.2, 3).astype(np.float32)
        a, ra, *_ = plain.step(action)
        b, rb, *_ = observed.step(action)
        np.testing.assert_array_equal(b[: a.size], a)
        assert ra == rb
        lift.append(b[a.size + 1])
    # The nominal 2.5 kg model lifts too much of a light platform and too little of a heavy one,
    # and every law makes up the difference in its y command.
    assert np.sign(np.mean(lift[100:])) == np.sign(mass - 2.5)


@pytest.mark.parametrize(
    ("action", "base", "extra"), [("residual", "smc", {}), ("torque", None, {})]
)
def test_history_length_appends_k_entries_of_error_and_command(action, base, extra):
    size = 3 if action == "residual" else 4
    for k in (0, 1, 8, 32):
        env = cablegym.CableRobotEnv(action=action, base=base, history_length=k, **extra)
        assert env.observation_space.shape == (25 + size + k * (3 + size),)
        obs, _ = env.reset(seed=0)
        assert obs.shape == env.observation_space.shape
        np.testing.assert_array_equal(obs[25 + size :], 0.0)  # nothing before the first step
    observed = cablegym.CableRobotEnv(history_length=2, observe_base_command=True)
    assert observed.observation_space.shape == (25 + 3 + 3 + 2 * 6,)
    assert observed.core.config["history_length"] == 2
    assert type(observed.core.config["history_length"]) is int


@pytest.mark.parametrize("value", [2.5, -1, 33, float("nan")])
def test_history_length_outside_0_to_32_names_the_option_and_its_range(value):
    with pytest.raises(
        cablegym.InvalidParameterError,
        match=r"^invalid history_length = .*: expected an integer in \[0, 32\]$",
    ):
        cablegym.CableRobotEnv(history_length=value)


def test_history_length_takes_a_whole_float_and_refuses_a_bool():
    env = cablegym.CableRobotEnv(history_length=4.0)
    assert env.observation_space.shape == (25 + 3 + 4 * 6,)
    with pytest.raises(TypeError, match="history_length"):
        cablegym.CableRobotEnv(history_length=True)


def test_observe_base_command_needs_a_base_controller():
    with pytest.raises(cablegym.InvalidParameterError, match="observe_base_command"):
        cablegym.CableRobotEnv(base="none", action="torque", observe_base_command=True)


def test_gym_make_circle_gives_a_cable_robot_that_limits_its_own_episodes():
    env = gym.make("cablegym/CableRobot-v0", task="circle")
    assert isinstance(env.unwrapped, cablegym.CableRobotEnv)
    # No TimeLimit: the env truncates after episode_time itself (1000 steps by default).
    assert not has_time_limit(env)
    assert env.spec.max_episode_steps is None
    assert env.unwrapped.core.max_steps == 1000
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    # The circle's reference starts 0.2 m to the right of home, where the robot rests.
    np.testing.assert_allclose(info["tracking_error"], [0.2, 0.0, 0.0])
    obs, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
    assert env.observation_space.contains(obs)
    assert np.isfinite(reward) and not terminated and not truncated
    assert info["time"] == pytest.approx(0.01)


def test_make_vec_with_vector_entry_point_gives_the_native_vector_env():
    envs = gym.make_vec(
        "cablegym/CableRobot-v0", num_envs=8, vectorization_mode="vector_entry_point", task="circle"
    )
    assert isinstance(envs, cablegym.CableRobotVectorEnv)
    assert envs.num_envs == 8
    obs, info = envs.reset(seed=0)
    assert obs.shape == (8, 28) and obs.dtype == np.float32
    obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert obs.shape == (8, 28)
    assert reward.shape == terminated.shape == truncated.shape == (8,)
    assert info["tension"].shape == (8, 4)
    envs.close()


@pytest.mark.parametrize(
    ("name", "task", "steps"),
    [
        ("cablegym/CableRobotStepX-v0", "step_x", 500),
        ("cablegym/CableRobotStepPhi-v0", "step_phi", 500),
        ("cablegym/CableRobotCircle-v0", "circle", 1000),
        ("cablegym/CableRobotRandom-v0", "random", 1000),
    ],
)
def test_registered_variant_tracks_its_task_and_truncates_at_its_step_limit(name, task, steps):
    env = gym.make(name)
    assert not has_time_limit(env)  # the env's episode_time is the only limit
    assert env.spec.max_episode_steps is None
    assert env.unwrapped.core.max_steps == steps
    env.reset(seed=0)
    times = np.linspace(0.0, 10.0, 50)
    expected = cablegym.CableRobotEnv(task=task, mass=(1.5, 3.5))
    expected.reset(seed=0)
    np.testing.assert_array_equal(
        env.unwrapped.core.reference_poses(0, times), expected.core.reference_poses(0, times)
    )


def has_time_limit(env: gym.Env) -> bool:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, gym.wrappers.TimeLimit):
            return True
        env = env.env
    return False


@pytest.mark.parametrize(("kwargs", "steps"), [({}, 500), ({"episode_time": 0.3}, 30)])
def test_wrappers_that_read_the_horizon_see_the_envs_own_given_as_the_docstring_says(kwargs, steps):
    """max_episode_steps = the env's own steps: TimeAwareObservation ends at 1 and sb3-contrib's
    TimeFeatureWrapper at 0 on the step where the env truncates (and its episode_metrics)."""
    from sb3_contrib.common.wrappers import TimeFeatureWrapper

    steps_of = cablegym.CableRobotEnv(task="step_x", **{"episode_time": 5.0} | kwargs)
    assert steps_of.core.max_steps == steps
    make = lambda: gym.make(  # noqa: E731
        "cablegym/CableRobotStepX-v0", max_episode_steps=steps, **kwargs
    )
    timed = gym.wrappers.TimeAwareObservation(make(), normalize_time=True)
    featured = TimeFeatureWrapper(make())
    for env, end in ((timed, 1.0), (featured, 0.0)):
        env.reset(seed=0)
        taken, truncated = 0, False
        while not truncated:
            obs, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
            assert not terminated
            taken += 1
        assert taken == steps and "episode_metrics" in info
        assert obs[-1] == pytest.approx(end)


def test_an_env_made_again_from_its_spec_with_a_longer_episode_runs_it_whole():
    """gym.make(env.spec, episode_time=...) adds no TimeLimit: a spec that held the old horizon
    would cut the new env's episodes there, without episode_metrics."""
    spec = gym.make("cablegym/CableRobotCircle-v0", episode_time=0.5).spec
    again = gym.make(spec, episode_time=0.8)
    assert not has_time_limit(again)
    again.reset(seed=0)
    for _ in range(80):
        *_, terminated, truncated, info = again.step(np.zeros(3, dtype=np.float32))
    assert truncated and not terminated and "episode_metrics" in info


def test_a_pickled_env_keeps_the_spec_gym_make_gave_it():
    env = gym.make("cablegym/CableRobotCircle-v0", episode_time=2.0)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.unwrapped.spec == env.unwrapped.spec
    assert clone.unwrapped.spec.kwargs["episode_time"] == 2.0
    assert pickle.loads(pickle.dumps(cablegym.CableRobotEnv())).spec is None


def test_random_variant_draws_the_mass_from_the_training_range():
    env = gym.make("cablegym/CableRobotRandom-v0")
    masses = np.array([env.reset(seed=s)[1]["mass"] for s in range(20)])
    assert np.all((masses >= 1.5) & (masses <= 3.5))
    assert masses.std() > 0.2  # drawn, not fixed


@pytest.mark.parametrize(
    "kwargs",
    [
        {"task": "random", "mass": (1.5, 3.5), "init_pose_noise": 0.01, "pose_noise": 1e-3},
        {"task": "custom", "reference": REFERENCE, "action": "residual_torque"},
    ],
)
def test_unpickled_env_behaves_like_the_original(kwargs):
    env = cablegym.CableRobotEnv(episode_time=0.2, **kwargs)
    env.reset(seed=1)
    env.step(env.action_space.sample())  # mid-episode state must not matter
    clone = pickle.loads(pickle.dumps(env))
    assert isinstance(clone, cablegym.CableRobotEnv)
    assert_same_rollouts(rollout(clone, seed=5, steps=45), rollout(env, seed=5, steps=45))


def test_same_seed_reproduces_and_another_seed_differs():
    kwargs = {"task": "random", "mass": (1.5, 3.5), "episode_time": 0.2}
    first = rollout(cablegym.CableRobotEnv(**kwargs), seed=3, steps=30)
    assert_same_rollouts(first, rollout(cablegym.CableRobotEnv(**kwargs), seed=3, steps=30))
    other = rollout(cablegym.CableRobotEnv(**kwargs), seed=4, steps=30)
    assert not np.array_equal(first[0][0], other[0][0])


def test_an_episode_that_ends_before_the_metrics_window_is_not_scored_as_perfect():
    # Full reverse torque leaves the workspace in about 0.4 s, before the window's 1 s: its
    # tracking figures cover the steps it ran, not an empty window's perfect 0.
    env = cablegym.CableRobotEnv(action="torque")
    env.reset(seed=0)
    errors = []
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(-np.ones(4, dtype=np.float32))
        errors.append(1e3 * np.hypot(*info["tracking_error"][:2]))
    assert info["termination_reason"] == "workspace" and info["time"] < 1.0
    metrics = info["episode_metrics"]
    assert 0.5 * max(errors) < metrics["max_err_pos_mm"] <= max(errors)
    assert np.sqrt(np.mean(np.square(errors))) / 2 < metrics["rmse_pos_mm"] < max(errors)


@pytest.mark.parametrize("end", ["truncated", "terminated"])
def test_a_step_after_the_episode_ended_is_refused_and_the_metrics_stay_the_episodes(end):
    # Stepping on would run the ended episode further and rescore it (as the vector env with
    # autoreset disabled, and SB3's Monitor, it is refused until a reset).
    # Full reverse torque leaves the workspace in about 0.4 s; the SMC runs to the 0.5 s end.
    action_mode = "residual" if end == "truncated" else "torque"
    env = cablegym.CableRobotEnv(episode_time=0.5, action=action_mode)
    env.reset(seed=0)
    action = np.zeros(3, np.float32) if end == "truncated" else -np.ones(4, np.float32)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(action)
    assert terminated if end == "terminated" else truncated
    metrics = info["episode_metrics"]
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        env.step(action)
    assert env.episode_metrics() == metrics
    env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step(action)
    assert not (terminated or truncated)


def platform_centroid(frame: np.ndarray) -> np.ndarray:
    """(row, column) centroid of the platform's fill colour in ``frame``."""
    mask = np.all(np.abs(frame.astype(int) - np.array(PLATFORM_COLOR)) <= 12, axis=-1)
    rows, cols = np.nonzero(mask)
    assert rows.size > 0, "the platform is not in the frame"
    return np.array([rows.mean(), cols.mean()])


def test_metadata_declares_render_modes_and_fps():
    for env_class in (cablegym.CableRobotEnv, cablegym.CableRobotVectorEnv):
        assert env_class.metadata["render_fps"] > 0
        assert "rgb_array" in env_class.metadata["render_modes"]


def test_rgb_array_render_draws_the_robot_where_it_is():
    env = gym.make("cablegym/CableRobot-v0", task="step_x", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3
    assert frame.dtype == np.uint8
    start = platform_centroid(frame)
    for _ in range(100):  # one second towards the step's target x = 0.2 m
        env.step(np.zeros(3, dtype=np.float32))
    moved = platform_centroid(env.render())
    assert moved[1] - start[1] > 10  # pixels to the right: the frame follows the platform
    assert abs(moved[0] - start[0]) < 5  # and it stays at the same height
    env.close()


def test_render_without_a_render_mode_warns_and_returns_none():
    env = cablegym.CableRobotEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_human_render_mode_steps_headless_and_says_once_that_it_shows_nothing():
    # matplotlib falls back to Agg without a display (as here): no frame is drawn, and the
    # first reset says why.
    env = cablegym.CableRobotEnv(render_mode="human", episode_time=0.05)
    with pytest.warns(UserWarning, match="(?i)render_mode='human' shows nothing: .*'agg'"):
        env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(5):
            env.step(np.zeros(3, dtype=np.float32))
        assert env.render() is None
    assert env._renderer is None  # nothing drawn
    env.close()


def test_vector_env_renders_its_sub_envs_in_one_image():
    envs = cablegym.CableRobotVectorEnv(3, render_mode="rgb_array")
    envs.reset(seed=0)
    image = envs.render_tiles()
    assert image.shape == (480, 480, 3) and image.dtype == np.uint8  # 2 × 2 tiles of 240 px
    for r, c in [(0, 0), (0, 1), (1, 0)]:
        platform_centroid(image[r * 240 : (r + 1) * 240, c * 240 : (c + 1) * 240])
    assert (image[240:, 240:] == 255).all()  # the fourth cell is empty
    envs.close()
