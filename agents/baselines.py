"""The classical controllers as policies: a zero residual over a base controller run in Rust.

Each baseline is usable wherever an SB3 model is (``predict``) and carries the env options that
select its controller (``env_kwargs``): the controller itself runs inside the environment, at
1 kHz, as the base under the (here always zero) residual action.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

RESIDUAL_DIM = 3


class Policy(Protocol):
    """What evaluation needs of a policy: a name, its env options and SB3's ``predict``."""

    name: str
    env_kwargs: dict[str, Any]

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]: ...


class ZeroResidual:
    """A zero residual acceleration over the base controller ``base``."""

    def __init__(self, name: str, base: str, description: str) -> None:
        self.name = name
        self.description = description
        self.env_kwargs: dict[str, Any] = {"base": base, "action": "residual"}

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Zeros of shape ``obs.shape[:-1] + (3,)`` (one residual per observation row)."""
        obs = np.asarray(obs)
        return np.zeros((*obs.shape[:-1], RESIDUAL_DIM), dtype=np.float32), None


BASELINES: dict[str, ZeroResidual] = {
    p.name: p
    for p in (
        ZeroResidual("smc", "smc", "boundary-layer sliding mode control"),
        ZeroResidual("smc_sign", "smc_sign", "the seed's pure sign(S) sliding mode control"),
        ZeroResidual("pid", "pid", "robust task-space PID with gravity compensation"),
        ZeroResidual("smc_integral", "smc_integral", "SMC with an integral sliding surface"),
    )
}


def get_policy(name: str) -> ZeroResidual:
    """The baseline called ``name`` (``smc``, ``smc_sign``, ``pid`` or ``smc_integral``)."""
    try:
        return BASELINES[name]
    except KeyError:
        raise KeyError(f"no baseline {name!r}; choose from {', '.join(BASELINES)}") from None
