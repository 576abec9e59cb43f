"""The recurrent residual (``agents.train --algo rppo``, sb3-contrib's RecurrentPPO): it trains,
its safe-format copy acts as SB3's model does with the same LSTM states and episode starts, and
evaluation runs it, carrying its state from step to step."""

import numpy as np
import pytest
from agents import evaluate, export, train
from agents.common import make_sb3_env
from agents.policies import load_policy_dir, predict_in_blocks
from agents.policy_format import SAFE_FILES, load_sb3
from sb3_contrib import RecurrentPPO

from helpers import tiny_config

STEPS = 2048


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A tiny RecurrentPPO run of rppo_hard.yml: 2048 steps of 4 sub-envs, 0.3 s episodes."""
    config = tiny_config("rppo") | {"total_timesteps": STEPS, "n_envs": 4}
    config["env"]["episode_time"] = 0.3
    out = tmp_path_factory.mktemp("rppo") / "run"
    result = train.train(config, out, "test", progress_bar=False)
    assert result.timesteps == STEPS
    return out


def rollout(policy, model, stats, envs: int = 4, steps: int = 60):
    """The safe copy's and SB3's actions on one rollout of the policy's own env under the safe
    copy's actions, each carrying its own LSTM state, and the episode starts."""
    env = make_sb3_env(envs, **policy.env_kwargs)
    env.seed(9)
    obs = env.reset()
    starts = np.ones(envs, dtype=bool)
    ours = theirs = None
    out = []
    for _ in range(steps):
        actions, ours = policy.predict(obs, ours, starts, deterministic=True)
        expected, theirs = predict_in_blocks(
            model.predict, stats.normalize_obs(obs), theirs, starts, True
        )
        out.append((obs, starts, actions, expected))
        obs, _, starts, _ = env.step(actions)
    env.close()
    return out


def test_the_safe_copy_acts_as_the_sb3_model_with_the_same_states_and_episode_starts(run):
    assert all((run / name).is_file() for name in SAFE_FILES)
    policy = load_policy_dir(run)  # the safe format: no unpickling
    assert policy.recurrent and policy.config["algo"] == "rppo"
    model, stats, _ = load_sb3(run)  # our own run's pickles, to compare against
    assert isinstance(model, RecurrentPPO)
    steps = rollout(policy, model, stats)
    fresh_differs = False
    for obs, starts, actions, expected in steps:
        np.testing.assert_array_equal(actions, expected)
        # Where an episode starts the state is reset: the action is a fresh state's.
        fresh, _ = policy.predict(obs, None, np.ones(len(obs), dtype=bool), deterministic=True)
        np.testing.assert_array_equal(actions[starts], fresh[starts])
        fresh_differs |= bool(np.any(actions[~starts] != fresh[~starts]))
    # Training moved the zero-initialised actor, and the carried state changes the actions.
    assert np.abs(np.concatenate([s[2] for s in steps])).max() > 0
    assert fresh_differs
    assert sum(int(s[1].sum()) for s in steps[1:]) >= 4  # episodes ended within the rollout


def test_export_checks_the_recurrent_copy_step_by_step(run, tmp_path):
    assert export.export(run, tmp_path / "copy", envs=3, steps=40) == 3 * 41


def test_evaluate_runs_the_recurrent_policy(run):
    policy = load_policy_dir(run)
    scenario = evaluate.Scenario(episode_time=0.3, condition="full", window_start=0.0)
    metrics = evaluate.run_episodes(policy, "random", 2.5, 3, seed=0, scenario=scenario)
    assert len(metrics) == 3
    assert all(np.isfinite(m["rmse_pos_mm"]) and m["rmse_pos_mm"] > 0 for m in metrics)
    records = evaluate.evaluate([policy], ["circle"], [2.5], 2, 0, scenario, show_progress=False)
    assert [r["policy"] for r in records] == [policy.name] * 2
