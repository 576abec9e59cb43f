"""Thread safety: environments stepped from several Python threads at once give exactly the results
they give stepped one after another, nothing deadlocks, and the Rust step releases the GIL."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

import cablegym

STEPS = 60
JOIN_TIMEOUT_S = 120.0  # far above the few seconds the concurrent runs take: only a deadlock
SHORT = {"task": "random", "mass": (1.5, 3.5), "episode_time": 0.2, "residual_scale": 20.0}


def vector_run(n: int, seed: int, **kwargs: Any) -> Callable[[], list[tuple]]:
    """A run of a fresh vector env: records of its reset and of STEPS steps under seeded random
    actions."""

    def run() -> list[tuple]:
        envs = cablegym.CableRobotVectorEnv(n, **kwargs)
        rng = np.random.default_rng(seed)
        out: list[tuple] = [(envs.reset(seed=seed)[0],)]
        for _ in range(STEPS):
            action = rng.uniform(-1.0, 1.0, envs.action_space.shape).astype(np.float32)
            obs, reward, terminated, truncated, info = envs.step(action)
            out.append((obs, reward, terminated, truncated, info["tension"]))
        return out

    return run


def single_run(seed: int, **kwargs: Any) -> Callable[[], list[tuple]]:
    """A run of a fresh single env, reset at each episode end."""

    def run() -> list[tuple]:
        env = cablegym.CableRobotEnv(**kwargs)
        rng = np.random.default_rng(seed)
        out: list[tuple] = [(env.reset(seed=seed)[0],)]
        for _ in range(STEPS):
            action = rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
            obs, reward, terminated, truncated, info = env.step(action)
            out.append((obs, reward, terminated, truncated, info["tension"]))
            if terminated or truncated:
                out.append((env.reset()[0],))
        return out

    return run


RUNS = {
    "vector, 1 thread": vector_run(64, 1, num_threads=1, **SHORT),
    "vector, 2 threads, full randomization": vector_run(
        96, 2, num_threads=2, **SHORT, randomize="full"
    ),
    "vector, elastic, same-step autoreset, rayon default": vector_run(
        40, 3, num_threads=0, plant="elastic", autoreset_mode=AutoresetMode.SAME_STEP, **SHORT
    ),
    "single": single_run(4, **(SHORT | {"mass": 3.2})),
}


def run_in_threads(runs: dict[str, Callable[[], Any]]) -> dict[str, Any]:
    """Each run on its own daemon thread, all released at once; fails on a thread still running
    after JOIN_TIMEOUT_S (a deadlock) or on a thread's exception."""
    results: dict[str, Any] = {}
    errors: dict[str, BaseException] = {}
    start = threading.Barrier(len(runs))

    def work(name: str, run: Callable[[], Any]) -> None:
        try:
            start.wait()
            results[name] = run()
        except BaseException as e:  # noqa: BLE001 -- reported by the main thread
            errors[name] = e

    threads = [
        threading.Thread(target=work, args=item, name=item[0], daemon=True) for item in runs.items()
    ]
    for t in threads:
        t.start()
    deadline = time.monotonic() + JOIN_TIMEOUT_S
    for t in threads:
        t.join(max(0.0, deadline - time.monotonic()))
    stuck = [t.name for t in threads if t.is_alive()]
    assert not stuck, f"threads still running after {JOIN_TIMEOUT_S} s (deadlock?): {stuck}"
    assert not errors, errors
    return results


def assert_same(got: list[tuple], expected: list[tuple], name: str) -> None:
    assert len(got) == len(expected), name
    for k, (a, b) in enumerate(zip(got, expected, strict=True)):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y, err_msg=f"{name}, record {k}")


def test_concurrent_envs_match_sequential_ones_exactly():
    sequential = {name: run() for name, run in RUNS.items()}
    for _ in range(2):
        concurrent = run_in_threads(RUNS)
        for name, expected in sequential.items():
            assert_same(concurrent[name], expected, name)


def test_one_env_per_thread_of_many_threads_does_not_deadlock():
    runs = {f"vector {i}": vector_run(33, 10 + i, num_threads=2, **SHORT) for i in range(6)}
    runs |= {f"single {i}": single_run(20 + i, **SHORT) for i in range(3)}
    results = run_in_threads(runs)
    assert set(results) == set(runs)


def test_python_threads_run_while_one_thread_is_inside_the_rust_step():
    """While a long Rust step runs, a Python thread that only counts keeps counting: the step
    released the GIL. Robust to load: it needs one count in the middle 80% of a ~0.2 s step, and
    a step that held the GIL would allow none."""
    envs = cablegym.CableRobotVectorEnv(2048, num_threads=1, agent_dt=0.05)
    envs.reset(seed=0)
    action = np.zeros(envs.action_space.shape, dtype=np.float32)
    ticks: list[float] = []
    stop = threading.Event()

    def count() -> None:
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.0005)  # returning from sleep needs the GIL too

    counter = threading.Thread(target=count, daemon=True)
    counter.start()
    windows = []
    try:
        for _ in range(3):
            begin = time.perf_counter()
            envs.step(action)
            windows.append((begin, time.perf_counter()))
    finally:
        stop.set()
        counter.join(10.0)
    inside = [sum(b + 0.1 * (e - b) < t < e - 0.1 * (e - b) for t in ticks) for b, e in windows]
    durations = [round(e - b, 3) for b, e in windows]
    print(f"step durations {durations} s, counts inside them {inside}")
    assert max(inside) > 0, f"no Python thread ran during any Rust step ({durations} s)"


def test_two_threads_stepping_big_batches_at_once():
    """Two threads each stepping a big single-threaded batch give the sequential results. The
    speed-up is printed, not asserted: on a loaded 2-core machine it can fall to 1x (the GIL
    release itself is asserted by the test above)."""

    def big_run(seed: int) -> Callable[[], tuple[float, np.ndarray]]:
        def run() -> tuple[float, np.ndarray]:
            envs = cablegym.CableRobotVectorEnv(1024, num_threads=1, task="random")
            obs, _ = envs.reset(seed=seed)
            action = np.full(envs.action_space.shape, 0.3, dtype=np.float32)
            begin = time.perf_counter()
            for _ in range(8):
                obs = envs.step(action)[0]
            return time.perf_counter() - begin, obs

        return run

    alone = {name: big_run(seed)() for name, seed in (("a", 1), ("b", 2))}
    begin = time.perf_counter()
    together = run_in_threads({"a": big_run(1), "b": big_run(2)})
    wall = time.perf_counter() - begin
    sequential = alone["a"][0] + alone["b"][0]
    print(
        f"stepping alone {alone['a'][0]:.3f} s + {alone['b'][0]:.3f} s; both at once {wall:.3f} s "
        f"wall (construction included): {sequential / wall:.2f}x"
    )
    for name in alone:
        np.testing.assert_array_equal(together[name][1], alone[name][1], err_msg=name)
