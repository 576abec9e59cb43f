"""Action sequences shared by the vector-env and SB3 tests."""

import numpy as np


def biased_actions(rng: np.random.Generator, n: int, steps: int) -> np.ndarray:
    """(steps, n, 3) actions in [-1, 1]: noise about a per-env bias from -2 (env 0) to +2, clipped.

    With a strong residual (``residual_scale=50``) the saturated envs at both ends leave the
    workspace within a few tenths of a second while those in the middle stay: episodes end by
    termination and by truncation, at different steps in different sub-envs.
    """
    bias = np.linspace(-2.0, 2.0, n)[:, None] * np.array([1.0, 0.5, 0.2])
    noise = 0.3 * rng.standard_normal((steps, n, 3))
    return np.clip(bias + noise, -1.0, 1.0).astype(np.float32)
