"""Spaces and info decoding shared by every environment class over the Rust batch."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from cablegym import _core

REASONS = np.array(_core.TERMINATION_REASONS)
_REASON_NAMES = list(_core.TERMINATION_REASONS)


def single_spaces(core: Any) -> tuple[spaces.Box, spaces.Box]:
    """(observation space, action space) of one robot of ``core``."""
    bound = np.float32(_core.OBS_BOUND)
    obs = spaces.Box(-bound, bound, shape=(core.obs_dim,), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, shape=(core.action_dim,), dtype=np.float32)
    return obs, act


def new_info_rows(n: int) -> np.ndarray:
    """A fresh (n, INFO_DIM) buffer for the core's info rows."""
    return np.zeros((n, _core.INFO_DIM), dtype=np.float64)


def decode_info(rows: np.ndarray) -> dict[str, np.ndarray]:
    """The named views of the core's info rows (no copies but the reason names)."""
    t, e, r = _core.INFO_TENSION, _core.INFO_TRACKING_ERROR, _core.INFO_REWARD_TERMS
    return {
        "tension": rows[:, t : t + 4],
        "tracking_error": rows[:, e : e + 3],
        "reward_tracking": rows[:, r],
        "reward_tension": rows[:, r + 1],
        "reward_smooth": rows[:, r + 2],
        "reward_chattering": rows[:, r + 3],
        "reward_action": rows[:, r + 4],
        "reward_slack": rows[:, r + 5],
        "termination_reason": REASONS[rows[:, _core.INFO_REASON].astype(np.intp)],
        "slack_events": rows[:, _core.INFO_SLACK_EVENTS].astype(np.int64),
        "slack_time_s": rows[:, _core.INFO_SLACK_TIME],
        "infeasible_ticks": rows[:, _core.INFO_INFEASIBLE_TICKS].astype(np.int64),
        "time": rows[:, _core.INFO_TIME],
        "mass": rows[:, _core.INFO_MASS],
        "torque": rows[:, _core.INFO_TORQUE : _core.INFO_TORQUE + 4],
        "observer_delay": rows[:, _core.INFO_OBSERVER_DELAY],
        "measurement_delay": rows[:, _core.INFO_MEASUREMENT_DELAY],
        "reward_base": rows[:, _core.INFO_BASE_REWARD],
    }


def single_info(row: np.ndarray) -> dict[str, Any]:
    """One robot's info row as a single environment reports it: the entries of `decode_info`,
    built straight from the row because this is on every step's path."""
    v = row.tolist()
    t, e, r, q = (
        _core.INFO_TENSION,
        _core.INFO_TRACKING_ERROR,
        _core.INFO_REWARD_TERMS,
        _core.INFO_TORQUE,
    )
    return {
        "tension": np.array(v[t : t + 4]),
        "tracking_error": np.array(v[e : e + 3]),
        "reward_tracking": v[r],
        "reward_tension": v[r + 1],
        "reward_smooth": v[r + 2],
        "reward_chattering": v[r + 3],
        "reward_action": v[r + 4],
        "reward_slack": v[r + 5],
        "termination_reason": _REASON_NAMES[int(v[_core.INFO_REASON])],
        "slack_events": int(v[_core.INFO_SLACK_EVENTS]),
        "slack_time_s": v[_core.INFO_SLACK_TIME],
        "infeasible_ticks": int(v[_core.INFO_INFEASIBLE_TICKS]),
        "time": v[_core.INFO_TIME],
        "mass": v[_core.INFO_MASS],
        "torque": np.array(v[q : q + 4]),
        "observer_delay": v[_core.INFO_OBSERVER_DELAY],
        "measurement_delay": v[_core.INFO_MEASUREMENT_DELAY],
        "reward_base": v[_core.INFO_BASE_REWARD],
    }
