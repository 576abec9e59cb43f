"""Soak test: step a large `CableRobotVectorEnv` for a fixed count of robot-steps and check that
memory stays flat and every value stays finite.

    python -m cablegym.soak [--robots 1024] [--robot-steps 1e8] [--report-every 1e7]

Random residual actions drive the training task (random references, masses drawn from
``--mass-range``, the ``--randomize`` preset of imperfections); now and then a random subset of
the robots is reset through ``reset_mask``. Every ``--report-every`` robot-steps it prints the
resident set size (VmRSS of /proc/self/status) and the running counts; at the end, the count of
non-finite observations, rewards and info values, the slack events (the sum of
``info["slack_events"]``), and the episode ends by termination reason. It exits with status 1 when
the RSS grew by more than ``--rss-tolerance`` MiB between the end of the warm-up and the end, or
when any non-finite value appeared; 0 otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from cablegym.config import RANDOMIZE_PRESETS
from cablegym.vector_env import CableRobotVectorEnv


def rss_mib() -> float:
    """This process's resident set size, MiB, from /proc/self/status."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS line in /proc/self/status")


@dataclass
class Tally:
    """What the soak has seen so far."""

    robot_steps: int = 0
    non_finite_obs: int = 0
    non_finite_reward: int = 0
    non_finite_info: int = 0
    slack_events: int = 0
    infeasible_ticks: int = 0
    truncations: int = 0
    masked_resets: int = 0
    terminations: Counter[str] = field(default_factory=Counter)

    @property
    def non_finite(self) -> int:
        return self.non_finite_obs + self.non_finite_reward + self.non_finite_info

    def add_step(
        self,
        obs: np.ndarray,
        reward: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        info: dict,
    ) -> None:
        self.robot_steps += len(reward)
        self.non_finite_obs += int(np.count_nonzero(~np.isfinite(obs)))
        self.non_finite_reward += int(np.count_nonzero(~np.isfinite(reward)))
        self.add_info(info)
        self.slack_events += int(info["slack_events"].sum())
        self.infeasible_ticks += int(info["infeasible_ticks"].sum())
        self.truncations += int(np.count_nonzero(truncated & ~terminated))
        if terminated.any():
            self.terminations.update(info["termination_reason"][terminated].tolist())

    def add_info(self, info: dict) -> None:
        """Counts the non-finite entries of the per-robot float arrays of ``info`` (not of
        ``episode_metrics``, whose times are infinite for an episode that never settled)."""
        for key, value in info.items():
            if (
                not key.startswith("_")
                and isinstance(value, np.ndarray)
                and value.dtype.kind == "f"
            ):
                self.non_finite_info += int(np.count_nonzero(~np.isfinite(value)))


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m cablegym.soak", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--robots", type=int, default=1024, help="robots in the batch (1024)")
    parser.add_argument(
        "--robot-steps", type=float, default=1e8, help="robot-steps to run in all (1e8)"
    )
    parser.add_argument(
        "--report-every", type=float, default=1e7, help="robot-steps between reports (1e7)"
    )
    parser.add_argument(
        "--warmup",
        type=float,
        default=0.1,
        help="fraction of the run after which the RSS baseline is taken (0.1)",
    )
    parser.add_argument(
        "--rss-tolerance",
        type=float,
        default=32.0,
        help="largest allowed RSS growth after the warm-up, MiB (32)",
    )
    parser.add_argument(
        "--reset-probability",
        type=float,
        default=0.01,
        help="chance per step of resetting a random subset of the robots (0.01)",
    )
    parser.add_argument(
        "--mass-range", type=float, nargs=2, default=(1.5, 3.5), help="true masses, kg (1.5 3.5)"
    )
    parser.add_argument(
        "--randomize",
        choices=sorted(RANDOMIZE_PRESETS),
        default="full",
        help="preset of imperfections (full)",
    )
    parser.add_argument("--num-threads", type=int, default=0, help="worker threads (0: per core)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the robots and actions (0)")
    args = parser.parse_args(argv)
    if args.robots < 1 or args.robot_steps < 1 or args.report_every < 1:
        parser.error("--robots, --robot-steps and --report-every must be >= 1")
    if not 0.0 <= args.warmup < 1.0:
        parser.error("--warmup must be in [0, 1)")
    return args


def report_line(tally: Tally, elapsed: float, rss: float) -> str:
    rate = tally.robot_steps / elapsed if elapsed > 0 else 0.0
    return (
        f"| {tally.robot_steps:>13,} | {elapsed:>8.1f} | {rate:>12,.0f} | {rss:>8.1f} "
        f"| {tally.non_finite:>10} | {tally.slack_events:>12,} "
        f"| {sum(tally.terminations.values()):>11,} | {tally.truncations:>11,} |"
    )


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    n = args.robots
    envs = CableRobotVectorEnv(
        n,
        task="random",
        mass=tuple(args.mass_range),
        randomize=args.randomize,
        num_threads=args.num_threads,
    )
    rng = np.random.default_rng(args.seed)
    total_steps = math.ceil(args.robot_steps / n)
    report_steps = max(1, round(args.report_every / n))
    warmup_steps = math.floor(args.warmup * total_steps)
    print(
        f"soak: {n} robots x {total_steps:,} steps = {n * total_steps:,} robot-steps, "
        f"randomize={args.randomize!r}, mass={tuple(args.mass_range)}, "
        f"RSS tolerance {args.rss_tolerance} MiB after {warmup_steps:,} warm-up steps",
        flush=True,
    )
    header = (
        "|   robot-steps |   wall s | robot-steps/s |  RSS MiB | non-finite "
        "| slack_events | terminated |   truncated |"
    )
    print(header)
    print("|" + "|".join("-" * (len(c)) for c in header.split("|")[1:-1]) + "|", flush=True)
    tally = Tally()
    obs, info = envs.reset(seed=args.seed)
    tally.non_finite_obs += int(np.count_nonzero(~np.isfinite(obs)))
    tally.add_info(info)
    start = time.perf_counter()
    rss_start = rss_mib()
    rss_baseline = rss_start
    print(report_line(tally, 0.0, rss_start), flush=True)
    for step in range(1, total_steps + 1):
        actions = rng.uniform(-1.0, 1.0, size=(n, 3)).astype(np.float32)
        obs, reward, terminated, truncated, info = envs.step(actions)
        tally.add_step(obs, reward, terminated, truncated, info)
        if rng.random() < args.reset_probability:
            mask = rng.random(n) < 0.05
            obs, info = envs.reset(options={"reset_mask": mask})
            tally.masked_resets += int(mask.sum())
            tally.non_finite_obs += int(np.count_nonzero(~np.isfinite(obs)))
            tally.add_info(info)
        if step == warmup_steps:
            rss_baseline = rss_mib()
        if step % report_steps == 0 or step == total_steps:
            print(report_line(tally, time.perf_counter() - start, rss_mib()), flush=True)
    elapsed = time.perf_counter() - start
    rss_end = rss_mib()
    growth = rss_end - rss_baseline
    rss_ok = growth <= args.rss_tolerance
    print()
    print(
        f"wall time             {elapsed:,.1f} s ({tally.robot_steps / elapsed:,.0f} robot-steps/s)"
    )
    print(
        f"RSS                   start {rss_start:.1f} MiB, after warm-up {rss_baseline:.1f} MiB, "
        f"end {rss_end:.1f} MiB: growth {growth:+.1f} MiB "
        f"({'within' if rss_ok else 'OVER'} the {args.rss_tolerance} MiB tolerance)"
    )
    print(
        f"non-finite values     {tally.non_finite} (observations {tally.non_finite_obs}, "
        f"rewards {tally.non_finite_reward}, info {tally.non_finite_info})"
    )
    print(
        f"slack events          {tally.slack_events:,} entries of a cable into slack (tension <= 0)"
    )
    print(f"infeasible ticks      {tally.infeasible_ticks:,}")
    print(f"masked resets         {tally.masked_resets:,} robots")
    print(f"truncations           {tally.truncations:,}")
    print("terminations by reason:")
    for reason, count in sorted(tally.terminations.items()):
        print(f"  {reason or '(none)':<20}{count:,}")
    if not tally.terminations:
        print("  (none)")
    ok = rss_ok and tally.non_finite == 0
    print(f"soak {'PASSED' if ok else 'FAILED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
