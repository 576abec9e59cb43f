"""Tune the integral SMC's gain Λ_I (``integral_gain``) on validation episodes.

    python -m agents.tune [--gains 3,6.25,10,16,25,32,40,50,64,100] [--out results/tune]

Every gain runs, as the baseline ``smc_integral:KI``, on two sets of cells: the seed's
experiments and random references on the rigid plant at 1.0–4.0 kg (``--rigid-episodes`` per
cell from seed 100; the range the realistic plant's ±0.5 kg payload change reaches from 1.5 and
3.5 kg), and target (b)'s cells on the realistic plant (circle and random at 1.5, 2.5 and
3.5 kg, ``--full-episodes`` per cell from seed 5000). Neither set is one that `make main`
reports. The rule: among the gains whose mean rmse_pos_mm stays under ``--bound`` mm in every
cell (5 mm, the bound the tests hold the boundary-layer SMC to at ±1 kg), the one with the
lowest geometric mean of rmse_pos_mm over all cells (each cell counts once, whatever its scale).

Prints the gains' table and the choice and writes them to ``OUT/tuning.md`` (the per-episode
metrics to ``OUT/metrics.json``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from typing import Any

from agents.baselines import IntegralSmc
from agents.common import output_dir, reports_bad_input
from agents.evaluate import Scenario, evaluate, summarise

RIGID_TASKS = ("step_x", "step_phi", "circle", "random")
RIGID_MASSES = (1.0, 1.5, 2.5, 3.5, 4.0)
RIGID_SEED = 100
FULL_TASKS = ("circle", "random")
FULL_MASSES = (1.5, 2.5, 3.5)
FULL_SEED = 5000
DEFAULT_GAINS = (3.0, 6.25, 10.0, 16.0, 25.0, 32.0, 40.0, 50.0, 64.0, 100.0)


def geometric_mean(values: list[float]) -> float:
    """exp(mean(log v)); a zero error counts as 1e-12 mm."""
    return math.exp(sum(math.log(max(v, 1e-12)) for v in values) / len(values))


@dataclass(frozen=True)
class GainScore:
    """One gain's cell means of rmse_pos_mm (mm) per set of cells, and of chattering on the
    realistic cells (N·m per tick; shown, not ruled on)."""

    gain: float
    rigid: list[float]
    full: list[float]
    full_chattering: list[float]

    @property
    def worst(self) -> float:
        """The largest cell mean of rmse_pos_mm over both sets, mm."""
        return max(self.rigid + self.full)

    @property
    def geometric_mean(self) -> float:
        """The geometric mean of the cell means of rmse_pos_mm over both sets, mm."""
        return geometric_mean(self.rigid + self.full)


def cell_means(summary: list[dict[str, Any]], policy: str, metric: str) -> list[float]:
    """``policy``'s mean ``metric`` per (task, mass) cell of a `summarise` ``summary``."""
    return [row[metric] for row in summary if row["policy"] == policy]


def score(
    rigid: list[dict[str, Any]], full: list[dict[str, Any]], policies: list[IntegralSmc]
) -> list[GainScore]:
    """Each gain's cell means, from the `evaluate` records of the rigid and realistic sets."""
    rigid_summary, full_summary = summarise(rigid), summarise(full)
    return [
        GainScore(
            p.gain,
            cell_means(rigid_summary, p.name, "rmse_pos_mm"),
            cell_means(full_summary, p.name, "rmse_pos_mm"),
            cell_means(full_summary, p.name, "chattering"),
        )
        for p in policies
    ]


def choose(scores: list[GainScore], bound: float) -> GainScore | None:
    """The rule: the lowest geometric mean among gains whose every cell is under ``bound``."""
    valid = [s for s in scores if s.worst < bound]
    return min(valid, key=lambda s: s.geometric_mean) if valid else None


def tuning_table(scores: list[GainScore], chosen: GainScore | None) -> str:
    """Markdown: per gain, the worst and geometric-mean rmse_pos_mm of each set and of both,
    and the realistic cells' geometric-mean chattering."""
    lines = [
        "| Λ_I (1/s²) | rigid: worst rmse_pos_mm | rigid: geometric mean | realistic: worst "
        "| realistic: geometric mean | all cells: geometric mean "
        "| realistic: chattering, geometric mean | |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in scores:
        lines.append(
            f"| {s.gain:g} | {max(s.rigid):.4g} | {geometric_mean(s.rigid):.4g} "
            f"| {max(s.full):.4g} | {geometric_mean(s.full):.4g} | {s.geometric_mean:.4g} "
            f"| {geometric_mean(s.full_chattering):.4g} | {'chosen' if s is chosen else ''} |"
        )
    return "\n".join(lines) + "\n"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.tune",
        description="Choose the integral SMC's integral gain on validation episodes.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--gains",
        type=lambda text: [float(v) for v in text.split(",") if v],
        default=list(DEFAULT_GAINS),
        help="comma-separated integral gains Λ_I, 1/s²",
    )
    parser.add_argument("--rigid-episodes", type=int, default=3, help="episodes per rigid cell")
    parser.add_argument(
        "--full-episodes", type=int, default=300, help="episodes per realistic-plant cell"
    )
    parser.add_argument("--bound", type=float, default=5.0, help="largest cell rmse_pos_mm, mm")
    parser.add_argument("--out", type=output_dir, default="results/tune", help="output directory")
    parser.add_argument("--no-progress-bar", action="store_true", help="hide the progress bars")
    args = parser.parse_args(argv)
    if not args.gains:
        parser.error("--gains: give at least one gain")
    if len(set(args.gains)) != len(args.gains):
        parser.error("--gains: each gain once")
    for name in ("rigid_episodes", "full_episodes"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    if not args.bound > 0:
        parser.error("--bound must be positive")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    try:
        policies = [IntegralSmc(g) for g in args.gains]
    except ValueError as error:
        sys.exit(f"error: --gains: {error}")
    show = not args.no_progress_bar
    rigid = evaluate(
        policies, RIGID_TASKS, RIGID_MASSES, args.rigid_episodes, RIGID_SEED, show_progress=show
    )
    full = evaluate(
        policies,
        FULL_TASKS,
        FULL_MASSES,
        args.full_episodes,
        FULL_SEED,
        Scenario(condition="full"),
        show_progress=show,
    )
    scores = score(rigid, full, policies)
    chosen = choose(scores, args.bound)
    verdict = (
        f"chosen: Λ_I = {chosen.gain:g} 1/s²"
        if chosen
        else f"no gain keeps every cell under {args.bound:g} mm"
    )
    text = tuning_table(scores, chosen) + "\n" + verdict + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "tuning.md").write_text(text)
    (args.out / "metrics.json").write_text(json.dumps(rigid + full, indent=1))
    print(text, end="")
    print(f"wrote {args.out / 'tuning.md'}, {args.out / 'metrics.json'}")


if __name__ == "__main__":
    main()
