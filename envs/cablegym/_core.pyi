"""Type stubs of the native module ``cablegym._core`` (the pyo3 bindings of cablegym-core)."""

from collections.abc import Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "ANCHORS",
    "ATTACHMENTS",
    "BatchCore",
    "EXPERIMENTS",
    "INFO_BASE_REWARD",
    "INFO_DIM",
    "INFO_INFEASIBLE_TICKS",
    "INFO_MASS",
    "INFO_MEASUREMENT_DELAY",
    "INFO_OBSERVER_DELAY",
    "INFO_REASON",
    "INFO_REWARD_TERMS",
    "INFO_SLACK_EVENTS",
    "INFO_SLACK_TIME",
    "INFO_TENSION",
    "INFO_TIME",
    "INFO_TORQUE",
    "INFO_TRACKING_ERROR",
    "InvalidParameterError",
    "InvalidShapeError",
    "MAX_THREADS",
    "METRIC_NAMES",
    "OBS_BOUND",
    "OPTION_ALIASES",
    "OPTION_SPECS",
    "TAU_MAX",
    "TAU_MIN",
    "TERMINATION_REASONS",
    "UnknownChoiceError",
    "default_config",
    "distribute",
    "kinematics",
    "run_experiment",
    "simulate",
    "validate_config",
]

class InvalidParameterError(ValueError):
    """A parameter is out of its valid range."""

class InvalidShapeError(ValueError):
    """An array or list has the wrong shape."""

class UnknownChoiceError(ValueError):
    """A name is not one of the valid choices."""

@final
class BatchCore:
    """N robots under one configuration."""

    def __new__(
        cls, num_envs: int, seed: int, config: dict[str, Any], num_threads: int = 0
    ) -> BatchCore: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def config(self) -> dict[str, Any]: ...
    def reset(
        self,
        obs: npt.NDArray[np.float32],
        info: npt.NDArray[np.float64],
        seeds: npt.NDArray[np.uint64] | None = None,
        mask: npt.NDArray[np.bool_] | None = None,
        mass: npt.NDArray[np.float64] | None = None,
        init_pose: npt.NDArray[np.float64] | None = None,
    ) -> None: ...
    def step(
        self,
        actions: npt.NDArray[np.float32],
        autoreset_mode: str,
        obs: npt.NDArray[np.float32],
        final_obs: npt.NDArray[np.float32],
        reward: npt.NDArray[np.float32],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
        info: npt.NDArray[np.float64],
    ) -> None: ...
    def time_steps(self, actions: npt.NDArray[np.float32], steps: int) -> float: ...
    def episode_metrics(self, i: int) -> dict[str, float] | None: ...
    def current_metrics(self, i: int) -> dict[str, float]: ...
    def state(self, i: int) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float]: ...
    def reference_poses(
        self, i: int, times: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]: ...
    def snapshot(self) -> bytes: ...
    def restore(self, state: bytes) -> None: ...

def default_config() -> dict[str, Any]: ...
def validate_config(config: dict[str, Any]) -> None: ...
def simulate(
    torques: npt.NDArray[np.float64],
    dt: float,
    x0: npt.NDArray[np.float64] | None = None,
    v0: npt.NDArray[np.float64] | None = None,
    plant: str = "rigid",
    params: dict[str, Any] | None = None,
    substeps: int | None = None,
) -> dict[str, Any]: ...
def kinematics(
    pose: npt.NDArray[np.float64], params: dict[str, Any] | None = None
) -> dict[str, Any]: ...
def distribute(
    pose: npt.NDArray[np.float64],
    velocity: npt.NDArray[np.float64],
    acceleration: npt.NDArray[np.float64],
    params: dict[str, Any] | None = None,
    tension_min: float | None = None,
    tension_max: float | None = None,
) -> dict[str, Any]: ...
def run_experiment(
    task: str,
    base: str = "smc",
    mass: float = 2.5,
    plant: str = "rigid",
    episode_time: float | None = None,
    trace: bool = False,
    integral_gain: float | Sequence[float] | None = None,
) -> dict[str, Any]: ...

INFO_DIM: int
INFO_TENSION: int
INFO_TRACKING_ERROR: int
INFO_REWARD_TERMS: int
INFO_REASON: int
INFO_SLACK_EVENTS: int
INFO_SLACK_TIME: int
INFO_INFEASIBLE_TICKS: int
INFO_TIME: int
INFO_MASS: int
INFO_TORQUE: int
INFO_OBSERVER_DELAY: int
INFO_MEASUREMENT_DELAY: int
INFO_BASE_REWARD: int
MAX_THREADS: int
TERMINATION_REASONS: list[str]
OBS_BOUND: float
OPTION_SPECS: list[dict[str, Any]]
OPTION_ALIASES: dict[str, str]
ANCHORS: list[list[float]]
ATTACHMENTS: list[list[float]]
METRIC_NAMES: list[str]
EXPERIMENTS: list[str]
TAU_MIN: float
TAU_MAX: float
