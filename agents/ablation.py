"""Which part of the realistic plant does what to a controller: an ablation over its imperfections.

    python -m agents.ablation --policies smc,smc_integral,pid --episodes 64 --seed 5 \\
        --out docs/slack_ablation.md
    python -m agents.ablation --preset hard --metric tracking --policies smc_eso_steep_hard \\
        --tasks figure8_8s,figure8_4s --mass 2.75 --episodes 100 --seed 2000 \\
        --out docs/hard_error_budget.md

Every condition runs on elastic cables (``plant="elastic"``), on random references unless
``--tasks`` names others; the conditions are the cables alone, each group of a randomization
preset's options alone (``--preset``: ``full`` or ``hard``), the preset without each group, and
the whole preset. Episode i of every condition and policy is seeded ``seed + i``. ``--metric
slack`` gives, for each policy and condition, the share of slack episodes (MODEL.md §10: any cable
at ``τ ≤ 0`` at a physics step), split by when the slack happened (during the start transient,
``t < --transient`` s, or after it), and the mean slack time per episode; ``--metric tracking``
gives the mean rmse_pos_mm and rmse_phi_mrad (± two standard errors), an error budget: how much of
a controller's error each imperfection causes. ``--delays-ms 2,3.5,5`` adds, for each fixed
measurement delay, the cables with that delay alone and the whole preset with it, once with the
observer's own assumed delay and once with the observer told the true one: how much of the
delay's error is the observer's wrong assumption rather than the delay. ``--without
wrench+payload`` adds the preset without those groups (and, with ``--delays-ms``, with each delay
told to the observer): what is left when several imperfections are taken away at once.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from agents.baselines import BASELINES
from agents.common import (
    TASK_SECONDS,
    episode_seconds,
    name_list,
    number_list,
    output_file,
    reports_bad_input,
    task_options,
)
from cablegym.config import OPTION_SPECS, RANDOMIZE_PRESETS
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
# Each preset's groups: "hard" adds the softer cables' damping to their stiffness and the drum
# motor's limits as a group of their own. A preset's ``plant`` is no group: the ablation runs on
# elastic cables throughout.
PRESET_GROUPS: dict[str, dict[str, tuple[str, ...]]] = {
    "full": GROUPS,
    "hard": GROUPS
    | {
        "stiffness": ("cable_stiffness", "cable_damping"),
        "motor": ("torque_limit", "torque_rate_limit"),
    },
}
METRICS = ("slack", "tracking")
AGENT_DT = 0.01  # s, the env's default agent step, which the ablation keeps
# The largest measurement delay and observer delay, ms (their option declarations' bound).
MAX_DELAY_MS = 1e3 * next(s["bounds"][1] for s in OPTION_SPECS if s["name"] == "measurement_delay")


def _check_groups(preset: str) -> None:
    covered = sorted(k for g in PRESET_GROUPS[preset].values() for k in g)
    options = sorted(k for k in RANDOMIZE_PRESETS[preset] if k != "plant")
    if covered != options:
        raise RuntimeError(f"ablation groups {covered} do not cover the {preset} preset {options}")


def _groups_removed(preset: str, removed: Sequence[str]) -> tuple[str, dict[str, Any]]:
    """The name and the options of ``preset`` without the groups ``removed``."""
    groups = PRESET_GROUPS[preset]
    unknown = [g for g in removed if g not in groups]
    if unknown:
        raise ValueError(
            f"no group {', '.join(unknown)} in the {preset} preset; choose from {', '.join(groups)}"
        )
    values = RANDOMIZE_PRESETS[preset]
    kept = {k: values[k] for g in groups if g not in removed for k in groups[g]}
    return " − ".join([preset, *removed]), kept


def delay_conditions(
    preset: str, delays_ms: Sequence[float], without: Sequence[Sequence[str]] = ()
) -> dict[str, dict[str, Any]]:
    """For each fixed measurement delay d (ms): the elastic cables with that delay alone and the
    whole ``preset`` with it, each once with the policy's own assumed delay and once with an
    observer told d (``observer_delay``): how much of the delay's error is the assumption's. Each
    set of groups in ``without`` adds the preset without them, with the delay d and told it."""
    whole = conditions(preset)[preset]
    reduced = [_groups_removed(preset, groups) for groups in without]
    out: dict[str, dict[str, Any]] = {}
    for d in delays_ms:
        fixed = {"measurement_delay": d / 1e3}
        told = {"observer_delay": d / 1e3}
        out[f"elastic cables + delay {d:g} ms"] = fixed
        out[f"elastic cables + delay {d:g} ms, observer told"] = fixed | told
        out[f"{preset}, delay {d:g} ms"] = whole | fixed
        out[f"{preset}, delay {d:g} ms, observer told"] = whole | fixed | told
        for name, options in reduced:
            out[f"{name}, delay {d:g} ms, observer told"] = options | fixed | told
    return out


def removal_conditions(preset: str, without: Sequence[Sequence[str]]) -> dict[str, dict[str, Any]]:
    """The preset without each set of groups in ``without`` ("hard − wrench − payload")."""
    return dict(_groups_removed(preset, groups) for groups in without)


def conditions(preset: str = "full") -> dict[str, dict[str, Any]]:
    """The ablation's conditions by name: env options on top of elastic cables."""
    _check_groups(preset)
    groups = PRESET_GROUPS[preset]
    values = RANDOMIZE_PRESETS[preset]

    def options(names: Sequence[str]) -> dict[str, Any]:
        return {k: values[k] for g in names for k in groups[g]}

    out: dict[str, dict[str, Any]] = {"elastic cables alone": {}}
    out.update({f"+ {g}": options([g]) for g in groups})
    out.update({f"{preset} − {g}": options([h for h in groups if h != g]) for g in groups})
    out[preset] = options(list(groups))
    return out


def run_condition(
    base_kwargs: dict[str, Any],
    options: dict[str, Any],
    episodes: int,
    seed: int,
    transient: float,
    episode_time: float,
    task: dict[str, Any] | None = None,
) -> dict[str, float]:
    """Slack and tracking statistics of ``episodes`` episodes side by side under ``options``
    (with the env options ``task`` on top, such as a task and a fixed mass; default random
    references)."""
    kwargs = (
        {"plant": "elastic", "episode_time": episode_time, "task": "random"}
        | base_kwargs
        | options
        | ({} if task is None else task)
    )
    env = CableRobotVectorEnv(episodes, autoreset_mode=AutoresetMode.NEXT_STEP, **kwargs)
    env.reset(seed=seed)
    actions = np.zeros((episodes, env.single_action_space.shape[0]), dtype=np.float32)
    early = np.zeros(episodes)
    late = np.zeros(episodes)
    done = np.zeros(episodes, dtype=bool)
    events = np.zeros(episodes, dtype=np.int64)
    final: dict[str, np.ndarray] = {
        k: np.zeros(episodes) for k in ("slack_events", "rmse_pos_mm", "rmse_phi_mrad")
    }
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
            for k, v in final.items():
                v[ended] = np.asarray(m[k])[ended]
        done |= terminated | truncated
    env.close()
    if not np.array_equal(events, final["slack_events"]):
        raise RuntimeError("per-step slack events disagree with the episode metrics")
    out = {
        "slack_episodes": float(np.mean(events > 0)),
        "slack_early": float(np.mean(early > 0)),
        "slack_late": float(np.mean(late > 0)),
        "slack_time_ms": 1e3 * float(np.mean(early + late)),
    }
    for k in ("rmse_pos_mm", "rmse_phi_mrad"):
        v = final[k]
        out[k] = float(np.mean(v))
        out[f"{k}_2se"] = (
            2.0 * float(np.std(v, ddof=1)) / np.sqrt(episodes) if episodes > 1 else 0.0
        )
    return out


def slack_cells(r: dict[str, float]) -> str:
    return (
        f"{r['slack_episodes']:.0%} ({r['slack_early']:.0%} / {r['slack_late']:.0%}) | "
        f"{r['slack_time_ms']:.2f}"
    )


def tracking_cells(r: dict[str, float]) -> str:
    return (
        f"{r['rmse_pos_mm']:.3f} ± {r['rmse_pos_mm_2se']:.3f} | "
        f"{r['rmse_phi_mrad']:.3f} ± {r['rmse_phi_mrad_2se']:.3f}"
    )


def ablation_table(
    policies: Sequence[str],
    episodes: int,
    seed: int,
    transient: float,
    episode_time: float | None = None,
    *,
    preset: str = "full",
    tasks: Sequence[str] = ("random",),
    mass: float | None = None,
    metric: str = "slack",
    delays_ms: Sequence[float] = (),
    without: Sequence[Sequence[str]] = (),
) -> str:
    """The markdown table: one row per task and condition, for each policy its slack-episode
    share (all, start transient, after) and mean slack time per episode (``metric="slack"``), or
    its mean rmse_pos_mm and rmse_phi_mrad (``metric="tracking"``). A ``mass`` (kg) holds the
    true mass in every condition; without it the load group draws it. ``without`` adds the rows
    of `removal_conditions`, ``delays_ms`` those of `delay_conditions`."""
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {', '.join(METRICS)}, got {metric!r}")
    if metric == "slack":
        columns = [
            f"{p}: slack episodes (t < {transient:g} s / after) | {p}: slack time, ms"
            for p in policies
        ]
        cells = slack_cells
    else:
        columns = [f"{p}: rmse_pos_mm | {p}: rmse_phi_mrad" for p in policies]
        cells = tracking_cells
    several = len(tasks) > 1
    header = "| " + ("task | " if several else "") + "condition | " + " | ".join(columns)
    lines = [header + " |", "|---|" + ("---|" if several else "") + "---|---|" * len(policies)]
    rows = (
        conditions(preset)
        | removal_conditions(preset, without)
        | delay_conditions(preset, delays_ms, without)
    )
    for task in tasks:
        seconds = TASK_SECONDS[task] if episode_time is None else episode_time
        for name, options in rows.items():
            row = [
                cells(
                    run_condition(
                        BASELINES[p].env_kwargs,
                        options,
                        episodes,
                        seed,
                        transient,
                        seconds,
                        task_options(task) | ({} if mass is None else {"mass": float(mass)}),
                    )
                )
                for p in policies
            ]
            lines.append(
                "| " + (f"{task} | " if several else "") + f"{name} | " + " | ".join(row) + " |"
            )
    return "\n".join(lines) + "\n"


def page(table: str, argv: Sequence[str], args: argparse.Namespace) -> str:
    """The markdown page ``--out`` writes: a title, the command and what the columns mean."""
    command = " ".join(["python -m agents.ablation", *argv])
    seeds = f"seeds {args.seed}–{args.seed + args.episodes - 1}"
    tasks = ", ".join("random references" if t == "random" else f"`{t}`" for t in args.tasks)
    mass = "" if args.mass is None else f" at a true mass of {args.mass:g} kg"
    conditions = (
        f'zero residual; "+ G" adds one group of the `randomize="{args.preset}"` preset, '
        f'"{args.preset} − G" is the preset without it (the groups: '
        f"`agents.ablation.PRESET_GROUPS[{args.preset!r}]`)."
    )
    if args.without:
        conditions += (
            f' "{args.preset} − G − H" leaves out several groups; with a delay d, the observer is '
            "told d."
        )
    if args.delays_ms:
        conditions += (
            ' "delay d ms" fixes the measurement delay at d; "observer told" also sets the '
            "observer's assumed delay (`observer_delay`) to d instead of the policy's own."
        )
    if args.metric == "slack":
        title = "Slack ablation"
        columns = (
            "Slack episodes: the share of episodes with a slack event (MODEL.md §10), in brackets "
            f"the share with slack in the start transient (t < {args.transient:g} s) and after "
            "it; slack time: the mean per episode."
        )
    else:
        title = "Tracking-error ablation"
        columns = (
            "Each cell is the mean over the episodes ± two standard errors; the tracking metrics "
            "cover t ≥ 1 s (MODEL.md §10)."
        )
    return (
        f"# {title}\n\n"
        f"Written by `{command}`. {tasks[0].upper()}{tasks[1:]} on elastic cables{mass}, "
        f"{args.episodes} episodes "
        f"per cell ({seeds}), {conditions} {columns}\n\n" + table
    )


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.ablation",
        description="Slack or tracking error of the classical controllers on elastic cables, with "
        "each part of a randomization preset alone and left out.",
    )
    parser.add_argument(
        "--policies",
        type=name_list,
        default="smc,smc_integral,pid",
        help="comma-separated baselines (default: %(default)s)",
    )
    parser.add_argument(
        "--preset",
        choices=sorted(PRESET_GROUPS),
        default="full",
        help="the randomization preset whose groups are ablated (default: %(default)s)",
    )
    parser.add_argument(
        "--metric",
        choices=METRICS,
        default="slack",
        help="slack: slack episodes and time; tracking: rmse_pos_mm and rmse_phi_mrad "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--tasks",
        type=name_list,
        default="random",
        help=f"comma-separated, from {', '.join(TASK_SECONDS)} (default: %(default)s)",
    )
    parser.add_argument(
        "--mass",
        type=float,
        default=None,
        help="true mass in every condition, kg (default: the load group draws it)",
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
        "--episode-time",
        type=episode_seconds,
        default=None,
        help="episode length, s (default: each task's own, 10 s for the tracking tasks)",
    )
    parser.add_argument(
        "--delays-ms",
        default="",
        help="comma-separated fixed measurement delays, ms (0-50): for each, rows with the "
        "delay fixed, with the policy's own assumed delay and with an observer told it "
        "(default: none)",
    )
    parser.add_argument(
        "--without",
        default="",
        help="comma-separated sets of groups joined by '+' (wrench+payload): for each, a row of "
        "the preset without them, and with each --delays-ms delay told to the observer "
        "(default: none)",
    )
    parser.add_argument("--out", type=output_file, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    args.without = [
        [g.strip() for g in item.split("+") if g.strip()]
        for item in args.without.split(",")
        if item.strip()
    ]
    try:
        removal_conditions(args.preset, args.without)
    except ValueError as e:
        parser.error(f"--without: {e}")
    unknown = [p for p in args.policies if p not in BASELINES]
    if unknown:
        parser.error(
            f"unknown baseline(s) {', '.join(unknown)}; choose from {', '.join(BASELINES)}"
        )
    try:
        args.delays_ms = number_list(args.delays_ms)
    except argparse.ArgumentTypeError:
        parser.error(f"--delays-ms: expected comma-separated numbers of ms, got {args.delays_ms!r}")
    if not all(0.0 <= d <= MAX_DELAY_MS for d in args.delays_ms):
        parser.error(f"--delays-ms: each delay must lie in [0, {MAX_DELAY_MS:g}] ms")
    blind = [p for p in args.policies if not BASELINES[p].env_kwargs.get("observer_bandwidth")]
    if args.delays_ms and blind:
        parser.error(
            f"--delays-ms needs policies with an observer (smc_eso...): {', '.join(blind)} "
            "have none to tell the delay"
        )
    bad = [t for t in args.tasks if t not in TASK_SECONDS]
    if bad:
        parser.error(
            f"--tasks: unknown task(s) {', '.join(bad)}; choose from {', '.join(TASK_SECONDS)}"
        )
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.mass is not None and not args.mass > 0.0:
        parser.error("--mass must be positive (kg)")
    shortest = min(
        TASK_SECONDS[t] if args.episode_time is None else args.episode_time for t in args.tasks
    )
    if not 0.0 < args.transient < shortest:
        parser.error("--transient must lie between 0 s and the episode length")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    table = ablation_table(
        args.policies,
        args.episodes,
        args.seed,
        args.transient,
        args.episode_time,
        preset=args.preset,
        tasks=args.tasks,
        mass=args.mass,
        metric=args.metric,
        delays_ms=args.delays_ms,
        without=args.without,
    )
    print(table)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        given = sys.argv[1:] if argv is None else argv
        args.out.write_text(page(table, given, args))


if __name__ == "__main__":
    main()
