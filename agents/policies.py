"""Learned policies saved as a policy directory, and the ``--policies`` names of evaluation.

A policy directory (what `agents.train` writes, and what agents/zoo/NAME/ holds) contains
``model.zip`` (the SB3 model), ``vecnormalize.pkl`` (its observation statistics),
``config.yml`` (the resolved training configuration; its ``algo`` and ``env`` are read here) and
``command.txt`` (how it was trained). See agents/zoo/README.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

from agents.baselines import BASELINES, ConstantResidual, IntegralSmc, Policy
from agents.common import ZOO_DIR, load_yaml, make_sb3_env

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}
POLICY_FILES = ("model.zip", "vecnormalize.pkl", "config.yml")


class LearnedPolicy:
    """An SB3 model with its frozen VecNormalize statistics, acting on raw observations.

    ``predict`` normalises the observation with the saved statistics (``training=False``,
    ``norm_reward=False``) and calls the model; ``env_kwargs`` are the training env's options.
    """

    def __init__(
        self,
        name: str,
        model: BaseAlgorithm,
        vecnormalize: VecNormalize,
        env_kwargs: dict[str, Any],
    ) -> None:
        self.name = name
        self.model = model
        self.vecnormalize = vecnormalize
        self.env_kwargs = env_kwargs

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The model's action for raw (unnormalised) observations ``obs``."""
        normalised = self.vecnormalize.normalize_obs(np.asarray(obs, dtype=np.float32))
        actions, _ = self.model.predict(normalised, state, episode_start, deterministic)
        return actions, None


def is_policy_dir(path: Path) -> bool:
    """Whether ``path`` is a directory with every file of a saved policy."""
    return path.is_dir() and all((path / f).is_file() for f in POLICY_FILES)


def load_policy_dir(path: Path | str, name: str | None = None) -> LearnedPolicy:
    """The policy saved in directory ``path`` (named ``name``, default the directory's name)."""
    path = Path(path)
    missing = [f for f in POLICY_FILES if not (path / f).is_file()]
    if missing:
        raise FileNotFoundError(f"{path} is not a policy directory: missing {', '.join(missing)}")
    config = load_yaml(path / "config.yml")
    algo = str(config.get("algo", "")).lower()
    if algo not in ALGOS:
        raise ValueError(f"{path / 'config.yml'}: algo must be one of {', '.join(ALGOS)}")
    env_kwargs = dict(config.get("env", {}))
    model = ALGOS[algo].load(path / "model.zip", device="cpu")
    vecnormalize = VecNormalize.load(str(path / "vecnormalize.pkl"), make_sb3_env(1, **env_kwargs))
    vecnormalize.training = False
    vecnormalize.norm_reward = False
    return LearnedPolicy(name or path.resolve().name, model, vecnormalize, env_kwargs)


def zoo_dirs(zoo: Path | None = None) -> list[Path]:
    """The policy directories under ``zoo`` (default agents/zoo/), sorted by name."""
    zoo = ZOO_DIR if zoo is None else zoo
    return sorted(p for p in zoo.iterdir() if is_policy_dir(p)) if zoo.is_dir() else []


def resolve_policies(specs: list[str], zoo: Path | None = None) -> list[Policy]:
    """The policies named by ``--policies`` items.

    An item is a baseline name, ``zoo`` (every policy under ``zoo``, default agents/zoo/),
    ``zoo:NAME``, the path of a policy directory, ``const:BASE:AX/AY/APHI`` (a constant
    residual over a baseline's controller, `agents.baselines.ConstantResidual`) or
    ``smc_integral:KI`` (the integral SMC with integral gain KI,
    `agents.baselines.IntegralSmc`). Raises ValueError for an unknown item, an empty zoo or a
    repeated name, FileNotFoundError for an incomplete policy directory.
    """
    zoo = ZOO_DIR if zoo is None else zoo
    policies: list[Policy] = []
    for spec in specs:
        if spec in BASELINES:
            policies.append(BASELINES[spec])
        elif spec == "zoo":
            dirs = zoo_dirs(zoo)
            if not dirs:
                raise ValueError(
                    f"--policies zoo: {zoo} holds no policy (a policy is a folder with "
                    f"{', '.join(POLICY_FILES)}; see {zoo / 'README.md'})"
                )
            policies.extend(load_policy_dir(d) for d in dirs)
        elif spec.startswith("const:"):
            policies.append(ConstantResidual.parse(spec))
        elif spec.startswith("smc_integral:"):
            policies.append(IntegralSmc.parse(spec))
        elif spec.startswith("zoo:"):
            policies.append(load_policy_dir(zoo / spec.removeprefix("zoo:")))
        elif Path(spec).is_dir():
            policies.append(load_policy_dir(spec))
        else:
            raise ValueError(
                f"unknown policy {spec!r}: use {', '.join(BASELINES)}, zoo, zoo:NAME, "
                "const:BASE:AX/AY/APHI, smc_integral:KI or the path of a directory with model.zip, "
                "vecnormalize.pkl and config.yml"
            )
    names = [p.name for p in policies]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"policy names must be distinct; repeated: {', '.join(repeated)}")
    return policies
