"""cablegym.sb3.CableRobotVecEnv: the stable-baselines3 VecEnv protocol, wrappers and training."""

import copy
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
        truncations += truncated.sum()
        terminations += terminated.sum()
    assert truncations > 0 and terminations > 0


def test_without_step_info_only_episode_ends_carry_info_and_nothing_else_changes():
    n = 4
    full, lean = CableRobotVecEnv(n, **KWARGS), CableRobotVecEnv(n, step_info=False, **KWARGS)
    full.seed(2)
    lean.seed(2)
    np.testing.assert_array_equal(full.reset(), lean.reset())
    assert all(info == {} for info in lean.reset_infos)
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
