"""Why the classical controllers let cables go slack: an ablation over the realistic plant's parts.

    python -m agents.ablation --policies smc,smc_integral,pid --episodes 64 --seed 5 \\
        --out docs/slack_ablation.md

Every condition runs on elastic cables (``plant="elastic"``) with random references; the
conditions are the cables alone, each group of the ``randomize="full"`` preset alone, the preset
without each group, and the whole preset. Episode i of every condition and policy is seeded
``seed + i``. For each policy and condition the table gives the share of slack episodes (MODEL.md
§10: any cable at ``τ ≤ 0`` at a physics step), split by when the slack happened (during the
start transient, ``t < --transient`` s, or after it), and the mean slack time per episode.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from agents.baselines import BASELINES
from cablegym.config import RANDOMIZE_PRESETS
from cablegym.vector_env import CableRobotVectorEnv

# The groups of the "full" preset, each a set of its options that model one imperfection.
GROUPS: dict[str, tuple[str, ...]] = {
    "load": ("mass", "inertia"),
    "noise": ("pose_noise", "tension_noise"),
    "delay": ("measurement_delay",),
    "viscous": ("viscous_friction",),
    "coulomb": ("coulomb_friction",),
    "wrench": ("disturbance", "disturbance_wrench", "disturbance_time"),
    "payload": ("payload_change", "payload_time"),
    "anchor": ("anchor_error",),
    "stiffness": ("cable_stiffness",),
}
FULL = RANDOMIZE_PRESETS["full"]
AGENT_DT = 0.01  # s, the env's default agent step, which the ablation keeps


def _check_groups() -> None:
    covered = sorted(k for g in GROUPS.values() for k in g)
    if covered != sorted(FULL):
        raise RuntimeError(f"ablation groups {covered} do not cover the full preset {sorted(FULL)}")


def conditions() -> dict[str, dict[str, Any]]:
    """The ablation's conditions by name: env options on top of elastic cables."""
    _check_groups()

    def options(groups: Sequence[str]) -> dict[str, Any]:
        return {k: FULL[k] for g in groups for k in GROUPS[g]}

    out: dict[str, dict[str, Any]] = {"elastic cables alone": {}}
    out.update({f"+ {g}": options([g]) for g in GROUPS})
    out.update({f"full − {g}": options([h for h in GROUPS if h != g]) for g in GROUPS})
    out["full"] = options(list(GROUPS))
    return out


def run_condition(
    base_kwargs: dict[str, Any],
    options: dict[str, Any],
    episodes: int,
    seed: int,
    transient: float,
    episode_time: float,
) -> dict[str, float]:
    """Slack statistics of ``episodes`` episodes side by side under ``options``."""
    env = CableRobotVectorEnv(
        episodes,
        autoreset_mode=AutoresetMode.NEXT_STEP,
        plant="elastic",
        task="random",
        episode_time=episode_time,
        **base_kwargs,
        **options,
    )
    env.reset(seed=seed)
    actions = np.zeros((episodes, env.single_action_space.shape[0]), dtype=np.float32)
    early = np.zeros(episodes)
    late = np.zeros(episodes)
    done = np.zeros(episodes, dtype=bool)
    events = np.zeros(episodes, dtype=np.int64)
    metrics_events = np.zeros(episodes, dtype=np.int64)
    while not done.all():
        _, _, terminated, truncated, info = env.step(actions)
        live = ~done
        # The step's slack belongs to the window its start falls in.
        start = info["time"] - AGENT_DT
        in_transient = start < transient - 1e-9
        early += np.where(live & in_transient, info["slack_time_s"], 0.0)
        late += np.where(live & ~in_transient, info["slack_time_s"], 0.0)
        events += np.where(live, info["slack_events"], 0)
        ended = (terminated | truncated) & live
        if ended.any():
            m = info["episode_metrics"]
            metrics_events[ended] = np.asarray(m["slack_events"])[ended]
        done |= terminated | truncated
    env.close()
    if not np.array_equal(events, metrics_events):
        raise RuntimeError("per-step slack events disagree with the episode metrics")
    return {
        "slack_episodes": float(np.mean(events > 0)),
        "slack_early": float(np.mean(early > 0)),
        "slack_late": float(np.mean(late > 0)),
        "slack_time_ms": 1e3 * float(np.mean(early + late)),
    }


def ablation_table(
    policies: Sequence[str], episodes: int, seed: int, transient: float, episode_time: float
) -> str:
    """The markdown table: one row per condition, for each policy its slack-episode share
    (all, start transient, after), and mean slack time per episode."""
    header = "| condition | " + " | ".join(
        f"{p}: slack episodes (t < {transient:g} s / after) | {p}: slack time, ms" for p in policies
    )
    lines = [header + " |", "|---|" + "---|---|" * len(policies)]
    for name, options in conditions().items():
        cells = []
        for p in policies:
            r = run_condition(
                BASELINES[p].env_kwargs, options, episodes, seed, transient, episode_time
            )
            cells.append(
                f"{r['slack_episodes']:.0%} ({r['slack_early']:.0%} / {r['slack_late']:.0%}) | "
                f"{r['slack_time_ms']:.2f}"
            )
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def page(table: str, argv: Sequence[str], episodes: int, seed: int, transient: float) -> str:
    """The markdown page ``--out`` writes: a title, the command and what the columns mean."""
    command = " ".join(["python -m agents.ablation", *argv])
    return (
        "# Slack ablation\n\n"
        f"Written by `{command}`. Random references on elastic cables, {episodes} episodes per "
        f'cell (seeds {seed}–{seed + episodes - 1}), zero residual; "+ G" adds one group of the '
        '`randomize="full"` preset, "full − G" is the preset without it (the groups: '
        "`agents.ablation.GROUPS`). Slack episodes: the share of episodes with a slack event "
        "(MODEL.md §10), in brackets the share with slack in the start transient "
        f"(t < {transient:g} s) and after it; slack time: the mean per episode.\n\n" + table
    )


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.ablation",
        description="Slack-episode share and slack time of the classical controllers on elastic "
        "cables, with each part of the realistic plant alone and left out.",
    )
    parser.add_argument(
        "--policies",
        default="smc,smc_integral,pid",
        help="comma-separated baselines (default: %(default)s)",
    )
    parser.add_argument("--episodes", type=int, default=64, help="episodes per cell (default 64)")
    parser.add_argument("--seed", type=int, default=5, help="seed of episode 0 (default 5)")
    parser.add_argument(
        "--transient",
        type=float,
        default=1.0,
        help="end of the start transient, s (default 1, the metrics window's start)",
    )
    parser.add_argument(
        "--episode-time", type=float, default=10.0, help="episode length, s (default 10)"
    )
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    args.policies = [p.strip() for p in args.policies.split(",") if p.strip()]
    unknown = [p for p in args.policies if p not in BASELINES]
    if unknown:
        parser.error(
            f"unknown baseline(s) {', '.join(unknown)}; choose from {', '.join(BASELINES)}"
        )
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if not 0.0 < args.transient < args.episode_time:
        parser.error("--transient must lie between 0 s and --episode-time")
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    table = ablation_table(
        args.policies, args.episodes, args.seed, args.transient, args.episode_time
    )
    print(table)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        given = sys.argv[1:] if argv is None else argv
        args.out.write_text(page(table, given, args.episodes, args.seed, args.transient))


if __name__ == "__main__":
    main()
