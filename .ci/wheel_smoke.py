"""Smoke test of an installed cablegym wheel (`make wheel-test` runs it in a clean venv).

Run outside the source tree, so that ``import cablegym`` finds the installed package: make an
env, step it, step the native vector env, simulate open loop and run one of the seed's
experiments; every figure must be finite and the installed package must be the wheel's.
"""

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import cablegym

source = Path(cablegym.__file__).resolve()
assert "site-packages" in source.parts, f"cablegym imported from {source}, not the wheel"

env = gym.make("cablegym/CableRobot-v0", task="circle", mass=3.5)
obs, info = env.reset(seed=0)
for _ in range(100):
    obs, reward, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
assert np.all(np.isfinite(obs)) and np.isfinite(reward) and not terminated
assert np.all(np.asarray(info["tension"]) > 0), info["tension"]

venv = gym.make_vec("cablegym/CableRobot-v0", num_envs=8, vectorization_mode="vector_entry_point")
obs, _ = venv.reset(seed=0)
for _ in range(50):
    obs, rewards, terminated, truncated, _ = venv.step(np.zeros((8, 3), dtype=np.float32))
assert obs.shape[0] == 8 and np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
venv.close()

# Open loop without gravity and without torque the platform stays at rest at home for 0.5 s;
# with gravity and no torque it falls.
trace = cablegym.simulate(np.zeros((50, 4)), dt=0.01, params={"gravity": False})
assert trace["pose"].shape == (51, 3) and not trace["diverged"]
np.testing.assert_allclose(trace["pose"][-1], trace["pose"][0], atol=1e-12)
falling = cablegym.simulate(np.zeros((50, 4)), dt=0.01)
assert falling["pose"][-1, 1] < falling["pose"][0, 1] - 0.01, falling["pose"][-1]

# The seed's step in x under the boundary-layer SMC at the nominal mass (about 1 mm RMS).
run = cablegym.run_experiment("step_x", "smc", mass=2.5, trace=True)
assert not run["diverged"] and 0.0 < run["metrics"]["rmse_pos_mm"] < 2.0, run["metrics"]

print(
    f"cablegym {cablegym.__version__} from {source.parent}: env, vector env, simulate and "
    f"run_experiment ok (python {sys.version.split()[0]})"
)
