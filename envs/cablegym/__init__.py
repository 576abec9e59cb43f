"""cablegym: a fast, faithful simulator and Gymnasium environment for cable-driven parallel robots.

``import cablegym`` registers ``cablegym/CableRobot-v0`` (and the seed's experiments as
``cablegym/CableRobotStepX-v0``, ``…StepPhi-v0``, ``…Circle-v0``, and the training task
``cablegym/CableRobotRandom-v0``) with Gymnasium. ``cablegym.sb3`` (the stable-baselines3 VecEnv)
is imported on first use, so ``import cablegym`` does not import stable-baselines3.
"""

import importlib
from typing import Any

from gymnasium.envs.registration import register

from cablegym._core import InvalidParameterError, InvalidShapeError, UnknownChoiceError
from cablegym.env import CableRobotEnv
from cablegym.model import distribute_tensions, kinematics
from cablegym.observation import decode_observation
from cablegym.simulation import run_experiment, simulate
from cablegym.vector_env import CableRobotVectorEnv

__all__ = [
    "CableRobotEnv",
    "CableRobotVectorEnv",
    "InvalidParameterError",
    "InvalidShapeError",
    "UnknownChoiceError",
    "decode_observation",
    "distribute_tensions",
    "kinematics",
    "run_experiment",
    "simulate",
]

__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    if name == "sb3":
        return importlib.import_module("cablegym.sb3")
    raise AttributeError(f"module 'cablegym' has no attribute {name!r}")


_VARIANTS = {
    "CableRobot-v0": {},
    "CableRobotStepX-v0": {"task": "step_x", "episode_time": 5.0},
    "CableRobotStepPhi-v0": {"task": "step_phi", "episode_time": 5.0},
    "CableRobotCircle-v0": {"task": "circle"},
    "CableRobotRandom-v0": {"task": "random", "mass": (1.5, 3.5)},
}

# No max_episode_steps: the environments truncate themselves after `episode_time` (so that
# gym.make(..., episode_time=20) runs 2000 steps and the last step's info has episode_metrics).
# A TimeLimit of gym.make(..., max_episode_steps=N) is outside the env and knows nothing of it.
for _name, _kwargs in _VARIANTS.items():
    register(
        id=f"cablegym/{_name}",
        entry_point="cablegym.env:CableRobotEnv",
        vector_entry_point="cablegym.vector_env:CableRobotVectorEnv",
        kwargs=_kwargs,
    )
