"""`agents.train` refuses a config it would silently misread, before building anything."""

import re
from pathlib import Path

import pytest
from agents import train
from agents.common import CONFIG_DIR, load_yaml, save_yaml
from agents.train import resolve_config
from agents.train_config import TrainConfigError, keys_table

from helpers import tiny_config

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(CONFIG_DIR.glob("*.yml")) + sorted((ROOT / "agents" / "zoo").glob("*/config.yml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_config_passes_the_check(path):
    config = load_yaml(path)
    resolve_config(config, config["algo"], 0, None, None)


def ppo_config(**changes):
    config = load_yaml(CONFIG_DIR / "ppo.yml")
    for key, value in changes.items():
        if isinstance(value, dict):
            config.setdefault(key, {}).update(value)
        else:
            config[key] = value
    return config


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"bogus_key": 1}, "unknown key 'bogus_key'; valid: algo, policy"),
        ({"total_timestep": 5}, "unknown key 'total_timestep'; did you mean 'total_timesteps'?"),
        (
            {"hyperparameters": {"learning_rat": 1e-3}},
            "unknown key 'hyperparameters.learning_rat'; did you mean 'learning_rate'?",
        ),
        ({"vecnormalize": {"clip_ob": 5.0}}, "'vecnormalize.clip_ob'; did you mean 'clip_obs'?"),
        ({"env": {"mas": 2.0}}, "unknown key 'env.mas'; did you mean 'mass'?"),
        ({"env": {"mass": -1.0}}, r"env: invalid mass = -1: expected a number in \[0.1"),
        ({"env": {"mass": "heavy"}}, "env: option mass must be a number or 2 numbers"),
        ({"n_envs": 0}, "n_envs = 0: expected a positive integer"),
        ({"total_timesteps": 1.5}, "total_timesteps = 1.5: expected a positive integer"),
        ({"checkpoint_every": -1}, "checkpoint_every = -1: expected an integer >= 0"),
        ({"init_log_std": "small"}, "init_log_std = 'small': expected a finite number"),
        ({"hyperparameters": []}, "hyperparameters must be a mapping, got list"),
        # PPO takes no action noise: build_model would pass it to PPO and fail after writing.
        ({"action_noise_std": 0.1}, "action_noise_std is for sac and td3, not ppo"),
        (
            {"hyperparameters": {"policy_kwargs": {"activation_fn": "gelu"}}},
            "activation_fn = 'gelu': expected one of",
        ),
        # Values that SB3 took and failed on with a traceback, after config.yml was written,
        # or trained with (a discount of 5).
        ({"hyperparameters": {"batch_size": "abc"}}, "batch_size = 'abc': expected a positive"),
        ({"hyperparameters": {"n_steps": 0}}, "n_steps = 0: expected a positive integer"),
        ({"hyperparameters": {"gamma": 5}}, r"gamma = 5: expected a number in \[0, 1\]"),
        ({"hyperparameters": {"learning_rate": "lin_x"}}, "learning_rate = 'lin_x': expected"),
        ({"hyperparameters": {"clip_range": -0.2}}, "clip_range = -0.2: expected a number >= 0"),
        ({"hyperparameters": {"max_grad_norm": float("nan")}}, "max_grad_norm = nan: expected"),
        ({"vecnormalize": {"clip_obs": "abc"}}, "vecnormalize.clip_obs = 'abc': expected a num"),
        ({"vecnormalize": {"norm_obs": 1}}, "vecnormalize.norm_obs = 1: expected true or false"),
        (
            {"hyperparameters": {"policy_kwargs": {"bogus_kw": 1}}},
            "unknown key 'hyperparameters.policy_kwargs.bogus_kw'",
        ),
        (
            {"hyperparameters": {"policy_kwargs": {"net_arch": "64"}}},
            "net_arch = '64': expected a list of layer widths",
        ),
        ({"init_from": 5}, "init_from = 5: expected a policy directory's path or null"),
        ({"init_log_std": float("nan")}, "init_log_std = nan: expected a finite number"),
        ({"seed": -1}, r"seed = -1: expected an integer in \[0, 2\*\*32 - 1\]"),
        ({"seed": 2**32}, r"seed = 4294967296: expected an integer in \[0, 2\*\*32 - 1\]"),
        ({"hyperparameters": {"stats_window_size": 0}}, "stats_window_size = 0: expected a pos"),
        ({"vecnormalize": {"clip_obs": -1.0}}, "vecnormalize.clip_obs = -1.0: expected a num"),
    ],
)
def test_a_config_with_an_unknown_key_or_a_bad_value_is_refused(changes, message):
    with pytest.raises(TrainConfigError, match=message):
        resolve_config(ppo_config(**changes), "ppo", 0, None, None)


def test_hyperparameters_are_checked_against_the_algorithm_they_are_for():
    """``buffer_size`` is SAC's, not PPO's; ``n_epochs`` is PPO's, not SAC's."""
    with pytest.raises(TrainConfigError, match="'hyperparameters.buffer_size'"):
        resolve_config(ppo_config(hyperparameters={"buffer_size": 1000}), "ppo", 0, None, None)
    sac = load_yaml(CONFIG_DIR / "sac.yml")
    sac["hyperparameters"]["n_epochs"] = 8
    with pytest.raises(TrainConfigError, match="'hyperparameters.n_epochs'"):
        resolve_config(sac, "sac", 0, None, None)


def test_whole_float_counts_become_ints_and_infinite_clips_pass():
    """A batch_size of 64.0 passed the check and failed in SB3's slicing after files were
    written; VecNormalize's clip_obs of .inf is its way to say no clipping."""
    config = ppo_config(
        seed=7.0,
        total_timesteps=2.0e6,
        hyperparameters={
            "batch_size": 64.0,
            "n_steps": 256.0,
            "policy_kwargs": {"net_arch": [32.0]},
        },
        vecnormalize={"clip_obs": float("inf")},
    )
    resolved = resolve_config(config, "ppo", 7.0, None, None)
    hyper = resolved["hyperparameters"]
    for value in (
        resolved["seed"],
        resolved["total_timesteps"],
        hyper["batch_size"],
        hyper["n_steps"],
        *hyper["policy_kwargs"]["net_arch"],
    ):
        assert type(value) is int, value
    assert resolved["vecnormalize"]["clip_obs"] == float("inf")


def test_a_command_line_seed_out_of_range_is_refused_before_writing(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(SystemExit, match=r"^error: seed = -1: expected an integer in \[0, 2\*\*32"):
        train.main(["--algo", "ppo", "--seed", "-1", "--out", str(out)])
    assert not out.exists()


def test_a_configs_seed_is_the_runs_unless_the_command_line_gives_one(tmp_path):
    """The key's doc says --seed replaces it; without --seed the run took seed 0."""
    path = tmp_path / "seeded.yml"
    save_yaml(tiny_config("ppo", seed=7), path)
    common = ["--algo", "ppo", "--config", str(path), "--no-progress-bar"]
    train.main([*common, "--out", str(tmp_path / "own")])
    train.main([*common, "--seed", "2", "--out", str(tmp_path / "given")])
    assert load_yaml(tmp_path / "own" / "config.yml")["seed"] == 7
    assert load_yaml(tmp_path / "given" / "config.yml")["seed"] == 2
    # A seed of null is no seed: the run takes 0 (it failed converting None).
    save_yaml(tiny_config("ppo") | {"seed": None}, path)
    train.main([*common, "--out", str(tmp_path / "null")])
    assert load_yaml(tmp_path / "null" / "config.yml")["seed"] == 0


def test_train_refuses_the_config_in_one_line_before_writing_anything(tmp_path, capsys):
    path = tmp_path / "typo.yml"
    path.write_text((CONFIG_DIR / "ppo.yml").read_text() + "total_timestep: 100\n")
    out = tmp_path / "run"
    with pytest.raises(SystemExit, match="^error: config: unknown key 'total_timestep'"):
        train.main(["--algo", "ppo", "--config", str(path), "--out", str(out)])
    assert not out.exists()


def test_the_readme_table_is_the_declared_keys():
    readme = (ROOT / "agents" / "README.md").read_text()
    section = readme.split("## Training configs", 1)[1]
    table = re.search(r"\| key \| what it is \|\n(\|.*\|\n)+", section)
    assert table is not None and table.group(0) == keys_table()


def test_off_policy_noise_and_whole_float_counts_pass_and_null_sections_are_empty():
    sac = load_yaml(CONFIG_DIR / "sac.yml")
    sac["action_noise_std"] = 0.2
    resolve_config(sac, "sac", 0, None, None)
    for bad in (None, -0.1):
        sac["action_noise_std"] = bad
        with pytest.raises(TrainConfigError, match=f"action_noise_std = {bad}: expected a num"):
            resolve_config(sac, "sac", 0, None, None)
    # YAML reads 2.0e6 as a float; it is a whole number of steps.
    config = ppo_config(total_timesteps=2.0e6, checkpoint_every=1.0e6)
    assert resolve_config(config, "ppo", 0, None, None)["total_timesteps"] == 2.0e6
    # A section whose entries are all commented out is null in YAML.
    nulls = ppo_config(vecnormalize=None, env=None)
    nulls["hyperparameters"] = None
    resolved = resolve_config(nulls, "ppo", 0, None, None)
    assert resolved["env"] == {"task": "random"} and resolved["hyperparameters"] == {}


def test_an_unknown_algorithm_is_refused_by_name():
    from agents.train_config import check_train_config

    with pytest.raises(TrainConfigError, match="algo 'a2c': expected one of ppo"):
        check_train_config({"algo": "a2c"}, "a2c")


@pytest.mark.parametrize(("train_freq", "recorded"), [(4.0, 4), ([2.0, "step"], [2, "step"])])
def test_sacs_train_freq_in_yamls_forms_trains(train_freq, recorded, tmp_path):
    """A whole float or YAML's list form failed in SB3 (which takes an int or a tuple) after
    config.yml was written."""
    path = tmp_path / "sac.yml"
    config = tiny_config("sac")
    config["hyperparameters"]["train_freq"] = train_freq
    save_yaml({k: v for k, v in config.items() if k != "seed"}, path)
    out = tmp_path / "run"
    train.main(["--algo", "sac", "--config", str(path), "--no-progress-bar", "--out", str(out)])
    assert load_yaml(out / "config.yml")["hyperparameters"]["train_freq"] == recorded
    episodic = {"hyperparameters": config["hyperparameters"] | {"train_freq": [2, "episode"]}}
    resolve_config(config | episodic, "sac", 0, None, None)
    hourly = {"hyperparameters": config["hyperparameters"] | {"train_freq": [2, "hour"]}}
    with pytest.raises(TrainConfigError, match=r"train_freq = \[2, 'hour'\]: expected"):
        resolve_config(config | hourly, "sac", 0, None, None)
