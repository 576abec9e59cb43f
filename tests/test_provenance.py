"""The shipped policies' commands reproduce their runs: same command, same steps, same weights.

`agents.train --stop-after STEPS` trains a run's first STEPS steps with the schedules of the whole
run (the learning rate of a ``lin_`` config still decays over the config's total_timesteps), so
the prefix ends where the whole run's checkpoint at that step stands; the first test holds that,
the second retrains the recommended realistic policy's command for a prefix and compares it with
a checkpoint kept in tests/data/.
"""

import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from agents import train
from agents.common import numerics
from agents.policy_format import STATS_FILE, WEIGHTS_FILE
from safetensors.torch import load_file

from helpers import tiny_config

ROOT = Path(__file__).resolve().parents[1]
RECOMMENDED = ROOT / "agents" / "zoo" / "ppo_integral_basecmd_lin"
PREFIX_STEPS = 32768  # 8 of the run's rollouts (16 envs x 256 steps), 320 gradient steps
REFERENCE = ROOT / "tests" / "data" / f"ppo_integral_basecmd_lin_step_{PREFIX_STEPS}"


# The largest weight difference that float rounding alone explains between machines or library
# versions (the reference's numerics.json differs from this machine's): other kernels move the
# weights by about 2e-6 after the prefix's 320 gradient steps, where a 3 % change of one reward
# weight moves them by 3e-3.
ROUNDING_TOLERANCE = 1e-4


def assert_close_policy(a: Path, b: Path, tolerance: float) -> None:
    """The two policy directories' weights differ by at most ``tolerance`` each, and their
    statistics by at most ``tolerance`` relative to each statistic's size."""
    wa, wb = load_file(str(a / WEIGHTS_FILE)), load_file(str(b / WEIGHTS_FILE))
    assert wa.keys() == wb.keys()
    for name in wa:
        assert (wa[name] - wb[name]).abs().max().item() <= tolerance, name
    sa, sb = (json.loads((d / STATS_FILE).read_text()) for d in (a, b))
    for key in ("mean", "var"):
        xa, xb = torch.tensor(sa["obs_rms"][key]), torch.tensor(sb["obs_rms"][key])
        assert torch.allclose(xa, xb, rtol=tolerance, atol=tolerance), key


def assert_same_policy(a: Path, b: Path) -> None:
    """The two policy directories hold equal weights (bit for bit) and equal statistics."""
    wa, wb = load_file(str(a / WEIGHTS_FILE)), load_file(str(b / WEIGHTS_FILE))
    assert wa.keys() == wb.keys()
    for name in wa:
        assert torch.equal(wa[name], wb[name]), name
    assert json.loads((a / STATS_FILE).read_text()) == json.loads((b / STATS_FILE).read_text())


def lin_config() -> dict:
    """A tiny PPO run whose learning rate and clip range decay linearly over 512 steps."""
    config = tiny_config("ppo") | {"total_timesteps": 512}
    config["hyperparameters"].update(learning_rate="lin_1e-3", clip_range="lin_0.2")
    return config


def test_a_prefix_under_a_decaying_rate_ends_at_the_whole_runs_checkpoint(tmp_path):
    config = lin_config()
    train.train(config, tmp_path / "whole", "test", progress_bar=False)
    prefix = train.train(config, tmp_path / "prefix", "test", progress_bar=False, stop_after=256)
    assert prefix.timesteps == 256
    assert_same_policy(tmp_path / "whole" / "checkpoints" / "step_256", tmp_path / "prefix")
    # A run bounded by total_timesteps instead decays its rate over 256 steps: other weights.
    short = tiny_config("ppo") | {"total_timesteps": 256}
    short["hyperparameters"].update(learning_rate="lin_1e-3", clip_range="lin_0.2")
    train.train(short, tmp_path / "short", "test", progress_bar=False)
    with pytest.raises(AssertionError):
        assert_same_policy(tmp_path / "whole" / "checkpoints" / "step_256", tmp_path / "short")


def test_stop_after_must_be_positive(capsys):
    with pytest.raises(SystemExit):
        train.parse_args(["--algo", "ppo", "--stop-after", "0"])
    assert "--stop-after must be at least 1" in capsys.readouterr().err


def test_the_recommended_policys_command_retrains_its_first_steps_bit_for_bit(tmp_path):
    """Guards the reproducibility of agents/zoo/ppo_integral_basecmd_lin/command.txt.

    No checkpoint of the shipped run at 32768 steps was kept; the reference in tests/data/ was
    written by this same command with ``--stop-after 32768`` (torch's single-threaded kernels, as
    the config's torch_threads: 1 sets), its ``numerics.json`` the libraries and CPU kernels it ran
    on, so from then on this test fails when the command no longer trains what it trained: a
    change of the plant, the env's observations or rewards, the config or agents.train. With the
    same numerics the retrained weights equal the reference's bit for bit; with others (another
    torch, another CPU) float rounding moves them, and they must stay within
    ROUNDING_TOLERANCE. If a change is meant, the shipped policy no longer follows from its
    command either: retrain it (or record the change in its model card) and write the reference
    again with the commands in its command.txt.
    """
    command = shlex.split((RECOMMENDED / "command.txt").read_text().splitlines()[0])
    assert command[:3] == ["python", "-m", "agents.train"]
    out = tmp_path / "prefix"
    args = [*command[3:], "--out", str(out), "--stop-after", str(PREFIX_STEPS)]
    subprocess.run([sys.executable, "-m", "agents.train", *args], cwd=ROOT, check=True)
    if json.loads((REFERENCE / "numerics.json").read_text()) == numerics():
        assert_same_policy(REFERENCE, out)
    else:
        assert_close_policy(REFERENCE, out, ROUNDING_TOLERANCE)


def test_other_training_is_outside_the_rounding_tolerance(tmp_path):
    # The tolerance is tight enough to catch a change of what is trained: one more rollout of
    # the tiny run moves its weights further than rounding may.
    config = lin_config()
    train.train(config, tmp_path / "whole", "test", progress_bar=False)
    checkpoints = tmp_path / "whole" / "checkpoints"
    with pytest.raises(AssertionError):
        assert_close_policy(checkpoints / "step_256", tmp_path / "whole", ROUNDING_TOLERANCE)
    assert_close_policy(checkpoints / "step_256", checkpoints / "step_256", ROUNDING_TOLERANCE)
