"""Interrupted training loses nothing: a run killed mid-checkpoint resumes from its last complete
checkpoint and ends exactly where the uninterrupted run ends."""

import pickle
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from agents import train
from agents.policies import ALGOS

from helpers import save_config_file, tiny_config

ROOT = Path(__file__).resolve().parent.parent

# Runs agents.train, but SIGKILLs itself as the second checkpoint is being written (after its
# model.zip, before its VecNormalize statistics): a crash at the worst moment.
KILL_DURING_SECOND_CHECKPOINT = """
import os, signal, sys
from stable_baselines3.common.vec_env import VecNormalize
from agents import train

saves = 0
save = VecNormalize.save

def save_then_die(self, path):
    global saves
    saves += 1
    if saves == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    save(self, path)

VecNormalize.save = save_then_die
train.main(sys.argv[1:])
"""

# (algo, config changes, first checkpoint, second checkpoint)
RUNS = {
    # 2 envs x 32 steps per rollout; checkpoints at 128, 256 and 384 of 512 steps.
    # Its learning rate decays with the step count, which the resumed run must carry on.
    "ppo": (
        {"total_timesteps": 512, "checkpoint_every": 128},
        {"n_steps": 32, "batch_size": 32, "learning_rate": "lin_3e-4"},
    ),
    # One vector step (2 agent steps) per rollout; checkpoints at 64, 128 and 192 of 256 steps.
    "sac": ({"total_timesteps": 256, "checkpoint_every": 64}, {}),
    "td3": ({"total_timesteps": 256, "checkpoint_every": 64}, {}),
    # As PPO; the LSTMs' states at the checkpoint's rollout start are part of what resumes.
    "rppo": (
        {"total_timesteps": 512, "checkpoint_every": 128},
        {"n_steps": 32, "batch_size": 32, "learning_rate": "lin_3e-4"},
    ),
}


def resumable_config(algo: str, tmp_path: Path) -> Path:
    top, hyper = RUNS[algo]
    config = tiny_config(algo) | top
    config["hyperparameters"].update(hyper)
    if algo == "td3":
        config["hyperparameters"]["policy_kwargs"] = {"net_arch": [16]}
    return save_config_file(config, tmp_path / f"{algo}.yml")


def run_train(*args: str, script: str | None = None) -> subprocess.CompletedProcess:
    head = ["-c", script] if script else ["-m", "agents.train"]
    return subprocess.run(
        [sys.executable, *head, *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )


def load(algo: str, directory: Path):
    model = ALGOS[algo].load(directory / "model.zip", device="cpu")
    with open(directory / "vecnormalize.pkl", "rb") as f:
        stats = pickle.load(f)
    return model, stats


@pytest.mark.parametrize("algo", sorted(RUNS))
def test_a_run_killed_mid_checkpoint_resumes_to_the_uninterrupted_result(algo, tmp_path):
    config = resumable_config(algo, tmp_path)
    common = ["--algo", algo, "--config", str(config), "--seed", "5", "--no-progress-bar"]
    whole, broken = tmp_path / "whole", tmp_path / "broken"

    done = run_train(*common, "--out", str(whole))
    assert done.returncode == 0, done.stderr
    killed = run_train(*common, "--out", str(broken), script=KILL_DURING_SECOND_CHECKPOINT)
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    checkpoints = sorted(p.name for p in (broken / "checkpoints").iterdir())
    assert len(checkpoints) == 2 and checkpoints[0].endswith(".partial"), checkpoints
    assert not (broken / "model.zip").exists()
    first = train.latest_checkpoint(broken)
    assert first.name == checkpoints[1]

    resumed = run_train("--resume", str(broken), "--no-progress-bar", "--trust-pickle")
    assert resumed.returncode == 0, resumed.stderr
    assert f"from {first.name}" in resumed.stdout

    (model_a, stats_a), (model_b, stats_b) = load(algo, whole), load(algo, broken)
    assert model_a.num_timesteps == model_b.num_timesteps == RUNS[algo][0]["total_timesteps"]
    params_a, params_b = model_a.policy.state_dict(), model_b.policy.state_dict()
    assert params_a.keys() == params_b.keys()
    for name in params_a:
        assert torch.equal(params_a[name], params_b[name]), name
    np.testing.assert_array_equal(stats_a.obs_rms.mean, stats_b.obs_rms.mean)
    np.testing.assert_array_equal(stats_a.obs_rms.var, stats_b.obs_rms.var)
    np.testing.assert_array_equal(model_a._last_obs, model_b._last_obs)
    # Every checkpoint of the uninterrupted run exists in the resumed one too, and only the
    # latest keeps the files that resuming needs.
    assert sorted(p.name for p in (broken / "checkpoints").iterdir()) == sorted(
        p.name for p in (whole / "checkpoints").iterdir()
    )
    latest = train.latest_checkpoint(broken)
    for path in (broken / "checkpoints").iterdir():
        assert (path / train.RESUME_FILE).exists() == (path == latest), path
    assert "--resume" in (broken / "command.txt").read_text()
    # The wall time of learning runs on across the resume: each checkpoint's record holds its
    # step and more time than the one before, and the final model's the most.
    timings = [
        train.read_timing(p)
        for p in sorted(
            (broken / "checkpoints").iterdir(), key=lambda p: int(p.name.removeprefix("step_"))
        )
    ]
    assert [t["num_timesteps"] for t in timings] == [
        int(p.name.removeprefix("step_"))
        for p in sorted(
            (whole / "checkpoints").iterdir(), key=lambda p: int(p.name.removeprefix("step_"))
        )
    ]
    seconds = [t["train_seconds"] for t in timings] + [train.read_timing(broken)["train_seconds"]]
    assert seconds == sorted(set(seconds)), seconds  # strictly increasing


def test_resume_refuses_other_options_and_a_run_without_checkpoints(tmp_path):
    with pytest.raises(SystemExit):
        train.parse_args(["--resume", str(tmp_path), "--seed", "1"])
    with pytest.raises(SystemExit):
        train.parse_args([])
    with pytest.raises(FileNotFoundError, match="no resumable checkpoint"):
        train.latest_checkpoint(tmp_path)


def test_an_algo_without_a_default_config_asks_for_one(capsys):
    # agents/configs/ has no rppo.yml: the error names the option and the algo's configs.
    with pytest.raises(SystemExit):
        train.parse_args(["--algo", "rppo"])
    err = capsys.readouterr().err
    assert "--config is required for --algo rppo" in err and "rppo_hard.yml" in err
