"""agents.evaluate's stochastic mode: learned PPO policies act with their exploration noise, as in
training, each episode's draws its own (the same in any batch); classical baselines unchanged."""

from types import SimpleNamespace

import numpy as np
import pytest
import torch
from agents import train
from agents.baselines import BASELINES
from agents.evaluate import (
    Scenario,
    evaluate,
    exploration_std,
    main,
    run_episodes,
    write_outputs,
)
from agents.policies import load_policy_dir

from helpers import tiny_config

NOISY = Scenario(condition="full", stochastic=True)
MEAN = Scenario(condition="full")


@pytest.fixture(scope="module")
def policy(tmp_path_factory):
    """A tiny PPO residual (exploration std 0.08 as the shipped configs start with)."""
    out = tmp_path_factory.mktemp("stochastic") / "ppo"
    config = tiny_config("ppo") | {"total_timesteps": 128}
    train.train(config, out, "test", progress_bar=False)
    return load_policy_dir(out, "tiny")


def metrics(policy, scenario, episodes=3, seed=7):
    return run_episodes(policy, "random", 2.5, episodes, seed, scenario)


def test_a_learned_policy_acts_with_its_own_exploration_std(policy):
    std = exploration_std(policy)
    assert std.shape == (3,)
    np.testing.assert_allclose(std, np.exp(-2.5), rtol=0.05)  # the config's init_log_std
    noisy, mean = metrics(policy, NOISY), metrics(policy, MEAN)
    assert all(n["rmse_pos_mm"] != m["rmse_pos_mm"] for n, m in zip(noisy, mean, strict=True))
    assert metrics(policy, NOISY) == noisy  # the draws are seeded


def test_an_episodes_noise_is_its_own_in_any_batch(policy):
    whole = evaluate([policy], ["random"], [2.5], 3, 7, NOISY, False)
    one_by_one = evaluate([policy], ["random"], [2.5], 3, 7, NOISY, False, chunk=1)
    # The noise is drawn per episode and the network runs on fixed blocks of rows
    # (agents.policies.INFERENCE_BLOCK): every figure is the same, to the last bit.
    assert one_by_one == whole


def test_a_classical_baseline_acts_the_same_with_or_without_noise():
    smc = BASELINES["smc_integral"]
    assert exploration_std(smc) is None
    assert metrics(smc, NOISY, episodes=2) == metrics(smc, MEAN, episodes=2)


@pytest.mark.parametrize(
    "network",
    [
        SimpleNamespace(log_std=None),  # SAC: a state-dependent, squashed Gaussian
        SimpleNamespace(log_std=torch.zeros((16, 3))),  # gSDE's matrix
    ],
)
def test_a_policy_without_a_state_independent_gaussian_is_refused(network):
    fake = SimpleNamespace(name="odd", policy=network, recurrent=False)
    with pytest.raises(ValueError, match="stochastic: odd is not a PPO policy"):
        exploration_std(fake)


def test_the_cli_refuses_stochastic_for_such_a_policy(monkeypatch, tmp_path):
    fake = SimpleNamespace(name="odd", policy=SimpleNamespace(log_std=None), recurrent=False)
    monkeypatch.setattr("agents.evaluate.resolve_policies", lambda *a, **k: [fake])
    with pytest.raises(SystemExit, match="error: stochastic: odd"):
        main(["--policies", "odd", "--stochastic", "--out", str(tmp_path), "--no-figures"])


def test_the_outputs_say_which_policies_acted_with_noise(policy, tmp_path):
    smc = BASELINES["smc_integral"]
    for scenario, label in ((NOISY, "noisy"), (MEAN, "mean")):
        records = evaluate([smc, policy], ["random"], [2.5], 2, 7, scenario, False)
        noise = {r["policy"]: r["exploration_noise"] for r in records}
        assert noise == {"smc_integral": False, "tiny": scenario is NOISY}
        _, table = write_outputs(records, tmp_path / label / "metrics.json", tmp_path / label)
        assert ("Actions of tiny: the mean plus" in table) == (scenario is NOISY)
        assert "smc_integral:" not in table
