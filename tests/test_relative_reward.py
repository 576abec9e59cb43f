"""`reward_relative_to_base`: the reward less that of the base controller alone on the same
episode, through the Gymnasium env, the native vector env and the SB3 VecEnv."""

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import cablegym
from cablegym.sb3 import CableRobotVecEnv

# Every per-episode draw of the hard preset (elastic cables, sensor noise and delay, a wrench
# and a payload change), with short episodes so that rollouts cross resets.
HARD = {"randomize": "hard", "task": "random", "episode_time": 0.3}


def rollout(env, steps, act):
    rewards, bases = [], []
    env.reset(seed=4)
    for k in range(steps):
        _, r, term, trunc, info = env.step(act(k))
        rewards.append(r)
        bases.append(info["reward_base"])
        if term or trunc:
            env.reset()
    return np.array(rewards), np.array(bases)


def varied(k):
    return np.array([np.sin(0.3 * k), np.cos(0.2 * k), 0.5 * np.sin(0.7 * k)], dtype=np.float32)


def zero(_k):
    return np.zeros(3, dtype=np.float32)


def test_the_base_alone_scores_zero_and_the_reward_is_its_gain_on_it():
    relative = cablegym.CableRobotEnv(**HARD, reward_relative_to_base=True)
    plain = cablegym.CableRobotEnv(**HARD)
    zero_reward, zero_base = rollout(relative, 70, zero)
    assert np.all(zero_reward == 0.0)
    plain_zero, plain_zero_base = rollout(plain, 70, zero)
    np.testing.assert_array_equal(zero_base, plain_zero)
    assert np.all(plain_zero_base == 0.0)  # no shadow without the option
    gain, base = rollout(relative, 70, varied)
    own, _ = rollout(plain, 70, varied)
    np.testing.assert_array_equal(base, plain_zero)  # the same episodes as the base alone's
    np.testing.assert_allclose(gain, own - base, atol=1e-6)
    assert np.count_nonzero(gain) > 60


@pytest.mark.parametrize("kind", ["sb3", "gymnasium"])
def test_vector_envs_give_each_robot_its_own_shadow(kind):
    n = 3
    if kind == "sb3":
        vec = CableRobotVecEnv(n, **HARD, reward_relative_to_base=True)
        vec.seed(4)
        vec.reset()
    else:
        vec = cablegym.CableRobotVectorEnv(
            n, autoreset_mode=AutoresetMode.SAME_STEP, **HARD, reward_relative_to_base=True
        )
        vec.reset(seed=4)
    singles = [cablegym.CableRobotEnv(**HARD, reward_relative_to_base=True) for _ in range(n)]
    for i, env in enumerate(singles):
        env.reset(seed=4 + i)
    for k in range(40):
        act = np.stack([varied(k + i) for i in range(n)])
        if kind == "sb3":
            _, rewards, _, step_infos = vec.step(act)
            bases = [info["reward_base"] for info in step_infos]
        else:
            _, rewards, _, _, infos = vec.step(act)
            bases = infos["reward_base"]
        for i, env in enumerate(singles):
            _, r, term, trunc, info = env.step(act[i])
            assert rewards[i] == r
            if not (term or trunc):  # else info is the reset's
                assert bases[i] == info["reward_base"]
            if term or trunc:
                env.reset()


def test_sb3_step_infos_carry_the_base_reward_only_with_the_option():
    for relative in (False, True):
        vec = CableRobotVecEnv(2, **HARD, reward_relative_to_base=relative)
        vec.seed(1)
        vec.reset()
        infos = vec.step(np.stack([varied(0), varied(1)]))[3]
        assert all(("reward_base" in info) == relative for info in infos)
        assert all(info.get("reward_base", 1.0) != 0.0 for info in infos)


def test_relative_reward_needs_a_base_controller():
    with pytest.raises(cablegym.InvalidParameterError, match="reward_relative_to_base"):
        cablegym.CableRobotEnv(base="none", action="torque", reward_relative_to_base=True)
    with pytest.raises(TypeError, match="reward_relative_to_base"):
        cablegym.CableRobotEnv(reward_relative_to_base=1.5)
