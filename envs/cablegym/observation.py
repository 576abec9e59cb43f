"""The observation's first 25 entries in physical units, for controllers written by hand.

The environment scales each block of its observation (the "Observation Space" table of
`cablegym.CableRobotEnv`) so that a network sees numbers near 1; a controller of one's own wants
them back in metres, radians and newtons. `decode_observation` undoes the scaling of the blocks
every observation starts with; the entries after them (the previous action, and the optional
blocks) depend on the options and are left to the caller.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from cablegym.config import OPTION_DEFAULTS
from cablegym.model import check_real


class ObservationBlock(NamedTuple):
    """One block: its name, first index, size, scale and offset (the observation holds
    ``(value - offset) / scale``), and the unit of its value."""

    name: str
    start: int
    size: int
    scale: tuple[float, ...]
    offset: float
    unit: str


#: `tension_max`'s default, N: the KNTU robot's cable force limit.
DEFAULT_TENSION_MAX: float = OPTION_DEFAULTS["tension_max"]

OBSERVATION_BLOCKS: tuple[ObservationBlock, ...] = (
    ObservationBlock("tracking_error", 0, 3, (0.01,) * 3, 0.0, "m, m, rad"),
    ObservationBlock("error_rate", 3, 3, (0.1,) * 3, 0.0, "m/s, m/s, rad/s"),
    ObservationBlock("error_integral", 6, 3, (0.01,) * 3, 0.0, "m·s, m·s, rad·s"),
    ObservationBlock("pose", 9, 3, (0.5,) * 3, 0.0, "m, m, rad"),
    ObservationBlock("velocity", 12, 3, (0.5, 0.5, 1.0), 0.0, "m/s, m/s, rad/s"),
    ObservationBlock("reference_velocity", 15, 3, (0.5, 0.5, 1.0), 0.0, "m/s, m/s, rad/s"),
    ObservationBlock("reference_acceleration", 18, 3, (1.0,) * 3, 0.0, "m/s², m/s², rad/s²"),
    # At the default tension_max; under another, both are half of it (`decode_observation`).
    ObservationBlock("tension", 21, 4, (30.0,) * 4, 30.0, "N"),
)


def decode_observation(
    obs: npt.ArrayLike, tension_max: float = DEFAULT_TENSION_MAX
) -> dict[str, np.ndarray]:
    """The physical values of an observation's first 25 entries (one observation, shape
    ``(n,)``, or a batch, ``(..., n)``), by block name of `OBSERVATION_BLOCKS`: the tracking
    error X_d − X̃ (m, m, rad, from the measured pose), its rate, the leaky integral of the
    error, the measured pose, the velocity, the reference's velocity and acceleration (each
    ``(..., 3)``) and the measured cable tensions (N, ``(..., 4)``), as float64. A block's value
    is saturated where the observation's clip (±50 scaled units: 0.5 m of tracking error) cut it.
    The tensions are observed about half the env's ``tension_max`` (N, default the KNTU robot's
    60), which the decoding takes. Raises ValueError for an observation shorter than 25
    entries or a ``tension_max`` that is not positive, TypeError for one that is not a number."""
    check_real("tension_max", tension_max)
    if not (math.isfinite(tension_max) and tension_max > 0):
        raise ValueError(f"tension_max must be a positive finite number (N), got {tension_max!r}")
    array = np.asarray(obs, dtype=np.float64)
    last = OBSERVATION_BLOCKS[-1]
    needed = last.start + last.size
    if array.ndim == 0 or array.shape[-1] < needed:
        raise ValueError(
            f"obs must have at least {needed} entries in its last axis, got shape {array.shape}"
        )
    decoded = {
        b.name: array[..., b.start : b.start + b.size] * np.asarray(b.scale) + b.offset
        for b in OBSERVATION_BLOCKS
    }
    # The block's scale and offset are both half the tension_max it was observed under.
    decoded["tension"] *= tension_max / DEFAULT_TENSION_MAX
    return decoded
