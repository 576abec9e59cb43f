"""Choose the tension-aware baselines' values on validation episodes of the realistic plant.

    python -m agents.tune_tension [--floors 5,7.5,10,12.5,15,20] [--gains 20,50,100,200,500]
        [--episodes 100] [--out docs/tension_tuning.md]

Each candidate runs as ``smc_integral_floor:T`` (the integral SMC planning its slackest cable at
T N) or ``smc_integral_tfb:G`` (tension feedback with gain G 1/s on the 5 N floor) on target
(b)'s cells under the realistic plant (``--condition full``: circle and random references at 1.5,
2.5 and 3.5 kg), ``--episodes`` per cell from seed 5000, the validation seeds that
`agents.tune` uses for the integral gain and that `make main` never reports. The rule, per
family: among the candidates with no slack episode in any cell, the one with the least mean
``energy_j`` over the cells; if none has, the one with the fewest slack episodes (then the least
energy).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from agents.baselines import TensionAwareSmc
from agents.common import number_list, output_file, print_and_write, reports_bad_input, scores_table
from agents.evaluate import Scenario, evaluate, summarise

TASKS = ("circle", "random")
MASSES = (1.5, 2.5, 3.5)
SEED = 5000
FAMILIES = {"floor": "smc_integral_floor", "gain": "smc_integral_tfb"}


def score(summary: list[dict[str, Any]], name: str, episodes: int) -> dict[str, float]:
    """A candidate's slack episodes (count over all cells), its worst cell's slack-episode
    share, and its means over the cells of energy_j, rmse_pos_mm and max_tension_n."""
    rows = [r for r in summary if r["policy"] == name]
    return {
        "slack_episodes": float(sum(round(r["slack_episodes"] * episodes) for r in rows)),
        "worst_share": max(r["slack_episodes"] for r in rows),
        "energy_j": float(np.mean([r["energy_j"] for r in rows])),
        "rmse_pos_mm": float(np.mean([r["rmse_pos_mm"] for r in rows])),
        "max_tension_n": max(r["max_tension_n"] for r in rows),
    }


def choose(scores: dict[str, dict[str, float]]) -> str:
    """The rule of the module's docstring over ``{name: score}``."""
    return min(scores, key=lambda n: (scores[n]["slack_episodes"], scores[n]["energy_j"]))


def table(scores: dict[str, dict[str, float]], chosen: set[str], cells: int) -> str:
    columns = [
        (f"slack episodes (of {cells})", "slack_episodes", "g"),
        ("worst cell's share", "worst_share", ".1%"),
        ("energy_j (mean)", "energy_j", ".4g"),
        ("rmse_pos_mm (mean)", "rmse_pos_mm", ".4g"),
        ("max_tension_n (max)", "max_tension_n", ".4g"),
    ]
    return scores_table(scores, columns, chosen)


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m agents.tune_tension",
        description="Choose the planning floor and the tension-feedback gain of the "
        "tension-aware integral SMC on validation episodes of the realistic plant.",
    )
    parser.add_argument(
        "--floors",
        type=number_list,
        default=[5.0, 7.5, 10.0, 12.5, 15.0, 20.0],
        help="comma-separated planning floors T of smc_integral_floor:T, N "
        "(default: 5,7.5,10,12.5,15,20)",
    )
    parser.add_argument(
        "--gains",
        type=number_list,
        default=[20.0, 50.0, 100.0, 200.0, 500.0],
        help="comma-separated tension-feedback gains G of smc_integral_tfb:G, 1/s "
        "(default: 20,50,100,200,500)",
    )
    parser.add_argument(
        "--episodes", type=int, default=100, help="episodes per cell (default: %(default)s)"
    )
    parser.add_argument("--out", type=output_file, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if not (args.floors or args.gains):
        parser.error("--floors and --gains: give at least one candidate (either may be empty)")
    candidates = {
        "floor": [TensionAwareSmc(FAMILIES["floor"], v) for v in args.floors],
        "gain": [TensionAwareSmc(FAMILIES["gain"], v) for v in args.gains],
    }
    everyone = [p for family in candidates.values() for p in family]
    records = evaluate(
        everyone, TASKS, MASSES, args.episodes, SEED, Scenario(condition="full"), False
    )
    summary = summarise(records)
    scores = {p.name: score(summary, p.name, args.episodes) for p in everyone}
    chosen = {
        choose({p.name: scores[p.name] for p in family}) for family in candidates.values() if family
    }
    cells = len(TASKS) * len(MASSES) * args.episodes
    text = table(scores, chosen, cells) + "\nchosen: " + ", ".join(sorted(chosen)) + "\n"
    print_and_write(text, args.out)


if __name__ == "__main__":
    main()
