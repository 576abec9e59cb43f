"""A learned policy's action for an observation does not depend on the batch it comes in
(`agents.policies.predict_in_blocks`), so an episode's figures do not depend on how many episodes
were evaluated beside it; an observation of the wrong shape or not finite is refused first."""

import re

import numpy as np
import pytest
import torch
from agents import evaluate
from agents.common import ZOO_DIR, make_sb3_env
from agents.policies import INFERENCE_BLOCK, load_policy_dir, predict_in_blocks

ROWS = 2 * INFERENCE_BLOCK + 22  # three blocks, the last one padded


@pytest.fixture(scope="module", params=["ppo_hard_id", "rppo_hard_id"])
def policy(request):
    """A shipped residual without recurrent state and one with an LSTM."""
    return load_policy_dir(ZOO_DIR / request.param)


@pytest.fixture(scope="module")
def batch(policy):
    """Observations of the policy's own env after five steps under its actions, with its state
    (an LSTM's, carried from step to step) and the episode starts."""
    env = make_sb3_env(ROWS, **policy.env_kwargs)
    env.seed(3)
    obs = env.reset()
    state, starts = None, np.ones(ROWS, dtype=bool)
    for _ in range(5):
        actions, state = policy.predict(obs, state, starts)
        obs, _, starts, _ = env.step(actions)
    env.close()
    return obs, state, starts


def state_rows(state, rows):
    return None if state is None else tuple(s[:, rows] for s in state)


def assert_same(a, b):
    np.testing.assert_array_equal(a[0], b[0])
    if a[1] is None or b[1] is None:
        assert a[1] is None and b[1] is None
    else:
        for x, y in zip(a[1], b[1], strict=True):
            np.testing.assert_array_equal(x, y)


def test_a_rows_action_is_the_same_alone_and_anywhere_in_a_batch(policy, batch):
    obs, state, starts = batch
    whole = policy.predict(obs, state, starts)
    assert np.abs(whole[0]).max() > 0  # the residual acts
    for i in (0, 1, INFERENCE_BLOCK - 1, INFERENCE_BLOCK, ROWS - 1):
        alone = policy.predict(obs[i : i + 1], state_rows(state, [i]), starts[i : i + 1])
        assert_same(alone, (whole[0][i : i + 1], state_rows(whole[1], [i])))
    for rows in (slice(0, 2), slice(0, 3), slice(5, None), slice(None, None, -1)):
        part = policy.predict(obs[rows], state_rows(state, rows), starts[rows])
        assert_same(part, (whole[0][rows], state_rows(whole[1], rows)))
    if state is None:  # a single observation gives a single action
        np.testing.assert_array_equal(policy.predict(obs[7])[0], whole[0][7])
        # A network without recurrent state ignores whatever state it is handed.
        assert_same(policy.predict(obs, ("not a state",), starts), whole)


def test_a_rows_action_is_the_same_on_one_thread_of_torch_or_two(policy, batch):
    obs, state, starts = batch
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        one = policy.predict(obs, state, starts)
        torch.set_num_threads(2)
        two = policy.predict(obs, state, starts)
    finally:
        torch.set_num_threads(threads)
    assert_same(one, two)


def test_an_episode_run_alone_repeats_its_row_of_a_larger_evaluation(policy):
    # Episode i of a run from seed s is episode 0 of a run from seed s + i; one episode per
    # batch (chunk=1) against five in one.
    scenario = evaluate.Scenario(episode_time=0.5, condition="hard", window_start=0.1)
    args = ([policy], ["random"], [2.5], 5, 21, scenario, False)
    whole = evaluate.evaluate(*args)
    assert evaluate.evaluate(*args, chunk=1) == whole
    assert len({r["rmse_pos_mm"] for r in whole}) == 5  # five different episodes


def test_an_observation_of_the_wrong_width_or_not_finite_is_refused_naming_its_shape(policy, batch):
    # Before the check, numpy's broadcasting or torch's distribution constraints raised.
    obs, state, starts = batch
    width = obs.shape[1]
    expected = f"observation must have shape (n, {width}) or ({width},), got"
    for wrong in (obs[:, :-1], obs[0, 1:], np.zeros((2, 3, width)), np.float32(1.0)):
        with pytest.raises(ValueError, match=re.escape(f"{expected} {wrong.shape}")):
            policy.predict(wrong)
    finite = re.escape(f"observation must be finite, of shape (n, {width}); it has NaN or inf")
    for value in (np.nan, np.inf):
        bad = obs.copy()
        bad[3, 5] = value
        with pytest.raises(ValueError, match=finite):
            policy.predict(bad, state, starts)


def test_a_state_or_episode_start_of_another_row_count_is_refused(policy, batch):
    """An LSTM state of 5 rows for 3 observations ran, each row with another row's state."""
    obs, state, starts = batch
    with pytest.raises(ValueError, match=r"episode_start has 5 rows, obs has 3"):
        policy.predict(obs[:3], state_rows(state, slice(0, 3)), starts[:5])
    if state is not None:
        with pytest.raises(ValueError, match=r"state\[0\] has 5 rows, obs has 3"):
            policy.predict(obs[:3], state_rows(state, slice(0, 5)), starts[:3])
    with pytest.raises(ValueError, match="block must be an integer >= 1, not 0"):
        predict_in_blocks(policy.predict, obs, block=0)
