"""A controller of one's own on cablegym's benchmarks: a task-space PID in Python.

    python -m agents.evaluate --policies pid,smc,py:agents.examples.task_space_pid:TaskSpacePid \\
        --tasks circle,random --masses 1.5,2.5,3.5 --episodes 10 --no-figures

With ``base="none"`` and ``action="residual"`` the env's action is the whole task-space
acceleration command, which the tension distribution realises on the nominal model (2.5 kg,
rigid cables) at 1 kHz, keeping every cable at or above the floor; ``agent_dt=0.001`` runs this
controller at the control rate, and ``residual_scale`` is its authority (each action entry is
clipped to ±1 of it). `cablegym.decode_observation` gives the observation in SI units.
docs/your_controller.md walks through it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cablegym import decode_observation

# The command's authority per axis: m/s², m/s², rad/s² (the circle's 0.2 m start error asks
# for more; the command is clipped there).
AUTHORITY = (50.0, 50.0, 200.0)
# The time constant of the observation's leaky error integral, s: long enough that the
# integral, not the proportional term, holds a load the model does not know (the steady error
# is that load's acceleration over K_p + K_i·T).
INTEGRAL_TIME = 10.0


class TaskSpacePid:
    """Ẍ_cmd = Ẍ_d + K_d ė + K_p e + K_i z per axis, its three closed-loop poles at −ω on the
    nominal model (K_d = 3ω, K_p = 3ω², K_i = ω³), z the observation's leaky integral of the
    error (time constant `INTEGRAL_TIME`)."""

    def __init__(self, omega: float = 10.0, name: str = "task_space_pid") -> None:
        if not omega > 0:
            raise ValueError(f"omega must be positive (rad/s), got {omega!r}")
        self.name = name
        self.kd, self.kp, self.ki = 3.0 * omega, 3.0 * omega**2, omega**3
        self.scale = np.asarray(AUTHORITY)
        self.env_kwargs: dict[str, Any] = {
            "base": "none",
            "action": "residual",
            "residual_scale": AUTHORITY,
            "agent_dt": 0.001,
            "integral_time": INTEGRAL_TIME,
        }

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The action for each observation row (no state: the integral is the env's)."""
        o = decode_observation(obs)
        command = (
            o["reference_acceleration"]
            + self.kd * o["error_rate"]
            + self.kp * o["tracking_error"]
            + self.ki * o["error_integral"]
        )
        return np.clip(command / self.scale, -1.0, 1.0).astype(np.float32), None
