"""cablegym: a fast, faithful simulator and Gymnasium environment for cable-driven parallel robots.

``import cablegym`` registers ``cablegym/CableRobot-v0`` (and the seed's experiments as
``cablegym/CableRobotStepX-v0``, ``…StepPhi-v0``, ``…Circle-v0``, and the training task
``cablegym/CableRobotRandom-v0``) with Gymnasium.
"""

from gymnasium.envs.registration import register

from cablegym._core import InvalidParameterError, InvalidShapeError, UnknownChoiceError
from cablegym.env import CableRobotEnv
from cablegym.simulation import run_experiment, simulate
from cablegym.vector_env import CableRobotVectorEnv

__all__ = [
    "CableRobotEnv",
    "CableRobotVectorEnv",
    "InvalidParameterError",
    "InvalidShapeError",
    "UnknownChoiceError",
    "run_experiment",
    "simulate",
]

__version__ = "0.1.0"

_VARIANTS = {
    "CableRobot-v0": ({}, 1000),
    "CableRobotStepX-v0": ({"task": "step_x", "episode_time": 5.0}, 500),
    "CableRobotStepPhi-v0": ({"task": "step_phi", "episode_time": 5.0}, 500),
    "CableRobotCircle-v0": ({"task": "circle"}, 1000),
    "CableRobotRandom-v0": ({"task": "random", "mass_range": (1.5, 3.5)}, 1000),
}

for _name, (_kwargs, _steps) in _VARIANTS.items():
    register(
        id=f"cablegym/{_name}",
        entry_point="cablegym.env:CableRobotEnv",
        vector_entry_point="cablegym.vector_env:CableRobotVectorEnv",
        max_episode_steps=_steps,
        kwargs=_kwargs,
    )
