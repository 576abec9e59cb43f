"""agents.bench: the training benchmark's table, at tiny settings (no timing is asserted)."""

import pytest
from agents import bench
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import VecNormalize

from helpers import markdown_rows

TINY = [
    "--ppo-envs", "2", "--ppo-batch", "64,128", "--ppo-steps", "512",
    "--sac-envs", "2", "--sac-batch", "32", "--sac-steps", "64",
    "--env-seconds", "0.05", "--torch-threads", "1",
]  # fmt: skip


def test_bench_writes_one_row_per_setting_with_shares_that_sum_to_one(tmp_path, capsys):
    out = tmp_path / "bench.md"
    bench.main([*TINY, "--out", str(out)])
    text = out.read_text()
    assert text.startswith("Command: `python -m agents.bench --ppo-envs 2")
    assert text.split("\n\n", 1)[1] in capsys.readouterr().out
    rows = markdown_rows(text)
    assert [(r["algo"], r["n_envs"], r["batch"]) for r in rows] == [
        ("ppo", "2", "64"),
        ("ppo", "2", "128"),
        ("sac", "2", "32"),
    ]
    # PPO's steps are whole rollouts of n_envs x n_steps (the config's 256): 512 exactly.
    assert [r["steps"] for r in rows] == ["512", "512", "64"]
    for r in rows:
        shares = [float(r[f"{p} share"]) for p in bench.PARTS]
        assert all(s >= 0 for s in shares), r  # no part counted twice
        assert sum(shares) == pytest.approx(1.0, abs=0.003)
        # Every part that the loop runs through was seen.
        assert min(shares[:4]) > 0, r
        train_rate = float(r["train steps/s"].replace(",", ""))
        env_rate = float(r["env-only steps/s"].replace(",", ""))
        # The rates print rounded to whole steps/s, which at SAC's few dozen steps/s moves
        # their ratio by up to half a step in the train rate.
        rounding = 0.5 / train_rate + 0.5 / env_rate
        assert float(r["env-only / train"]) == pytest.approx(
            env_rate / train_rate, rel=0.01 + rounding
        )


def test_instrumented_puts_every_method_back():
    methods = [PPO.train, SAC.train, VecNormalize.step_wait]
    with bench.instrumented():
        assert PPO.train is not methods[0]
    assert [PPO.train, SAC.train, VecNormalize.step_wait] == methods


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--algos", "td3"], "--algos: choose from ppo, sac"),
        (["--ppo-envs", "0"], "argument --ppo-envs: expected comma-separated positive integers"),
        (["--sac-batch", "x"], "argument --sac-batch: expected comma-separated positive integers"),
        (["--ppo-steps", "0"], "--ppo-steps must be at least 1"),
        (["--env-seconds", "0"], "--env-seconds must be positive"),
    ],
)
def test_bench_refuses_bad_settings_naming_the_flag(args, message, capsys):
    with pytest.raises(SystemExit):
        bench.parse_args(args)
    assert message in capsys.readouterr().err


def test_compare_trains_each_config_as_written_and_divides_by_the_first(tmp_path):
    from helpers import save_config_file, tiny_config

    paths = []
    for name, n_envs, batch in (("slow", 2, 32), ("wide", 4, 64)):
        config = tiny_config("ppo")
        config["n_envs"] = n_envs
        config["torch_threads"] = 1
        config["hyperparameters"].update(n_steps=32, batch_size=batch, n_epochs=1)
        paths.append(save_config_file(config, tmp_path / f"{name}.yml"))
    out = tmp_path / "compare.md"
    bench.main(
        ["--compare", ",".join(map(str, paths)), "--ppo-steps", "200", "--env-seconds", "0.05",
         "--out", str(out)]
    )  # fmt: skip
    grid_table, compare_table = out.read_text().split("\n\n", 1)[1].split("\n\n")
    # Whole rollouts of each config's own n_envs x n_steps: 4 of 2 x 32 and 2 of 4 x 32 steps.
    assert [(r["n_envs"], r["batch"], r["steps"]) for r in markdown_rows(grid_table)] == [
        ("2", "32", "256"),
        ("4", "64", "256"),
    ]
    rows = markdown_rows(compare_table)
    assert [r["config"] for r in rows] == ["slow.yml", "wide.yml"]
    assert [(r["n_envs"], r["n_steps"], r["batch"], r["epochs"]) for r in rows] == [
        ("2", "32", "32", "1"),
        ("4", "32", "64", "1"),
    ]
    rates = [float(r["train steps/s"].replace(",", "")) for r in rows]
    assert rows[0]["× the first"] == "1.0"
    assert float(rows[1]["× the first"]) == pytest.approx(rates[1] / rates[0], abs=0.051)


def test_compare_refuses_a_missing_config(tmp_path, capsys):
    with pytest.raises(SystemExit):
        bench.parse_args(["--compare", str(tmp_path / "none.yml")])
    assert "--compare: expected comma-separated PPO config files" in capsys.readouterr().err
