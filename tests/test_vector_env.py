"""CableRobotVectorEnv: equivalence with single envs, determinism and the autoreset modes."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import cablegym
from helpers import biased_actions

# Short episodes (30 steps) so that every test crosses episode boundaries; a strong residual so
# that the biased actions below push most robots out of the workspace (terminations at
# different times in different sub-envs) while the others reach truncation.
RANDOM_TASK = {
    "task": "random",
    "mass": (1.5, 3.5),
    "episode_time": 0.3,
    "residual_scale": 50.0,
    "init_pose_noise": 0.01,
    "pose_noise": 1e-3,
    "tension_noise": 0.1,
}


def assert_info_row_equal(batched: dict, i: int, single: dict) -> None:
    """Sub-env i's entries of a vector info equal a single env's info, key for key."""
    own = [k for k in batched if not k.startswith(("_", "final_"))]
    present = {k for k in own if batched[f"_{k}"][i]}
    assert present == set(single)
    for key, value in single.items():
        if isinstance(value, dict):
            for name, v in value.items():
                assert batched[key][name][i] == v, (key, name)
        else:
            np.testing.assert_array_equal(batched[key][i], value, err_msg=key)


def run_batch(n: int, steps: int, seed: int = 11, **kwargs) -> dict[str, np.ndarray]:
    """Observations, rewards and flags of a NEXT_STEP batch under fixed random actions."""
    envs = cablegym.CableRobotVectorEnv(n, **{**RANDOM_TASK, **kwargs})
    obs, _ = envs.reset(seed=seed)
    actions = biased_actions(np.random.default_rng(0), 64, steps)[:, :n]
    out = {"obs": [obs], "reward": [], "terminated": [], "truncated": []}
    for a in actions:
        obs, reward, terminated, truncated, _ = envs.step(a)
        for key, value in zip(out, (obs, reward, terminated, truncated), strict=True):
            out[key].append(value)
    return {key: np.array(value) for key, value in out.items()}


def test_make_vec_matches_single_envs_across_autoresets():
    n, seed, steps = 4, 7, 70
    envs = gym.make_vec(
        "cablegym/CableRobot-v0", num_envs=n, vectorization_mode="vector_entry_point", **RANDOM_TASK
    )
    singles = [gym.make("cablegym/CableRobot-v0", **RANDOM_TASK) for _ in range(n)]
    obs, info = envs.reset(seed=seed)
    for i, env in enumerate(singles):
        single_obs, single_info = env.reset(seed=seed + i)
        np.testing.assert_array_equal(obs[i], single_obs)
        assert_info_row_equal(info, i, single_info)
    done = np.zeros(n, dtype=bool)
    ends = terminations = 0
    for actions in biased_actions(np.random.default_rng(1), n, steps):
        obs, reward, terminated, truncated, info = envs.step(actions)
        for i, env in enumerate(singles):
            if done[i]:  # NEXT_STEP: this step is the reset
                single_obs, single_info = env.reset()
                expected = (single_obs, 0.0, False, False, single_info)
            else:
                expected = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], expected[0])
            assert (reward[i], terminated[i], truncated[i]) == expected[1:4]
            assert_info_row_equal(info, i, expected[4])
        done = terminated | truncated
        ends += done.sum()
        terminations += terminated.sum()
    assert terminations > 0 and ends > terminations  # both kinds of episode end were crossed


def test_seed_list_gives_each_sub_env_its_own_seed():
    seeds = [11, 3, 99]
    envs = cablegym.CableRobotVectorEnv(3, **RANDOM_TASK)
    obs, info = envs.reset(seed=seeds)
    for i, seed in enumerate(seeds):
        single_obs, single_info = cablegym.CableRobotEnv(**RANDOM_TASK).reset(seed=seed)
        np.testing.assert_array_equal(obs[i], single_obs)
        assert info["mass"][i] == single_info["mass"]


def test_a_none_in_the_seed_list_continues_that_sub_envs_stream():
    # As SyncVectorEnv's sub-envs reset with seed=None: sub-env 1 goes on from its seed 6.
    envs = cablegym.CableRobotVectorEnv(2, **RANDOM_TASK)
    envs.reset(seed=5)
    obs, info = envs.reset(seed=[11, None])
    single = cablegym.CableRobotEnv(**RANDOM_TASK)
    single.reset(seed=6)
    continued_obs, continued_info = single.reset()
    np.testing.assert_array_equal(obs[1], continued_obs)
    assert info["mass"][1] == continued_info["mass"]
    seeded_obs, seeded_info = cablegym.CableRobotEnv(**RANDOM_TASK).reset(seed=11)
    np.testing.assert_array_equal(obs[0], seeded_obs)
    assert info["mass"][0] == seeded_info["mass"]


def test_a_refused_reset_with_a_none_in_the_seed_list_leaves_every_sub_env_as_it_was():
    # The seeded and the continuing sub-envs reset in two parts; a pose the second refuses
    # puts the first back too.
    envs = cablegym.CableRobotVectorEnv(3, **RANDOM_TASK)
    envs.reset(seed=5)
    for _ in range(3):
        envs.step(np.zeros((3, 3), dtype=np.float32))
    before = envs.snapshot()
    poses = [[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    with pytest.raises(cablegym.InvalidParameterError, match="init_pose"):
        envs.reset(seed=[100, None, 102], options={"init_pose": poses})
    assert envs.snapshot()["core"] == before["core"]


def test_arrays_the_caller_changes_in_place_change_nothing_in_the_env():
    # A masked reset gives the other sub-envs' observations as they were, whatever the caller
    # did to the arrays the env returned.
    envs = cablegym.CableRobotVectorEnv(2, autoreset_mode=AutoresetMode.DISABLED, episode_time=0.5)
    obs, info = envs.reset(seed=0)
    for _ in range(5):
        obs, *_, info = envs.step(np.zeros((2, 3), dtype=np.float32))
    kept = obs[1].copy()
    obs *= 0
    info["tension"][:] = 0
    again, _ = envs.reset(options={"reset_mask": np.array([True, False])})
    np.testing.assert_array_equal(again[1], kept)
    assert (envs.snapshot()["info"][1] != 0).any()


def test_each_info_mask_is_an_array_of_its_own_not_the_reset_mask():
    """Gymnasium gives each key its own mask; one array shared by every key (and, after a
    masked reset, the caller's reset_mask itself) turned an edit of one into an edit of all."""
    envs = cablegym.CableRobotVectorEnv(3, episode_time=0.02)
    envs.reset(seed=0)
    mask = np.array([True, False, False])
    _, info = envs.reset(options={"reset_mask": mask})
    mask[:] = [False, True, True]
    assert list(info["_mass"]) == [True, False, False]
    info["_mass"][0] = False
    assert info["_tension"][0]
    for _ in range(2):  # the second step ends every episode
        *_, info = envs.step(np.zeros((3, 3), dtype=np.float32))
    info["_episode_metrics"][0] = False
    info["episode_metrics"]["_rmse_pos_mm"][1] = False
    assert info["_tension"].all() and info["episode_metrics"]["_rmse_phi_mrad"].all()


def test_call_and_get_attr_give_what_sync_vector_envs_sub_envs_give():
    n = 3
    reference = SyncVectorEnv([lambda: cablegym.CableRobotEnv(**RANDOM_TASK) for _ in range(n)])
    envs = gym.make_vec("cablegym/CableRobot-v0", num_envs=n, **RANDOM_TASK)  # the native env
    for name in ("observation_space", "action_space", "render_mode"):
        assert envs.get_attr(name) == reference.get_attr(name)
    assert envs.call("episode_metrics") == reference.call("episode_metrics") == (None,) * n
    reference.reset(seed=4)
    envs.reset(seed=4)
    for actions in biased_actions(np.random.default_rng(3), n, 70):
        reference.step(actions)
        envs.step(actions)
    ended = reference.call("episode_metrics")
    assert all(m is not None for m in ended)
    assert envs.call("episode_metrics") == ended
    with pytest.raises(AttributeError, match="no attribute 'reset' of their own"):
        envs.call("reset")
    with pytest.raises(TypeError, match="takes no arguments"):
        envs.call("episode_metrics", 0)
    with pytest.raises(AttributeError, match="no settable attribute 'mass'"):
        envs.set_attr("mass", 3.0)


def test_a_numpy_integer_seed_seeds_np_random_as_a_python_one_does():
    # np_random follows an np.int64 seed as it follows an int (the sub-envs' seeds do anyway).
    envs = cablegym.CableRobotVectorEnv(2, **RANDOM_TASK)
    envs.reset(seed=9)
    python = envs.np_random.random()
    envs.reset(seed=5)
    envs.reset(seed=np.int64(9))
    assert envs.np_random_seed == 9 and envs.np_random.random() == python


def test_make_vec_truncates_after_as_many_steps_as_gym_make():
    # agent_dt = 0.02 s: the 10 s default episode is 500 steps, under the registered 1000.
    kwargs = {"agent_dt": 0.02}
    envs = gym.make_vec(
        "cablegym/CableRobot-v0", num_envs=2, vectorization_mode="vector_entry_point", **kwargs
    )
    single = gym.make("cablegym/CableRobot-v0", **kwargs)

    def steps_to_truncation(step, action) -> int:
        for k in range(1, 2000):
            if np.any(step(action)[3]):
                return k
        raise AssertionError("never truncated")

    single.reset(seed=0)
    envs.reset(seed=0)
    expected = steps_to_truncation(single.step, np.zeros(3, dtype=np.float32))
    assert expected == 500
    assert steps_to_truncation(envs.step, np.zeros((2, 3), dtype=np.float32)) == expected


def test_make_vec_honours_a_shorter_max_episode_steps():
    envs = gym.make_vec(
        "cablegym/CableRobot-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        max_episode_steps=7,
    )
    envs.reset(seed=0)
    truncated = [envs.step(np.zeros((2, 3), dtype=np.float32))[3].all() for _ in range(7)]
    assert truncated == [False] * 6 + [True]


@pytest.mark.parametrize("steps", ["5", True, 7.9, 7.0, "abc", [7]])
def test_max_episode_steps_of_another_type_is_a_type_error_naming_it(steps):
    with pytest.raises(TypeError, match="max_episode_steps must be an integer >= 1 or None, got"):
        cablegym.CableRobotVectorEnv(2, max_episode_steps=steps)


@pytest.mark.parametrize("steps", [0, -3])
def test_max_episode_steps_below_one_is_refused_naming_it_not_episode_time(steps):
    message = rf"^max_episode_steps must be an integer >= 1 or None, got {steps}$"
    with pytest.raises(cablegym.InvalidParameterError, match=message):
        cablegym.CableRobotVectorEnv(2, max_episode_steps=steps)


def test_same_seed_gives_identical_trajectories_across_runs():
    first, second = run_batch(64, 60), run_batch(64, 60)
    for key in first:
        np.testing.assert_array_equal(first[key], second[key], err_msg=key)
    assert first["terminated"].any()  # the runs cross terminations and autoresets


def test_another_seed_gives_other_trajectories():
    assert not np.array_equal(run_batch(8, 10, seed=1)["obs"], run_batch(8, 10, seed=2)["obs"])


@pytest.mark.parametrize("k", [1, 5, 40])
def test_first_k_envs_of_a_batch_of_64_equal_a_batch_of_k(k):
    big, small = run_batch(64, 60), run_batch(k, 60)
    for key in big:
        np.testing.assert_array_equal(big[key][:, :k], small[key], err_msg=key)


def test_trajectories_do_not_depend_on_the_thread_count():
    # 64 robots: above the 32 from which the Rust batch splits the work across threads.
    one, two = run_batch(64, 60, num_threads=1), run_batch(64, 60, num_threads=2)
    for key in one:
        np.testing.assert_array_equal(one[key], two[key], err_msg=key)


@pytest.mark.parametrize(
    "mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED]
)
def test_metadata_declares_the_autoreset_mode(mode):
    envs = cablegym.CableRobotVectorEnv(2, autoreset_mode=mode)
    assert envs.metadata["autoreset_mode"] == mode
    assert envs.autoreset_mode == mode
    made = gym.make_vec(
        "cablegym/CableRobot-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
    )
    assert made.metadata["autoreset_mode"] == mode


def test_next_step_autoreset_returns_the_reset_obs_with_zero_reward_and_no_flags():
    envs = cablegym.CableRobotVectorEnv(3, task="circle", episode_time=0.05)
    first_obs, _ = envs.reset(seed=0)
    zeros = np.zeros((3, 3), dtype=np.float32)
    for _ in range(4):
        assert not envs.step(zeros)[3].any()
    _, reward, terminated, truncated, info = envs.step(zeros)
    assert truncated.all() and not terminated.any() and np.all(reward != 0.0)
    assert info["_episode_metrics"].all()
    obs, reward, terminated, truncated, info = envs.step(zeros)
    # The circle starts at rest at home every episode: the reset obs is the first one again.
    np.testing.assert_array_equal(obs, first_obs)
    np.testing.assert_array_equal(reward, 0.0)
    assert not terminated.any() and not truncated.any()
    np.testing.assert_array_equal(info["time"], 0.0)
    assert "episode_metrics" not in info


def assert_infos_match(expected: dict, actual: dict) -> None:
    """The same keys and masks, and equal entries wherever ``expected``'s masks are set."""
    assert expected.keys() == actual.keys()
    for key, value in expected.items():
        if isinstance(value, dict):
            assert_infos_match(value, actual[key])
        elif key.startswith("_"):
            np.testing.assert_array_equal(actual[key], value, err_msg=key)
        elif key == "final_obs":
            for e, a in zip(value, actual[key], strict=True):
                assert (e is None and a is None) or np.array_equal(e, a)
        else:
            mask = expected[f"_{key}"]
            if value.dtype != object:  # Gymnasium keeps strings in object arrays
                assert actual[key].dtype == value.dtype, key
            np.testing.assert_array_equal(actual[key][mask], value[mask], err_msg=key)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_matches_gymnasium_sync_vector_env(mode):
    n = 5
    reference = SyncVectorEnv(
        [lambda: cablegym.CableRobotEnv(**RANDOM_TASK) for _ in range(n)], autoreset_mode=mode
    )
    envs = cablegym.CableRobotVectorEnv(n, autoreset_mode=mode, **RANDOM_TASK)
    expected, actual = reference.reset(seed=4), envs.reset(seed=4)
    np.testing.assert_array_equal(actual[0], expected[0])
    assert_infos_match(expected[1], actual[1])
    partial_ends = 0
    for actions in biased_actions(np.random.default_rng(3), n, 70):
        expected, actual = reference.step(actions), envs.step(actions)
        for e, a in zip(expected[:4], actual[:4], strict=True):
            np.testing.assert_array_equal(a, e)
        assert_infos_match(expected[4], actual[4])
        done = expected[2] | expected[3]
        partial_ends += done.any() and not done.all()
    assert partial_ends > 0  # episodes ended at different steps in different sub-envs


def test_same_step_autoreset_returns_the_reset_obs_and_the_last_one_in_final_obs():
    n = 5
    envs = cablegym.CableRobotVectorEnv(n, autoreset_mode=AutoresetMode.SAME_STEP, **RANDOM_TASK)
    singles = [cablegym.CableRobotEnv(**RANDOM_TASK) for _ in range(n)]
    envs.reset(seed=8)
    for i, env in enumerate(singles):
        env.reset(seed=8 + i)
    ends = 0
    for actions in biased_actions(np.random.default_rng(4), n, 50):
        obs, reward, terminated, truncated, info = envs.step(actions)
        for i, env in enumerate(singles):
            last = env.step(actions[i])
            assert (reward[i], terminated[i], truncated[i]) == last[1:4]
            if last[2] or last[3]:
                ends += 1
                assert info["_final_obs"][i] and info["_final_info"][i]
                np.testing.assert_array_equal(info["final_obs"][i], last[0])
                final_info = info["final_info"]
                assert final_info["termination_reason"][i] == last[4]["termination_reason"]
                for name, value in last[4]["episode_metrics"].items():
                    assert final_info["episode_metrics"][name][i] == value
                reset_obs, reset_info = env.reset()
                np.testing.assert_array_equal(obs[i], reset_obs)
                assert_info_row_equal(info, i, reset_info)
            else:
                assert "final_obs" not in info or info["final_obs"][i] is None
                np.testing.assert_array_equal(obs[i], last[0])
                assert_info_row_equal(info, i, last[4])
    assert ends >= n


def test_disabled_autoreset_waits_for_a_reset_mask():
    n = 6
    envs = cablegym.CableRobotVectorEnv(n, autoreset_mode=AutoresetMode.DISABLED, **RANDOM_TASK)
    singles = [cablegym.CableRobotEnv(**RANDOM_TASK) for _ in range(n)]
    envs.reset(seed=5)
    for i, env in enumerate(singles):
        env.reset(seed=5 + i)
    partial_resets = 0
    for actions in biased_actions(np.random.default_rng(5), n, 60):
        obs, reward, terminated, truncated, info = envs.step(actions)
        for i, env in enumerate(singles):
            expected = env.step(actions[i])
            np.testing.assert_array_equal(obs[i], expected[0])
            assert (reward[i], terminated[i], truncated[i]) == expected[1:4]
        done = terminated | truncated
        if not done.any():
            continue
        with pytest.raises(RuntimeError, match="reset_mask"):
            envs.step(actions)  # refused, and nothing advanced (the singles check that)
        before = obs.copy()
        obs, info = envs.reset(options={"reset_mask": done})
        for i, env in enumerate(singles):
            if done[i]:
                reset_obs, reset_info = env.reset()
                np.testing.assert_array_equal(obs[i], reset_obs)
                assert_info_row_equal(info, i, reset_info)
            else:
                np.testing.assert_array_equal(obs[i], before[i])
        np.testing.assert_array_equal(info["_tension"], done)
        partial_resets += not done.all()
    assert partial_resets > 0


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_history_holds_each_episodes_earlier_errors_and_commands_across_autoresets(mode):
    # Entry j of k (oldest first) of an episode's observation t is the error block (0-2) and
    # the previous-action block (25-27) of its observation t - k + j, zeros before its first.
    n, k = 6, 4
    options = {**RANDOM_TASK, "action_filter_time": 0.02}
    envs = cablegym.CableRobotVectorEnv(n, autoreset_mode=mode, history_length=k, **options)
    plain = cablegym.CableRobotVectorEnv(n, autoreset_mode=mode, **options)
    assert envs.single_observation_space.shape == (28 + k * 6,)
    obs, _ = envs.reset(seed=5)
    np.testing.assert_array_equal(obs[:, :28], plain.reset(seed=5)[0])
    episodes = [[[row]] for row in obs]
    ended = np.zeros(n, dtype=bool)
    for actions in biased_actions(np.random.default_rng(2), n, 80):
        obs, _, terminated, truncated, info = envs.step(actions)
        np.testing.assert_array_equal(obs[:, :28], plain.step(actions)[0])
        done = terminated | truncated
        for i in range(n):
            if mode == AutoresetMode.SAME_STEP and done[i]:
                episodes[i][-1].append(info["final_obs"][i])
                episodes[i].append([obs[i]])
            elif mode == AutoresetMode.NEXT_STEP and ended[i]:
                episodes[i].append([obs[i]])
            else:
                episodes[i][-1].append(obs[i])
        ended = done
    resets = 0
    for robot in episodes:
        resets += len(robot) - 1
        for episode in robot:
            for t, row in enumerate(episode):
                history = row[28:].reshape(k, 6)
                for j, entry in enumerate(history):
                    earlier = t - k + j
                    if earlier < 0:
                        np.testing.assert_array_equal(entry, 0.0)
                    else:
                        seen = episode[earlier]
                        np.testing.assert_array_equal(
                            entry, np.concatenate([seen[:3], seen[25:28]])
                        )
    assert resets >= n  # every sub-env crossed an episode's end


@pytest.mark.parametrize("given", ["SameStep", "same_step", "SAME_STEP", AutoresetMode.SAME_STEP])
def test_autoreset_mode_takes_the_mode_its_value_or_its_name(given):
    assert cablegym.CableRobotVectorEnv(1, autoreset_mode=given).autoreset_mode == (
        AutoresetMode.SAME_STEP
    )


def test_an_unknown_autoreset_mode_names_the_valid_ones():
    with pytest.raises(
        cablegym.UnknownChoiceError, match="autoreset_mode must be one of NEXT_STEP"
    ):
        cablegym.CableRobotVectorEnv(1, autoreset_mode="same")
    with pytest.raises(TypeError, match="autoreset_mode must be an AutoresetMode or a str"):
        cablegym.CableRobotVectorEnv(1, autoreset_mode=1)
