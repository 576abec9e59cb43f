"""Choose the observer SMC's bandwidth, boundary layer, assumed delay and steepness on
validation episodes.

    python -m agents.tune_observer [--condition hard] [--bandwidths 20,40,80,160]
        [--boundaries 0.05,0.1,0.2] [--delays-ms 0,3.5] [--steep L/C,...] [--frictions F,...]
        [--tension-mins T,...] [--schedules W1@M0-M1,...] [--dithers A,...]
        [--mass-adaptations T,...] [--episodes 100] [--confirm K [--confirm-episodes 1000]]
        [--out docs/observer_tuning.md]

Each candidate runs as ``smc_eso:W/PHI/D`` (`agents.baselines.ObserverSmc`: the boundary-layer
SMC with layer width PHI m/s (rad/s for φ) and an extended-state observer of bandwidth W rad/s
assuming a measurement delay of D ms), and with ``--steep`` also as ``smc_eso:W/PHI/D/L/C`` for
each pair L/C (in x and φ, sliding-surface slope L 1/s and C times the switching gain and
boundary layer); with ``--frictions`` each steepened candidate runs as ``smc_eso:W/PHI/D/L/C/F``
for each F instead, feeding forward a Coulomb friction of F N·m per drum, and with
``--tension-mins`` as ``smc_eso:W/PHI/D/L/C/F/T`` for each planning floor T N as well. With
``--schedules``, every candidate also runs with each bandwidth schedule W1@M0-M1 (W rad/s up to
an estimated mass of M0 kg, rising to W1 rad/s at M1 kg: ``smc_eso:W-W1@M0-M1/...``).
With ``--dithers``, every candidate also runs identifying the sensors' delay under each dither
amplitude A m/s² (``smc_eso:W/PHI/D~A/...``), and with ``--mass-adaptations`` planning on the
mass its observer estimates, followed with each time constant T s, or T^M down to M kg only
(``smc_eso:W+T/...``, ``smc_eso:W+T^M/...``).
``--condition hard`` (the default) runs the training task's random references and the circle at
1.5, 2.75 and 4.0 kg under the hard preset (the figure-eights the hard benchmark reports on are
not among these cells); ``--condition full`` runs the tension target's cells, the circle and
random references at 1.5, 2.5 and 3.5 kg on the realistic plant.
``--episodes`` per cell from seed 5000 (validation seeds, which no reported evaluation uses).
The rule, as for the integral gain: among the candidates with no slack episode in any cell, the
one with the lowest geometric mean of rmse_pos_mm over the cells; if none has, the one with the
fewest slack episodes, then the lowest mean. With ``--confirm K``, the K best by the rule run
again on ``--confirm-episodes`` per cell (default 1000, from the same seed), and the rule
chooses among them there: 100 episodes per cell cannot tell a slack rate of 0.2 % from none.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from agents.baselines import ObserverSmc
from agents.common import number_list, output_file, print_and_write, reports_bad_input, scores_table
from agents.evaluate import Scenario, evaluate, summarise
from agents.targets import TARGET_TAUT
from agents.tune import geometric_mean

# Per condition, the validation cells: tasks and true masses (kg).
CELLS: dict[str, tuple[tuple[str, ...], tuple[float, ...]]] = {
    "hard": (("random", "circle"), (1.5, 2.75, 4.0)),
    "full": (TARGET_TAUT.tasks, TARGET_TAUT.masses),
}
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


def steepness_list(text: str) -> list[tuple[float, float]]:
    """``"10/2,8/1.6"`` as [(10, 2), (8, 1.6)]: slope L (1/s) and gain multiple C pairs."""
    pairs = []
    for part in text.split(","):
        fields = part.strip().split("/")
        try:
            slope, scale = (float(f) for f in fields)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--steep takes L/C pairs (slope 1/s, gain multiple), got {part!r}"
            ) from None
        pairs.append((slope, scale))
    return pairs


def schedule_list(text: str) -> list[tuple[float, float, float]]:
    """``"240@2-2.5"`` as [(240, 2, 2.5)]: heavy bandwidth (rad/s) and the masses (kg) of a
    bandwidth schedule."""
    schedules = []
    for part in text.split(","):
        bandwidth, _, masses = part.strip().partition("@")
        try:
            light, heavy = (float(m) for m in masses.split("-"))
            schedules.append((float(bandwidth), light, heavy))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--schedules takes W1@M0-M1 (rad/s, kg), got {part!r}"
            ) from None
    return schedules


def adaptation_list(text: str) -> list[tuple[float, float | None]]:
    """``T`` or ``T^M`` items, comma-separated: a mass adaptation's lag (s) and its lightest
    mass (kg; None: the env's default)."""
    adaptations: list[tuple[float, float | None]] = []
    for part in text.split(","):
        lag, caret, lightest = part.partition("^")
        try:
            adaptations.append((float(lag), float(lightest) if caret else None))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--mass-adaptations takes T or T^M (s, kg), got {part!r}"
            ) from None
    return adaptations


def rank(score: dict[str, float]) -> tuple[float, float]:
    """The rule's order: fewer slack episodes first, then the lower geometric-mean error."""
    return score["slack_episodes"], score["rmse_pos_mm"]


def choose(scores: dict[str, dict[str, float]]) -> str:
    """The rule of the module's docstring over ``{name: score}``."""
    return min(scores, key=lambda n: rank(scores[n]))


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


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m agents.tune_observer",
        description="Choose the observer SMC's bandwidth, boundary layer, assumed delay and "
        "steepness on validation episodes.",
    )
    parser.add_argument(
        "--condition",
        choices=sorted(CELLS),
        default="hard",
        help="the hard benchmark's cells or the tension target's on the realistic plant "
        "(default: %(default)s)",
    )
    parser.add_argument("--bandwidths", type=number_list, default=[20.0, 40.0, 80.0, 160.0])
    parser.add_argument("--boundaries", type=number_list, default=[0.05, 0.1, 0.2])
    parser.add_argument("--delays-ms", type=number_list, default=[0.0, 3.5])
    parser.add_argument(
        "--steep",
        type=steepness_list,
        default=[],
        help="comma-separated L/C pairs: also run each candidate steepened in x and φ "
        "(smc_eso:W/PHI/D/L/C)",
    )
    parser.add_argument(
        "--frictions",
        type=number_list,
        default=None,
        help="comma-separated Coulomb frictions (N·m per drum) that each steepened candidate "
        "feeds forward (smc_eso:W/PHI/D/L/C/F; default: none)",
    )
    parser.add_argument(
        "--tension-mins",
        type=number_list,
        default=None,
        help="comma-separated planning floors (N) for each friction candidate "
        "(smc_eso:W/PHI/D/L/C/F/T; needs --frictions)",
    )
    parser.add_argument(
        "--schedules",
        type=schedule_list,
        default=[],
        help="comma-separated bandwidth schedules W1@M0-M1: also run each candidate with its "
        "bandwidth rising to W1 rad/s between estimated masses M0 and M1 kg "
        "(smc_eso:W-W1@M0-M1/...)",
    )
    parser.add_argument(
        "--dithers",
        type=number_list,
        default=[],
        help="comma-separated dither amplitudes A (m/s²): also run each candidate identifying "
        "the sensors' delay under a dither of A (smc_eso:W/PHI/D~A/...)",
    )
    parser.add_argument(
        "--mass-adaptations",
        type=adaptation_list,
        default=[],
        help="comma-separated time constants T (s), or T^M: also run each candidate planning on "
        "the mass its observer estimates, followed with a lag of T, down to M kg "
        "(smc_eso:W+T/..., smc_eso:W+T^M/...)",
    )
    parser.add_argument("--episodes", type=int, default=100, help="episodes per cell")
    parser.add_argument(
        "--confirm",
        type=int,
        default=0,
        help="rerun the K best candidates by the rule on --confirm-episodes per cell and choose "
        "among them on that run (default 0: choose on the first run)",
    )
    parser.add_argument(
        "--confirm-episodes",
        type=int,
        default=1000,
        help="episodes per cell of the --confirm run (default %(default)s)",
    )
    parser.add_argument("--out", type=output_file, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.confirm < 0 or args.confirm_episodes < 1:
        parser.error("--confirm must be at least 0 and --confirm-episodes at least 1")
    if args.tension_mins is not None and args.frictions is None:
        parser.error("--tension-mins needs --frictions")
    for flag, values in (
        ("--bandwidths", args.bandwidths),
        ("--boundaries", args.boundaries),
        ("--delays-ms", args.delays_ms),
        ("--frictions", args.frictions),
        ("--tension-mins", args.tension_mins),
    ):
        if values is not None and not values:
            parser.error(f"{flag}: give at least one")
    steepness: list[tuple[float, ...]] = [(), *args.steep]
    if args.frictions is not None:
        floors: list[tuple[float, ...]] = [()]
        if args.tension_mins is not None:
            floors = [(t,) for t in args.tension_mins]
        steepness = [()] + [
            (*pair, f, *t) for pair in args.steep for f in args.frictions for t in floors
        ]
    candidates = [
        ObserverSmc(
            w,
            phi,
            d,
            *steep,
            schedule=schedule,
            dither=dither,
            mass_adaptation=None if adaptation is None else adaptation[0],
            adapted_mass_min=None if adaptation is None else adaptation[1],
        )
        for phi in args.boundaries
        for w in args.bandwidths
        for d in args.delays_ms
        for steep in steepness
        for schedule in [None, *args.schedules]
        for dither in [None, *args.dithers]
        for adaptation in [None, *args.mass_adaptations]
    ]
    tasks, masses = CELLS[args.condition]
    scores = score_candidates(candidates, args.condition, args.episodes)
    chosen = choose(scores)
    cells = len(tasks) * len(masses)
    text = table(scores, chosen, cells * args.episodes)
    if args.confirm:
        ranked = sorted(scores, key=lambda n: rank(scores[n]))[: args.confirm]
        finalists = [p for p in candidates if p.name in ranked]
        scores = score_candidates(finalists, args.condition, args.confirm_episodes)
        chosen = choose(scores)
        text += (
            f"\nThe {len(finalists)} best, confirmed on {args.confirm_episodes} episodes per cell "
            f"(from seed {SEED}, the first {args.episodes} those above):\n\n"
            + table(scores, chosen, cells * args.confirm_episodes)
        )
    text += f"\nchosen: {chosen}\n"
    print_and_write(text, args.out)


def score_candidates(
    candidates: list[ObserverSmc], condition: str, episodes: int
) -> dict[str, Any]:
    """Every candidate's `score` on ``episodes`` validation episodes per cell."""
    tasks, masses = CELLS[condition]
    records = evaluate(
        candidates, tasks, masses, episodes, SEED, Scenario(condition=condition), False
    )
    summary = summarise(records)
    return {p.name: score(summary, p.name, episodes) for p in candidates}


if __name__ == "__main__":
    main()
