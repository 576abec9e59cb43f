"""Reproduce the seed's experiments and compare the residual policies with sliding mode.

    python -m agents.main [--full] [--train] [--train-minutes 20] [--out results] \
        [--episodes 10] [--realistic-episodes N]

1. The seed's three experiments (step_x, step_phi, circle) with every baseline of
   `agents.baselines.BASELINES` at 1.5, 2.5 and 3.5 kg (the controllers assume 2.5 kg).
2. The residual policies shipped in agents/zoo/ (and, with ``--train``, a PPO residual trained
   first within ``--train-minutes``) against smc and smc_integral on circle, random and the
   custom rounded square (agents/references/rounded_square.csv), with the project's target
   checked for each: rmse_pos_mm ≤ 1/20 of smc's, rmse_phi_mrad no worse, chattering at most
   5 % higher, no slack.
3. The same policies on the realistic plant (``--condition full`` of agents.evaluate) on circle
   and random, checked against smc_integral: rmse_pos_mm lower, chattering no higher, no slack.
   Over ``--realistic-episodes`` per cell: 100 by default (a quick run, its verdicts
   indicative), 1000 with ``--full``, enough to decide the cells: the disturbances make single
   episodes vary far more than the differences this target turns on (0.1 % of chattering). The
   report's first lines say which ran.

Writes ``<out>/report.md`` (tables and figures), ``<out>/seed_experiments/`` and
``<out>/residual/`` (per-episode JSON, table.md, PNGs), ``<out>/realistic/`` (JSON, table.md),
and prints the comparison tables.
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import sys
from pathlib import Path
from typing import Any

from agents.baselines import BASELINES, Policy
from agents.common import (
    CONFIG_DIR,
    DEFAULT_REFERENCE,
    SEED_EXPERIMENTS,
    episode_seconds,
    load_yaml,
    output_dir,
    reports_bad_input,
)
from agents.evaluate import Scenario, evaluate, make_figures, write_outputs
from agents.policies import load_policy_dir, zoo_dirs
from agents.slack_trace import slack_figure
from agents.targets import (
    MASSES,
    SPREAD_NOTE,
    TARGET_REALISTIC,
    TARGET_SMC,
    TARGET_TAUT,
    TAUT_CHECKED_BASELINES,
    target_rows,
    target_table,
)
from agents.train import resolve_config, train

COMPARED_BASELINES = ("smc", "smc_integral")
# The tension-aware baselines and the observer SMC, which keeps the cables taut there too
# (docs/tension.md), compared on the realistic plant and in its slack figure.
TENSION_BASELINES = ("smc_integral_floor", "smc_integral_tfb", *TAUT_CHECKED_BASELINES)
SLACK_SEARCH_EPISODES = 64
QUICK_REALISTIC_EPISODES = 100
FULL_REALISTIC_EPISODES = 1000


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
    episodes: int | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], str, list[Path]]:
    """Evaluate ``episodes`` per cell (default ``args.episodes``) under ``condition``, write the
    part's JSON, table and (where ``figures``) figures under ``args.out/name``; returns the
    records, their summary, the table and the figures."""
    part = args.out / name
    scenario = Scenario(episode_time=args.episode_time, condition=condition)
    n = args.episodes if episodes is None else episodes
    records = evaluate(policies, tasks, masses, n, args.seed, scenario)
    summary, table = write_outputs(records, part / "metrics.json", part)
    paths = (
        make_figures(policies, tasks, masses, args.seed, part, summary, scenario) if figures else []
    )
    return records, summary, table, paths


def run_mode(args: argparse.Namespace) -> str:
    """The report's first line: which evaluation ran (quick or full) and how many episodes."""
    n = args.realistic_episodes
    if args.full:
        return (
            f"Full run (--full): {n} episodes per policy, task and mass on the realistic plant, "
            "enough to decide target (b)'s cells (docs/results.md)."
        )
    return (
        f"Quick run: {n} episodes per policy, task and mass on the realistic plant (the "
        f"default), where the full run (--full) has {FULL_REALISTIC_EPISODES}; its target (b) "
        "verdicts are indicative: with 100 episodes a cell's mean chattering ratio carries about "
        "three times the full run's standard error."
    )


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
        "--out",
        type=output_dir,
        default="results",
        help="output directory (default: %(default)s)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=10,
        help="episodes per policy, task and mass (default: %(default)s)",
    )
    parser.add_argument(
        "--full",
        action="store_true",
        help=f"the full evaluation: {FULL_REALISTIC_EPISODES} episodes per policy, task and mass "
        "on the realistic plant (enough to decide target (b)'s cells, docs/results.md; "
        f"about ten times the quick run's time) instead of {QUICK_REALISTIC_EPISODES}",
    )
    parser.add_argument(
        "--realistic-episodes",
        type=int,
        default=None,
        help="episodes per policy, task and mass on the realistic plant, where target (b) is "
        f"checked (default: {QUICK_REALISTIC_EPISODES}, {FULL_REALISTIC_EPISODES} with --full)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the evaluation episodes and of --train (default: 0)",
    )
    parser.add_argument(
        "--episode-time",
        type=episode_seconds,
        default=None,
        help="episode length, s, for every task, for a quick smoke run "
        "(default: each task's own, 5 s for steps, 10 s otherwise)",
    )
    args = parser.parse_args(argv)
    if args.realistic_episodes is None:
        args.realistic_episodes = FULL_REALISTIC_EPISODES if args.full else QUICK_REALISTIC_EPISODES
    elif args.full and args.realistic_episodes != FULL_REALISTIC_EPISODES:
        parser.error("--full runs 1000 realistic episodes per cell; drop --realistic-episodes")
    for flag, value in (
        ("--episodes", args.episodes),
        ("--realistic-episodes", args.realistic_episodes),
    ):
        if value < 1:
            parser.error(f"{flag} must be at least 1, not {value}")
    if not args.train_minutes > 0:
        parser.error(f"--train-minutes must be positive, not {args.train_minutes}")
    if args.seed < 0:
        parser.error(f"--seed must be at least 0, not {args.seed}")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    masses = list(MASSES)
    command = shlex.join(["python", "-m", "agents.main", *(sys.argv[1:] if argv is None else argv)])
    mode = run_mode(args)
    print(mode)
    (out / "run.json").write_text(
        json.dumps(
            {
                "command": command,
                "full": args.full,
                "episodes": args.episodes,
                "realistic_episodes": args.realistic_episodes,
                "seed": args.seed,
                "episode_time": args.episode_time,
            },
            indent=1,
        )
        + "\n"
    )
    report = [
        "# cablegym: classical controllers and residual policies\n\n",
        f"{mode}\n\n",
        f"Command: `{command}`. "
        f"Episodes per policy, task and mass: {args.episodes} (sub-env i seeded "
        f"{args.seed} + i). Tracking metrics (MODEL.md §10) cover t ≥ 1 s; the "
        "figures show one whole episode at 2.5 kg. The controllers assume 2.5 kg.\n",
    ]

    # A zoo folder with only pickled files raises here, reported by `reports_bad_input`.
    learned: list[Policy] = [load_policy_dir(d) for d in zoo_dirs()]
    if not learned:
        note = "agents/zoo/ holds no shipped policy (see agents/zoo/README.md)."
        print(note)
        report.append(f"\n{note}\n")
    if args.train:
        config = resolve_config(load_yaml(CONFIG_DIR / "ppo.yml"), "ppo", args.seed, "random", None)
        run_dir = out / f"ppo_random_{args.seed}"
        print(f"training PPO for at most {args.train_minutes:g} min into {run_dir}")
        shutil.rmtree(run_dir, ignore_errors=True)  # the main job's own run, from its last time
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
        compared + [BASELINES[n] for n in TENSION_BASELINES],
        TARGET_REALISTIC.tasks,
        masses,
        args,
        TARGET_REALISTIC.condition,
        figures=False,
        episodes=args.realistic_episodes,
    )
    print("\nOn the realistic plant (--condition full)\n\n" + table)
    report += [
        "\n## On the realistic plant\n\n",
        'Elastic cables and every imperfection of `randomize="full"` drawn per episode (sensor '
        "noise and delay, friction, anchor errors, a step wrench, a payload change), the true "
        f"mass held at the stated value; tasks circle and random; {args.realistic_episodes} "
        f"episodes per policy, task and mass (sub-env i seeded {args.seed} + i).\n\n",
        table,
    ]
    if learned:
        names = [p.name for p in learned]
        rows = target_rows(realistic, names, TARGET_REALISTIC, records)
        check = target_table(rows, TARGET_REALISTIC)
        print("Target check against smc_integral on the realistic plant\n\n" + check)
        report += ["\n### Target check against smc_integral\n\n", SPREAD_NOTE, check]
    taut_names = [p.name for p in learned] + list(TAUT_CHECKED_BASELINES)
    taut = target_table(target_rows(realistic, taut_names, TARGET_TAUT, records), TARGET_TAUT)
    print("Tension target check (docs/tension.md)\n\n" + taut)
    report += ["\n### Tension target check\n\n", SPREAD_NOTE, taut]
    report += slack_section(learned, out, args.seed, args.episode_time)
    (out / "report.md").write_text("".join(report))
    print(f"wrote {out / 'report.md'}")


def slack_section(
    learned: list[Policy], out: Path, seed: int, episode_time: float | None
) -> list[str]:
    """The report's slack figure: the first slack episode of smc_integral on the realistic
    plant (random references at 2.5 kg, searched among 64 from ``seed``), replayed under the
    tension-aware baselines and the shipped policies."""
    policies = [BASELINES[n] for n in ("smc_integral", *TENSION_BASELINES)] + learned
    path, found = slack_figure(
        policies,
        "random",
        2.5,
        seed,
        SLACK_SEARCH_EPISODES,
        out / "realistic" / "slack.png",
        episode_time,
    )
    if path is None:
        return [
            f"\nNo slack episode of smc_integral among {SLACK_SEARCH_EPISODES} from seed {seed}.\n"
        ]
    print(f"wrote {path}")
    return [
        "\n### A slack episode\n\n",
        f"The first of {SLACK_SEARCH_EPISODES} random-reference episodes at 2.5 kg (seed {found}) "
        "in which smc_integral lets a cable go slack (MODEL.md §10), replayed under the other "
        "policies; red: agent steps with a slack physics step (docs/tension.md).\n\n",
        figure_links([path], out),
    ]


if __name__ == "__main__":
    main()
