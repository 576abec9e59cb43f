"""Choose the observer SMC's bandwidth, boundary layer and assumed delay on validation episodes
of the hard benchmark.

    python -m agents.tune_observer [--bandwidths 20,40,80,160] [--boundaries 0.05,0.1,0.2]
        [--delays-ms 0,3.5] [--episodes 100] [--out docs/observer_tuning.md]

Each candidate runs as ``smc_eso:W/PHI/D`` (`agents.baselines.ObserverSmc`: the boundary-layer
SMC with layer width PHI m/s (rad/s for φ) and an extended-state observer of bandwidth W rad/s
assuming a measurement delay of D ms) under ``--condition hard`` on the training task's random
references and on the circle at 1.5, 2.75 and 4.0 kg, ``--episodes`` per cell from seed 5000
(validation seeds, which no reported evaluation uses; the figure-eights the hard benchmark
reports on are not among these cells). The rule, as for the integral gain: among the candidates
with no slack episode in any cell, the one with the lowest geometric mean of rmse_pos_mm over
the cells; if none has, the one with the fewest slack episodes, then the lowest mean.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from agents.baselines import ObserverSmc
from agents.common import number_list, print_and_write, scores_table
from agents.evaluate import Scenario, evaluate, summarise
from agents.tune import geometric_mean

TASKS = ("random", "circle")
MASSES = (1.5, 2.75, 4.0)
SEED = 5000


def score(summary: list[dict[str, Any]], name: str, episodes: int) -> dict[str, float]:
    """A candidate's slack episodes (count over the cells), and over the cells the geometric
    mean of rmse_pos_mm and the means of rmse_phi_mrad, chattering and energy_j."""
    rows = [r for r in summary if r["policy"] == name]
    return {
        "slack_episodes": float(sum(round(r["slack_episodes"] * episodes) for r in rows)),
        "rmse_pos_mm": geometric_mean([r["rmse_pos_mm"] for r in rows]),
        "worst_rmse_pos_mm": max(r["rmse_pos_mm"] for r in rows),
        "rmse_phi_mrad": float(np.mean([r["rmse_phi_mrad"] for r in rows])),
        "chattering": float(np.mean([r["chattering"] for r in rows])),
        "energy_j": float(np.mean([r["energy_j"] for r in rows])),
    }


def choose(scores: dict[str, dict[str, float]]) -> str:
    """The rule of the module's docstring over ``{name: score}``."""
    return min(scores, key=lambda n: (scores[n]["slack_episodes"], scores[n]["rmse_pos_mm"]))


def table(scores: dict[str, dict[str, float]], chosen: str, cells: int) -> str:
    columns = [
        (f"slack episodes (of {cells})", "slack_episodes", "g"),
        ("rmse_pos_mm (geometric mean)", "rmse_pos_mm", ".3g"),
        ("worst cell", "worst_rmse_pos_mm", ".3g"),
        ("rmse_phi_mrad (mean)", "rmse_phi_mrad", ".3g"),
        ("chattering (mean)", "chattering", ".3g"),
        ("energy_j (mean)", "energy_j", ".4g"),
    ]
    return scores_table(scores, columns, {chosen})


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m agents.tune_observer",
        description="Choose the observer SMC's bandwidth, boundary layer and assumed delay on "
        "validation episodes of the hard benchmark.",
    )
    parser.add_argument("--bandwidths", type=number_list, default=[20.0, 40.0, 80.0, 160.0])
    parser.add_argument("--boundaries", type=number_list, default=[0.05, 0.1, 0.2])
    parser.add_argument("--delays-ms", type=number_list, default=[0.0, 3.5])
    parser.add_argument("--episodes", type=int, default=100, help="episodes per cell")
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    candidates = [
        ObserverSmc(w, phi, d)
        for phi in args.boundaries
        for w in args.bandwidths
        for d in args.delays_ms
    ]
    records = evaluate(
        candidates, TASKS, MASSES, args.episodes, SEED, Scenario(condition="hard"), False
    )
    summary = summarise(records)
    scores = {p.name: score(summary, p.name, args.episodes) for p in candidates}
    chosen = choose(scores)
    cells = len(TASKS) * len(MASSES) * args.episodes
    text = table(scores, chosen, cells) + f"\nchosen: {chosen}\n"
    print_and_write(text, args.out)


if __name__ == "__main__":
    main()
