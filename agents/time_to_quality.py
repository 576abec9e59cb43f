"""Time-to-quality of a training config: the wall time until a run's checkpoint meets a research
target's validation rule, over several seeds.

    python -m agents.time_to_quality --config agents/configs/ppo_realistic_fast.yml --seeds 0-7 \\
        --out runs/ttq_fast [--target realistic] [--episodes 300] [--seed 5000] \\
        [--screen-episodes 100] [--table FILE]

Trains the config once per seed, one run at a time (wall times compare only between runs that
had the machine to themselves), into ``OUT/seed_<S>/``; a seed whose run already finished there
(its final model's timing.json) is not trained again. Then each run's checkpoints, and last its
final model, are judged in step order by `agents.select`'s evaluation: the target's baseline
and the candidate on ``--episodes`` validation episodes per cell from ``--seed`` (the same
episodes for every seed; the baseline is evaluated once). The first candidate that meets the
target in every cell is the run's; its time-to-quality is the run's wall time of learning up to
it (`agents.train.TIMING_FILE`; the time spent judging is not counted). A run none of whose
candidates meets the target has not reached quality.

With ``--screen-episodes N`` (0 < N < episodes) a candidate is first judged on the first N of
those episodes and set aside, unjudged on the rest, where it `clearly_misses` the target there:
a slack episode or one that ended early (which the whole set holds too), or a cell whose
rmse_pos or chattering ratio lies above its bound by more than ``SCREEN_MARGIN`` times its
paired spread (two standard errors, `agents.targets.paired_spread`), i.e. three standard errors.
Every other candidate is judged on all the episodes, as without screening (its network then
runs at batches of N and of episodes - N, which rounds its actions differently: ratios agree to
about 1e-9); so screening changes which candidate is first only where the whole set would pass a
candidate three standard errors worse on its first N episodes.

Prints, and with ``--table`` writes, one row per seed and the summary: how many seeds reached
quality, and the median time-to-quality over every seed (a run that never reached it counts as
longer than any that did, so the median is finite only while at least half succeed).
"""

from __future__ import annotations

import argparse
import math
import shlex
import shutil
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.baselines import BASELINES
from agents.common import (
    load_yaml,
    output_dir,
    output_file,
    parse_seeds,
    print_and_write,
    reports_bad_input,
    set_torch_threads,
)
from agents.evaluate import Scenario, evaluate, summarise
from agents.policies import Policy, load_policy_dir
from agents.policy_format import PICKLE_RISK
from agents.select import DEFAULT_SEED, Candidate, candidate_dirs, judge
from agents.targets import TARGETS, Target, target_rows
from agents.train import TIMING_FILE, read_timing, resolve_config, train


@dataclass(frozen=True)
class Outcome:
    """One seed's run: its first candidate meeting the target (None if none did), that
    candidate's step and wall time of learning, the run's whole wall time and steps, how many
    candidates were judged and how many of those the screen set aside."""

    seed: int
    reached: Candidate | None
    step: int | None
    seconds: float | None
    run_seconds: float
    run_steps: int
    judged: int
    screened_out: int = 0


def median_time(outcomes: list[Outcome]) -> float:
    """The median time-to-quality over every seed, a run that never reached quality counting as
    infinitely long (so the median is infinite when fewer than half reached it)."""
    return statistics.median(math.inf if o.seconds is None else o.seconds for o in outcomes)


def train_seed(config_path: Path, seed: int, out: Path, trust_pickle: bool = False) -> None:
    """Train the config at ``config_path`` with ``seed`` into ``out`` unless a finished run is
    there (a config's ``init_from`` unpickles that run: only with ``trust_pickle``)."""
    if (out / TIMING_FILE).is_file():
        return
    # An unfinished run of this program's own is trained again from its start.
    shutil.rmtree(out, ignore_errors=True)
    config = load_yaml(config_path)
    algo = config["algo"]
    resolved = resolve_config(config, algo, seed=seed, task=None, total_timesteps=None)
    command = shlex.join(
        [
            "python",
            "-m",
            "agents.train",
            "--algo",
            algo,
            "--config",
            str(config_path),
            "--seed",
            str(seed),
            "--out",
            str(out),
            "--no-progress-bar",
            *(["--trust-pickle"] if trust_pickle else []),
        ]
    )
    result = train(resolved, out, command, progress_bar=False, trust_pickle=trust_pickle)
    print(
        f"seed {seed}: {result.timesteps} steps in {result.seconds:.1f} s "
        f"({result.steps_per_s:,.0f} agent-steps/s)",
        flush=True,
    )


# How far above its bound, in paired spreads (two standard errors each), a screened cell's ratio
# must lie for the screen to set its candidate aside: three standard errors.
SCREEN_MARGIN = 1.5


def screen_size(screen_episodes: int, episodes: int) -> int:
    """The episodes the screen judges a candidate on first: ``screen_episodes`` where it is a
    part of the ``episodes``, else 0 (no screen)."""
    return screen_episodes if 0 < screen_episodes < episodes else 0


def clearly_misses(rows: list[dict[str, Any]], target: Target) -> bool:
    """Whether a candidate's `target_rows` (with records, so with spreads) on a screen of the
    validation episodes miss ``target`` where the whole set would too: a slack episode or one that
    ended early in a cell, or a rmse_pos or chattering ratio above its bound by more than
    `SCREEN_MARGIN` spreads. A cell without a spread (fewer than two episodes) is never clear."""

    def beyond(ratio: float, bound: float, spread: float | None) -> bool:
        return spread is not None and ratio - bound > SCREEN_MARGIN * spread

    for r in rows:
        if "slack" in r["failed"] or "ended early" in r["failed"]:
            return True
        if beyond(r["pos_ratio"], target.pos_ratio, r["pos_spread"]):
            return True
        if beyond(r["chatter_ratio"], target.chatter_margin, r["chatter_spread"]):
            return True
    return False


def validation_records(
    policy: Policy,
    target: Target,
    scenario: Scenario,
    episodes: range,
    validation_seed: int,
) -> list[dict[str, Any]]:
    """``policy``'s records of validation ``episodes`` (a range of episode numbers, the episodes
    of `evaluate` from ``validation_seed`` with the same numbers)."""
    records = evaluate(
        [policy],
        target.tasks,
        list(target.masses),
        len(episodes),
        validation_seed + episodes.start,
        scenario,
        False,
    )
    return [r | {"episode": r["episode"] + episodes.start} for r in records]


def first_reaching(
    run: Path,
    seed: int,
    target: Target,
    baseline: list[dict[str, Any]],
    scenario: Scenario,
    episodes: int,
    validation_seed: int,
    screen_episodes: int = 0,
) -> Outcome:
    """Judge ``run``'s candidates in step order until one meets ``target`` in every cell
    (``baseline``: the baseline's validation records, evaluated once for every run), each first
    screened on its first ``screen_episodes`` episodes where 0 < ``screen_episodes`` <
    ``episodes``."""
    final = read_timing(run)
    if final is None:
        raise FileNotFoundError(f"{run} has no {TIMING_FILE}: train it with agents.train first")
    screen = screen_size(screen_episodes, episodes)
    screened_baseline = [r for r in baseline if r["episode"] < screen]
    judged = screened_out = 0
    for name, path in candidate_dirs(run):
        policy = load_policy_dir(path, f"{run.name}/{name}")
        judged += 1
        records = []
        if screen:
            records = validation_records(policy, target, scenario, range(screen), validation_seed)
            both = screened_baseline + records
            if clearly_misses(target_rows(summarise(both), [policy.name], target, both), target):
                screened_out += 1
                continue
        records += validation_records(
            policy, target, scenario, range(screen, episodes), validation_seed
        )
        (candidate,) = judge([(name, path, policy)], summarise(baseline + records), target)
        if candidate.cells_met == candidate.cells:
            timing = read_timing(path)
            if timing is None:
                raise FileNotFoundError(f"{path} has no {TIMING_FILE}")
            return Outcome(
                seed,
                candidate,
                int(timing["num_timesteps"]),
                float(timing["train_seconds"]),
                float(final["train_seconds"]),
                int(final["num_timesteps"]),
                judged,
                screened_out,
            )
    return Outcome(
        seed,
        None,
        None,
        None,
        float(final["train_seconds"]),
        int(final["num_timesteps"]),
        judged,
        screened_out,
    )


def table(outcomes: list[Outcome]) -> str:
    """Per seed the first candidate meeting the target, its step and time, then the summary."""
    lines = [
        "| seed | first candidate meeting the target | its step | time-to-quality (min) "
        "| run: steps | run: minutes | run: agent-steps/s | candidates judged "
        "| set aside by the screen |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for o in outcomes:
        name = "none" if o.reached is None else o.reached.name
        step = "—" if o.step is None else f"{o.step:,}"
        minutes = "not reached" if o.seconds is None else f"{o.seconds / 60:.2f}"
        lines.append(
            f"| {o.seed} | {name} | {step} | {minutes} | {o.run_steps:,} | "
            f"{o.run_seconds / 60:.2f} | {o.run_steps / max(o.run_seconds, 1e-9):,.0f} "
            f"| {o.judged} | {o.screened_out} |"
        )
    reached = sum(o.reached is not None for o in outcomes)
    median = median_time(outcomes)
    median_text = "not reached" if math.isinf(median) else f"{median / 60:.2f} min"
    lines.append("")
    lines.append(
        f"Reached quality: {reached} of {len(outcomes)} seeds; median time-to-quality over "
        f"every seed: {median_text}."
    )
    return "\n".join(lines) + "\n"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.time_to_quality",
        description="Train a config over several seeds, one run at a time, and measure each "
        "run's wall time until a checkpoint meets a research target on validation episodes.",
    )
    parser.add_argument("--config", type=Path, required=True, help="the agents.train config")
    parser.add_argument(
        "--seeds", type=parse_seeds, default=list(range(8)), help="seeds (default: 0-7)"
    )
    parser.add_argument("--out", type=output_dir, required=True, help="runs go to OUT/seed_<S>/")
    parser.add_argument(
        "--target",
        choices=list(TARGETS),
        default="realistic",
        help="the research target whose validation rule defines quality (default: %(default)s)",
    )
    parser.add_argument(
        "--episodes", type=int, default=300, help="validation episodes per cell (default: 300)"
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=DEFAULT_SEED,
        help="seed of validation episode 0 (default: %(default)s)",
    )
    parser.add_argument(
        "--screen-episodes",
        type=int,
        default=0,
        help="judge each candidate on its first N validation episodes first and set it aside "
        "where it clearly misses the target there (module docstring); 0, or N >= --episodes, "
        "judges every candidate on every episode (default: %(default)s)",
    )
    parser.add_argument("--table", type=output_file, default=None, help="also write the table here")
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help=f"let a config's init_from unpickle that run's files. RISK: {PICKLE_RISK}; use it "
        "only for a run you trained yourself",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.screen_episodes < 0:
        parser.error("--screen-episodes must be at least 0")
    if not args.config.is_file():
        parser.error(f"--config: no such file {args.config}")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    config = load_yaml(args.config)
    if not config.get("checkpoint_every"):
        raise SystemExit(
            "error: the config has no checkpoint_every: time-to-quality judges checkpoints"
        )
    for seed in args.seeds:
        train_seed(args.config, seed, args.out / f"seed_{seed}", args.trust_pickle)
    set_torch_threads(1)
    target = TARGETS[args.target]
    scenario = Scenario(condition=target.condition)
    baseline = evaluate(
        [BASELINES[b] for b in target.baselines],
        target.tasks,
        list(target.masses),
        args.episodes,
        args.seed,
        scenario,
        False,
    )
    outcomes = [
        first_reaching(
            args.out / f"seed_{s}",
            s,
            target,
            baseline,
            scenario,
            args.episodes,
            args.seed,
            args.screen_episodes,
        )
        for s in args.seeds
    ]
    command = shlex.join(
        ["python", "-m", "agents.time_to_quality", *(sys.argv[1:] if argv is None else argv)]
    )
    text = (
        f"Command: `{command}`. Target {args.target!r} against {target.baseline}, "
        f"{args.episodes} validation episodes per cell from seed {args.seed}"
        + (
            f", each candidate screened on the first {args.screen_episodes}"
            if screen_size(args.screen_episodes, args.episodes)
            else ""
        )
        + ".\n\n"
        + table(outcomes)
    )
    print_and_write(text, args.table)


if __name__ == "__main__":
    main()
