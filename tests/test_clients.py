"""Reinforcement-learning libraries no one here wrote, used as their own documentation shows,
on cablegym's environments: torchrl's ``GymEnv``, stable-baselines3's ``make_vec_env`` with
``SubprocVecEnv``, sb3-contrib's ``RecurrentPPO`` and rl-zoo3's ``train`` and ``enjoy``.

They are the optional ``clients`` extra (``pip install -e ".[clients]"``, which ``make setup``
installs); without it this module fails to import, naming the missing package.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import torch
import yaml
from agents.zoo_hooks import ZeroInitActor
from rl_zoo3.utils import get_callback_list
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv, VecMonitor
from torchrl.envs import GymEnv
from torchrl.envs.utils import check_env_specs

import cablegym

ROOT = Path(__file__).resolve().parents[1]
ZOO_CONFIG = ROOT / "agents" / "configs" / "rl_zoo3" / "ppo.yml"
RECOMMENDED_CONFIG = ROOT / "agents" / "configs" / "ppo_realistic_basecmd_lin.yml"
ZOO_ENV = "cablegym/CableRobot-v0"


# torchrl


def test_torchrl_gym_env_passes_check_env_specs_and_rolls_out():
    # GymEnv passes frameskip=1 and drops it on Python's own TypeError for an unknown keyword.
    env = GymEnv(ZOO_ENV, task="random", episode_time=0.2)
    check_env_specs(env)
    assert env.action_spec.shape == (3,)
    assert (env.action_spec.space.low == -1).all() and (env.action_spec.space.high == 1).all()
    assert env.observation_spec["observation"].shape == (28,)
    env.set_seed(0)
    rollout = env.rollout(50, break_when_any_done=True)
    # 0.2 s of 10 ms steps: truncated by the env's own episode_time at step 20.
    assert rollout.batch_size == (20,)
    assert rollout["next", "truncated"][-1].item() and not rollout["next", "truncated"][:-1].any()
    assert not rollout["next", "terminated"].any()
    assert torch.isfinite(rollout["next", "reward"]).all()
    env.close()


def test_torchrl_frame_skip_repeats_the_action_outside_the_env():
    env = GymEnv(ZOO_ENV, frame_skip=4, task="random", episode_time=0.2)
    rollout = env.rollout(50, break_when_any_done=True)
    assert rollout.batch_size == (5,)  # 20 env steps, four per torchrl step
    env.close()


# stable-baselines3 and sb3-contrib


class EpisodeEnds(BaseCallback):
    """Collects the info dicts of the episode ends that SB3 sees."""

    def __init__(self) -> None:
        super().__init__()
        self.ends: list[dict] = []

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
            if done:
                self.ends.append(info)
        return True


def test_sb3_ppo_learns_on_make_vec_env_with_subprocesses():
    # SubprocVecEnv's workers start fresh interpreters (forkserver), which know an id only once
    # its module is imported: Gymnasium's "module:id" form imports cablegym there.
    env = make_vec_env(
        f"cablegym:{ZOO_ENV}",
        n_envs=2,
        seed=0,
        vec_env_cls=SubprocVecEnv,
        env_kwargs={"task": "random", "episode_time": 1.0},
    )
    assert env.get_attr("metadata")[0]["render_fps"] == 100.0
    model = PPO("MlpPolicy", env, n_steps=512, batch_size=256, n_epochs=2, seed=0, device="cpu")
    ends = EpisodeEnds()
    model.learn(2048, callback=ends)
    assert model.num_timesteps == 2048
    # Episodes of episode_time = 1 s end by truncation at 100 steps, with the env's metrics.
    lengths = [episode["l"] for episode in model.ep_info_buffer]
    assert len(lengths) == 20 and set(lengths) == {100}
    assert len(ends.ends) == 20
    assert all(info["TimeLimit.truncated"] for info in ends.ends)
    assert all(info["episode_metrics"]["energy_j"] > 0 for info in ends.ends)
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (2, 3) and np.abs(action).max() <= 1.0
    env.close()


def test_sb3_contrib_recurrent_ppo_learns_on_cable_robot_vec_env():
    env = VecMonitor(cablegym.sb3.CableRobotVecEnv(num_envs=4, task="random", episode_time=0.25))
    model = RecurrentPPO(
        "MlpLstmPolicy",
        env,
        n_steps=64,
        batch_size=128,
        n_epochs=1,
        seed=0,
        device="cpu",
        policy_kwargs={"lstm_hidden_size": 16, "net_arch": [32]},
    )
    model.learn(256)
    assert model.num_timesteps == 256
    lengths = [episode["l"] for episode in model.ep_info_buffer]
    assert len(lengths) == 8 and set(lengths) == {25}
    obs = env.reset()
    state, starts = None, np.ones(4, dtype=bool)
    for _ in range(3):
        action, state = model.predict(obs, state=state, episode_start=starts, deterministic=True)
        obs, _, starts, _ = env.step(action)
    assert action.shape == (4, 3) and state[0].shape == (1, 4, 16)


# rl-zoo3


def zoo_hyperparameters() -> dict:
    with ZOO_CONFIG.open() as f:
        return yaml.safe_load(f)[ZOO_ENV]


def zoo_policy_kwargs(hyper: dict) -> dict:
    # rl-zoo3 evaluates policy_kwargs with torch.nn imported as nn.
    return eval(hyper["policy_kwargs"], {"nn": torch.nn, "dict": dict})  # noqa: S307


def test_rl_zoo3_config_reproduces_the_recommended_training():
    with RECOMMENDED_CONFIG.open() as f:
        recommended = yaml.safe_load(f)
    hyper = zoo_hyperparameters()
    assert hyper["env_kwargs"] == recommended["env"]
    assert hyper["n_envs"] == recommended["n_envs"]
    assert hyper["n_timesteps"] == recommended["total_timesteps"]
    assert hyper["policy"] == recommended["policy"]
    assert eval(hyper["normalize"]) == recommended["vecnormalize"]  # noqa: S307
    expected = dict(recommended["hyperparameters"])
    net = expected.pop("policy_kwargs")
    assert {k: hyper[k] for k in expected} == expected
    policy_kwargs = zoo_policy_kwargs(hyper)
    assert policy_kwargs == {
        "log_std_init": recommended["init_log_std"],
        "net_arch": net["net_arch"],
        "activation_fn": torch.nn.Tanh,
    }
    assert net["activation_fn"] == "tanh"
    (callback,) = get_callback_list(hyper)
    assert isinstance(callback, ZeroInitActor)


def test_zero_init_actor_makes_a_fresh_model_the_base_controller():
    hyper = zoo_hyperparameters()
    env = cablegym.sb3.CableRobotVecEnv(num_envs=2, **hyper["env_kwargs"])
    model = PPO("MlpPolicy", env, policy_kwargs=zoo_policy_kwargs(hyper), seed=0, device="cpu")
    obs = env.reset()
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 1e-3  # random init
    (callback,) = get_callback_list(hyper)
    callback.init_callback(model)
    callback.on_training_start(locals(), globals())
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    np.testing.assert_allclose(model.policy.log_std.detach().numpy(), -2.5)


def run_zoo(script: str, *args: str) -> str:
    command = [sys.executable, "-m", f"rl_zoo3.{script}", "--algo", "ppo", "--env", ZOO_ENV]
    command += ["--gym-packages", "cablegym", *args]
    out = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=False)
    assert out.returncode == 0, f"{' '.join(command)}\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out.stdout


def test_rl_zoo3_trains_and_enjoys_with_gym_packages(tmp_path):
    logs = tmp_path / "logs"
    # One rollout of the shipped settings: 16 envs x 256 steps.
    train_args = ["-conf", str(ZOO_CONFIG), "-n", "4096", "--seed", "0", "--num-threads", "1"]
    out = run_zoo("train", *train_args, "--eval-freq", "-1", "-f", str(logs))
    assert "Using 16 environments" in out
    (run,) = (logs / "ppo").glob("cablegym-CableRobot-v0_*")
    assert (run / "cablegym-CableRobot-v0.zip").is_file()
    with (run / "cablegym-CableRobot-v0" / "config.yml").open() as f:
        saved = dict(yaml.unsafe_load(f))
    assert saved["env_kwargs"]["base"] == "smc_integral"
    # enjoy loads the model, its VecNormalize statistics and env_kwargs; one 1 s episode.
    out = run_zoo(
        "enjoy",
        *["-f", str(logs), "--no-render", "-n", "150", "--deterministic"],
        *["--env-kwargs", "episode_time:1.0", "--num-threads", "1"],
    )
    assert "Loading running average" in out
    assert "Episode Length 100" in out
