"""Throughput benchmark: ``python -m cablegym.bench [--out DIR] [--seconds S]``.

Measures in one run, at the default configuration (circle task, boundary-layer SMC at 1 kHz, RK4
at 2 kHz, residual action, rigid plant; one agent step = 10 SMC ticks and 20 RK4 steps):

* agent-steps/s of `CableRobotVectorEnv` for batch 1, 16, 256, 4096 on 1 and 2 threads;
* the stable-baselines3 VecEnv's overhead over the raw vector env, with and without per-step
  info dicts (``step_info``);
* the single env's per-step overhead over the Rust step of one robot;
* the elastic plant's cost per simulated second against the rigid plant's;
* the same workload on the tests' independent NumPy implementation (``tests/reference_model.py``,
  batched), and the ratio.

It prints a table and writes ``bench_throughput.png`` (throughput against batch size) to --out.
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np

from cablegym.env import CableRobotEnv
from cablegym.vector_env import CableRobotVectorEnv

BATCHES = (1, 16, 256, 4096)
THREADS = (1, 2)


def rate(step: Callable[[], None], robots: int, min_seconds: float) -> float:
    """Agent-steps/s of ``step`` (advancing ``robots`` robots) over at least ``min_seconds``."""
    step()  # warm-up: first-touch allocation, thread-pool start
    calls, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < min_seconds:
        step()
        calls += 1
    return robots * calls / elapsed


def vector_rate(n: int, threads: int, seconds: float) -> float:
    env = CableRobotVectorEnv(n, num_threads=threads, task="circle")
    env.reset(seed=0)
    actions = np.zeros((n, 3), dtype=np.float32)
    return rate(lambda: env.step(actions), n, seconds)


def raw_core_rate(n: int, threads: int, seconds: float) -> float:
    """The Rust step alone, timed inside Rust: the floor under every wrapper."""
    env = CableRobotVectorEnv(n, num_threads=threads, task="circle")
    env.reset(seed=0)
    actions = np.zeros((n, 3), dtype=np.float32)
    per_step = env.core.time_steps(actions, 1)  # warm-up, and a first estimate of the cost
    steps = max(1, int(seconds / max(per_step, 1e-7)))
    return n / env.core.time_steps(actions, steps)


def plant_rate(plant: str, seconds: float) -> float:
    """The Rust step of 256 robots on one thread with ``plant``, agent-steps/s."""
    env = CableRobotVectorEnv(256, num_threads=1, task="circle", plant=plant)
    env.reset(seed=0)
    actions = np.zeros((256, 3), dtype=np.float32)
    per_step = env.core.time_steps(actions, 1)
    return 256 / env.core.time_steps(actions, max(1, int(seconds / per_step)))


def sb3_rate(n: int, threads: int, seconds: float, step_info: bool = True) -> float | None:
    try:
        from cablegym.sb3 import CableRobotVecEnv
    except ImportError:
        return None
    env = CableRobotVecEnv(n, num_threads=threads, step_info=step_info, task="circle")
    env.reset()
    actions = np.zeros((n, 3), dtype=np.float32)
    return rate(lambda: env.step(actions), n, seconds)


def single_env_rate(seconds: float) -> float:
    env = CableRobotEnv(task="circle", episode_time=1e6)
    env.reset(seed=0)
    action = np.zeros(3, dtype=np.float32)
    return rate(lambda: env.step(action), 1, seconds)


def load_numpy_model() -> ModuleType | None:
    """The tests' NumPy implementation, when running from a checkout."""
    path = Path(__file__).resolve().parents[2] / "tests" / "reference_model.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location("reference_model", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def numpy_rate(model: ModuleType, n: int, seconds: float) -> float:
    """The same closed loop in batched NumPy: SMC (Λ 5, K (2, 5, 2), Φ 0.02), §7, RK4."""
    lam, gain, phi = 5.0, np.array([2.0, 5.0, 2.0]), 0.02
    X, V = np.zeros((n, 3)), np.zeros((n, 3))
    w = 2 * np.pi / 10.0
    t = 0.0

    def agent_step() -> None:
        nonlocal X, V, t
        for _ in range(10):
            c, s = np.cos(w * t), np.sin(w * t)
            xd = np.array([0.2 * c, 0.2 * s, 0.0])
            vd = np.array([-0.2 * w * s, 0.2 * w * c, 0.0])
            ad = np.array([-0.2 * w * w * c, -0.2 * w * w * s, 0.0])
            e, edot = xd - X, vd - V
            sliding = edot + lam * e
            acc = ad + lam * edot + gain * np.clip(sliding / phi, -1.0, 1.0)
            u = model.distribute(X, V, acc)["u"]
            for _ in range(2):
                X, V = model.rk4_step(X, V, u, 5e-4)
            t += 1e-3

    return rate(agent_step, n, seconds)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m cablegym.bench", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--out", type=Path, default=Path("results"), help="folder for the plot")
    parser.add_argument("--seconds", type=float, default=1.0, help="time per measurement, s")
    args = parser.parse_args(argv)
    secs = args.seconds

    print(
        "| batch | threads | vector env steps/s | raw Rust step steps/s | SB3 VecEnv steps/s "
        "| SB3 VecEnv, step_info=False |"
    )
    print("|---|---|---|---|---|---|")
    results: dict[int, list[float]] = {t: [] for t in THREADS}
    for threads in THREADS:
        for n in BATCHES:
            vec = vector_rate(n, threads, secs)
            raw = raw_core_rate(n, threads, secs)
            sb3, lean = sb3_rate(n, threads, secs), sb3_rate(n, threads, secs, step_info=False)
            results[threads].append(vec)
            cells = [
                "—" if r is None else f"{r:,.0f} ({r / vec:.2f}× the vector env)"
                for r in (sb3, lean)
            ]
            print(f"| {n} | {threads} | {vec:,.0f} | {raw:,.0f} | {' | '.join(cells)} |")

    single = single_env_rate(secs)
    one = raw_core_rate(1, 1, secs)
    print(
        f"\nsingle env: {1e6 / single:.1f} µs per step; the Rust step of one robot "
        f"{1e6 / one:.1f} µs; overhead {1e6 / single - 1e6 / one:.1f} µs per step"
    )

    rigid, elastic = plant_rate("rigid", secs), plant_rate("elastic", secs)
    print(
        f"elastic plant: {elastic:,.0f} agent-steps/s against the rigid plant's {rigid:,.0f} "
        f"(batch 256, 1 thread): {rigid / elastic:.2f}× the rigid plant's cost per simulated second"
    )

    model = load_numpy_model()
    if model is None:
        print("NumPy comparison skipped: tests/reference_model.py not found (run from a checkout)")
    else:
        n = 256
        np_rate = numpy_rate(model, n, secs)
        rust = results[max(THREADS)][BATCHES.index(n)]
        print(
            f"NumPy implementation, batch {n}: {np_rate:,.0f} agent-steps/s; the Rust vector "
            f"env on {max(THREADS)} threads is {rust / np_rate:.0f}× faster"
        )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for threads, rates in results.items():
        ax.plot(BATCHES, rates, marker="o", label=f"{threads} thread(s)")
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="batch size (robots)",
        ylabel="agent-steps/s",
        title="CableRobotVectorEnv throughput (circle, SMC 1 kHz, RK4 2 kHz)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "bench_throughput.png", dpi=120, bbox_inches="tight")
    print(f"plot: {args.out / 'bench_throughput.png'}")


if __name__ == "__main__":
    main()
