"""The environments behave as Python and Gymnasium lead a user to expect: explicit options beat a
preset, ``base`` follows the action, ``cablegym.sb3`` is an attribute, ``render_fps`` follows
``agent_dt``, ``reset(options=...)`` overrides one episode, the vector env draws its sub-envs,
and the episode length is ``episode_time`` however the env is made."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import cablegym
from cablegym import InvalidParameterError
from cablegym.config import OPTION_DEFAULTS, RANDOMIZE_PRESETS, RESET_OPTIONS, env_options
from cablegym.vector_env import MAX_RENDER_TILES, RENDER_TILE_SIZE


def as_tuple(value):
    return tuple(value) if isinstance(value, list | tuple) else value


PRESET_OPTIONS = [(preset, key) for preset, values in RANDOMIZE_PRESETS.items() for key in values]
# The preset entries that change an option's default: the ones an explicit default must beat.
PRESET_CHANGES = [
    (preset, key)
    for preset, key in PRESET_OPTIONS
    if as_tuple(RANDOMIZE_PRESETS[preset][key]) != as_tuple(env_options()[key])
]


# Explicit beats preset.


def test_every_preset_entry_but_one_changes_a_default():
    # "full" restates payload_time's default (2, 8) s; every other entry changes its option.
    assert sorted(set(PRESET_OPTIONS) - set(PRESET_CHANGES)) == [("full", "payload_time")]


@pytest.mark.parametrize(("preset", "key"), PRESET_CHANGES)
def test_an_explicit_default_beats_the_preset(preset, key):
    """Passing an option's default value explicitly keeps it, whatever the preset would set."""
    default = env_options()[key]
    explicit = env_options(randomize=preset, **{key: OPTION_DEFAULTS[key]})
    assert as_tuple(explicit[key]) == as_tuple(default)
    # The preset still fills every other option of its own.
    for other, value in RANDOMIZE_PRESETS[preset].items():
        if other != key:
            assert as_tuple(explicit[other]) == as_tuple(value), other


@pytest.mark.parametrize(("preset", "key"), PRESET_OPTIONS)
def test_an_explicit_other_value_beats_the_preset(preset, key):
    value = RANDOMIZE_PRESETS[preset][key]
    other = "impulse" if isinstance(value, str) else np.add(value, 0.001).tolist()
    assert as_tuple(env_options(randomize=preset, **{key: other})[key]) == as_tuple(other)


@pytest.mark.parametrize("preset", [p for p, values in RANDOMIZE_PRESETS.items() if values])
def test_a_preset_fills_each_option_not_passed(preset):
    options = env_options(randomize=preset)
    for key, value in RANDOMIZE_PRESETS[preset].items():
        assert as_tuple(options[key]) == as_tuple(value), key


@pytest.mark.parametrize("preset", ["seed", "full"])
def test_an_explicit_mass_keeps_the_presets_mass_range_out(preset):
    assert env_options(randomize=preset, mass=2.5)["mass"] == 2.5
    assert env_options(randomize=preset, mass=3.0)["mass"] == 3.0
    env = cablegym.CableRobotEnv(task="random", randomize=preset, mass=2.5)
    assert [env.reset(seed=s)[1]["mass"] for s in range(5)] == [2.5] * 5


def test_an_explicit_zero_tension_noise_under_full_observes_the_true_tensions():
    def observed_minus_true(**kwargs):
        env = cablegym.CableRobotEnv(task="random", randomize="full", **kwargs)
        env.reset(seed=0)
        obs, *_, info = env.step(np.zeros(3, dtype=np.float32))
        return np.abs(obs[21:25] * 30.0 + 30.0 - info["tension"]).max()

    assert observed_minus_true(tension_noise=0.0) < 1e-4  # float32 rounding only
    assert observed_minus_true() > 0.01  # the preset's 0.5 N noise


# base follows the action.


def test_torque_action_defaults_to_no_base_controller():
    assert cablegym.CableRobotEnv(action="torque").core.config["base"] == "none"
    for action in ("residual", "residual_rate", "residual_torque"):
        assert cablegym.CableRobotEnv(action=action).core.config["base"] == "smc"
    env = gym.make("cablegym/CableRobot-v0", action="torque")
    assert env.action_space.shape == (4,)
    env.reset(seed=0)
    # Zero torque and no controller: the platform falls.
    for _ in range(50):
        *_, terminated, truncated, info = env.step(np.zeros(4, dtype=np.float32))
        if terminated or truncated:
            break
    assert info["tracking_error"][1] > 0.01


def test_an_explicit_base_with_the_torque_action_is_refused_naming_both():
    with pytest.raises(InvalidParameterError, match="base") as excinfo:
        cablegym.CableRobotEnv(action="torque", base="smc")
    assert '"none"' in str(excinfo.value) and "torque" in str(excinfo.value)


# cablegym.sb3 without stable-baselines3 at import.


def fresh_python(code: str) -> str:
    """What ``code`` prints in a new interpreter (whose modules are its own), stripped."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_sb3_is_an_attribute_imported_on_first_use():
    code = (
        "import sys, cablegym\n"
        "assert 'stable_baselines3' not in sys.modules\n"
        "env = cablegym.sb3.CableRobotVecEnv(num_envs=2)\n"
        "assert 'stable_baselines3' in sys.modules\n"
        "print(env.reset().shape)\n"
    )
    assert fresh_python(code) == "(2, 28)"


def test_matplotlib_is_imported_only_when_an_env_first_renders():
    code = (
        "import sys, cablegym\n"
        "assert 'matplotlib' not in sys.modules\n"
        "env = cablegym.CableRobotEnv(render_mode='rgb_array')\n"
        "envs = cablegym.CableRobotVectorEnv(2, render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "assert 'matplotlib' not in sys.modules\n"
        "print(env.render().shape, envs.render()[1].shape, envs.render_tiles().shape)\n"
        "assert 'matplotlib' in sys.modules\n"
    )
    assert fresh_python(code) == "(480, 480, 3) (480, 480, 3) (240, 480, 3)"


def test_a_missing_attribute_of_cablegym_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'sb4'"):
        cablegym.sb4  # noqa: B018


# render_fps follows agent_dt.


@pytest.mark.parametrize("agent_dt", [0.01, 0.02, 0.004])
def test_render_fps_is_one_over_agent_dt(agent_dt):
    single = cablegym.CableRobotEnv(agent_dt=agent_dt)
    vector = cablegym.CableRobotVectorEnv(2, agent_dt=agent_dt)
    made = gym.make("cablegym/CableRobot-v0", agent_dt=agent_dt)
    for env in (single, vector, made):
        assert env.metadata["render_fps"] == pytest.approx(1.0 / agent_dt)
    # The class's metadata (which Gymnasium reads before building an env) is untouched.
    assert cablegym.CableRobotEnv.metadata["render_fps"] == 100


# reset(options=...).


def rollout(env, steps=40, **reset_kwargs):
    obs, info = env.reset(**reset_kwargs)
    out = [obs]
    for _ in range(steps):
        out.append(env.step(np.full(3, 0.1, dtype=np.float32))[0])
    return info, np.array(out)


def test_reset_options_start_the_episode_of_an_env_with_those_options():
    env = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5))
    info, got = rollout(env, seed=7, options={"mass": 3.2, "init_pose_noise": 0.05})
    expected_info, expected = rollout(
        cablegym.CableRobotEnv(task="random", mass=3.2, init_pose_noise=0.05), seed=7
    )
    assert info["mass"] == expected_info["mass"] == 3.2
    np.testing.assert_array_equal(got, expected)


def test_reset_options_hold_for_one_episode():
    env = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5))
    _, plain = rollout(env, seed=3)
    assert env.reset(seed=3, options={"mass": 3.4})[1]["mass"] == 3.4
    # Back to the env's own options and stream: the same episode as before the override.
    _, again = rollout(env, seed=3)
    np.testing.assert_array_equal(plain, again)
    assert env.reset(options={})[1]["mass"] != 3.4  # an empty dict overrides nothing


def test_reset_options_without_a_seed_follow_the_envs_seed():
    def masses_and_obs():
        env = cablegym.CableRobotEnv(task="random", init_pose_noise=0.05)
        env.reset(seed=11)
        return [rollout(env, options={"mass": 2.0})[1] for _ in range(2)]

    first, second = masses_and_obs(), masses_and_obs()
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert not np.array_equal(first[0], first[1])  # each seedless reset draws anew


def test_reset_options_refuse_unknown_keys_naming_the_valid_ones():
    env = cablegym.CableRobotEnv()
    for key in ("massa", "agent_dt", "action", "seed"):
        with pytest.raises(ValueError, match=f"unknown key '{key}'") as excinfo:
            env.reset(options={key: 1})
        assert all(name in str(excinfo.value) for name in RESET_OPTIONS)
    with pytest.raises(TypeError, match="must be a dict"):
        env.reset(options=[("mass", 3.0)])


def test_a_bad_reset_option_value_is_refused_and_leaves_the_env_as_it_was():
    env = cablegym.CableRobotEnv(task="random")
    _, plain = rollout(env, seed=5)
    with pytest.raises(InvalidParameterError, match="mass"):
        env.reset(seed=5, options={"mass": -1.0})
    with pytest.raises(TypeError, match="option mass must be a number"):
        env.reset(seed=5, options={"mass": "3"})
    _, again = rollout(env, seed=5)
    np.testing.assert_array_equal(plain, again)


def test_a_nan_mass_or_init_pose_is_refused_as_the_constructor_refuses_a_nan_mass():
    # NaN is the vector env's "keep this sub-env's draw"; a single env has no use for it.
    env = cablegym.CableRobotEnv(task="random", mass=(1.5, 3.5), init_pose_noise=0.05)
    _, plain = rollout(env, seed=5)
    with pytest.raises(InvalidParameterError) as constructor:
        cablegym.CableRobotEnv(mass=float("nan"))
    with pytest.raises(InvalidParameterError) as reset:
        env.reset(seed=5, options={"mass": float("nan")})
    assert str(reset.value) == str(constructor.value)
    with pytest.raises(InvalidParameterError, match="invalid mass = NaN"):
        env.reset(options={"mass": np.float32("nan")})
    with pytest.raises(InvalidParameterError, match="invalid init_pose"):
        env.reset(seed=5, options={"init_pose": [np.nan] * 3})
    with pytest.raises(InvalidParameterError, match="invalid init_pose"):
        env.reset(seed=5, options={"init_pose": [np.nan] * 3, "mass": 3.0})
    _, again = rollout(env, seed=5)
    np.testing.assert_array_equal(plain, again)


def test_every_reset_option_is_an_env_option_that_keeps_the_spaces():
    env = cablegym.CableRobotEnv()
    values = {
        "mass": (2.0, 3.0),
        "inertia": (0.04, 0.06),
        "viscous_friction": (0.0, 0.002),
        "coulomb_friction": 0.01,
        "cable_stiffness": 9e4,
        "anchor_error": 0.002,
        "measurement_delay": 0.002,
        "init_pose": (0.05, -0.02, 0.01),
        "init_pose_noise": 0.01,
        "pose_noise": 1e-4,
        "velocity_noise": 1e-4,
        "tension_noise": 0.5,
        "disturbance": "step",
        "disturbance_wrench": (1.0, 0.0, 0.0),
        "disturbance_time": 0.05,
        "disturbance_duration": 0.2,
        "disturbance_frequency": 2.0,
        "payload_change": 0.3,
        "payload_time": 0.05,
        "task": "step_x",
        "reference": None,
    }
    assert sorted(values) == sorted(RESET_OPTIONS)
    for key, value in values.items():
        obs, _ = env.reset(seed=0, options={key: value})
        assert obs.shape == env.observation_space.shape, key
        env.step(np.zeros(3, dtype=np.float32))


def test_vector_env_reset_refuses_options_other_than_its_own():
    envs = cablegym.CableRobotVectorEnv(2)
    with pytest.raises(ValueError, match="unknown key 'inertia'.*reset_mask.*mass.*init_pose"):
        envs.reset(seed=0, options={"inertia": 0.06})
    envs.reset(seed=0, options={"reset_mask": np.array([True, False])})


def test_vector_env_reset_options_must_be_a_dict_as_for_the_single_env():
    envs = cablegym.CableRobotVectorEnv(2)
    for options in ([1], [], ("mass", 3.0)):
        with pytest.raises(TypeError, match="reset options must be a dict or None, got"):
            envs.reset(seed=0, options=options)


def test_vector_env_reset_gives_a_number_mass_to_every_sub_env():
    envs = cablegym.CableRobotVectorEnv(3, task="random", mass=(1.5, 3.5))
    twin = cablegym.CableRobotVectorEnv(3, task="random", mass=(1.5, 3.5))
    obs, info = envs.reset(seed=0, options={"mass": 3.0})
    expected, _ = twin.reset(seed=0, options={"mass": [3.0, 3.0, 3.0]})
    assert list(info["mass"]) == [3.0] * 3
    np.testing.assert_array_equal(obs, expected)
    mask = np.array([False, True, False])
    _, info = envs.reset(options={"mass": 2.0, "reset_mask": mask})
    assert info["mass"][1] == 2.0 and list(info["_mass"]) == [False, True, False]
    shape = r"option mass must be a number or an array of shape \(num_envs,\) = \(3,\)"
    with pytest.raises(cablegym.InvalidShapeError, match=rf"{shape}, got shape \(2,\)"):
        envs.reset(options={"mass": [3.0, 3.0]})
    with pytest.raises(TypeError, match=rf"{shape} of numbers, got dtype bool"):
        envs.reset(options={"mass": True})


def sb3_pair(n: int = 3):
    """A CableRobotVecEnv and SB3's DummyVecEnv over CableRobotEnv, alike and seeded alike."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    kwargs = {"task": "random", "mass": (1.5, 3.5), "episode_time": 0.05}
    native = cablegym.sb3.CableRobotVecEnv(n, **kwargs)
    dummy = DummyVecEnv([lambda: cablegym.CableRobotEnv(**kwargs)] * n)
    native.seed(4)
    dummy.seed(4)
    return native, dummy


def assert_reset_infos_alike(native, dummy):
    for mine, theirs in zip(native.reset_infos, dummy.reset_infos, strict=True):
        assert sorted(mine) == sorted(theirs)
        for key in theirs:
            np.testing.assert_array_equal(mine[key], theirs[key], err_msg=key)


@pytest.mark.parametrize(
    "options",
    [
        {"mass": 3.0},
        [{"mass": 2.0}, None, {"init_pose": (0.01, 0.0, 0.02), "mass": 1.7}],
    ],
)
def test_sb3_vec_env_reset_options_start_the_episodes_dummy_vec_env_starts(options):
    """set_options' mass and init_pose, for one reset alone, as SB3's DummyVecEnv passes them
    to CableRobotEnv.reset (they were refused, and the refusal stopped every later reset)."""
    native, dummy = sb3_pair()
    for env in (native, dummy):
        env.set_options(options)
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    assert_reset_infos_alike(native, dummy)
    assert native.reset_infos[0]["mass"] == (2.0 if isinstance(options, list) else 3.0)
    # Used once: the next reset draws its masses again, as the DummyVecEnv's does.
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    assert_reset_infos_alike(native, dummy)
    assert native.reset_infos[0]["mass"] not in (2.0, 3.0)


def test_sb3_vec_env_reset_infos_hold_what_the_single_envs_reset_and_autoreset_give():
    native, dummy = sb3_pair()
    native.reset()
    dummy.reset()
    assert_reset_infos_alike(native, dummy)
    for _ in range(12):  # 5-step episodes: two auto-resets
        actions = np.zeros((3, 3), dtype=np.float32)
        native.step(actions)
        dummy.step(actions)
        assert_reset_infos_alike(native, dummy)


@pytest.mark.parametrize(
    ("options", "error", "message"),
    [
        ({"task": "step_x"}, ValueError, "unknown key 'task' for sub-env 0"),
        ({"mass": float("nan")}, cablegym.InvalidParameterError, "mass must be finite"),
        ({"mass": -1.0}, cablegym.InvalidParameterError, r"mass = -1"),
        ({"mass": "3"}, TypeError, "mass must be a number"),
        ({"mass": (1.5, 2.0)}, TypeError, "mass must be a number per sub-env"),
        ({"init_pose": (0.0, 0.0)}, cablegym.InvalidShapeError, "init_pose must have shape"),
        ([{"mass": 3.0}], TypeError, "a list of 2 dicts"),
    ],
)
def test_sb3_vec_env_refuses_bad_reset_options_once(options, error, message):
    envs = cablegym.sb3.CableRobotVecEnv(2)
    envs.set_options(options)
    with pytest.raises(error, match=message):
        envs.reset()
    envs.reset()  # the options were used up by the refused reset


# The vector env's render.


def tiles(image, columns):
    rows = image.shape[0] // RENDER_TILE_SIZE
    return [
        image[r * RENDER_TILE_SIZE : (r + 1) * RENDER_TILE_SIZE][
            :, c * RENDER_TILE_SIZE : (c + 1) * RENDER_TILE_SIZE
        ]
        for r in range(rows)
        for c in range(columns)
    ]


def test_vector_render_tiles_every_sub_env():
    envs = cablegym.CableRobotVectorEnv(5, render_mode="rgb_array", init_pose_noise=0.1)
    envs.reset(seed=[0, 0, 1, 2, 3])
    image = envs.render_tiles()
    assert image.shape == (2 * RENDER_TILE_SIZE, 3 * RENDER_TILE_SIZE, 3)
    cells = tiles(image, 3)
    np.testing.assert_array_equal(cells[0], cells[1])  # the same seed, the same picture
    for i in (2, 3, 4):
        assert not np.array_equal(cells[0], cells[i]), i  # other initial poses
    assert (cells[5] == 255).all()  # the empty sixth cell
    envs.close()


def test_vector_render_draws_at_most_max_render_tiles():
    envs = cablegym.CableRobotVectorEnv(MAX_RENDER_TILES + 3, render_mode="rgb_array")
    envs.reset(seed=0)
    image = envs.render_tiles()
    assert image.shape == (4 * RENDER_TILE_SIZE, 4 * RENDER_TILE_SIZE, 3)
    assert not any((cell == 255).all() for cell in tiles(image, 4))
    assert cablegym.CableRobotVectorEnv(2).render_tiles() is None  # no render_mode
    assert cablegym.CableRobotVectorEnv(2).render() is None


def test_vector_render_gives_each_sub_envs_frame_as_a_single_env_draws_it():
    kwargs = {"task": "random", "init_pose_noise": 0.1, "render_mode": "rgb_array"}
    envs = cablegym.CableRobotVectorEnv(3, **kwargs)
    singles = [cablegym.CableRobotEnv(**kwargs) for _ in range(3)]
    envs.reset(seed=4)
    for i, env in enumerate(singles):
        env.reset(seed=4 + i)
    actions = np.zeros((3, 3), dtype=np.float32)
    for _ in range(20):
        envs.step(actions)
        for env in singles:
            env.step(actions[0])
    frames = envs.render()
    assert isinstance(frames, tuple) and len(frames) == 3
    for frame, env in zip(frames, singles, strict=True):
        np.testing.assert_array_equal(frame, env.render())


def test_gymnasiums_vector_record_video_records_the_vector_env(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers.vector import RecordVideo

    folder = tmp_path / "videos"  # one that does not exist yet (else RecordVideo warns)
    envs = RecordVideo(
        cablegym.CableRobotVectorEnv(2, render_mode="rgb_array", episode_time=0.1),
        str(folder),
        episode_trigger=lambda episode: episode == 0,
    )
    envs.reset(seed=0)
    for _ in range(12):  # past the 10-step episode: its video is written at the next reset
        envs.step(np.zeros((2, 3), dtype=np.float32))
    envs.close()
    assert [p.suffix for p in folder.iterdir()] == [".mp4"]


# The episode length is episode_time.


@pytest.mark.parametrize(
    ("name", "kwargs", "steps"),
    [
        ("cablegym/CableRobot-v0", {"episode_time": 20.0}, 2000),
        ("cablegym/CableRobot-v0", {"episode_time": 3.0, "agent_dt": 0.02}, 150),
        ("cablegym/CableRobotStepX-v0", {}, 500),
        ("cablegym/CableRobotStepX-v0", {"episode_time": 12.0}, 1200),
        ("cablegym/CableRobotRandom-v0", {}, 1000),
    ],
)
def test_gym_make_runs_episode_time_and_ends_with_episode_metrics(name, kwargs, steps):
    env = gym.make(name, **kwargs)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    taken, truncated = 0, False
    while not truncated and taken <= steps:
        _, _, terminated, truncated, info = env.step(action)
        assert not terminated
        taken += 1
    assert taken == steps
    assert info["episode_metrics"]["rmse_pos_mm"] > 0.0
    assert info["time"] == pytest.approx(steps * kwargs.get("agent_dt", 0.01))


def test_make_vec_runs_episode_time_too():
    envs = gym.make_vec(
        "cablegym/CableRobot-v0", 2, vectorization_mode="vector_entry_point", episode_time=0.5
    )
    envs.reset(seed=0)
    truncated = [envs.step(np.zeros((2, 3), dtype=np.float32))[3].all() for _ in range(50)]
    assert truncated == [False] * 49 + [True]
