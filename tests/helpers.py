"""Action sequences, tiny training configs and reference measures shared by the tests."""

from pathlib import Path

import numpy as np
from agents import train
from agents.common import CONFIG_DIR, load_yaml, save_yaml

import cablegym


def biased_actions(rng: np.random.Generator, n: int, steps: int) -> np.ndarray:
    """(steps, n, 3) actions in [-1, 1]: noise about a per-env bias from -2 (env 0) to +2, clipped.

    With a strong residual (``residual_scale=50``) the saturated envs at both ends leave the
    workspace within a few tenths of a second while those in the middle stay: episodes end by
    termination and by truncation, at different steps in different sub-envs.
    """
    bias = np.linspace(-2.0, 2.0, n)[:, None] * np.array([1.0, 0.5, 0.2])
    noise = 0.3 * rng.standard_normal((steps, n, 3))
    return np.clip(bias + noise, -1.0, 1.0).astype(np.float32)


TINY_PPO = {
    "total_timesteps": 256,
    "n_envs": 2,
    "checkpoint_every": 128,
    "hyperparameters": {
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 2,
        "policy_kwargs": {"net_arch": {"pi": [16], "vf": [16]}, "activation_fn": "tanh"},
    },
}


# The shipped config each algorithm's tiny config starts from.
CONFIG_FILES = {"ppo": "ppo.yml", "sac": "sac.yml", "td3": "td3.yml", "rppo": "rppo_hard.yml"}
TINY_RPPO = {
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 2,
    "policy_kwargs": {
        "net_arch": {"pi": [16], "vf": [16]},
        "activation_fn": "tanh",
        "lstm_hidden_size": 8,
    },
}


def tiny_config(algo: str, seed: int = 3) -> dict:
    """The shipped config of ``algo`` with a tiny budget and network."""
    config = train.resolve_config(
        load_yaml(CONFIG_DIR / CONFIG_FILES[algo]), algo, seed, "random", 256
    )
    config["n_envs"] = 2
    config["env"]["episode_time"] = 0.5
    if algo == "rppo":
        config.update({k: v for k, v in TINY_PPO.items() if k != "hyperparameters"})
        config["hyperparameters"].update(TINY_RPPO)
    elif algo == "ppo":
        config.update({k: v for k, v in TINY_PPO.items() if k != "hyperparameters"})
        config["hyperparameters"].update(TINY_PPO["hyperparameters"])
    else:
        config["hyperparameters"].update(
            buffer_size=1000, batch_size=32, policy_kwargs={"net_arch": [16]}
        )
    return config


def save_config_file(config: dict, path: Path) -> Path:
    """Write ``config`` as a file for ``agents.train --config``, without the seed that
    resolve_config put in (the CLI's ``--seed`` sets it); returns ``path``."""
    save_yaml({k: v for k, v in config.items() if k != "seed"}, path)
    return path


def assert_episode_the_same_for_any_batch_and_threads(kwargs: dict, seed: int) -> None:
    """Runs the env with ``kwargs`` (zero actions) as a batch of 1 on one thread and of 64 on one
    and two (above the 32 robots from which the Rust batch splits the work across threads), and
    asserts the first episode's metrics equal across the three, and the batches' all of them."""
    import cablegym

    runs = {}
    for n, threads in ((1, 1), (64, 1), (64, 2)):
        env = cablegym.CableRobotVectorEnv(n, num_threads=threads, **kwargs)
        env.reset(seed=seed)
        done = np.zeros(n, dtype=bool)
        info: dict = {}
        while not done[0]:
            _, _, terminated, truncated, info = env.step(np.zeros((n, 3), dtype=np.float32))
            done = terminated | truncated
        runs[n, threads] = {k: np.asarray(v) for k, v in info["episode_metrics"].items()}
        env.close()
    for key, single in runs[1, 1].items():
        assert single[0] == runs[64, 1][key][0], key
        np.testing.assert_array_equal(runs[64, 1][key], runs[64, 2][key], err_msg=key)


def peak_reference_speed(seed: int, **env_kwargs) -> float:
    """The largest |ẋ_d| or |ẏ_d| (m/s) of the reference of the episode from ``seed`` of the env
    built from ``env_kwargs``, over its first 10 s (finite differences at 5 ms)."""
    env = cablegym.CableRobotEnv(**env_kwargs)
    env.reset(seed=seed)
    times = np.linspace(0.0, 10.0, 2001)
    poses = env.unwrapped.core.reference_poses(0, times)
    return float(np.abs(np.diff(poses[:, :2], axis=0)).max() / (times[1] - times[0]))


def markdown_rows(table: str) -> list[dict[str, str]]:
    """The rows of the markdown table that the lines of ``table`` starting with "|" make, each a
    dict by the header's names."""
    lines = [line for line in table.splitlines() if line.startswith("|")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    assert set(lines[1].replace("|", "")) == {"-"}
    return [dict(zip(head, (c.strip() for c in line.strip("|").split("|")), strict=True))
            for line in lines[2:]]  # fmt: skip


class Payload:
    """Unpickling this creates the file ``marker``: a stand-in for arbitrary code."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (exec, (f"import pathlib; pathlib.Path({self.marker!r}).write_text('ran')",))
