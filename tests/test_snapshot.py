"""snapshot()/restore() of the SB3 VecEnv and the Gymnasium vector env: a restored env continues
bit for bit, and anything that is not a snapshot of an env like it is refused."""

import copy
import pickle

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import cablegym
from cablegym.sb3 import CableRobotVecEnv
from helpers import biased_actions

# Short episodes with every per-episode draw in play, so resets happen after the snapshot.
KWARGS = {
    "task": "random",
    "randomize": "full",
    "episode_time": 0.3,
    "pose_noise": 1e-3,
}


ACTIONS = {n: biased_actions(np.random.default_rng(n), n, 70) for n in (3, 4)}


def sb3_steps(env, steps, start):
    out = []
    for k in range(start, start + steps):
        obs, reward, done, infos = env.step(ACTIONS[env.num_envs][k])
        metrics = [i.get("episode_metrics") for i in infos]
        out.append((obs, reward, done, metrics))
    return out


def assert_steps_on_alike(env, other):
    """40 more steps of ``env`` and ``other`` (from step 17) give the same observations,
    rewards, ends and episode metrics, across episode ends."""
    a, b = sb3_steps(env, 40, 17), sb3_steps(other, 40, 17)
    assert sum(step[2].sum() for step in a) >= 4, "the test should cross episode ends"
    for (obs_a, rew_a, done_a, met_a), (obs_b, rew_b, done_b, met_b) in zip(a, b, strict=True):
        np.testing.assert_array_equal(obs_a, obs_b)
        np.testing.assert_array_equal(rew_a, rew_b)
        np.testing.assert_array_equal(done_a, done_b)
        assert met_a == met_b


def test_sb3_env_restored_from_a_pickled_snapshot_continues_bit_identically():
    env = CableRobotVecEnv(4, num_threads=1, **KWARGS)
    env.seed(11)
    env.reset()
    sb3_steps(env, 17, 0)
    state = pickle.loads(pickle.dumps(env.snapshot()))
    other = CableRobotVecEnv(4, num_threads=2, **KWARGS)
    other.seed(99)
    other.reset()
    other.restore(state)
    assert_steps_on_alike(env, other)


@pytest.mark.parametrize("copy_env", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))])
def test_a_copied_or_unpickled_sb3_env_steps_on_as_the_original(copy_env):
    env = CableRobotVecEnv(4, num_threads=1, step_info=False, **KWARGS)
    env.seed(11)
    env.reset()
    sb3_steps(env, 17, 0)
    env.seed(3)  # pending until the next reset, which the copy must keep
    other = copy_env(env)
    assert other.core is not env.core and other._step_info is False
    np.testing.assert_array_equal(env.reset(), other.reset())
    assert_steps_on_alike(env, other)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_restored_from_a_snapshot_continues_bit_identically(mode):
    env = cablegym.CableRobotVectorEnv(3, autoreset_mode=mode, **KWARGS)
    env.reset(seed=4)
    for k in range(29):  # ends the first episodes (30 steps) on the next step
        env.step(ACTIONS[3][k])
    state = env.snapshot()
    other = cablegym.CableRobotVectorEnv(3, autoreset_mode=mode, num_threads=2, **KWARGS)
    other.reset(seed=123)
    other.restore(state)
    for k in range(29, 70):
        a, b = env.step(ACTIONS[3][k]), other.step(ACTIONS[3][k])
        for x, y in zip(a[:4], b[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(a[4]["tension"], b[4]["tension"])


@pytest.mark.parametrize("copy_env", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))])
def test_a_copied_or_unpickled_vector_env_steps_on_as_the_original(copy_env):
    env = cablegym.CableRobotVectorEnv(3, autoreset_mode=AutoresetMode.SAME_STEP, **KWARGS)
    env.reset(seed=4)
    for k in range(29):
        env.step(ACTIONS[3][k])
    other = copy_env(env)
    assert other is not env and other.core is not env.core
    for k in range(29, 70):
        a, b = env.step(ACTIONS[3][k]), other.step(ACTIONS[3][k])
        for x, y in zip(a[:4], b[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(a[4]["tension"], b[4]["tension"])
    assert other.autoreset_mode == AutoresetMode.SAME_STEP


@pytest.mark.parametrize("reset_options", [None, {"mass": 3.1}, {"task": "circle"}])
def test_a_deep_copied_single_env_steps_and_resets_on_as_the_original(reset_options):
    # {"task": ...} runs the episode on a core built for it, which the copy must rebuild too.
    env = gymnasium.make("cablegym/CableRobot-v0", **KWARGS)
    env.reset(seed=4, options=reset_options)
    env.action_space.seed(1)
    for k in range(12):
        env.step(ACTIONS[3][k][0])
    other = copy.deepcopy(env)
    assert other.unwrapped.core is not env.unwrapped.core
    ended = 0
    for k in range(12, 70):
        a, b = env.step(ACTIONS[3][k][0]), other.step(ACTIONS[3][k][0])
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        np.testing.assert_array_equal(a[4]["tension"], b[4]["tension"])
        if a[2] or a[3]:
            ended += 1
            # No seed: each continues its own copy of the env's random stream.
            np.testing.assert_array_equal(env.reset()[0], other.reset()[0])
    assert ended >= 1, "the test should cross an episode end"
    np.testing.assert_array_equal(env.action_space.sample(), other.action_space.sample())


def test_restore_refuses_other_envs_and_garbage_and_changes_nothing():
    env = CableRobotVecEnv(2, **KWARGS)
    env.reset()
    before = env.snapshot()
    with pytest.raises(cablegym.InvalidParameterError, match="state"):
        env.restore(b"not a snapshot")
    with pytest.raises(cablegym.InvalidParameterError, match="same options"):
        env.restore(CableRobotVecEnv(2, task="circle").snapshot())
    with pytest.raises(cablegym.InvalidShapeError, match="state"):
        env.restore(CableRobotVecEnv(3, **KWARGS).snapshot())
    with pytest.raises(cablegym.InvalidParameterError, match="state"):
        env.restore(before[:-1])
    assert env.snapshot() == before
    vector = cablegym.CableRobotVectorEnv(2, **KWARGS)
    with pytest.raises(TypeError, match="snapshot"):
        vector.restore(before)
