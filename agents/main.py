"""Reproduce the seed's experiments and compare the residual policies with sliding mode.

    python -m agents.main [--train] [--train-minutes 20] [--out results] [--episodes 10]

1. The seed's three experiments (step_x, step_phi, circle) with smc, smc_sign, pid and
   smc_integral at 1.5, 2.5 and 3.5 kg (the controllers assume 2.5 kg).
2. The residual policies shipped in agents/zoo/ (and, with ``--train``, a PPO residual trained
   first within ``--train-minutes``) against smc and smc_integral on circle, random and the
   custom rounded square (agents/references/rounded_square.csv), with the project's target
   checked for each: rmse_pos_mm ≤ 1/20 of smc's, rmse_phi_mrad no worse, chattering at most
   5 % higher, no slack.
3. The same policies on the realistic plant (``--condition full`` of agents.evaluate) on circle
   and random, checked against smc_integral: rmse_pos_mm lower, chattering no higher, no slack.

Writes ``<out>/report.md`` (tables and figures), ``<out>/seed_experiments/`` and
``<out>/residual/`` (per-episode JSON, table.md, PNGs), ``<out>/realistic/`` (JSON, table.md),
and prints the comparison tables.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.baselines import BASELINES, Policy
from agents.common import CONFIG_DIR, DEFAULT_REFERENCE, SEED_EXPERIMENTS, TRACKING_TASKS, load_yaml
from agents.evaluate import Scenario, evaluate, make_figures, write_outputs
from agents.policies import load_policy_dir, zoo_dirs
from agents.train import resolve_config, train

MASSES = (1.5, 2.5, 3.5)  # kg, the true masses of every part of the report


@dataclass(frozen=True)
class Target:
    """A research target: against ``baseline``, rmse_pos_mm at most ``pos_ratio`` times the
    baseline's (strictly less where ``strict``), chattering at most ``chatter_margin`` times its,
    rmse_phi_mrad no worse (where ``phi``) and no slack, on each of ``tasks`` at each of
    `MASSES` under the benchmark ``condition`` (`agents.common.CONDITIONS`)."""

    baseline: str
    pos_ratio: float
    chatter_margin: float
    phi: bool
    tasks: tuple[str, ...]
    condition: str
    strict: bool = False


# (a): the seed's SMC on the seed's rigid plant; (b): the integral SMC on the realistic plant.
TARGET_SMC = Target(
    "smc",
    pos_ratio=1 / 20,
    chatter_margin=1.05,
    phi=True,
    tasks=TRACKING_TASKS,
    condition="nominal",
)
TARGET_REALISTIC = Target(
    "smc_integral",
    pos_ratio=1.0,
    chatter_margin=1.0,
    phi=False,
    tasks=("circle", "random"),
    condition="full",
    strict=True,
)
COMPARED_BASELINES = ("smc", "smc_integral")
SPREAD_NOTE = (
    "The verdict compares means; ± is two standard errors of each ratio, from the per-episode "
    "differences (every policy runs the same episodes).\n\n"
)


def paired_spread(
    policy: dict[int, dict[str, Any]], baseline: dict[int, dict[str, Any]], metric: str
) -> float | None:
    """Two standard errors of the ratio of ``policy``'s mean ``metric`` to ``baseline``'s, from
    the per-episode differences (``{episode: record}``, the same episodes for both: evaluation
    gives every policy the same seeds); None with fewer than two shared episodes."""
    shared = sorted(set(policy) & set(baseline))
    if len(shared) < 2:
        return None
    diff = np.array([policy[i][metric] - baseline[i][metric] for i in shared])
    base_mean = float(np.mean([baseline[i][metric] for i in shared]))
    return 2.0 * float(diff.std(ddof=1)) / np.sqrt(len(shared)) / max(base_mean, 1e-12)


def target_rows(
    summary: list[dict[str, Any]],
    learned: list[str],
    target: Target = TARGET_SMC,
    records: list[dict[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """The check of each learned policy against ``target`` per task and mass, judged on the
    means of ``summary``; with the per-episode ``records`` behind it, each ratio also gets its
    `paired_spread` (``pos_spread``, ``chatter_spread``; None without records)."""
    base = {(r["task"], r["mass"]): r for r in summary if r["policy"] == target.baseline}
    episodes: dict[tuple[str, str, float], dict[int, dict[str, Any]]] = {}
    for rec in records or []:
        episodes.setdefault((rec["policy"], rec["task"], rec["mass"]), {})[rec["episode"]] = rec

    def spread(r: dict[str, Any], metric: str) -> float | None:
        mine = episodes.get((r["policy"], r["task"], r["mass"]), {})
        theirs = episodes.get((target.baseline, r["task"], r["mass"]), {})
        return paired_spread(mine, theirs, metric)

    rows = []
    for r in summary:
        b = base.get((r["task"], r["mass"]))
        if r["policy"] not in learned or b is None:
            continue
        ratio = r["rmse_pos_mm"] / max(b["rmse_pos_mm"], 1e-12)
        chatter = r["chattering"] / max(b["chattering"], 1e-12)
        checks = {
            "pos": ratio < target.pos_ratio if target.strict else ratio <= target.pos_ratio,
            # A target that leaves φ out passes it.
            "phi": not target.phi or r["rmse_phi_mrad"] <= b["rmse_phi_mrad"],
            "chattering": chatter <= target.chatter_margin,
            "slack": r["slack_events"] == 0,
        }
        rows.append(
            {
                "policy": r["policy"],
                "task": r["task"],
                "mass": r["mass"],
                "pos_ratio": ratio,
                "pos_spread": spread(r, "rmse_pos_mm"),
                "phi": r["rmse_phi_mrad"],
                "phi_base": b["rmse_phi_mrad"],
                "chatter_ratio": chatter,
                "chatter_spread": spread(r, "chattering"),
                "slack_events": r["slack_events"],
                "failed": [k for k, ok in checks.items() if not ok],
            }
        )
    return rows


def with_spread(ratio: float, spread: float | None) -> str:
    """A ratio, and ``± spread`` where there is one (``± 0`` below 5e-5: episodes that repeat
    each other, such as the circle's on the noise-free plant, differ only by rounding)."""
    if spread is None:
        return f"{ratio:.4g}"
    return f"{ratio:.4g} ± " + ("0" if spread < 5e-5 else f"{spread:.2g}")


def target_table(rows: list[dict[str, Any]], target: Target = TARGET_SMC) -> str:
    """The check of ``target`` as a markdown table (ratios ± two paired standard errors where
    the rows have them)."""
    less = "<" if target.strict else "≤"
    phi = "rmse_phi_mrad" + (
        f" (≤ {target.baseline}'s)" if target.phi else f" ({target.baseline}'s)"
    )
    lines = [
        f"| policy | task | mass (kg) | rmse_pos / {target.baseline} ({less} {target.pos_ratio:g}) "
        f"| {phi} | chattering / {target.baseline} (≤ {target.chatter_margin:g}) "
        "| slack_events | target |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        verdict = "met" if not r["failed"] else "missed: " + ", ".join(r["failed"])
        lines.append(
            f"| {r['policy']} | {r['task']} | {r['mass']:g} | "
            f"{with_spread(r['pos_ratio'], r.get('pos_spread'))} | "
            f"{r['phi']:.3g} ({r['phi_base']:.3g}) | "
            f"{with_spread(r['chatter_ratio'], r.get('chatter_spread'))} | "
            f"{r['slack_events']:g} | {verdict} |"
        )
    return "\n".join(lines) + "\n"


def figure_links(paths: list[Path], root: Path) -> str:
    """Markdown images of ``paths``, relative to ``root``."""
    return "\n".join(f"![{p.stem}]({p.relative_to(root).as_posix()})" for p in paths) + "\n"


def run_part(
    name: str,
    policies: list[Policy],
    tasks: tuple[str, ...],
    masses: list[float],
    args: argparse.Namespace,
    condition: str = "nominal",
    figures: bool = True,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], str, list[Path]]:
    """Evaluate under ``condition``, write the part's JSON, table and (where ``figures``) figures
    under ``args.out/name``; returns the records, their summary, the table and the figures."""
    part = args.out / name
    scenario = Scenario(episode_time=args.episode_time, condition=condition)
    records = evaluate(policies, tasks, masses, args.episodes, args.seed, scenario)
    summary, table = write_outputs(records, part / "metrics.json", part)
    paths = (
        make_figures(policies, tasks, masses, args.seed, part, summary, scenario) if figures else []
    )
    return records, summary, table, paths


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.main",
        description="Reproduce the seed's experiments with the classical controllers and "
        "compare the residual policies (agents/zoo/, or one trained now) with SMC.",
    )
    parser.add_argument(
        "--train",
        action="store_true",
        help="train a fresh PPO residual first (agents/configs/ppo.yml)",
    )
    parser.add_argument(
        "--train-minutes",
        type=float,
        default=20.0,
        help="wall-time budget of --train, minutes (default: %(default)s)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("results"), help="output directory (default: %(default)s)"
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=10,
        help="episodes per policy, task and mass (default: %(default)s)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the evaluation episodes and of --train (default: 0)",
    )
    parser.add_argument(
        "--episode-time",
        type=float,
        default=None,
        help="episode length, s, for every task, for a quick smoke run "
        "(default: each task's own, 5 s for steps, 10 s otherwise)",
    )
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    masses = list(MASSES)
    report = [
        "# cablegym: classical controllers and residual policies\n\n",
        f"Command: `{shlex.join(['python', '-m', 'agents.main', *sys.argv[1:]])}`. "
        f"Episodes per policy, task and mass: {args.episodes} (sub-env i seeded "
        f"{args.seed} + i). Tracking metrics (MODEL.md §10) cover t ≥ 1 s; the "
        "figures show one whole episode at 2.5 kg. The controllers assume 2.5 kg.\n",
    ]

    learned: list[Policy] = [load_policy_dir(d) for d in zoo_dirs()]
    if not learned:
        note = "agents/zoo/ holds no shipped policy (see agents/zoo/README.md)."
        print(note)
        report.append(f"\n{note}\n")
    if args.train:
        config = resolve_config(load_yaml(CONFIG_DIR / "ppo.yml"), "ppo", args.seed, "random", None)
        run_dir = out / f"ppo_random_{args.seed}"
        command = shlex.join(["python", "-m", "agents.main", *sys.argv[1:]])
        print(f"training PPO for at most {args.train_minutes:g} min into {run_dir}")
        result = train(config, run_dir, command, max_seconds=60.0 * args.train_minutes)
        learned.append(load_policy_dir(run_dir))
        report.append(
            f"\n## Training\n\nPPO (agents/configs/ppo.yml, seed {args.seed}) on the random task "
            f"with the mass drawn from [1.5, 3.5] kg: {result.timesteps} steps in "
            f"{result.seconds / 60:.1f} min ({result.steps_per_s:.0f} steps/s), "
            f"saved to `{run_dir}`.\n"
        )

    baselines: list[Policy] = list(BASELINES.values())
    _, _, seed_table, seed_figs = run_part(
        "seed_experiments", baselines, SEED_EXPERIMENTS, masses, args
    )
    print("\nThe seed's experiments\n\n" + seed_table)
    report += ["\n## The seed's experiments\n\n", seed_table, "\n", figure_links(seed_figs, out)]

    compared = [BASELINES[n] for n in COMPARED_BASELINES] + learned
    records, summary, table, figs = run_part("residual", compared, TARGET_SMC.tasks, masses, args)
    print("\nResidual policies against sliding mode\n\n" + table)
    report += [
        "\n## Residual policies against sliding mode\n\n",
        f"Tasks: circle, random, custom ({DEFAULT_REFERENCE.name}).\n\n",
        table,
    ]
    if learned:
        check = target_table(target_rows(summary, [p.name for p in learned], TARGET_SMC, records))
        print("Target check against smc\n\n" + check)
        report += ["\n### Target check against smc\n\n", SPREAD_NOTE, check]
    report += ["\n", figure_links(figs, out)]

    records, realistic, table, _ = run_part(
        "realistic",
        compared,
        TARGET_REALISTIC.tasks,
        masses,
        args,
        TARGET_REALISTIC.condition,
        figures=False,
    )
    print("\nOn the realistic plant (--condition full)\n\n" + table)
    report += [
        "\n## On the realistic plant\n\n",
        'Elastic cables and every imperfection of `randomize="full"` drawn per episode (sensor '
        "noise and delay, friction, anchor errors, a step wrench, a payload change), the true "
        "mass held at the stated value; tasks circle and random.\n\n",
        table,
    ]
    if learned:
        names = [p.name for p in learned]
        rows = target_rows(realistic, names, TARGET_REALISTIC, records)
        check = target_table(rows, TARGET_REALISTIC)
        print("Target check against smc_integral on the realistic plant\n\n" + check)
        report += ["\n### Target check against smc_integral\n\n", SPREAD_NOTE, check]
    (out / "report.md").write_text("".join(report))
    print(f"wrote {out / 'report.md'}")


if __name__ == "__main__":
    main()
