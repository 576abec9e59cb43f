"""The classical controllers as policies: a zero residual over a base controller run in Rust.

Each baseline is usable wherever an SB3 model is (``predict``) and carries the env options that
select its controller (``env_kwargs``): the controller itself runs inside the environment, at
1 kHz, as the base under the (here always zero) residual action.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from cablegym._core import validate_config
from cablegym.config import env_options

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
        self.residual = np.zeros(RESIDUAL_DIM, dtype=np.float32)

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """``residual`` once per observation row: shape ``obs.shape[:-1] + (3,)``."""
        obs = np.asarray(obs)
        return np.broadcast_to(self.residual, (*obs.shape[:-1], RESIDUAL_DIM)).copy(), None


class ConstantResidual(ZeroResidual):
    """A constant residual acceleration over the base controller ``base``: ``residual`` in
    m/s², m/s², rad/s² (each in [-1, 1]), held for the whole episode.

    Not a controller anyone should use; it shows how a base controller's metrics move under a
    fixed offset of its command (with no variation of the residual itself).
    """

    def __init__(self, base: str, residual: tuple[float, ...]) -> None:
        if base not in BASELINES:
            raise ValueError(f"const: base must be one of {', '.join(BASELINES)}, got {base!r}")
        if len(residual) != RESIDUAL_DIM or not all(np.isfinite(residual)):
            raise ValueError(f"const: residual must be 3 finite numbers, got {residual!r}")
        if max(abs(r) for r in residual) > 1.0:
            raise ValueError(f"const: residual components must lie in [-1, 1], got {residual!r}")
        super().__init__(
            f"const:{base}:" + "/".join(f"{r:g}" for r in residual),
            base,
            f"{base} with a constant residual {residual} m/s², m/s², rad/s²",
        )
        # A unit scale, so that the action is the residual in m/s² and rad/s².
        self.env_kwargs["residual_scale"] = 1.0
        self.residual = np.asarray(residual, dtype=np.float32)

    @classmethod
    def parse(cls, spec: str) -> ConstantResidual:
        """``const:BASE:AX/AY/APHI`` (e.g. ``const:smc_integral:0/-0.3/0``)."""
        parts = spec.split(":")
        if len(parts) != 3 or parts[0] != "const":
            raise ValueError(f"a constant residual is const:BASE:AX/AY/APHI, got {spec!r}")
        try:
            residual = tuple(float(v) for v in parts[2].split("/"))
        except ValueError:
            raise ValueError(
                f"const: residual must be three numbers AX/AY/APHI, got {parts[2]!r}"
            ) from None
        return cls(parts[1], residual)


class IntegralSmc(ZeroResidual):
    """The integral SMC with another integral gain ``gain`` (Λ_I, 1/s², for x, y and φ), for
    tuning it: ``smc_integral:KI``. The plain ``smc_integral`` keeps the env's default gain.
    Raises the env's InvalidParameterError (a ValueError) for a gain out of its range.
    """

    def __init__(self, gain: float) -> None:
        super().__init__(
            f"smc_integral:{gain:g}",
            "smc_integral",
            f"SMC with an integral sliding surface, Λ_I = {gain:g} 1/s²",
        )
        self.gain = gain
        self.env_kwargs["integral_gain"] = gain
        # The Rust config holds the valid range: checking it here gives the error when the policy
        # is named, rather than at the first evaluation.
        validate_config(env_options(**self.env_kwargs))

    @classmethod
    def parse(cls, spec: str) -> IntegralSmc:
        """``smc_integral:KI`` (e.g. ``smc_integral:16``)."""
        prefix, _, gain = spec.partition(":")
        if prefix != "smc_integral":
            raise ValueError(f"an integral SMC with another gain is smc_integral:KI, got {spec!r}")
        try:
            value = float(gain)
        except ValueError:
            raise ValueError(f"smc_integral: gain must be a number, got {gain!r}") from None
        return cls(value)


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
