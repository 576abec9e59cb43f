"""The safe policy format (agents.policy_format): it acts as SB3's model does, bit for bit, and
loading a policy never unpickles unless --trust-pickle says so."""

import base64
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from agents import evaluate, export, main, policies, select, train
from agents.common import load_yaml, make_sb3_env, save_yaml
from agents.policies import UnsafePolicyError, load_policy_dir, resolve_policies
from agents.policy_format import (
    PICKLE_FILES,
    SAFE_FILES,
    STATS_FILE,
    STATS_FORMAT,
    WEIGHTS_FILE,
    ObsNormalizer,
    load_safe,
)
from safetensors.torch import load_file, save_file
from stable_baselines3.common.vec_env import VecNormalize

from helpers import Payload, tiny_config

ALGOS = ("ppo", "sac", "td3")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A tiny trained run of each algorithm (agents.train writes both formats)."""
    root = tmp_path_factory.mktemp("runs")
    for algo in ALGOS:
        train.train(tiny_config(algo), root / algo, "test", progress_bar=False)
    return root


def observations(n: int = 64, scale: float = 1.0) -> np.ndarray:
    """Raw observations of n random-task episodes after 15 steps of random residuals."""
    env = make_sb3_env(n, task="random", mass=(1.5, 3.5))
    env.seed(21)
    obs = env.reset()
    rng = np.random.default_rng(1)
    for _ in range(15):
        obs, *_ = env.step(rng.uniform(-0.5, 0.5, (n, 3)).astype(np.float32))
    return (obs * scale).astype(np.float32)


def sb3_actions(run: Path, obs: np.ndarray) -> np.ndarray:
    """What SB3 itself does with the run's model.zip and vecnormalize.pkl (our own files), on the
    blocks of rows that a loaded policy runs."""
    algo = load_yaml(run / "config.yml")["algo"]
    model = policies.ALGOS[algo].load(run / "model.zip", device="cpu")
    stats = VecNormalize.load(str(run / "vecnormalize.pkl"), make_sb3_env(1))
    stats.training = False
    actions, _ = policies.predict_in_blocks(model.predict, stats.normalize_obs(obs))
    return actions


def safe_only(source: Path, dest: Path) -> Path:
    """A copy of a run's policy files without SB3's pickled ones."""
    dest.mkdir(parents=True)
    for name in SAFE_FILES:
        shutil.copy2(source / name, dest / name)
    return dest


def pickle_only(source: Path, dest: Path) -> Path:
    """A copy of a run's policy files in SB3's format only (as runs were written before)."""
    dest.mkdir(parents=True)
    for name in (*PICKLE_FILES, "config.yml", "command.txt"):
        shutil.copy2(source / name, dest / name)
    return dest


@pytest.mark.parametrize("algo", ALGOS)
def test_the_safe_format_acts_as_the_sb3_model_bit_for_bit(runs, algo, tmp_path):
    # Bit for bit, not to float32 rounding: the same float32 weights in the same network on
    # the same normalised observations. Outliers (x 50) exercise the clipping at clip_obs.
    run = safe_only(runs / algo, tmp_path / algo)
    obs = np.concatenate([observations(), 50.0 * observations(8)])
    expected = sb3_actions(runs / algo, obs)
    policy = load_policy_dir(run)
    actions, _ = policy.predict(obs)
    assert actions.dtype == expected.dtype and actions.shape == (72, 3)
    np.testing.assert_array_equal(actions, expected)
    if algo == "ppo":  # training moved PPO's zero-initialised actor, so the check has teeth
        assert np.abs(expected).max() > 0


def test_the_statistics_json_reads_back_exactly_and_normalises_as_vecnormalize(runs):
    stats = VecNormalize.load(str(runs / "ppo" / "vecnormalize.pkl"), make_sb3_env(1))
    normalizer = ObsNormalizer.from_vecnormalize(stats)
    again = ObsNormalizer.from_json(json.loads(json.dumps(normalizer.to_json())))
    assert again.obs_mean.tobytes() == stats.obs_rms.mean.tobytes()
    assert again.obs_var.tobytes() == stats.obs_rms.var.tobytes()
    assert again.obs_count == stats.obs_rms.count and again.ret_var == float(stats.ret_rms.var)
    assert (again.clip_obs, again.epsilon, again.gamma) == (
        stats.clip_obs,
        stats.epsilon,
        stats.gamma,
    )
    obs = np.concatenate([observations(16), 1e3 * observations(4)])
    expected = stats.normalize_obs(obs)
    assert np.abs(expected).max() == stats.clip_obs  # the outliers are clipped
    assert again.normalize(obs).tobytes() == expected.tobytes()
    with pytest.raises(ValueError, match="format"):
        ObsNormalizer.from_json({"obs_rms": {}})
    broken = normalizer.to_json() | {"norm_obs": "yes"}
    with pytest.raises(ValueError, match="true or false"):
        ObsNormalizer.from_json(broken)


def tampered_statistics(**changes: object) -> dict:
    """A valid statistics mapping (two observations) with ``changes``: "key" or "nest.key"."""
    stats = {
        "format": STATS_FORMAT,
        "obs_rms": {"mean": [0.0, 1.0], "var": [1.0, 2.0], "count": 10.0},
        "ret_rms": {"mean": 0.0, "var": 1.0, "count": 10.0},
        "clip_obs": 10.0,
        "clip_reward": 10.0,
        "epsilon": 1e-8,
        "gamma": 0.99,
        "norm_obs": True,
        "norm_reward": False,
    }
    for key, value in changes.items():
        where, _, name = key.rpartition(".")
        (stats[where] if where else stats)[name] = value
    return stats


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"obs_rms.var": [1.0, float("nan")]}, r"obs_rms\.var must be a finite number, not nan"),
        ({"obs_rms.var": [1.0, -2.0]}, r"obs_rms\.var must not be negative"),
        ({"obs_rms.mean": "0, 1"}, r"obs_rms\.mean must be a list of numbers"),
        ({"clip_obs": "nan"}, r"clip_obs must be a finite number, not 'nan'"),
        ({"clip_reward": float("inf")}, r"clip_reward must be a finite number, not inf"),
        ({"ret_rms.count": 10**400}, r"ret_rms\.count must be a finite number"),
        ({"clip_obs": 0.0}, r"clip_obs must be positive"),
        ({"epsilon": True}, r"epsilon must be a finite number, not True"),
        ({"ret_rms.count": float("inf")}, r"ret_rms\.count must be a finite number"),
        ({"clip_actions": 1.0}, r"the file has unknown keys \['clip_actions'\]"),
        ({"obs_rms.median": [0.0, 0.0]}, r"obs_rms has unknown keys \['median'\]"),
    ],
)
def test_statistics_that_would_make_nan_observations_are_refused_naming_the_key(changes, message):
    """A NaN or negative variance loaded silently and failed deep in torch, naming no file."""
    assert ObsNormalizer.from_json(tampered_statistics()).obs_var.tolist() == [1.0, 2.0]
    # VecNormalize's clip_obs=inf (no clipping) is null in the file, which stays strict JSON.
    unclipped = ObsNormalizer.from_json(tampered_statistics(clip_obs=None))
    assert unclipped.clip_obs == float("inf")
    written = json.dumps(unclipped.to_json(), allow_nan=False)
    assert ObsNormalizer.from_json(json.loads(written)).clip_obs == float("inf")
    with pytest.raises(ValueError, match=f"^stats.json: {message}"):
        ObsNormalizer.from_json(tampered_statistics(**changes), "stats.json")


def test_weights_with_non_finite_values_and_a_mistyped_config_are_refused(runs, tmp_path):
    run = safe_only(runs / "ppo", tmp_path / "ppo")
    weights = load_file(str(run / WEIGHTS_FILE))
    name = sorted(weights)[0]
    save_file(weights | {name: torch.full_like(weights[name], float("nan"))}, run / WEIGHTS_FILE)
    with pytest.raises(ValueError, match=f"{WEIGHTS_FILE}: {name} holds non-finite values"):
        load_safe(run)
    run = safe_only(runs / "ppo", tmp_path / "ppo_config")
    config = load_yaml(run / "config.yml")
    save_yaml(config | {"env": config["env"] | {"bogus_option": 1}}, run / "config.yml")
    with pytest.raises(ValueError, match=r"config\.yml: env: .*'bogus_option'"):
        load_safe(run)
    config["hyperparameters"]["policy_kwargs"]["bogus_kw"] = 1
    save_yaml(config, run / "config.yml")
    with pytest.raises(ValueError, match=r"config\.yml: .*'bogus_kw'"):
        load_safe(run)


def test_weights_that_do_not_fit_the_configs_network_are_refused(runs, tmp_path):
    run = safe_only(runs / "ppo", tmp_path / "ppo")
    config = load_yaml(run / "config.yml")
    config["hyperparameters"]["policy_kwargs"]["net_arch"] = {"pi": [32], "vf": [32]}
    save_yaml(config, run / "config.yml")
    with pytest.raises(ValueError, match="does not fit the config's network"):
        load_safe(run)
    (run / WEIGHTS_FILE).write_bytes(b"\x80\x04not safetensors")
    with pytest.raises(ValueError, match="not a safetensors file"):
        load_safe(run)


def crafted_model_zip(source: Path, dest: Path, marker: Path) -> None:
    """``source``'s model.zip with the payload as one of its cloudpickled entries."""
    with zipfile.ZipFile(source) as original, zipfile.ZipFile(dest, "w") as crafted:
        for item in original.infolist():
            data = original.read(item)
            if item.filename == "data":
                fields = json.loads(data)
                payload = base64.b64encode(pickle.dumps(Payload(marker))).decode()
                fields["policy_class"][":serialized:"] = payload
                data = json.dumps(fields).encode()
            crafted.writestr(item, data)


@pytest.mark.parametrize("crafted", PICKLE_FILES)
def test_a_crafted_pickle_is_refused_without_the_flag_and_never_runs(
    runs, crafted, tmp_path, capsys, monkeypatch
):
    marker = tmp_path / "payload_ran"
    folder = pickle_only(runs / "ppo", tmp_path / "ppo_crafted")
    if crafted == "vecnormalize.pkl":
        (folder / crafted).write_bytes(pickle.dumps(Payload(marker)))
    else:
        crafted_model_zip(runs / "ppo" / "model.zip", folder / crafted, marker)
    # The payload is live: unpickling it the way SB3 would runs it.
    blob = (folder / crafted).read_bytes()
    if crafted == "model.zip":
        with zipfile.ZipFile(folder / crafted) as z:
            fields = json.loads(z.read("data"))
        blob = base64.b64decode(fields["policy_class"][":serialized:"])
    pickle.loads(blob)
    assert marker.read_text() == "ran"
    marker.unlink()

    with pytest.raises(UnsafePolicyError, match="--trust-pickle"):
        load_policy_dir(folder)
    with pytest.raises(SystemExit, match=r"unpickled when loaded.*--trust-pickle"):
        evaluate.main(["--policies", str(folder), "--tasks", "circle", "--no-figures"])
    zoo = tmp_path / "zoo"
    shutil.copytree(folder, zoo / "crafted")
    with pytest.raises(UnsafePolicyError):
        resolve_policies(["zoo"], zoo=zoo)
    with pytest.raises(UnsafePolicyError):
        resolve_policies(["zoo:crafted"], zoo=zoo, trust_pickle=True)  # the zoo: never
    monkeypatch.setattr(policies, "ZOO_DIR", zoo)
    with pytest.raises(SystemExit, match="--trust-pickle"):
        main.main(["--out", str(tmp_path / "results"), "--episodes", "1"])
    run = tmp_path / "run"
    shutil.copytree(folder, run / "checkpoints" / "step_128")
    with pytest.raises(SystemExit, match="--trust-pickle"):
        select.main([str(run), "--episodes", "1"])
    capsys.readouterr()
    for refused in (
        lambda: export.main([str(folder), str(tmp_path / "out")]),
        lambda: train.parse_args(["--algo", "ppo", "--init-from", str(folder)]),
    ):
        with pytest.raises(SystemExit):
            refused()
        assert "--trust-pickle" in capsys.readouterr().err
    assert not marker.exists() and not (tmp_path / "out").exists()

    # Beside the safe files the crafted one is never opened: the policy loads and acts.
    shipped = safe_only(runs / "ppo", tmp_path / "shipped")
    shutil.copy2(folder / crafted, shipped / crafted)
    obs = observations(8)
    actions, _ = load_policy_dir(shipped).predict(obs)
    np.testing.assert_array_equal(actions, sb3_actions(runs / "ppo", obs))
    assert not marker.exists()


def test_trust_pickle_loads_sb3_files_and_export_writes_the_safe_format(runs, tmp_path, capsys):
    folder = pickle_only(runs / "ppo", tmp_path / "old_run")
    obs = observations(16)
    trusted = load_policy_dir(folder, trust_pickle=True)
    np.testing.assert_array_equal(trusted.predict(obs)[0], sb3_actions(runs / "ppo", obs))
    (policy,) = resolve_policies([str(folder)], trust_pickle=True)
    assert policy.name == "old_run"

    out = tmp_path / "converted"
    export.main([str(folder), str(out), "--trust-pickle", "--envs", "4", "--steps", "3"])
    assert "bit for bit on 16 observations" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == sorted([*SAFE_FILES, "command.txt"])
    np.testing.assert_array_equal(load_policy_dir(out).predict(obs)[0], trusted.predict(obs)[0])
    assert json.loads((out / STATS_FILE).read_text())["format"] == "cablegym-vecnormalize/1"


def test_select_copies_the_chosen_candidate_in_the_safe_format_only(runs, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(runs / "ppo", run, ignore=shutil.ignore_patterns("tb"))
    dest = tmp_path / "chosen"
    select.main([str(run), "--episodes", "1", "--episode-time", "0.3", "--copy-to", str(dest)])
    assert sorted(p.name for p in dest.iterdir()) == sorted(
        [*SAFE_FILES, "command.txt", "timing.json", "numerics.json", "selection.md"]
    )
    chosen = (dest / "selection.md").read_text().split("`")[1]
    source = run if chosen == "final" else run / "checkpoints" / chosen
    obs = observations(8)
    np.testing.assert_array_equal(load_policy_dir(dest).predict(obs)[0], sb3_actions(source, obs))


def test_a_checkpoint_at_step_n_is_the_final_model_of_a_run_bounded_at_n_steps(runs, tmp_path):
    # What lets a shipped checkpoint's command.txt bound its run by --total-timesteps: under a
    # constant learning rate and clip range, the checkpoint written as the rollout after step N
    # starts holds what a run of N steps ends with (weights and statistics).
    config = tiny_config("ppo") | {"total_timesteps": 128}
    train.train(config, tmp_path / "short", "test", progress_bar=False)
    checkpoint, short = runs / "ppo" / "checkpoints" / "step_128", tmp_path / "short"
    weights, bounded = (load_safe(d)[0].state_dict() for d in (checkpoint, short))
    assert weights.keys() == bounded.keys()
    for name in weights:
        assert torch.equal(weights[name], bounded[name]), name
    assert (checkpoint / STATS_FILE).read_text() == (short / STATS_FILE).read_text()
    final = load_safe(runs / "ppo")[0].state_dict()
    assert any(not torch.equal(final[k], weights[k]) for k in final)  # 256 steps differ
