"""cablegym.sb3.CableRobotVecEnv: the stable-baselines3 VecEnv protocol, wrappers and training."""

import copy
import pickle
import warnings

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

import cablegym
from cablegym.sb3 import CableRobotVecEnv
from helpers import biased_actions

# 30-step episodes; the strong residual lets biased actions end some episodes by termination.
KWARGS = {
    "task": "random",
    "mass": (1.5, 3.5),
    "episode_time": 0.3,
    "residual_scale": 50.0,
    "pose_noise": 1e-3,
}


def test_construction_warns_nothing():
    # VecEnv.__init__ warns (an error under -W error) when the env has no render_mode.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = CableRobotVecEnv(2)
    assert env.render_mode is None


def test_episode_ends_carry_terminal_observation_and_timelimit_flag():
    # Against the Gymnasium vector env in SAME_STEP mode, the other path over the same core.
    n = 5
    env = CableRobotVecEnv(n, **KWARGS)
    reference = cablegym.CableRobotVectorEnv(n, autoreset_mode=AutoresetMode.SAME_STEP, **KWARGS)
    env.seed(6)
    obs = env.reset()
    np.testing.assert_array_equal(obs, reference.reset(seed=6)[0])
    truncations = terminations = 0
    for actions in biased_actions(np.random.default_rng(0), n, 70):
        obs, reward, done, infos = env.step(actions)
        ref_obs, ref_reward, terminated, truncated, ref_info = reference.step(actions)
        np.testing.assert_array_equal(obs, ref_obs)
        np.testing.assert_array_equal(reward, ref_reward)
        np.testing.assert_array_equal(done, terminated | truncated)
        for i, info in enumerate(infos):
            if not done[i]:
                assert "terminal_observation" not in info and "TimeLimit.truncated" not in info
                continue
            np.testing.assert_array_equal(info["terminal_observation"], ref_info["final_obs"][i])
            assert info["TimeLimit.truncated"] == bool(truncated[i])
            final_info = ref_info["final_info"]
            assert info["termination_reason"] == final_info["termination_reason"][i]
            for name, value in info["episode_metrics"].items():
                assert value == final_info["episode_metrics"][name][i]
            # reset_infos hold the new episode's first info, as SB3's DummyVecEnv's do.
            for name in ("tension", "tracking_error"):
                np.testing.assert_array_equal(env.reset_infos[i][name], ref_info[name][i])
        truncations += truncated.sum()
        terminations += terminated.sum()
    assert truncations > 0 and terminations > 0


def test_without_step_info_only_episode_ends_carry_info_and_nothing_else_changes():
    n = 4
    full, lean = CableRobotVecEnv(n, **KWARGS), CableRobotVecEnv(n, step_info=False, **KWARGS)
    full.seed(2)
    lean.seed(2)
    np.testing.assert_array_equal(full.reset(), lean.reset())
    # reset_infos are built at resets alone, so step_info leaves them whole.
    for mine, theirs in zip(lean.reset_infos, full.reset_infos, strict=True):
        assert sorted(mine) == sorted(theirs) and mine["mass"] == theirs["mass"]
    ends = 0
    for actions in biased_actions(np.random.default_rng(1), n, 40):
        obs, reward, done, infos = full.step(actions)
        lean_obs, lean_reward, lean_done, lean_infos = lean.step(actions)
        np.testing.assert_array_equal(obs, lean_obs)
        np.testing.assert_array_equal(reward, lean_reward)
        np.testing.assert_array_equal(done, lean_done)
        for i in range(n):
            expected = set(infos[i]) - {"tension", "tracking_error"}
            assert set(lean_infos[i]) == expected
            assert bool(expected) == bool(done[i])
        ends += done.sum()
    assert ends > 0


def test_step_info_must_be_a_bool():
    with pytest.raises(TypeError, match="step_info"):
        CableRobotVecEnv(2, step_info="no")


def test_step_returns_fresh_arrays():
    env = CableRobotVecEnv(3, task="circle", episode_time=0.05)
    env.reset()
    zeros = np.zeros((3, 3), dtype=np.float32)
    outputs = []
    for _ in range(12):  # two episode ends: terminal observations too
        obs, reward, done, infos = env.step(zeros)
        outputs.append((obs, reward, done, infos))
    snapshots = copy.deepcopy(outputs)
    for (obs, reward, done, infos), (obs0, reward0, done0, infos0) in zip(
        outputs, snapshots, strict=True
    ):
        np.testing.assert_array_equal(obs, obs0)
        np.testing.assert_array_equal(reward, reward0)
        np.testing.assert_array_equal(done, done0)
        for info, info0 in zip(infos, infos0, strict=True):
            for key in ("tension", "tracking_error", "terminal_observation"):
                if key in info0:
                    np.testing.assert_array_equal(info[key], info0[key])
    assert sum(d.sum() for _, _, d, _ in outputs) == 6
    for (a, *_), (b, *_) in zip(outputs[:-1], outputs[1:], strict=True):
        assert not np.shares_memory(a, b)


def seeded_reset(seed: int, n: int = 3) -> np.ndarray:
    env = CableRobotVecEnv(n, **KWARGS)
    env.seed(seed)
    return env.reset()


@pytest.mark.parametrize(
    ("seed", "error", "message"),
    [
        (-1, cablegym.InvalidParameterError, r"seed must be an integer in \[0, 2\*\*64\)"),
        (2**64 - 1, cablegym.InvalidParameterError, r"seed \+ num_envs - 1 must be < 2\*\*64"),
        (2**64 - 2, cablegym.InvalidParameterError, r"seed \+ num_envs - 1"),
        (True, TypeError, "seed must be an integer"),
        (1.5, TypeError, "seed must be an integer"),
        ("7", TypeError, "seed must be an integer"),
    ],
)
def test_seed_refuses_a_bad_seed_at_once_and_keeps_the_pending_one(seed, error, message):
    env = CableRobotVecEnv(3, **KWARGS)
    env.seed(5)
    with pytest.raises(error, match=message):
        env.seed(seed)
    np.testing.assert_array_equal(env.reset(), seeded_reset(5))  # seed 5 still pending
    env.step(np.zeros((3, 3), dtype=np.float32))
    with pytest.raises(error):
        env.seed(seed)
    env.reset()  # nothing pending: the streams continue


def test_seed_takes_the_largest_seeds_and_numpy_integers():
    env = CableRobotVecEnv(3, **KWARGS)
    assert env.seed(2**64 - 3) == [2**64 - 3, 2**64 - 2, 2**64 - 1]
    env.reset()
    # Python ints: np.int64's seed + i would overflow past 2**63 - 1.
    assert env.seed(np.int64(2**63 - 1)) == [2**63 - 1, 2**63, 2**63 + 1]
    env.reset()
    assert env.seed(np.uint64(5)) == [5, 6, 7]
    np.testing.assert_array_equal(env.reset(), seeded_reset(5))


def episodes_ended(n: int = 3) -> CableRobotVecEnv:
    """A VecEnv whose sub-envs have each finished a 10-step episode on its own random task."""
    env = CableRobotVecEnv(n, **{**KWARGS, "episode_time": 0.1})
    env.seed(0)
    env.reset()
    for _ in range(10):
        env.step(np.zeros((n, 3), dtype=np.float32))
    return env


def test_env_method_gives_each_indexed_sub_envs_episode_metrics():
    env = episodes_ended()
    own = [env.episode_metrics(i) for i in range(3)]
    assert own[1] != own[2]
    assert env.env_method("episode_metrics", indices=[1, 2]) == own[1:]
    assert env.env_method("episode_metrics", indices=2) == own[2:]
    assert env.env_method("episode_metrics") == own
    with pytest.raises(TypeError, match=r"env_method\('episode_metrics'\) takes no arguments"):
        env.env_method("episode_metrics", 0, indices=[1, 2])
    with pytest.raises(IndexError, match=r"indices: sub-env 3 out of range; valid .* 0\.\.2"):
        env.env_method("episode_metrics", indices=[0, 3])


@pytest.mark.parametrize("method", ["reset", "seed", "snapshot", "close", "no_such_method"])
def test_env_method_refuses_what_acts_on_the_whole_batch_and_runs_nothing(method):
    env = episodes_ended()
    states = [env.core.state(i)[0] for i in range(3)]
    env.seed(9)
    with pytest.raises(AttributeError, match=f"no method '{method}' of their own.*episode_metrics"):
        env.env_method(method)
    np.testing.assert_array_equal([env.core.state(i)[0] for i in range(3)], states)
    np.testing.assert_array_equal(env.reset(), seeded_reset(9))  # the pending seed is untouched


def test_get_attr_reads_the_shared_attribute_once_per_checked_index():
    env = CableRobotVecEnv(3)
    assert env.get_attr("render_mode", indices=[0, 2]) == [None, None]
    assert env.get_attr("env_kwargs") == [{}, {}, {}]
    with pytest.raises(IndexError, match="sub-env 3 out of range"):
        env.get_attr("render_mode", indices=[3])
    with pytest.raises(TypeError, match="indices must be None, an integer or integers"):
        env.get_attr("render_mode", indices=[0.0])
    with pytest.raises(AttributeError, match="no settable attribute 'mass'"):
        env.set_attr("mass", 3.0)


def test_works_under_vec_normalize_and_vec_monitor():
    n = 4
    raw = CableRobotVecEnv(n, **KWARGS)
    raw.seed(2)
    raw.reset()
    wrapped = VecNormalize(VecMonitor(CableRobotVecEnv(n, **KWARGS)), gamma=0.99)
    wrapped.seed(2)
    obs = wrapped.reset()
    assert obs.shape == (n, 28)
    returns, lengths = np.zeros(n), np.zeros(n, dtype=int)
    episodes = 0
    for actions in biased_actions(np.random.default_rng(1), n, 70):
        raw_obs, raw_reward, raw_done, _ = raw.step(actions)
        obs, reward, done, infos = wrapped.step(actions)
        assert np.all(np.isfinite(obs)) and np.all(np.abs(obs) <= wrapped.clip_obs)
        np.testing.assert_array_equal(wrapped.get_original_obs(), raw_obs)
        np.testing.assert_array_equal(wrapped.get_original_reward(), raw_reward)
        np.testing.assert_array_equal(done, raw_done)
        returns += raw_reward
        lengths += 1
        for i in np.flatnonzero(done):
            # VecMonitor, inside VecNormalize, saw the raw rewards.
            assert infos[i]["episode"]["l"] == lengths[i]
            assert infos[i]["episode"]["r"] == pytest.approx(returns[i], rel=1e-5)
            returns[i], lengths[i] = 0.0, 0
            episodes += 1
    assert episodes > n
    assert not np.allclose(wrapped.obs_rms.mean, 0.0)  # the running statistics were updated


def test_ppo_trains_a_few_thousand_steps():
    env = VecNormalize(VecMonitor(CableRobotVecEnv(8, **{**KWARGS, "episode_time": 1.0})))
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=128,
        n_epochs=2,
        policy_kwargs={"net_arch": [32, 32]},
        device="cpu",
        seed=0,
    )
    model.learn(total_timesteps=3072)
    assert model.num_timesteps >= 3072
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (8, 3) and np.all(np.abs(action) <= 1.0)


def test_sac_trains_a_few_thousand_steps():
    env = VecMonitor(CableRobotVecEnv(4, **{**KWARGS, "episode_time": 0.5}))
    model = SAC(
        "MlpPolicy",
        env,
        learning_starts=256,
        batch_size=64,
        train_freq=4,
        buffer_size=10_000,
        policy_kwargs={"net_arch": [32, 32]},
        device="cpu",
        seed=0,
    )
    model.learn(total_timesteps=3000)
    assert model.num_timesteps >= 3000
    assert model.replay_buffer.size() > 0
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (4, 3) and np.all(np.abs(action) <= 1.0)


def test_an_episode_end_carries_its_true_mass_and_length_for_vec_monitor():
    # VecMonitor(info_keywords=("mass",)) reads the mass from the end-of-episode info.
    kwargs = {**KWARGS, "payload_change": (-1.0, -1.0), "payload_time": (0.1, 0.1)}
    env = VecMonitor(CableRobotVecEnv(3, **kwargs), info_keywords=("mass", "time"))
    env.seed(4)
    env.reset()
    for _ in range(30):
        _, _, dones, infos = env.step(np.zeros((3, 3), dtype=np.float32))
    assert dones.all()
    for i, info in enumerate(infos):
        # The payload change left the drawn mass 1 kg lighter: the mass at the episode's end.
        drawn = cablegym.CableRobotEnv(**kwargs).reset(seed=4 + i)[1]["mass"]
        assert info["episode"]["mass"] == pytest.approx(drawn - 1.0)
        assert info["episode"]["time"] == pytest.approx(0.3)


def test_rgb_array_images_are_the_vector_envs_frames_after_auto_resets_too():
    kwargs = {**KWARGS, "render_mode": "rgb_array"}
    env = CableRobotVecEnv(2, **kwargs)
    reference = cablegym.CableRobotVectorEnv(2, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    env.seed(3)
    env.reset()
    reference.reset(seed=3)
    actions = np.zeros((2, 3), dtype=np.float32)
    for _ in range(31):  # past the 30-step episodes' end
        env.step(actions)
        reference.step(actions)
    for image, frame in zip(env.get_images(), reference.render(), strict=True):
        np.testing.assert_array_equal(image, frame)
    assert env.render().shape == (960, 480, 3)  # SB3 tiles the two, one above the other
    for copied in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        for image, frame in zip(copied.get_images(), reference.render(), strict=True):
            np.testing.assert_array_equal(image, frame)
    assert CableRobotVecEnv(2).get_images() == [None, None]
    with pytest.raises(ValueError, match="render_mode must be None or 'rgb_array'"):
        CableRobotVecEnv(2, render_mode="human")
    env.close()


@pytest.mark.parametrize("agent_dt", [0.01, 0.02])
def test_vec_video_recorder_plays_the_vec_envs_frames_at_their_own_rate(tmp_path, agent_dt):
    """One frame per agent step, as for DummyVecEnv over CableRobotEnv (it recorded at SB3's
    fallback of 30 fps, 3.3 times slow, for want of a render_fps in the metadata)."""
    from stable_baselines3.common.vec_env import VecVideoRecorder

    env = CableRobotVecEnv(2, render_mode="rgb_array", agent_dt=agent_dt)
    recorder = VecVideoRecorder(env, str(tmp_path), record_video_trigger=lambda step: False)
    assert recorder.frames_per_sec == pytest.approx(1 / agent_dt)
    assert env.metadata["render_modes"] == ["human", "rgb_array"]  # SB3's own entry stays


def test_vec_video_recorder_records_the_vec_env(tmp_path):
    pytest.importorskip("moviepy")
    from stable_baselines3.common.vec_env import VecVideoRecorder

    env = VecVideoRecorder(
        CableRobotVecEnv(2, render_mode="rgb_array", **KWARGS),
        str(tmp_path),
        record_video_trigger=lambda step: step == 0,
        video_length=5,
    )
    env.reset()
    for _ in range(6):
        env.step(np.zeros((2, 3), dtype=np.float32))
    env.close()
    assert [p.suffix for p in tmp_path.iterdir()] == [".mp4"]
