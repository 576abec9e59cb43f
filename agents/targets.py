"""The project's research targets (issue #4's (a) and (b)) and their check.

A `Target` names a baseline and the bounds a learned policy must keep against it in every cell
(task × mass) of its benchmark; `target_rows` judges evaluated policies against it on the means
of `agents.evaluate.summarise`, with each ratio's paired standard error where the per-episode
records are given, and `target_table` prints the check. `agents.main`, `agents.select` and
`agents.evaluate --target` use them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from agents.common import REFERENCE_TASKS, TRACKING_TASKS

MASSES = (1.5, 2.5, 3.5)  # kg, the true masses of every part of the report
# The hard benchmark's cells: the figure-eights at both ends and the middle of its mass range
# (policies for it train on 1.5-3.5 kg, so 4.0 kg is a mass they never saw).
HARD_TASKS = tuple(REFERENCE_TASKS)
HARD_MASSES = (1.5, 2.75, 4.0)


@dataclass(frozen=True)
class Target:
    """A research target: against ``baseline``, rmse_pos_mm at most ``pos_ratio`` times the
    baseline's (strictly less where ``strict``), chattering at most ``chatter_margin`` times its,
    rmse_phi_mrad no worse (where ``phi``) and no slack episode (MODEL.md §10), on each of
    ``tasks`` at each of ``masses`` (kg; `MASSES` unless given) under the benchmark
    ``condition``
    (`agents.common.CONDITIONS`)."""

    baseline: str
    pos_ratio: float
    chatter_margin: float
    phi: bool
    tasks: tuple[str, ...]
    condition: str
    strict: bool = False
    # energy_j at most ``energy_margin`` times ``energy_baseline``'s (not checked where None),
    # and the peak tension at most ``tension_max`` N (not checked where None).
    energy_baseline: str | None = None
    energy_margin: float = float("inf")
    tension_max: float | None = None
    # The true masses of its cells, kg.
    masses: tuple[float, ...] = MASSES

    @property
    def baselines(self) -> tuple[str, ...]:
        """The policies the check compares with."""
        extra = () if self.energy_baseline in (None, self.baseline) else (self.energy_baseline,)
        return (self.baseline, *extra)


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
# The tension target: half the error of the tension-aware classical baseline that keeps every
# cable taut on validation (agents.tune_tension), no slack episode, at most 10 % more energy
# than the plain integral SMC, the peak tension within τ_max.
TARGET_TAUT = Target(
    "smc_integral_floor",
    pos_ratio=0.5,
    chatter_margin=1.0,
    phi=True,
    tasks=("circle", "random"),
    condition="full",
    energy_baseline="smc_integral",
    energy_margin=1.10,
    tension_max=60.0,
)
# The classical controllers checked against the tension target beside the learned policies: the
# observer SMCs, which keep every cable taut without a raised floor (docs/tension.md).
TAUT_CHECKED_BASELINES = ("smc_eso", "smc_eso_steep")
# The hard benchmark's target: half the error of the steepened observer SMC with friction
# feed-forward, its bandwidth scheduled on the estimated mass, identifying the sensors' delay
# under a dither, the strongest classical baseline there (agents.tune_observer on its validation
# cells), on the figure-eights, which neither training nor the observer's tuning uses; φ and
# chattering no worse, no slack episode.
TARGET_HARD = Target(
    "smc_eso_id_hard",
    pos_ratio=0.5,
    chatter_margin=1.0,
    phi=True,
    tasks=HARD_TASKS,
    condition="hard",
    masses=HARD_MASSES,
)
# Its validation twin, on which checkpoints are chosen (agents.select): the same bounds on the
# training task's random references and the circle, at masses inside the training range.
TARGET_HARD_VALIDATION = replace(TARGET_HARD, tasks=("circle", "random"), masses=MASSES)
# The same with random references up to 0.5 Hz beside them (agents.common's TASK_VARIANTS): the
# default random references and the circle stay below the fast figure-eight's speeds, so a
# residual that loses at those speeds can still win ``hard_validation``.
TARGET_HARD_VALIDATION_FAST = replace(
    TARGET_HARD_VALIDATION, tasks=(*TARGET_HARD_VALIDATION.tasks, "random_fast")
)
# The same target and twin on the observer SMCs that assume a fixed delay: scheduled
# (smc_eso_sched_hard), of a fixed bandwidth assuming 3 ms (smc_eso_hard), 3.5 ms with and
# without the friction feed-forward, and unsteepened (smc_eso), which the residuals over those
# controllers were selected and reported against (docs/hard.md).
TARGET_HARD_SCHED = replace(TARGET_HARD, baseline="smc_eso_sched_hard")
TARGET_HARD_SCHED_VALIDATION = replace(TARGET_HARD_VALIDATION, baseline="smc_eso_sched_hard")
TARGET_HARD_FIXED = replace(TARGET_HARD, baseline="smc_eso_hard")
TARGET_HARD_FIXED_VALIDATION = replace(TARGET_HARD_VALIDATION, baseline="smc_eso_hard")
TARGET_HARD_FC = replace(TARGET_HARD, baseline="smc_eso_fc_hard")
TARGET_HARD_FC_VALIDATION = replace(TARGET_HARD_VALIDATION, baseline="smc_eso_fc_hard")
TARGET_HARD_STEEP = replace(TARGET_HARD, baseline="smc_eso_steep_hard")
TARGET_HARD_STEEP_VALIDATION = replace(TARGET_HARD_VALIDATION, baseline="smc_eso_steep_hard")
TARGET_HARD_ESO = replace(TARGET_HARD, baseline="smc_eso")
TARGET_HARD_ESO_VALIDATION = replace(TARGET_HARD_VALIDATION, baseline="smc_eso")
# The CLIs' --target names.
TARGETS = {
    "smc": TARGET_SMC,
    "realistic": TARGET_REALISTIC,
    "taut": TARGET_TAUT,
    "hard": TARGET_HARD,
    "hard_validation": TARGET_HARD_VALIDATION,
    "hard_validation_fast": TARGET_HARD_VALIDATION_FAST,
    "hard_sched": TARGET_HARD_SCHED,
    "hard_sched_validation": TARGET_HARD_SCHED_VALIDATION,
    "hard_fixed": TARGET_HARD_FIXED,
    "hard_fixed_validation": TARGET_HARD_FIXED_VALIDATION,
    "hard_fc": TARGET_HARD_FC,
    "hard_fc_validation": TARGET_HARD_FC_VALIDATION,
    "hard_steep": TARGET_HARD_STEEP,
    "hard_steep_validation": TARGET_HARD_STEEP_VALIDATION,
    "hard_eso": TARGET_HARD_ESO,
    "hard_eso_validation": TARGET_HARD_ESO_VALIDATION,
}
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
    energy_base = {
        (r["task"], r["mass"]): r for r in summary if r["policy"] == target.energy_baseline
    }
    episodes: dict[tuple[str, str, float], dict[int, dict[str, Any]]] = {}
    for rec in records or []:
        episodes.setdefault((rec["policy"], rec["task"], rec["mass"]), {})[rec["episode"]] = rec

    def spread(r: dict[str, Any], metric: str, baseline: str = target.baseline) -> float | None:
        mine = episodes.get((r["policy"], r["task"], r["mass"]), {})
        theirs = episodes.get((baseline, r["task"], r["mass"]), {})
        return paired_spread(mine, theirs, metric)

    def energy_spread(r: dict[str, Any], metric: str) -> float | None:
        return spread(r, metric, target.energy_baseline or target.baseline)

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
            "slack": r["slack_episodes"] == 0,
            # An episode that ended early (left the workspace) has tracking figures of its
            # shorter run only; records written before `terminated` existed count as complete.
            "ended early": r.get("terminated", 0.0) == 0,
        }
        energy = None
        if target.energy_baseline is not None:
            e = energy_base.get((r["task"], r["mass"]))
            energy = None if e is None else r["energy_j"] / max(e["energy_j"], 1e-12)
            checks["energy"] = energy is not None and energy <= target.energy_margin
        if target.tension_max is not None:
            checks["peak tension"] = r["max_tension_n"] <= target.tension_max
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
                "slack_episodes": r["slack_episodes"],
                "energy_ratio": energy,
                "energy_spread": None if energy is None else energy_spread(r, "energy_j"),
                "failed": [k for k, ok in checks.items() if not ok],
            }
        )
    return rows


def cells_met(rows: list[dict[str, Any]], policy: str) -> tuple[int, int]:
    """How many of ``policy``'s cells in `target_rows`' ``rows`` meet the target, of how many."""
    mine = [r for r in rows if r["policy"] == policy]
    return sum(not r["failed"] for r in mine), len(mine)


def with_spread(ratio: float, spread: float | None, bound: float | None = None) -> str:
    """A ratio to 4 significant digits (more where 4 would print it as the ``bound`` it is not:
    1.00004 beside a bound of 1 prints as 1.00004, not 1), and ``± spread`` where there is one
    (``± 0`` below 5e-5: episodes that repeat each other, such as the circle's on the
    noise-free plant, differ only by rounding)."""
    digits = 4
    while bound is not None and ratio != bound and float(f"{ratio:.{digits}g}") == bound:
        digits += 1
    text = f"{ratio:.{digits}g}"
    if spread is None:
        return text
    return f"{text} ± " + ("0" if spread < 5e-5 else f"{spread:.2g}")


def target_table(rows: list[dict[str, Any]], target: Target = TARGET_SMC) -> str:
    """The check of ``target`` as a markdown table (ratios ± two paired standard errors where
    the rows have them)."""
    less = "<" if target.strict else "≤"
    phi = "rmse_phi_mrad" + (
        f" (≤ {target.baseline}'s)" if target.phi else f" ({target.baseline}'s)"
    )
    energy = target.energy_baseline is not None
    energy_head = (
        f"| energy_j / {target.energy_baseline} (≤ {target.energy_margin:g}) " if energy else ""
    )
    lines = [
        f"| policy | task | mass (kg) | rmse_pos / {target.baseline} ({less} {target.pos_ratio:g}) "
        f"| {phi} | chattering / {target.baseline} (≤ {target.chatter_margin:g}) "
        + energy_head
        + "| slack episodes | target |",
        "|---|---|---|---|---|---|---|" + ("---|" if energy else "") + "---|",
    ]
    for r in rows:
        verdict = "met" if not r["failed"] else "missed: " + ", ".join(r["failed"])
        energy_cell = ""
        if energy:
            ratio = r.get("energy_ratio")
            energy_cell = (
                "n/a | "
                if ratio is None
                else f"{with_spread(ratio, r.get('energy_spread'), target.energy_margin)} | "
            )
        lines.append(
            f"| {r['policy']} | {r['task']} | {r['mass']:g} | "
            f"{with_spread(r['pos_ratio'], r.get('pos_spread'), target.pos_ratio)} | "
            f"{r['phi']:.3g} ({r['phi_base']:.3g}) | "
            f"{with_spread(r['chatter_ratio'], r.get('chatter_spread'), target.chatter_margin)} | "
            + energy_cell
            + f"{r['slack_episodes']:.1%} | {verdict} |"
        )
    return "\n".join(lines) + "\n"
