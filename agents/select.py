"""Choose a training run's checkpoint by a research target, on validation episodes.

    python -m agents.select runs/ppo_realistic_0 --target realistic --episodes 300 \\
        --seed 5000 [--every 2] [--copy-to agents/zoo/NAME] [--trust-pickle]

Every checkpoint under ``RUN/checkpoints/`` and the run's final model are evaluated with the
target's baseline, on the target's tasks and condition at 1.5, 2.5 and 3.5 kg
(`agents.targets`' `TARGET_SMC`, ``--target smc``, and `TARGET_REALISTIC`, ``--target
realistic``), ``--episodes`` per cell from ``--seed``. Choose episodes the benchmark does not
use (`make main` evaluates seeds 0–9, and 0–99 on the realistic plant, 0–999 with `--full`; the
default is 5000), and enough of them to resolve the differences the target turns on (the
default 300 puts two standard errors of a chattering ratio on the realistic plant near 0.1 %).
The candidate that meets the target in the most cells wins; a tie goes to the one with the
fewest cells that have a slack episode, then to the one whose worst cell is nearest its bounds
(the smallest largest ratio of rmse_pos, chattering and, where the target bounds it, energy to
the target's bounds; see `worst_ratio`), then to the later one.

Several runs (``agents.select RUN_A RUN_B ... --target hard_validation``) are judged together:
every candidate of each on the same episodes, each named ``RUN/CANDIDATE``, one winner by the
same rule, to choose among runs (seeds, configs) as among checkpoints. A policy directory with
no ``checkpoints/`` (a chosen checkpoint, a shipped policy) is a run of one candidate.

Prints the candidates' table and writes it to ``RUN/selection.md`` (with several runs, or a
policy in agents/zoo/, to ``DIR/selection.md`` of ``--copy-to`` only, so that no run's own
selection and no shipped policy's record is overwritten);
``--copy-to DIR`` writes the winner into DIR in the safe format (policy.safetensors,
vecnormalize.json, config.yml; `agents.policy_format`) with its command.txt, timing.json and
numerics.json, and the table and the command in ``DIR/selection.md``.

Candidates load from the safe files that `agents.train` writes into every checkpoint; a run
written without them holds only SB3's model.zip and vecnormalize.pkl, which unpickle (a crafted
file runs arbitrary code as it loads) and load only with ``--trust-pickle``.
"""

from __future__ import annotations

import argparse
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.baselines import BASELINES, Policy
from agents.common import ZOO_DIR, episode_seconds, reports_bad_input, set_torch_threads
from agents.evaluate import Scenario, evaluate, summarise
from agents.policies import POLICY_FILES, LearnedPolicy, is_policy_dir, load_policy_dir
from agents.policy_format import PICKLE_RISK, destination_problem, save_safe
from agents.targets import TARGETS, Target, cells_met, target_rows
from agents.train import RUN_RECORD_FILES

DEFAULT_SEED = 5000


@dataclass(frozen=True)
class Candidate:
    """One checkpoint (``step_<N>``) or the final model (``final``) of a run, as judged."""

    name: str
    path: Path
    cells_met: int
    cells: int
    worst_ratio: float
    missed: tuple[str, ...] = ()
    """The cells not met, each as ``TASK MASS kg: CHECKS`` (e.g. ``random 2.5 kg: pos``)."""
    slack_cells: int = 0
    """The cells with a slack episode."""


def candidate_dirs(run: Path, trust_pickle: bool = False) -> list[tuple[str, Path]]:
    """(name, directory) of the run's complete checkpoints in step order, then its final model
    (with ``trust_pickle``, also those with only SB3's pickled files).

    Raises ValueError when the run holds neither.
    """
    checkpoints = sorted(
        (p for p in (run / "checkpoints").glob("step_*") if is_policy_dir(p, trust_pickle)),
        key=lambda p: int(p.name.removeprefix("step_")),
    )
    found = [(p.name, p) for p in checkpoints]
    if is_policy_dir(run, trust_pickle):
        # A checkpoint given as the run is named by its step, not as a run's final model.
        found.append((run.name if run.parent.name == "checkpoints" else "final", run))
    if not found:
        raise ValueError(
            f"{run} holds no checkpoint (checkpoints/step_<N>/) and no final model "
            f"({', '.join(POLICY_FILES)}"
            + ("" if trust_pickle else "; or SB3's model.zip and vecnormalize.pkl: --trust-pickle")
            + ")"
        )
    return found


def worst_ratio(rows: list[dict[str, Any]], target: Target) -> float:
    """The largest, over a candidate's cells, of its rmse_pos and chattering ratios to the
    baseline (and its energy ratio where the target bounds energy), each divided by the
    target's bound: at most 1 where every cell is within them."""

    def ratios(r: dict[str, Any]) -> list[float]:
        out = [r["pos_ratio"] / target.pos_ratio, r["chatter_ratio"] / target.chatter_margin]
        if r.get("energy_ratio") is not None:
            out.append(r["energy_ratio"] / target.energy_margin)
        return out

    return max(max(ratios(r)) for r in rows)


def judge(
    named: list[tuple[str, Path, Policy]], summary: list[dict[str, Any]], target: Target
) -> list[Candidate]:
    """Each (name, directory, policy)'s cells met and worst ratio, from an evaluation
    ``summary`` that holds the policies and the target's baseline."""
    rows = target_rows(summary, [p.name for *_, p in named], target)
    judged = []
    for name, path, policy in named:
        mine = [r for r in rows if r["policy"] == policy.name]
        met, cells = cells_met(mine, policy.name)
        missed = tuple(
            f"{r['task']} {r['mass']:g} kg: {', '.join(r['failed'])}" for r in mine if r["failed"]
        )
        slack = sum("slack" in r["failed"] for r in mine)
        judged.append(Candidate(name, path, met, cells, worst_ratio(mine, target), missed, slack))
    return judged


def best(candidates: list[Candidate]) -> Candidate:
    """The candidate meeting the target in the most cells; then the fewest cells with a slack
    episode; then the smallest worst ratio; then the last (the longest trained)."""
    return min(reversed(candidates), key=lambda c: (-c.cells_met, c.slack_cells, c.worst_ratio))


def select(
    run: Path | list[Path],
    target: Target,
    episodes: int,
    seed: int,
    every: int = 1,
    episode_time: float | None = None,
    show_progress: bool = True,
    trust_pickle: bool = False,
    final_only: bool = False,
) -> list[Candidate]:
    """Every ``every``-th checkpoint of ``run`` (and its final model), judged by ``target``
    (``trust_pickle``: see `candidate_dirs` and `agents.policies.load_policy_dir`). A list of
    runs is judged on the same episodes, each candidate named ``RUN/CANDIDATE`` (a policy
    directory without checkpoints just ``RUN``).

    With ``final_only``, each run's final model alone (to compare runs' final models).

    Raises ValueError when a run holds no candidate (with ``final_only``: no final model) or is
    given twice.
    """
    runs = [run] if isinstance(run, Path) else list(run)
    resolved = [r.resolve() for r in runs]
    if len(set(resolved)) < len(resolved):
        raise ValueError(f"a run is given twice: {', '.join(map(str, runs))}")
    named = []
    for r in runs:
        dirs = candidate_dirs(r, trust_pickle)
        if final_only and dirs[-1][1] != r:
            raise ValueError(
                f"{r} has checkpoints but no final model (an unfinished run?); judge its "
                "checkpoints without --final"
            )
        if final_only:
            kept = dirs[-1:]
        else:
            kept = [*dirs[:-1][::every], dirs[-1]] if every > 1 else dirs
        for name, path in kept:
            if len(runs) == 1:
                label, policy_name = name, f"{r.name}/{name}"
            else:
                label = policy_name = str(r) if path == r and len(dirs) == 1 else f"{r}/{name}"
            named.append(
                (label, path, load_policy_dir(path, policy_name, trust_pickle=trust_pickle))
            )
    scenario = Scenario(episode_time=episode_time, condition=target.condition)
    records = evaluate(
        [*(BASELINES[b] for b in target.baselines), *(p for *_, p in named)],
        target.tasks,
        list(target.masses),
        episodes,
        seed,
        scenario,
        show_progress=show_progress,
    )
    return judge(named, summarise(records), target)


def selection_table(candidates: list[Candidate], chosen: Candidate) -> str:
    """The candidates as a markdown table, the chosen one marked."""
    lines = [
        "| candidate | cells met | cells with slack | worst ratio to the bounds | cells missed "
        "| chosen |",
        "|---|---|---|---|---|---|",
    ]
    for c in candidates:
        mark = "yes" if c is chosen else ""
        missed = "; ".join(c.missed)
        lines.append(
            f"| {c.name} | {c.cells_met} of {c.cells} | {c.slack_cells} | {c.worst_ratio:.4f} "
            f"| {missed} | {mark} |"
        )
    return "\n".join(lines) + "\n"


def copy_policy(source: Path, dest: Path, trust_pickle: bool = False) -> None:
    """Write the policy of directory ``source`` into ``dest`` in the safe format, with its
    command.txt, timing.json and numerics.json (those it has)."""
    policy: LearnedPolicy = load_policy_dir(source, trust_pickle=trust_pickle)
    save_safe(dest, policy.policy, policy.normalizer, policy.config)
    for name in RUN_RECORD_FILES:
        if (source / name).is_file():
            shutil.copy2(source / name, dest / name)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.select",
        description="Evaluate a training run's checkpoints and final model on validation "
        "episodes and choose the one that best meets a research target.",
    )
    parser.add_argument(
        "run",
        type=Path,
        nargs="+",
        help="the run's directory (agents.train's --out); several: their candidates are judged "
        "together on the same episodes (a policy directory without checkpoints/ is one candidate)",
    )
    parser.add_argument(
        "--target",
        choices=list(TARGETS),
        default="realistic",
        help="the research target (agents/targets.py): smc is (a), against the seed's SMC on the "
        "rigid plant; realistic is (b), against smc_integral on the realistic plant; taut is the "
        "tension target; hard* are the hard benchmark's, *_validation their validation cells "
        "(docs/hard.md) (default: %(default)s)",
    )
    parser.add_argument(
        "--episodes", type=int, default=300, help="episodes per task and mass (default: 300)"
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=DEFAULT_SEED,
        help="seed of validation episode 0 (episode i: +i); keep clear of the benchmark's "
        "seeds 0-999 (default: %(default)s)",
    )
    parser.add_argument(
        "--every", type=int, default=1, help="judge every N-th checkpoint (default: every one)"
    )
    parser.add_argument(
        "--final",
        action="store_true",
        help="judge each run's final model only, not its checkpoints (to compare the final "
        "models of several runs)",
    )
    parser.add_argument(
        "--episode-time",
        type=episode_seconds,
        default=None,
        help="episode length, s, for a quick smoke run (default: each task's own)",
    )
    parser.add_argument(
        "--copy-to",
        type=Path,
        default=None,
        help="write the chosen policy into this directory in the safe format",
    )
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help="load candidates that have only SB3's model.zip and vecnormalize.pkl. RISK: "
        f"{PICKLE_RISK}; use it only for a run you trained yourself",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.every < 1:
        parser.error("--every must be at least 1")
    if args.copy_to is not None:
        # Checked before the evaluation, and so that no policy is left half replaced.
        problem = destination_problem(args.copy_to)
        if problem:
            parser.error(f"--copy-to: {problem}")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    set_torch_threads(1)
    target = TARGETS[args.target]
    candidates = select(
        args.run,
        target,
        args.episodes,
        args.seed,
        args.every,
        args.episode_time,
        trust_pickle=args.trust_pickle,
        final_only=args.final,
    )
    chosen = best(candidates)
    command = shlex.join(
        ["python", "-m", "agents.select", *(sys.argv[1:] if argv is None else argv)]
    )
    table = selection_table(candidates, chosen)
    text = (
        f"Command: `{command}`. Target {args.target!r} against {target.baseline} "
        f"({', '.join(target.tasks)} at {', '.join(f'{m:g}' for m in target.masses)} kg, condition "
        f"{target.condition}), {args.episodes} episodes per cell from seed {args.seed}.\n\n" + table
    )
    print(table + f"chosen: {chosen.name} ({chosen.path})")
    if chosen.cells_met < chosen.cells:
        # The rule still chooses (the least worst), but a copy is not a policy that meets it.
        note = (
            f"No candidate meets the target in every cell: {chosen.name} meets "
            f"{chosen.cells_met} of {chosen.cells}."
        )
        print(note, file=sys.stderr)
        text += f"\n{note}\n"
    if len(args.run) == 1 and ZOO_DIR.resolve() in args.run[0].resolve().parents:
        # A shipped policy's selection.md records how it was chosen: it stays.
        print(f"{args.run[0]} is in the zoo: its selection.md is left as it is", file=sys.stderr)
    elif len(args.run) == 1:
        (args.run[0] / "selection.md").write_text(text)
    if args.copy_to is not None:
        copy_policy(chosen.path, args.copy_to, args.trust_pickle)
        (args.copy_to / "selection.md").write_text(
            f"Chosen: `{chosen.name}` of `{' '.join(map(str, args.run))}`.\n\n" + text
        )
        print(f"copied {chosen.path} to {args.copy_to}")


if __name__ == "__main__":
    main()
