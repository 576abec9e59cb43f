"""Tests of the agents package: baselines, training, policy directories, evaluation, main."""

import json
import pickle
import shlex
import shutil
import statistics
from pathlib import Path

import numpy as np
import pytest
import safetensors
from agents import evaluate, export, main, policies, select, targets, time_to_quality, train
from agents.baselines import BASELINES, IntegralSmc, ZeroResidual, get_policy
from agents.common import (
    CONFIG_DIR,
    POLICY_OPTION_KEYS,
    load_yaml,
    make_sb3_env,
    numerics,
    save_yaml,
)
from agents.evaluate import Scenario
from agents.policies import load_policy_dir, resolve_policies
from agents.references.rounded_square import CSV, reference_rows
from stable_baselines3.common.vec_env import VecNormalize

import cablegym
from cablegym import _core
from cablegym.config import OPTION_DEFAULTS, OPTION_SPECS, env_options
from helpers import Payload, save_config_file, tiny_config

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny PPO run through the CLI, and the in-memory result of the same config."""
    out = tmp_path_factory.mktemp("run") / "ppo_tiny"
    config_path = out.parent / "tiny.yml"
    save_config_file(tiny_config("ppo"), config_path)
    train.main(
        [
            "--algo",
            "ppo",
            "--task",
            "random",
            "--config",
            str(config_path),
            "--seed",
            "3",
            "--out",
            str(out),
            "--no-progress-bar",
        ]
    )
    return out


def sample_obs(n: int = 8) -> np.ndarray:
    """Observations from a few steps of the random task with random residuals."""
    env = make_sb3_env(n, task="random", mass=(1.5, 3.5))
    env.seed(11)
    obs = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, *_ = env.step(rng.uniform(-0.5, 0.5, (n, 3)).astype(np.float32))
    return obs


STEEP_GAINS = {"sliding_slope", "switching_gain"}


def test_baselines_predict_zero_residuals_of_batch_shape():
    obs = sample_obs(5)
    for name, policy in BASELINES.items():
        assert get_policy(name) is policy
        # The tension-aware baselines are the integral SMC with one tension option more, the
        # observer SMCs the plain SMC with the observer's three (and the steep one's gains).
        observer = {"observer_bandwidth", "boundary_layer", "observer_delay"}
        observers = {
            "smc_eso": observer,
            "smc_eso_steep": observer | STEEP_GAINS,
            "smc_eso_steep_hard": observer | STEEP_GAINS,
            "smc_eso_fc_hard": observer | STEEP_GAINS | {"friction_compensation", "tension_min"},
            "smc_eso_hard": observer | STEEP_GAINS | {"friction_compensation", "tension_min"},
            "smc_eso_sched_hard": observer
            | STEEP_GAINS
            | {"friction_compensation", "tension_min"}
            | {"observer_bandwidth_heavy", "observer_schedule_masses"},
            "smc_eso_id_hard": observer
            | STEEP_GAINS
            | {"friction_compensation", "tension_min"}
            | {"observer_bandwidth_heavy", "observer_schedule_masses", "observer_delay_dither"},
        }
        base = "smc" if name in observers else name.split("_floor")[0].split("_tfb")[0]
        extra = {k: v for k, v in policy.env_kwargs.items() if k not in ("base", "action")}
        assert policy.env_kwargs["base"] == base and policy.env_kwargs["action"] == "residual"
        if name in observers:
            assert set(extra) == observers[name]
        else:
            assert set(extra) <= {"tension_min", "tension_feedback_gain"}
            assert len(extra) == (0 if base == name else 1)
        actions, state = policy.predict(obs, deterministic=True)
        assert state is None
        assert actions.shape == (5, 3) and actions.dtype == np.float32
        assert not actions.any()
        assert policy.predict(obs[0])[0].shape == (3,)
    with pytest.raises(KeyError, match="no baseline"):
        get_policy("lqr")


# The baselines that are a controller law alone (run_experiment knows the laws by name).
LAW_BASELINES = [n for n, p in BASELINES.items() if set(p.env_kwargs) == {"base", "action"}]


@pytest.mark.parametrize("name", LAW_BASELINES)
@pytest.mark.parametrize(
    ("task", "mass"), [("step_x", 1.5), ("step_phi", 3.5), ("circle", 2.5), ("circle", 3.5)]
)
def test_baseline_episode_reproduces_run_experiment(name, task, mass):
    metrics = evaluate.run_episodes(BASELINES[name], task, mass, episodes=2, seed=0)
    expected = cablegym.run_experiment(task, name, mass)["metrics"]
    assert len(metrics) == 2
    for m in metrics:
        assert set(m) == set(expected) | {"terminated"} and m["terminated"] == 0.0
        for key, value in expected.items():
            assert m[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key


def test_an_integral_gain_reaches_run_experiment_as_it_reaches_the_env():
    (metrics,) = evaluate.run_episodes(IntegralSmc(6.25), "step_x", 1.5, episodes=1, seed=0)
    expected = cablegym.run_experiment("step_x", "smc_integral", 1.5, integral_gain=6.25)
    default = cablegym.run_experiment("step_x", "smc_integral", 1.5)["metrics"]
    assert expected["metrics"]["rmse_pos_mm"] > 2 * default["rmse_pos_mm"]
    for key, value in expected["metrics"].items():
        assert metrics[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
    with pytest.raises(_core.InvalidParameterError, match="integral_gain"):
        cablegym.run_experiment("step_x", "smc_integral", integral_gain=-1.0)


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_zero_initialised_actor_starts_from_the_base_controller(algo, tmp_path):
    config = tiny_config(algo)
    venv = make_sb3_env(2, **config["env"])
    model = train.build_model(config, VecNormalize(venv, **config["vecnormalize"]), None)
    obs = np.random.default_rng(1).normal(size=(6, venv.observation_space.shape[0]))
    actions, _ = model.predict(obs.astype(np.float32), deterministic=True)
    np.testing.assert_array_equal(actions, np.zeros((6, 3)))


def test_a_lin_hyperparameter_decays_linearly_to_zero_over_the_run(tmp_path):
    config = tiny_config("ppo")
    config["hyperparameters"].update(learning_rate="lin_1e-3", clip_range="lin_0.2")
    model = train.train(config, tmp_path / "run", "test", progress_bar=False).model
    assert model.lr_schedule(1.0) == pytest.approx(1e-3)
    assert model.lr_schedule(0.25) == pytest.approx(2.5e-4)
    assert model.clip_range(0.5) == pytest.approx(0.1)
    # The last update ran at the end of the run, where the schedule reaches zero.
    assert model._current_progress_remaining == pytest.approx(0.0)
    assert model.policy.optimizer.param_groups[0]["lr"] == pytest.approx(0.0)
    saved = load_yaml(tmp_path / "run" / "config.yml")["hyperparameters"]
    assert saved["learning_rate"] == "lin_1e-3" and saved["clip_range"] == "lin_0.2"


@pytest.mark.parametrize("value", ["lin_", "lin_fast", "lin_-1e-3", "lin_nan", "cos_1e-3", True])
def test_a_hyperparameter_schedule_other_than_a_number_or_lin_is_refused(value):
    with pytest.raises(ValueError, match=r"hyperparameters\.learning_rate: expected a number"):
        train.schedule("learning_rate", value)


def test_training_saves_a_policy_dir_that_reproduces_its_actions(trained, tmp_path):
    for f in ("model.zip", "vecnormalize.pkl", "config.yml", "command.txt", *policies.POLICY_FILES):
        assert (trained / f).is_file(), f
    assert (trained / "tb").is_dir()
    for f in ("model.zip", *policies.POLICY_FILES):
        assert (trained / "checkpoints" / "step_128" / f).is_file(), f
    config = load_yaml(trained / "config.yml")
    assert config["algo"] == "ppo" and config["seed"] == 3
    assert config["env"]["task"] == "random" and config["env"]["mass"] == [1.5, 3.5]
    assert config["total_timesteps"] == 256
    command = (trained / "command.txt").read_text()
    assert "agents.train" in command and "--seed 3" in command and "seed: 3" in command

    # The same config trained in memory gives the same model: the saved one acts identically.
    result = train.train(tiny_config("ppo"), tmp_path / "again", "test", progress_bar=False)
    obs = sample_obs()
    expected, _ = policies.predict_in_blocks(
        result.model.predict, result.model.get_env().normalize_obs(obs)
    )
    loaded = load_policy_dir(trained)
    actions, _ = loaded.predict(obs)
    assert loaded.name == "ppo_tiny"
    assert np.abs(expected).max() > 0  # training moved the actor off zero
    np.testing.assert_array_equal(actions, expected)
    np.testing.assert_array_equal(load_policy_dir(tmp_path / "again").predict(obs)[0], expected)


def test_evaluate_writes_json_table_and_figures(tmp_path):
    out, json_path = tmp_path / "eval", tmp_path / "m.json"
    tasks = ["step_x", "step_phi", "circle", "random", "custom"]
    evaluate.main(
        [
            "--policies",
            "smc,pid",
            "--tasks",
            ",".join(tasks),
            "--masses",
            "1.5,3.5",
            "--episodes",
            "1",
            "--episode-time",
            "0.3",
            "--json",
            str(json_path),
            "--out",
            str(out),
            "--seed",
            "4",
        ]
    )
    records = json.loads(json_path.read_text())
    assert len(records) == 2 * len(tasks) * 2
    keys = {
        "policy",
        "task",
        "mass",
        "condition",
        "exploration_noise",
        "episode",
        "terminated",
        *_core.METRIC_NAMES,
    }
    assert all(set(r) == keys for r in records)
    assert not any(r["terminated"] for r in records)
    assert {(r["policy"], r["task"], r["mass"]) for r in records} == {
        (p, t, m) for p in ("smc", "pid") for t in tasks for m in (1.5, 3.5)
    }
    table = (out / "table.md").read_text().splitlines()
    assert table[0].startswith("| task | mass (kg) | policy | rmse_pos_mm | rmse_phi_mrad")
    assert len(table) == 2 + 2 * len(tasks) * 2
    figures = {p.name for p in out.glob("*.png")}
    expected = {f"{t}_{kind}.png" for t in tasks for kind in ("pose", "tension", "error")}
    expected |= {f"{t}_{k}.png" for t in ("circle", "random", "custom") for k in ("path", "phi")}
    assert figures == expected | {"bars.png"}
    assert all((out / f).stat().st_size > 10_000 for f in figures)


def test_an_episode_that_leaves_the_workspace_is_counted_and_fails_a_target():
    # Regression: evaluation read only the episode's metrics, whose tracking figures cover the
    # time it ran, so an episode that left the workspace early passed for a short good one. A
    # constant φ residual of 5 rad/s² overpowers the SMC's 2 rad/s² switching gain.
    (pushed,) = resolve_policies(["const:smc:0/0/1"])
    pushed.env_kwargs["residual_scale"] = 5.0
    (record,) = evaluate.run_episodes(pushed, "circle", 2.5, 1, 0)
    assert record["terminated"] == 1.0
    (held,) = evaluate.run_episodes(get_policy("smc"), "circle", 2.5, 1, 0)
    assert held["terminated"] == 0.0
    summary = evaluate.summarise(
        evaluate.cell_records(pushed, "circle", 2.5, Scenario(), [record])
        + evaluate.cell_records(get_policy("smc"), "circle", 2.5, Scenario(), [held])
    )
    (row,) = targets.target_rows(summary, [pushed.name])
    assert "ended early" in row["failed"]


def test_evaluate_checks_a_target_and_writes_target_md(tmp_path, capsys):
    out, json_path = tmp_path / "eval", tmp_path / "m.json"
    pushes = "const:smc_integral:0/0.3/0,const:smc_integral:0/-0.3/0"
    evaluate.main(
        ["--policies", f"smc_integral,{pushes}", "--tasks", "circle", "--masses", "3.5"]
        + ["--episodes", "3", "--episode-time", "1.5", "--condition", "full", "--seed", "2"]
        + ["--json", str(json_path), "--out", str(out), "--no-figures", "--target", "realistic"]
    )
    records = json.loads(json_path.read_text())
    means = {
        name: {
            key: statistics.mean(r[key] for r in records if r["policy"] == name)
            for key in ("rmse_pos_mm", "chattering")
        }
        for name in {r["policy"] for r in records}
    }
    check = (out / "target.md").read_text()
    assert check.startswith(targets.SPREAD_NOTE)
    assert check in capsys.readouterr().out
    rows = [line for line in check.splitlines() if line.startswith("| const:")]
    assert len(rows) == 2 and "smc_integral | circle" not in check
    base = means["smc_integral"]
    for row in rows:
        name = row.split(" | ")[0].removeprefix("| ")
        failed = [
            label
            for label, ok in (
                ("pos", means[name]["rmse_pos_mm"] < base["rmse_pos_mm"]),
                ("chattering", means[name]["chattering"] <= base["chattering"]),
            )
            if not ok
        ]
        verdict = "met" if not failed else "missed: " + ", ".join(failed)
        assert row.endswith(f"| {verdict} |"), row
        assert f"\n{name}: met in {int(not failed)} of 1 cells\n" in check
        ratio = means[name]["rmse_pos_mm"] / base["rmse_pos_mm"]
        assert f"| {ratio:.4g} ± " in row


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--condition", "nominal"], "judged under --condition full, not nominal"),
        (["--condition", "full", "--tasks", "circle,step_x"], "not on step_x"),
    ],
)
def test_evaluate_refuses_a_target_outside_its_condition_or_tasks(args, message, capsys):
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--target", "realistic", "--tasks", "circle", *args])
    assert message in capsys.readouterr().err


def test_evaluate_refuses_a_target_without_its_baseline():
    with pytest.raises(
        SystemExit, match="compares with smc_integral: add smc_integral to --policies"
    ):
        evaluate.main(
            ["--policies", "smc", "--tasks", "circle", "--condition", "full"]
            + ["--target", "realistic", "--no-figures"]
        )


SHORT = Scenario(episode_time=0.2)


def test_random_task_gives_every_policy_the_same_references():
    a = evaluate.record_trace(BASELINES["smc"], "random", 2.5, 7, SHORT)
    b = evaluate.record_trace(BASELINES["pid"], "random", 2.5, 7, SHORT)
    c = evaluate.record_trace(BASELINES["smc"], "random", 2.5, 8, SHORT)
    np.testing.assert_array_equal(a.reference, b.reference)
    assert not np.array_equal(a.reference, c.reference)
    assert a.time.shape == (21,) and a.pose.shape == (21, 3) and a.tension.shape == (21, 4)
    assert not np.array_equal(a.pose, b.pose)


def fine_tune_config(tmp_path: Path, **env: object) -> Path:
    """The tiny PPO config with a frozen optimiser (learning rate 0) and other env options."""
    config = tiny_config("ppo")
    config["hyperparameters"]["learning_rate"] = 0.0
    config["env"].update(env)
    return save_config_file(config, tmp_path / "fine_tune.yml")


def test_init_from_starts_from_the_policy_dirs_weights_and_statistics(trained, tmp_path):
    # A fine-tuning reward (chatter_weight) and learning rate 0: the run must keep the source's
    # network exactly (not zero its actor) and continue its normalisation statistics.
    out = tmp_path / "fine_tuned"
    config_path = fine_tune_config(tmp_path, chatter_weight=1.0)
    common = ["--algo", "ppo", "--config", str(config_path), "--seed", "4", "--no-progress-bar"]
    train.main([*common, "--init-from", str(trained), "--trust-pickle", "--out", str(out)])

    config = load_yaml(out / "config.yml")
    assert config["init_from"] == str(trained) and config["env"]["chatter_weight"] == 1.0
    source, tuned = (load_policy_dir(d).policy for d in (trained, out))
    assert policies.ALGOS["ppo"].load(out / "model.zip", device="cpu").num_timesteps == 256
    assert source.action_net.weight.abs().max() > 0
    source_params, tuned_params = source.state_dict(), tuned.state_dict()
    assert source_params.keys() == tuned_params.keys()
    for name, value in source_params.items():
        np.testing.assert_array_equal(tuned_params[name].numpy(), value.numpy(), err_msg=name)
    stats = [
        VecNormalize.load(str(d / "vecnormalize.pkl"), make_sb3_env(2)) for d in (trained, out)
    ]
    # The run's 256 agent steps and its first reset's 2 observations, on top of the source's.
    assert stats[1].obs_rms.count == pytest.approx(stats[0].obs_rms.count + 256 + 2)

    fresh = tmp_path / "fresh"
    train.main([*common, "--out", str(fresh)])
    assert load_policy_dir(fresh).policy.action_net.weight.abs().max() == 0


def crafted_run(trained: Path, tmp_path: Path) -> tuple[Path, Path]:
    """A copy of the trained run whose pickles (the run's and its checkpoints') leave a mark."""
    run, mark = tmp_path / "crafted", tmp_path / "unpickled.txt"
    shutil.copytree(trained, run, ignore=shutil.ignore_patterns("tb"))
    for pkl in [*run.rglob("*.pkl")]:
        pkl.write_bytes(pickle.dumps(Payload(mark)))
    return run, mark


def test_training_unpickles_no_run_without_trust_pickle(trained, tmp_path, capsys):
    """--init-from was refused without --trust-pickle, but a config's init_from and --resume
    unpickled the run's files unasked."""
    run, mark = crafted_run(trained, tmp_path)
    config = tiny_config("ppo") | {"init_from": str(run)}
    config_path = save_config_file(config, tmp_path / "init_from.yml")
    out = tmp_path / "out"
    argv = ["--algo", "ppo", "--config", str(config_path), "--out", str(out)]
    with pytest.raises(SystemExit, match=r"init_from: .*pass --trust-pickle"):
        train.main([*argv, "--no-progress-bar"])
    with pytest.raises(SystemExit):
        train.main(["--resume", str(run), "--no-progress-bar"])
    assert "--resume reads" in capsys.readouterr().err
    resolved = load_yaml(run / "config.yml")
    with pytest.raises(policies.UnsafePolicyError, match="resuming reads"):
        train.train(resolved, out, "", resume_from=train.latest_checkpoint(run))
    with pytest.raises(policies.UnsafePolicyError, match="init_from: .*pass --trust-pickle"):
        time_to_quality.train_seed(config_path, 0, out)
    assert not mark.exists() and not out.exists()
    # Trusted, the crafted pickle runs: the flag is what stood between it and the machine (and
    # the None it unpickles to is then no VecNormalize).
    with pytest.raises(AttributeError):
        train.main([*argv, "--no-progress-bar", "--trust-pickle"])
    assert mark.read_text() == "ran"


def test_init_from_refuses_another_algorithm_other_spaces_and_a_non_policy_dir(
    trained, tmp_path, capsys
):
    other_spaces = fine_tune_config(tmp_path, action="residual_torque")
    args = ["--algo", "ppo", "--config", str(other_spaces), "--no-progress-bar", "--trust-pickle"]
    with pytest.raises(
        SystemExit,
        match=r"error: init_from: .* observation shape \(28,\), this config's env has \(29,\)",
    ):
        train.main([*args, "--init-from", str(trained), "--out", str(tmp_path / "a")])
    sac_dir = tmp_path / "sac_policy"
    shutil.copytree(trained, sac_dir)
    save_yaml(load_yaml(trained / "config.yml") | {"algo": "sac"}, sac_dir / "config.yml")
    with pytest.raises(SystemExit, match="error: .*holds a 'sac' policy, the config trains 'ppo'"):
        train.main([*args, "--init-from", str(sac_dir), "--out", str(tmp_path / "b")])
    with pytest.raises(SystemExit):
        train.parse_args(["--algo", "ppo", "--init-from", str(tmp_path)])
    with pytest.raises(SystemExit):
        train.parse_args(["--resume", str(trained), "--init-from", str(trained)])
    capsys.readouterr()
    with pytest.raises(SystemExit):  # it unpickles the source: only under --trust-pickle
        train.parse_args(["--algo", "ppo", "--init-from", str(trained)])
    assert "pass --trust-pickle if it is a run of your own" in capsys.readouterr().err


def test_policy_dir_runs_through_policies_path(trained, tmp_path):
    json_path = tmp_path / "m.json"
    evaluate.main(
        [
            "--policies",
            f"smc,{trained}",
            "--tasks",
            "circle",
            "--masses",
            "2.5",
            "--episodes",
            "2",
            "--episode-time",
            "0.5",
            "--json",
            str(json_path),
            "--out",
            str(tmp_path),
            "--no-figures",
        ]
    )
    records = json.loads(json_path.read_text())
    assert [(r["policy"], r["episode"]) for r in records] == [
        ("smc", 0),
        ("smc", 1),
        ("ppo_tiny", 0),
        ("ppo_tiny", 1),
    ]
    # The CLI's 0.5 s episodes end before the default metrics window starts, so it counts them
    # from 0 s.
    learned = evaluate.run_episodes(
        load_policy_dir(trained), "circle", 2.5, 1, 0, Scenario(episode_time=0.5, window_start=0.0)
    )
    assert records[2]["rmse_pos_mm"] == learned[0]["rmse_pos_mm"] > 0
    assert records[2]["chattering"] != records[0]["chattering"]


def test_zoo_loading_and_the_empty_zoo(trained, tmp_path, monkeypatch):
    zoo = tmp_path / "zoo"
    zoo.mkdir()
    (zoo / "README.md").write_text("empty")
    with pytest.raises(ValueError, match="holds no policy"):
        resolve_policies(["zoo"], zoo=zoo)
    monkeypatch.setattr(policies, "ZOO_DIR", zoo)
    with pytest.raises(SystemExit, match="holds no policy"):
        evaluate.main(["--policies", "zoo", "--tasks", "circle"])
    shutil.copytree(trained, zoo / "shipped", ignore=shutil.ignore_patterns("tb", "checkpoints"))
    (zoo / "incomplete").mkdir()
    (zoo / "incomplete" / "model.zip").write_text("")
    found = resolve_policies(["smc", "zoo"], zoo=zoo)
    assert [p.name for p in found] == ["smc", "shipped"]
    assert [p.name for p in resolve_policies(["zoo:shipped"], zoo=zoo)] == ["shipped"]
    with pytest.raises(FileNotFoundError, match="missing"):
        resolve_policies(["zoo:incomplete"], zoo=zoo)
    with pytest.raises(ValueError, match="unknown policy"):
        resolve_policies(["lqr"], zoo=zoo)
    with pytest.raises(ValueError, match="repeated"):
        resolve_policies(["smc", "smc"], zoo=zoo)


def test_labelled_items_rename_one_policy_each_without_renaming_the_baseline(
    trained, tmp_path, monkeypatch
):
    # Two runs' checkpoints of one step share the directory name; labels tell them apart.
    a = tmp_path / "a" / "step_8"
    b = tmp_path / "b" / "step_8"
    for d in (a, b, tmp_path / "x=y"):
        shutil.copytree(trained, d, ignore=shutil.ignore_patterns("tb", "checkpoints"))
    with pytest.raises(ValueError, match="repeated: step_8"):
        resolve_policies([str(a), str(b)])
    found = resolve_policies([f"s0={a}", f"s1={b}", "base=smc", "smc"])
    assert [p.name for p in found] == ["s0", "s1", "base", "smc"]
    assert found[3] is BASELINES["smc"] and found[2].env_kwargs == found[3].env_kwargs
    # A path with '=' in it stays a path; an item that is not one policy is refused.
    monkeypatch.chdir(tmp_path)
    assert [p.name for p in resolve_policies(["x=y"])] == ["x=y"]
    with pytest.raises(ValueError, match="names one policy"):
        resolve_policies(["all=zoo"])
    with pytest.raises(ValueError, match="needs an item"):
        resolve_policies(["s0="])
    with pytest.raises(ValueError, match="repeated: s0"):
        resolve_policies(["s0=smc", "s0=pid"])


@pytest.mark.parametrize("path", policies.zoo_dirs(), ids=lambda p: p.name)
def test_a_shipped_policy_loads_tracks_and_says_how_it_was_trained(path):
    policy = load_policy_dir(path)
    (record,) = evaluate.evaluate(
        [policy], ["circle"], [2.5], 1, 0, Scenario(episode_time=3.0), show_progress=False
    )
    assert record["slack_events"] == 0 and record["rmse_pos_mm"] < 5.0, record
    assert (path / "command.txt").read_text().startswith("python -m agents.train ")
    assert not [f for f in ("model.zip", "vecnormalize.pkl") if (path / f).exists()]
    card = (path / "README.md").read_text()
    for heading in ("## Training", "## Selection", "## Results", "## Where it loses"):
        assert heading in card, heading


def command_options(line: str) -> dict[str, str]:
    """The ``--flag value`` pairs (``--flag``: "") of one command line."""
    tokens = shlex.split(line)
    options: dict[str, str] = {}
    for i, token in enumerate(tokens):
        if token.startswith("--"):
            value = tokens[i + 1] if i + 1 < len(tokens) else ""
            options[token] = "" if value.startswith("--") else value
    return options


@pytest.mark.parametrize("path", policies.zoo_dirs(), ids=lambda p: p.name)
def test_a_shipped_policys_command_is_bounded_by_steps_and_gives_its_config(path):
    # Every training command names committed configs only and stops at a step count, so that
    # it trains the same steps on any machine; a fine-tuning's source is trained by an earlier
    # line of the same file; the last line's resolved config is the shipped config.yml.
    lines = [
        line
        for line in (path / "command.txt").read_text().splitlines()
        if line.startswith("python -m agents.train ")
    ]
    assert lines
    outputs: list[str] = []
    for line in lines:
        options = command_options(line)
        assert "--max-minutes" not in options, line
        config_path = Path(options["--config"])
        assert not config_path.is_absolute() and (ROOT / config_path).is_file(), line
        assert str(config_path).startswith("agents/configs/"), line
        if "--init-from" in options:
            assert options["--init-from"] in outputs, line
        outputs.append(options["--out"])
        total = options.get("--total-timesteps")
        resolved = train.resolve_config(
            load_yaml(ROOT / config_path),
            options["--algo"],
            int(options["--seed"]),
            options.get("--task"),
            None if total is None else int(total),
        )
        if "--init-from" in options:
            resolved["init_from"] = options["--init-from"]
        if "--checkpoint-every" in options:
            resolved["checkpoint_every"] = int(options["--checkpoint-every"])
    assert resolved == load_yaml(path / "config.yml")


@pytest.mark.parametrize("path", sorted(CONFIG_DIR.glob("*.yml")), ids=lambda p: p.name)
def test_every_shipped_config_resolves_and_builds_its_model(path):
    config = load_yaml(path)
    resolved = train.resolve_config(config, config["algo"], 0, None, None)
    n_envs = int(resolved["n_envs"])
    env = VecNormalize(make_sb3_env(n_envs, **resolved["env"]), **resolved["vecnormalize"])
    model = train.build_model(resolved, env, None)
    assert model.n_envs == n_envs and model.action_space.shape == env.action_space.shape


def step_x_metrics_under_a_held_action(action: list[float], **env_kwargs) -> dict[str, float]:
    """The §10 metrics of the 1.5 kg step_x episode (seed 0) run by hand with ``action`` held."""
    env = cablegym.CableRobotEnv(task="step_x", mass=1.5, episode_time=5.0, **env_kwargs)
    env.reset(seed=0)
    truncated = False
    while not truncated:
        _, _, _, truncated, info = env.step(np.array(action, dtype=np.float32))
    return info["episode_metrics"]


def test_an_integral_smc_spec_is_the_integral_base_with_that_gain():
    (policy,) = resolve_policies(["smc_integral:6.25"])
    (record,) = evaluate.evaluate([policy], ["step_x"], [1.5], 1, 0, show_progress=False)
    by_hand = step_x_metrics_under_a_held_action([0, 0, 0], base="smc_integral", integral_gain=6.25)
    assert record["policy"] == "smc_integral:6.25"
    assert record["rmse_pos_mm"] == pytest.approx(by_hand["rmse_pos_mm"])
    (default,) = evaluate.evaluate(
        resolve_policies(["smc_integral"]), ["step_x"], [1.5], 1, 0, show_progress=False
    )
    assert record["rmse_pos_mm"] > 2 * default["rmse_pos_mm"]  # the old gain: a weaker integral
    for bad in ("smc_integral:fast", "smc_integral:"):
        with pytest.raises(ValueError, match="smc_integral: gain must be a number"):
            resolve_policies([bad])
    for out_of_range in ("smc_integral:-1", "smc_integral:nan", "smc_integral:2e4"):
        with pytest.raises(_core.InvalidParameterError, match=r"integral_gain .*\[0, 1e4\]"):
            resolve_policies([out_of_range])


def test_a_constant_residual_is_its_base_under_that_fixed_action():
    (policy,) = resolve_policies(["const:smc_integral:0/-0.3/0"])
    (record,) = evaluate.evaluate([policy], ["step_x"], [1.5], 1, 0, show_progress=False)
    by_hand = step_x_metrics_under_a_held_action(
        [0, -0.3, 0], base="smc_integral", residual_scale=1.0
    )
    assert record["policy"] == "const:smc_integral:0/-0.3/0"
    assert record["rmse_pos_mm"] == pytest.approx(by_hand["rmse_pos_mm"])
    (zero,) = evaluate.evaluate(
        resolve_policies(["smc_integral"]), ["step_x"], [1.5], 1, 0, show_progress=False
    )
    # The integral SMC rejects most of a constant push from its error; the tensions show it.
    assert record["max_tension_n"] != pytest.approx(zero["max_tension_n"], rel=1e-3)
    for bad in ("const:lqr:0/0/0", "const:smc:0/0", "const:smc:2/0/0", "const:smc:a/b/c"):
        with pytest.raises(ValueError, match="const"):
            resolve_policies([bad])


def test_main_writes_report_and_checks_the_target(trained, tmp_path, monkeypatch, capsys):
    zoo = tmp_path / "zoo"
    shutil.copytree(trained, zoo / "shipped", ignore=shutil.ignore_patterns("tb", "checkpoints"))
    monkeypatch.setattr(policies, "ZOO_DIR", zoo)
    out = tmp_path / "results"
    main.main(
        ["--out", str(out), "--episodes", "1", "--realistic-episodes", "2", "--episode-time", "0.3"]
    )
    report = (out / "report.md").read_text()
    for section in (
        "## The seed's experiments",
        "## Residual policies against sliding mode",
        "### Target check against smc",
        "## On the realistic plant",
        "### Target check against smc_integral",
        "### Tension target check",
    ):
        assert section in report
    for fig in (
        "seed_experiments/step_x_pose.png",
        "seed_experiments/circle_path.png",
        "residual/custom_tension.png",
        "residual/bars.png",
    ):
        assert f"]({fig})" in report and (out / fig).is_file()
    records = json.loads((out / "residual" / "metrics.json").read_text())
    assert {r["policy"] for r in records} == {"smc", "smc_integral", "shipped"}
    seed = json.loads((out / "seed_experiments" / "metrics.json").read_text())
    assert {r["policy"] for r in seed} == set(BASELINES)
    realistic = json.loads((out / "realistic" / "metrics.json").read_text())
    assert {r["condition"] for r in realistic} == {"full"}
    assert {(r["policy"], r["task"]) for r in realistic} == {
        (p, t)
        for p in (
            "smc",
            "smc_integral",
            "shipped",
            "smc_integral_floor",
            "smc_integral_tfb",
            "smc_eso",
            "smc_eso_steep",
        )
        for t in ("circle", "random")
    }
    assert {r["episode"] for r in realistic} == {0, 1} and {r["episode"] for r in records} == {0}
    printed = capsys.readouterr().out
    assert "Target check against smc\n" in printed
    assert "Target check against smc_integral on the realistic plant" in printed


@pytest.mark.parametrize("flag", ["--episodes", "--realistic-episodes"])
def test_main_refuses_fewer_than_one_episode(flag, capsys):
    with pytest.raises(SystemExit):
        main.parse_args([flag, "0"])
    assert f"{flag} must be at least 1, not 0" in capsys.readouterr().err


def test_target_rows_flag_each_criterion():
    summary = [
        {
            "policy": "smc",
            "task": "circle",
            "mass": 1.5,
            "rmse_pos_mm": 2.0,
            "rmse_phi_mrad": 1.0,
            "chattering": 1e-3,
            "slack_episodes": 0.0,
        },
        {
            "policy": "good",
            "task": "circle",
            "mass": 1.5,
            "rmse_pos_mm": 0.1,
            "rmse_phi_mrad": 1.0,
            "chattering": 1.05e-3,
            "slack_episodes": 0.0,
        },
        {
            "policy": "bad",
            "task": "circle",
            "mass": 1.5,
            "rmse_pos_mm": 0.11,
            "rmse_phi_mrad": 1.1,
            "chattering": 1.1e-3,
            "slack_episodes": 0.25,
            "terminated": 0.25,
        },
    ]
    rows = targets.target_rows(summary, ["good", "bad"])
    assert [r["failed"] for r in rows] == [[], ["pos", "phi", "chattering", "slack", "ended early"]]
    table = targets.target_table(rows)
    assert "| good | circle | 1.5 | 0.05 |" in table and "missed: pos, phi" in table


def metrics_record(
    policy: str, pos: float, phi: float, chattering: float, mass: float = 2.5, episode: int = 0
) -> dict:
    """One episode's (or a summary's) record of the random task with the metrics the target
    checks read."""
    return {
        "policy": policy,
        "task": "random",
        "mass": mass,
        "episode": episode,
        "rmse_pos_mm": pos,
        "rmse_phi_mrad": phi,
        "chattering": chattering,
        "slack_events": 0,
        "slack_episodes": 0.0,
    }


def test_the_realistic_target_wants_strictly_less_error_and_ignores_phi():
    summary = [
        metrics_record("smc_integral", 1.0, 1.0, 1e-3),
        metrics_record("better", 0.9, 5.0, 1e-3),
        metrics_record("equal", 1.0, 0.5, 1e-3),
        metrics_record("jittery", 0.5, 0.5, 1.01e-3),
    ]
    rows = targets.target_rows(summary, ["better", "equal", "jittery"], targets.TARGET_REALISTIC)
    assert [r["failed"] for r in rows] == [[], ["pos"], ["chattering"]]
    table = targets.target_table(rows, targets.TARGET_REALISTIC)
    assert "rmse_pos / smc_integral (< 1)" in table and "| better | random | 2.5 | 0.9 |" in table


def test_shipped_reference_is_the_generators_and_loads():
    rows = np.loadtxt(CSV, delimiter=",", skiprows=1)
    np.testing.assert_allclose(rows, reference_rows(), atol=1e-9)
    assert CSV.read_text().splitlines()[0] == "t,x,y,phi"
    assert rows[0, 1:].tolist() == [0.0, 0.0, 0.0] and rows[-1, 0] == 10.0
    metrics = evaluate.run_episodes(BASELINES["smc"], "custom", 2.5, 1, 0)[0]
    assert metrics["rmse_pos_mm"] < 0.01 and metrics["slack_events"] == 0


def test_benchmark_conditions_change_the_plant_but_never_the_evaluated_mass():
    options = env_options(
        **evaluate.eval_env_kwargs(BASELINES["smc"], "circle", 3.0, Scenario(condition="full"))
    )
    assert options["plant"] == "elastic" and options["mass"] == 3.0
    assert options["disturbance"] == "step"  # the full preset's imperfections are on
    results = {
        c: evaluate.run_episodes(
            BASELINES["smc"], "circle", 3.0, 1, 0, Scenario(episode_time=1.5, condition=c)
        )
        for c in ("nominal", "elastic", "full")
    }
    rmse = {c: m[0]["rmse_pos_mm"] for c, m in results.items()}
    assert len(set(rmse.values())) == 3, rmse


def test_the_nominal_condition_runs_a_policy_trained_on_elastic_cables_on_the_rigid_plant(trained):
    policy = load_policy_dir(trained)
    policy.env_kwargs = {**policy.env_kwargs, "plant": "elastic"}
    nominal = evaluate.eval_env_kwargs(policy, "random", 2.0, Scenario(condition="nominal"))
    assert nominal["plant"] == "rigid"
    elastic = evaluate.eval_env_kwargs(policy, "random", 2.0, Scenario(condition="elastic"))
    assert elastic["plant"] == "elastic"


def test_window_start_moves_only_the_tracking_metrics_window():
    # On the circle the boundary-layer SMC's error after 1 s is the tail of its approach from
    # 0.2 m away; from 2 s on it tracks to micrometres. Whole-run metrics do not move.
    smc = BASELINES["smc"]
    early = evaluate.run_episodes(smc, "circle", 2.5, 1, 0, Scenario(episode_time=3.0))[0]
    late = evaluate.run_episodes(
        smc, "circle", 2.5, 1, 0, Scenario(episode_time=3.0, window_start=2.0)
    )[0]
    assert late["rmse_pos_mm"] < 0.05 * early["rmse_pos_mm"]
    assert late["max_err_pos_mm"] < early["max_err_pos_mm"]
    assert late["energy_j"] == early["energy_j"]
    assert late["chattering"] == early["chattering"]


@pytest.mark.parametrize("window", ["-0.5", "5"])
def test_evaluate_refuses_a_window_outside_every_episode(window, capsys):
    with pytest.raises(SystemExit):
        evaluate.parse_args(["--tasks", "step_x,circle", "--window-start", window])
    assert "--window-start" in capsys.readouterr().err


def test_select_prefers_cells_met_then_the_nearest_worst_cell_then_the_later_candidate():
    def c(name: str, met: int, worst: float) -> select.Candidate:
        return select.Candidate(name, Path(name), met, 6, worst)

    assert select.best([c("a", 4, 0.9), c("b", 5, 1.2), c("c", 3, 0.5)]).name == "b"
    assert select.best([c("a", 5, 1.01), c("b", 5, 1.003), c("c", 5, 1.02)]).name == "b"
    assert select.best([c("a", 5, 1.003), c("b", 5, 1.003)]).name == "b"


def test_select_worst_ratio_is_the_largest_ratio_to_either_bound():
    rows = [
        {"pos_ratio": 0.9, "chatter_ratio": 1.002},
        {"pos_ratio": 1.01, "chatter_ratio": 0.99},
    ]
    assert select.worst_ratio(rows, targets.TARGET_REALISTIC) == pytest.approx(1.01)
    # Target (a)'s bound on the error is 1/20 of the SMC's: a ratio of 0.04 is 0.8 of it.
    rows = [{"pos_ratio": 0.04, "chatter_ratio": 1.0}]
    assert select.worst_ratio(rows, targets.TARGET_SMC) == pytest.approx(max(0.8, 1.0 / 1.05))


def test_select_names_the_cells_a_candidate_misses_and_why():
    def row(policy: str, task: str, mass: float, rmse: float, chattering: float) -> dict:
        return {
            "policy": policy,
            "task": task,
            "mass": mass,
            "rmse_pos_mm": rmse,
            "rmse_phi_mrad": 0.1,
            "chattering": chattering,
            "slack_events": 0,
            "slack_episodes": 0.0,
        }

    summary = [
        row("smc_integral", "random", 1.5, 1.0, 0.1),
        row("smc_integral", "random", 2.5, 1.0, 0.1),
        row("run/step_1", "random", 1.5, 0.8, 0.099),
        row("run/step_1", "random", 2.5, 1.03, 0.1001),
    ]
    named = [("step_1", Path("run/step_1"), ZeroResidual("run/step_1", "smc", "a checkpoint"))]
    (judged,) = select.judge(named, summary, targets.TARGET_REALISTIC)
    assert (judged.cells_met, judged.cells) == (1, 2)
    assert judged.missed == ("random 2.5 kg: pos, chattering",)
    assert judged.worst_ratio == pytest.approx(1.03)
    table = select.selection_table([judged], judged)
    assert "| random 2.5 kg: pos, chattering | yes |" in table


def test_select_judges_every_checkpoint_and_copies_the_chosen_one(trained, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(trained, run, ignore=shutil.ignore_patterns("tb"))
    steps = sorted(p.name for p in (run / "checkpoints").glob("step_*"))
    assert steps  # with the final model, at least two candidates
    dest = tmp_path / "chosen"
    select.main([str(run), "--episodes", "1", "--episode-time", "0.3", "--copy-to", str(dest)])
    table = (run / "selection.md").read_text()
    names = [line.split("|")[1].strip() for line in table.splitlines() if line.startswith("| ")]
    assert sorted(names[1:]) == sorted([*steps, "final"])
    chosen = [line.split("|")[1].strip() for line in table.splitlines() if "| yes |" in line]
    assert len(chosen) == 1
    source = run if chosen[0] == "final" else run / "checkpoints" / chosen[0]
    for name in ("vecnormalize.json", "config.yml", "command.txt", "timing.json"):
        assert (dest / name).read_bytes() == (source / name).read_bytes(), name
    # The weights: the same tensors and metadata (the header's key order may differ).
    weights = [safetensors.safe_open(d / "policy.safetensors", "pt") for d in (dest, source)]
    assert weights[0].metadata() == weights[1].metadata()
    assert sorted(weights[0].keys()) == sorted(weights[1].keys())
    for key in weights[0].keys():
        assert weights[0].get_tensor(key).equal(weights[1].get_tensor(key)), key
    assert (dest / "selection.md").read_text().startswith(f"Chosen: `{chosen[0]}`")
    assert f"chosen: {chosen[0]}" in capsys.readouterr().out
    load_policy_dir(dest)


def _selection_rows(text: str) -> dict[str, str]:
    """A selection table's worst ratio per candidate."""
    rows = [line.split("|") for line in text.splitlines() if line.startswith("| ")]
    return {r[1].strip(): r[4].strip() for r in rows[1:]}


def test_a_checkpoint_says_its_step_and_is_named_by_it_when_selected_alone(trained, tmp_path):
    """A checkpoint copied out of its run had the run's whole command and no step (re-running
    it trained another policy), and selected alone it was called its run's "final"."""
    checkpoint = sorted(
        (trained / "checkpoints").glob("step_*"), key=lambda p: int(p.name.split("_")[1])
    )[0]
    step = int(checkpoint.name.removeprefix("step_"))
    lines = (checkpoint / "command.txt").read_text().splitlines()
    assert lines[0].startswith("python -m agents.train ") and "--stop-after" not in lines[0]
    note = f"  # this checkpoint: the first command with --stop-after {step}"
    assert lines[-1] == f"step: {step}{note}"
    assert json.loads((checkpoint / "timing.json").read_text())["num_timesteps"] == step
    assert "step:" not in (trained / "command.txt").read_text()  # the final model's
    dest = tmp_path / "chosen"
    argv = [str(checkpoint), "--episodes", "1", "--episode-time", "0.3", "--copy-to", str(dest)]
    select.main(argv)
    text = (dest / "selection.md").read_text()
    assert text.startswith(f"Chosen: `{checkpoint.name}`")
    for name in ("timing.json", "numerics.json"):
        assert (dest / name).read_bytes() == (checkpoint / name).read_bytes(), name
    # What bit-for-bit retraining depends on, beside every model the run saved.
    for model in (checkpoint, trained):
        assert json.loads((model / "numerics.json").read_text()) == numerics()
    # The record says when the chosen one meets the target nowhere near every cell.
    (row,) = [line.split("|") for line in text.splitlines() if line.endswith("| yes |")]
    met, _, cells = row[2].split()
    assert ("No candidate meets the target in every cell" in text) == (int(met) < int(cells))


def test_checkpoint_every_on_the_command_line_sets_the_runs_checkpoints(tmp_path):
    config = tiny_config("ppo") | {"checkpoint_every": 10_000, "total_timesteps": 512}
    config_path = save_config_file(config, tmp_path / "tiny.yml")
    out = tmp_path / "run"
    argv = ["--algo", "ppo", "--config", str(config_path), "--out", str(out), "--no-progress-bar"]
    train.main([*argv, "--checkpoint-every", "64"])
    steps = sorted(int(p.name.removeprefix("step_")) for p in (out / "checkpoints").iterdir())
    assert steps == [128, 256, 384]  # at the rollouts (2 envs x 64 steps) from 64 on; none at 10k
    assert load_yaml(out / "config.yml")["checkpoint_every"] == 64
    other = [*argv[:-2], str(tmp_path / "other"), "--no-progress-bar"]
    with pytest.raises(SystemExit, match="checkpoint_every"):  # judged as the config's own
        train.main([*other, "--checkpoint-every", "-5"])


def test_a_new_run_into_a_runs_directory_is_refused(trained, tmp_path):
    """A second run's final model landed beside the first run's checkpoints, which
    agents.select then judged as the second run's; a start killed before its first checkpoint
    (config.yml and tb/ only), which --resume cannot continue, is trained over."""
    out = tmp_path / "run"
    shutil.copytree(trained, out)
    before = sorted((p.relative_to(out), p.stat().st_mtime_ns) for p in out.rglob("*"))
    config_path = save_config_file(tiny_config("ppo"), tmp_path / "tiny.yml")
    argv = ["--algo", "ppo", "--config", str(config_path), "--seed", "9", "--out", str(out)]
    message = r"holds a run's model or checkpoints: .*--resume .* or pass another --out"
    with pytest.raises(SystemExit, match=message):
        train.main([*argv, "--no-progress-bar"])
    assert sorted((p.relative_to(out), p.stat().st_mtime_ns) for p in out.rglob("*")) == before
    started = tmp_path / "started"
    started.mkdir()
    shutil.copy2(trained / "config.yml", started / "config.yml")
    (started / "tb").mkdir()
    train.main([*argv[:-1], str(started), "--no-progress-bar"])
    assert (started / "model.zip").is_file()


def test_select_final_takes_a_chosen_checkpoint_as_its_own_final_model(trained, tmp_path):
    """Named by its step, a checkpoint given as a run was refused by --final as a run without
    a final model."""
    checkpoint = next((trained / "checkpoints").glob("step_*"))
    dest = tmp_path / "chosen"
    argv = ["--final", "--episodes", "1", "--episode-time", "0.3", "--copy-to", str(dest)]
    select.main([str(checkpoint), str(trained), *argv])
    table = (dest / "selection.md").read_text()
    assert f"| {checkpoint} |" in table and f"| {trained}/final |" in table


def test_select_judges_several_runs_together_as_each_alone(trained, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(trained, run, ignore=shutil.ignore_patterns("tb"))
    steps = sorted(p.name for p in (run / "checkpoints").glob("step_*"))
    bare = tmp_path / "one_checkpoint"
    shutil.copytree(run / "checkpoints" / steps[0], bare)
    argv = ["--episodes", "2", "--episode-time", "0.3", "--seed", "5000"]
    select.main([str(run), *argv])
    alone = _selection_rows((run / "selection.md").read_text())
    (run / "selection.md").unlink()
    dest = tmp_path / "chosen"
    select.main([str(run), str(bare), *argv, "--copy-to", str(dest)])
    assert not (run / "selection.md").exists()  # a joint selection leaves each run's own alone
    text = (dest / "selection.md").read_text()
    joint = _selection_rows(text)
    assert sorted(joint) == sorted([*(f"{run}/{n}" for n in alone), str(bare)])
    # The same episodes: every candidate scores as it does alone, the copy as its original.
    assert all(joint[f"{run}/{n}"] == ratio for n, ratio in alone.items())
    assert joint[str(bare)] == alone[steps[0]]
    (chosen,) = (line.split("|")[1].strip() for line in text.splitlines() if "| yes |" in line)
    assert text.startswith(f"Chosen: `{chosen}` of `{run} {bare}`")
    assert f"chosen: {chosen}" in capsys.readouterr().out
    load_policy_dir(dest)


def test_select_final_judges_each_runs_final_model_alone(trained, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(trained, run, ignore=shutil.ignore_patterns("tb"))
    assert list((run / "checkpoints").glob("step_*"))  # checkpoints that --final leaves out
    other = tmp_path / "other"
    shutil.copytree(run, other)
    dest = tmp_path / "chosen"
    argv = ["--final", "--episodes", "1", "--episode-time", "0.3", "--copy-to", str(dest)]
    select.main([str(run), str(other), *argv])
    assert sorted(_selection_rows((dest / "selection.md").read_text())) == [
        f"{other}/final",
        f"{run}/final",
    ]
    shutil.rmtree(other)
    shutil.copytree(run / "checkpoints", other / "checkpoints")  # an unfinished run
    with pytest.raises(SystemExit, match="no final model"):
        select.main([str(run), str(other), *argv[:-1], str(tmp_path / "chosen_again")])


def test_select_leaves_a_shipped_policys_selection_record_alone(trained, tmp_path, monkeypatch):
    """Judging a policy of agents/zoo/ alone overwrote the selection.md that records how it was
    chosen."""
    zoo = tmp_path / "zoo"
    shipped = zoo / "shipped"
    shutil.copytree(trained / "checkpoints" / "step_128", shipped)
    (shipped / "selection.md").write_text("how it was chosen")
    monkeypatch.setattr(select, "ZOO_DIR", zoo)
    select.main([str(shipped), "--episodes", "1", "--episode-time", "0.3"])
    assert (shipped / "selection.md").read_text() == "how it was chosen"
    monkeypatch.setattr(select, "ZOO_DIR", tmp_path / "elsewhere")
    select.main([str(shipped), "--episodes", "1", "--episode-time", "0.3"])
    assert (shipped / "selection.md").read_text().startswith("Command: ")


def test_select_refuses_a_run_given_twice(trained):
    with pytest.raises(SystemExit, match="given twice"):
        select.main([str(trained), str(trained), "--episodes", "1"])


def test_select_refuses_a_directory_without_checkpoints(tmp_path):
    with pytest.raises(SystemExit, match="holds no checkpoint"):
        select.main([str(tmp_path), "--episodes", "1"])


def test_target_rows_give_each_ratio_two_paired_standard_errors():
    def record(policy: str, episode: int, pos: float, chattering: float) -> dict:
        return metrics_record(policy, pos, 1.0, chattering, mass=3.5, episode=episode)

    base_pos, base_chat = [2.0, 1.0, 3.0, 2.0], [1.0, 2.0, 1.0, 2.0]
    pol_pos, pol_chat = [1.0, 1.0, 2.0, 2.0], [1.1, 1.9, 1.2, 1.8]
    records = [
        record("smc_integral", i, p, c)
        for i, (p, c) in enumerate(zip(base_pos, base_chat, strict=True))
    ]
    records += [
        record("residual", i, p, c) for i, (p, c) in enumerate(zip(pol_pos, pol_chat, strict=True))
    ]
    summary = evaluate.summarise(records)
    rows = targets.target_rows(summary, ["residual"], targets.TARGET_REALISTIC, records)

    def two_se(pol: list[float], base: list[float]) -> float:
        diffs = [p - b for p, b in zip(pol, base, strict=True)]
        return 2 * statistics.stdev(diffs) / len(diffs) ** 0.5 / statistics.mean(base)

    assert rows[0]["pos_spread"] == pytest.approx(two_se(pol_pos, base_pos))
    assert rows[0]["chatter_spread"] == pytest.approx(two_se(pol_chat, base_chat))
    table = targets.target_table(rows, targets.TARGET_REALISTIC)
    assert f"| {6 / 8:.4g} ± {two_se(pol_pos, base_pos):.2g} |" in table
    # One episode has no spread, and the table then shows the bare ratio.
    single = [r for r in records if r["episode"] == 0]
    rows = targets.target_rows(
        evaluate.summarise(single), ["residual"], targets.TARGET_REALISTIC, single
    )
    assert rows[0]["pos_spread"] is None
    assert "| 0.5 |" in targets.target_table(rows, targets.TARGET_REALISTIC)


def test_ratios_print_off_their_bound_and_a_spread_below_rounding_as_zero():
    assert targets.with_spread(0.309, 6e-12) == "0.309 ± 0"
    assert targets.with_spread(0.9789, 0.026) == "0.9789 ± 0.026"
    assert targets.with_spread(1.0, None) == "1"
    # Beside its bound a ratio gets the digits that keep it off the bound's side it is not on.
    assert targets.with_spread(1.00004, 0.001, bound=1.0) == "1.00004 ± 0.001"
    assert targets.with_spread(0.99996, None, bound=1.0) == "0.99996"
    assert targets.with_spread(1.0, None, bound=1.0) == "1"
    assert targets.with_spread(1.00004, None, bound=1.05) == "1"


def test_a_policy_trained_over_another_integral_gain_is_evaluated_over_it(trained, tmp_path):
    # Regression: the default integral gain changed (6.25 -> 40); a policy whose config pins
    # the gain it was trained over must be evaluated over that gain.
    folder = tmp_path / "pinned"
    shutil.copytree(trained, folder, ignore=shutil.ignore_patterns("tb", "checkpoints"))
    config = load_yaml(folder / "config.yml")
    config["env"] |= {"base": "smc_integral", "integral_gain": 6.25}
    save_yaml(config, folder / "config.yml")
    (policy,) = resolve_policies([str(folder)])
    kwargs = evaluate.eval_env_kwargs(policy, "circle", 2.5, Scenario(condition="full"))
    assert kwargs["base"] == "smc_integral" and kwargs["integral_gain"] == 6.25
    baseline = evaluate.eval_env_kwargs(get_policy("smc_integral"), "circle", 2.5)
    assert env_options(**baseline)["integral_gain"] == env_options()["integral_gain"]


def test_every_switch_that_changes_the_observation_travels_with_a_policy():
    # Regression: a policy trained with observe_base_command must be evaluated with it, or its
    # network gets an observation three entries short.
    # With an observer, so that every switch is valid flipped alone (observer_ignores_residual
    # needs one).
    base = {"observer_bandwidth": 40.0}
    shape = cablegym.CableRobotEnv(**base).observation_space.shape
    changing = [
        name
        for name, default in OPTION_DEFAULTS.items()
        if isinstance(default, bool)
        and cablegym.CableRobotEnv(**base, **{name: not default}).observation_space.shape != shape
    ]
    assert "observe_base_command" in changing
    assert set(changing) <= set(POLICY_OPTION_KEYS)


def test_every_number_that_lengthens_the_action_travels_with_a_policy():
    # Regression: a policy trained with an extra action entry (pretension, the observer's delay)
    # must be evaluated with it, or its network's action is one entry too long.
    base = {"observer_bandwidth": 40.0}
    plain = cablegym.CableRobotEnv(**base)
    shapes = (plain.action_space.shape, plain.observation_space.shape)
    changing = []
    for spec in OPTION_SPECS:
        if spec["kind"] != "number" or spec["default"] != 0.0 or spec["bounds"] is None:
            continue
        value = 0.5 * spec["bounds"][0] + 0.5 * min(spec["bounds"][1], 1.0)
        try:
            env = cablegym.CableRobotEnv(**(base | {spec["name"]: value}))
        except ValueError:
            continue
        if (env.action_space.shape, env.observation_space.shape) != shapes:
            changing.append(spec["name"])
    assert {"pretension", "observer_delay_action"} <= set(changing)
    assert set(changing) <= set(POLICY_OPTION_KEYS)


def test_resume_past_the_runs_end_is_refused_and_leaves_the_run_as_it_was(trained, tmp_path):
    # It would train nothing and overwrite the final model with its latest checkpoint's.
    run = tmp_path / "run"
    shutil.copytree(trained, run, ignore=shutil.ignore_patterns("tb"))
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    for extra in (["--stop-after", "1"], []):
        with pytest.raises(SystemExit, match="nothing is left to train"):
            train.main(["--resume", str(run), *extra, "--no-progress-bar", "--trust-pickle"])
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before


def test_select_and_export_refuse_a_destination_that_holds_a_policy(trained, tmp_path, capsys):
    dest = tmp_path / "shipped"
    shutil.copytree(trained, dest, ignore=shutil.ignore_patterns("tb", "checkpoints"))
    with pytest.raises(SystemExit):
        select.parse_args([str(trained), "--copy-to", str(dest)])
    assert "--copy-to: " in capsys.readouterr().err
    with pytest.raises(SystemExit):
        export.parse_args([str(trained), str(dest), "--trust-pickle"])
    assert "already holds a policy" in capsys.readouterr().err
    export.parse_args([str(dest), str(dest), "--trust-pickle"])  # in place: adds the safe files
    file = tmp_path / "a_file"
    file.write_text("")
    with pytest.raises(SystemExit):
        select.parse_args([str(trained), "--copy-to", str(file)])
    assert "is a file, not a directory" in capsys.readouterr().err


def test_the_progress_bar_stays_out_of_output_that_is_no_terminal(capsys):
    """A log file got the bar redrawn into one line of some 36,000 characters."""
    evaluate.evaluate([BASELINES["smc"]], ["step_x"], [2.5], 1, 0, Scenario(episode_time=0.2))
    assert "evaluate" not in capsys.readouterr().err  # pytest's capture is no terminal


def test_verbose_training_prints_sb3s_statistics_and_a_quiet_one_does_not(tmp_path, capsys):
    config_path = save_config_file(tiny_config("ppo"), tmp_path / "tiny.yml")
    for flag, out in (("--verbose", tmp_path / "loud"), (None, tmp_path / "quiet")):
        argv = ["--algo", "ppo", "--config", str(config_path), "--out", str(out)]
        train.main([*argv, "--no-progress-bar", *([flag] if flag else [])])
        printed = capsys.readouterr().out
        assert ("ep_rew_mean" in printed) == (flag is not None), printed
