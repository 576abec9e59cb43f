"""Where in time a policy's tracking error lies: the share of it in the moments after the hard
benchmark's payload change and wrench step.

`step_windows` runs ``--episodes`` episodes of one cell side by side with the payload change
at ``--payload-time`` and the wrench step at ``--wrench-time`` (the preset draws them per
episode, in 1.5–8.5 s and 1–9 s; fixed here, so that every episode has them at the same
moment) and splits each episode's squared position error over the metrics window (t ≥ 1 s,
MODEL.md §10) into the ``--window`` seconds after each step and the rest. A policy whose error
lies mostly after the steps loses it to the time it takes to answer them; one whose error is
spread evenly, to what it tracks between them.

    python -m agents.step_windows --policies smc_eso_id_hard,zoo:rppo_hard_id \\
        --task figure8_8s --mass 2.75 --episodes 100 --seed 2000
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from agents.baselines import Policy
from agents.common import TASK_SECONDS, name_list, policy_steps, reports_bad_input
from agents.evaluate import WINDOW_START, Scenario, eval_env_kwargs
from agents.policies import resolve_policies
from cablegym.vector_env import CableRobotVectorEnv

HARD = Scenario(condition="hard")


@dataclass(frozen=True)
class Windows:
    """A policy's position error in one cell: the mean over episodes of each episode's rmse
    (mm) and of the share of its squared error after the payload change, after the wrench step
    and elsewhere."""

    rmse_pos_mm: float
    after_payload: float
    after_wrench: float
    elsewhere: float


def position_errors(
    policy: Policy, task: str, mass: float, episodes: int, seed: int, times: dict[str, float]
) -> tuple[np.ndarray, np.ndarray]:
    """The true position error's norm (m) at every agent step of ``episodes`` episodes under
    ``hard`` with ``times`` (``payload_time``, ``disturbance_time``) fixed: (time (T,), error
    (T, episodes)), 0 after an episode that ended early (left the workspace or diverged)."""
    kwargs = eval_env_kwargs(policy, task, mass, HARD) | times
    # Episodes that end are reset on the next step (autoreset), which `running` leaves out.
    env = CableRobotVectorEnv(episodes, **kwargs)
    obs, _ = env.reset(seed=seed)
    time, error = [], []
    for step in policy_steps(env, policy, obs):
        time.append(float(step.info["time"][step.running][0]))
        position = np.linalg.norm(step.info["tracking_error"][:, :2], axis=1)
        error.append(np.where(step.running, position, 0.0))
    env.close()
    return np.array(time), np.array(error)


def step_windows(
    policy: Policy,
    task: str,
    mass: float,
    episodes: int,
    seed: int,
    payload_time: float,
    wrench_time: float,
    window: float,
) -> Windows:
    """The split of ``policy``'s squared position error (see the module docstring)."""
    times = {"payload_time": payload_time, "disturbance_time": wrench_time}
    t, e = position_errors(policy, task, mass, episodes, seed, times)
    counted = t > WINDOW_START
    t, sq = t[counted], e[counted] ** 2
    total = sq.sum(axis=0)

    def share(start: float) -> float:
        inside = (t > start) & (t <= start + window)
        return float((sq[inside].sum(axis=0) / total).mean())

    after_payload, after_wrench = share(payload_time), share(wrench_time)
    return Windows(
        rmse_pos_mm=float(np.sqrt(sq.mean(axis=0)).mean() * 1e3),
        after_payload=after_payload,
        after_wrench=after_wrench,
        elsewhere=1.0 - after_payload - after_wrench,
    )


def markdown_table(rows: dict[str, Windows], window: float) -> str:
    lines = [
        f"| policy | rmse_pos_mm | share of the squared error in the {window:g} s after the "
        "payload change | after the wrench step | elsewhere |",
        "|---|---|---|---|---|",
    ]
    for name, w in rows.items():
        lines.append(
            f"| {name} | {w.rmse_pos_mm:.3f} | {w.after_payload:.2f} | {w.after_wrench:.2f} "
            f"| {w.elsewhere:.2f} |"
        )
    return "\n".join(lines)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.step_windows",
        description="The share of a policy's squared position error in the moments after the "
        "hard benchmark's payload change and wrench step.",
    )
    parser.add_argument(
        "--policies",
        type=name_list,
        default="smc_eso_id_hard",
        help="comma-separated, as agents.evaluate names them (default: %(default)s)",
    )
    parser.add_argument(
        "--task", default="figure8_8s", choices=sorted(TASK_SECONDS), help="(default: %(default)s)"
    )
    parser.add_argument(
        "--mass", type=float, default=2.75, help="true mass, kg (default: %(default)s)"
    )
    parser.add_argument("--episodes", type=int, default=100, help="episodes (default: %(default)s)")
    parser.add_argument(
        "--seed", type=int, default=2000, help="seed of episode 0 (default: %(default)s)"
    )
    parser.add_argument(
        "--payload-time",
        type=float,
        default=3.0,
        help="time of the payload change, s (default: %(default)s)",
    )
    parser.add_argument(
        "--wrench-time",
        type=float,
        default=6.0,
        help="onset of the wrench step, s (default: %(default)s)",
    )
    parser.add_argument(
        "--window",
        type=float,
        default=0.3,
        help="seconds after each step counted as its answer (default: %(default)s)",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if not args.window > 0:
        parser.error("--window must be positive (s)")
    steps = sorted([args.payload_time, args.wrench_time])
    if steps[0] < WINDOW_START or steps[0] + args.window > steps[1]:
        parser.error(
            f"--payload-time and --wrench-time must be at least {WINDOW_START:g} s and "
            "--window apart, so that the windows do not overlap"
        )
    if steps[1] + args.window > TASK_SECONDS[args.task]:
        parser.error(f"the last window must end within the episode ({TASK_SECONDS[args.task]} s)")
    return args


@reports_bad_input
def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    rows = {
        policy.name: step_windows(
            policy,
            args.task,
            args.mass,
            args.episodes,
            args.seed,
            args.payload_time,
            args.wrench_time,
            args.window,
        )
        for policy in resolve_policies(args.policies)
    }
    print(markdown_table(rows, args.window))


if __name__ == "__main__":
    main()
