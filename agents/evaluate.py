"""Evaluate policies on the seed's experiments and the tracking tasks, at fixed true masses.

    python -m agents.evaluate --policies smc,smc_sign,pid,smc_integral,zoo \\
        --tasks step_x,step_phi,circle,random,custom --masses 1.5,2.5,3.5 --episodes 10 \\
        --json results/metrics.json --out results/eval --seed 0

For each (policy, task, mass) N episodes run batched on one `CableRobotVecEnv` (num_envs = N,
sub-env i seeded seed + i, so every policy sees the same random references), each of the task's
natural length (5 s for the steps, 10 s otherwise), and the §10 metrics of each episode are
collected from ``info["episode_metrics"]``. Every policy is evaluated on the same plant: it
brings only the options that define its observation and action (`POLICY_OPTION_KEYS`), never
noise or randomisation. Writes the per-episode JSON, a markdown table of the means
(``table.md``) and the figures (`agents.plots`) into ``--out``. With ``--target smc|realistic``
it also checks every other policy against that research target (`agents.targets`; its baseline
among ``--policies``, its condition, its tasks) and writes the check to ``target.md``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import numbers
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from agents.baselines import BASELINES, Policy
from agents.common import (
    CONDITIONS,
    PATH_TASKS,
    POLICY_OPTION_KEYS,
    TASK_SECONDS,
    episode_seconds,
    make_sb3_env,
    make_trace_env,
    name_list,
    number_list,
    output_dir,
    output_file,
    policy_steps,
    reports_bad_input,
    set_torch_threads,
    task_kwargs,
)
from agents.plots import (
    Trace,
    plot_bars,
    plot_error,
    plot_path,
    plot_phi,
    plot_pose,
    plot_tension,
)
from agents.policies import resolve_policies
from agents.policy_format import PICKLE_RISK
from agents.ray_setup import init_ray
from agents.targets import (
    SPREAD_NOTE,
    TARGETS,
    Target,
    cells_met,
    target_rows,
    target_table,
)
from cablegym.config import OPTION_DEFAULTS

# The steps the benchmark sets for every policy, at the env's defaults.
BENCHMARK_STEPS = ("control_dt", "physics_dt")

TABLE_METRICS = (
    "rmse_pos_mm",
    "rmse_phi_mrad",
    "max_err_pos_mm",
    "min_tension_n",
    "slack_episodes",
    "slack_time_s",
    "chattering",
    "energy_j",
)
NOMINAL_MASS = 2.5
WINDOW_START = 1.0  # s, the env's default metrics_window_start (MODEL.md §10's "after 1 s")


@dataclass(frozen=True)
class Scenario:
    """What an evaluation holds the same for every policy, task and mass.

    ``reference``: the custom task's CSV (default: the shipped rounded square);
    ``episode_time``: episode length, s (default: each task's own); ``condition``: the benchmark
    condition (`agents.common.CONDITIONS`); ``window_start``: start of the tracking metrics'
    window, s; ``stochastic``: learned policies act as in PPO's training, their mean action plus
    their exploration noise (`ExplorationNoise`), instead of the mean action alone.
    """

    reference: Path | None = None
    episode_time: float | None = None
    condition: str = "nominal"
    window_start: float = WINDOW_START
    stochastic: bool = False


class ExplorationNoise:
    """The actions a PPO policy takes in training, for evaluation: its mean action plus a draw
    of its diagonal Gaussian (std ``exp(log_std)``, the same in every state), clipped to the
    action space's [-1, 1] as SB3's rollouts clip them.

    Episode i's draws come from a generator of its own, seeded ``seed + i``, so an episode acts
    the same in any batch (`evaluate`'s ``chunk`` included). A classical baseline has no noise.
    """

    def __init__(self, policy: Policy, episodes: int, seed: int) -> None:
        self.std = exploration_std(policy)
        self.generators = [np.random.default_rng(seed + i) for i in range(episodes)]

    def perturb(self, actions: np.ndarray) -> np.ndarray:
        """``actions`` (episodes x action dim, the mean actions) with one draw each."""
        if self.std is None:
            return actions
        draws = np.stack([g.standard_normal(actions.shape[1]) for g in self.generators])
        return np.clip(actions + self.std * draws, -1.0, 1.0).astype(actions.dtype)


def exploration_std(policy: Policy) -> np.ndarray | None:
    """A learned PPO policy's exploration std per action entry (None for a classical
    baseline); ValueError for a policy whose noise is not a state-independent Gaussian (SAC's
    squashed one, gSDE, TD3's action noise, a recurrent policy)."""
    network = getattr(policy, "policy", None)
    if network is None:
        return None
    log_std = getattr(network, "log_std", None)
    plain = isinstance(log_std, torch.Tensor) and log_std.ndim == 1
    if not plain or getattr(network, "use_sde", False) or getattr(policy, "recurrent", False):
        raise ValueError(
            f"stochastic: {policy.name} is not a PPO policy with a state-independent Gaussian; "
            "evaluate it with its mean action"
        )
    return np.exp(log_std.detach().cpu().numpy().astype(np.float64))


def progress_off(show_progress: bool) -> bool | None:
    """tqdm's ``disable``: off where not asked for, and (None) where stderr is no terminal, so
    that a log file gets no bar redrawn into one line of thousands of characters."""
    return None if show_progress else True


def check_benchmark_steps(policy: Policy) -> None:
    """ValueError where ``policy`` sets a step of `BENCHMARK_STEPS` other than the env's: a
    policy trained at another tick or step would run at the benchmark's unasked."""
    for key in BENCHMARK_STEPS:
        value = policy.env_kwargs.get(key, OPTION_DEFAULTS[key])
        if value != OPTION_DEFAULTS[key]:
            raise ValueError(
                f"{policy.name} sets {key} = {value}; the benchmark runs every policy at "
                f"{key} = {OPTION_DEFAULTS[key]} s (chattering is counted per control tick)"
            )


def eval_env_kwargs(
    policy: Policy, task: str, mass: float, scenario: Scenario = Scenario()
) -> dict[str, Any]:
    """The env options for ``policy`` on ``task`` at true mass ``mass`` (kg) in ``scenario``
    (whose condition wins over the policy's own plant: the benchmark sets the plant for every
    policy)."""
    check_benchmark_steps(policy)
    own = {k: v for k, v in policy.env_kwargs.items() if k in POLICY_OPTION_KEYS}
    return own | task_kwargs(
        task,
        mass,
        reference=scenario.reference,
        episode_time=scenario.episode_time,
        condition=scenario.condition,
        window_start=scenario.window_start,
    )


def run_episodes(
    policy: Policy,
    task: str,
    mass: float,
    episodes: int,
    seed: int,
    scenario: Scenario = Scenario(),
    progress: tqdm | None = None,
) -> list[dict[str, float]]:
    """The §10 metrics of ``episodes`` episodes run side by side (mean actions, or with
    ``scenario.stochastic`` the training's noisy ones), and ``terminated``: 1.0 for an episode
    that ended before its time (it left the workspace or its state stopped being finite), whose
    tracking figures cover only the time it ran, else 0.0."""
    try:
        return _run_episodes(policy, task, mass, episodes, seed, scenario, progress)
    except (ValueError, TypeError) as err:
        # The env's and the action check's errors name the option, not the policy.
        err.add_note(f"running {policy.name} on {task} at {mass:g} kg")
        raise


def _run_episodes(
    policy: Policy,
    task: str,
    mass: float,
    episodes: int,
    seed: int,
    scenario: Scenario,
    progress: tqdm | None,
) -> list[dict[str, float]]:
    kwargs = eval_env_kwargs(policy, task, mass, scenario)
    noise = ExplorationNoise(policy, episodes, seed) if scenario.stochastic else None
    env = make_sb3_env(episodes, **kwargs)
    env.seed(seed)
    obs: Any = env.reset()
    metrics: list[dict[str, float] | None] = [None] * episodes
    # A recurrent policy's state, reset where an episode starts.
    state, starts = None, np.ones(episodes, dtype=bool)
    while any(m is None for m in metrics):
        actions, state = policy.predict(obs, state=state, episode_start=starts, deterministic=True)
        if noise is not None:
            actions = noise.perturb(actions)
        obs, _, dones, infos = env.step(actions)
        starts = dones
        for i in np.flatnonzero(dones):
            if metrics[i] is None:
                ended_early = not infos[i]["TimeLimit.truncated"]
                metrics[i] = infos[i]["episode_metrics"] | {"terminated": float(ended_early)}
        if progress is not None:
            progress.update(1)
    return [m for m in metrics if m is not None]


def record_trace(
    policy: Policy, task: str, mass: float, seed: int, scenario: Scenario = Scenario()
) -> Trace:
    """One episode's pose, reference and tensions, at t = 0 and after every agent step.

    The episode is sub-env 0 of `run_episodes` with the same ``seed``.
    """
    env = make_trace_env(**eval_env_kwargs(policy, task, mass, scenario))
    obs, info = env.reset(seed=seed)
    pose, _, t = env.core.state(0)
    times, poses, tensions = [t], [np.array(pose)], [np.array(info["tension"][0])]
    for step in policy_steps(env, policy, obs):
        pose, _, t = env.core.state(0)
        times.append(t)
        poses.append(np.array(pose))
        tensions.append(np.array(step.info["tension"][0]))
    time = np.array(times)
    return Trace(
        time, np.array(poses), np.asarray(env.core.reference_poses(0, time)), np.array(tensions)
    )


def evaluate(
    policies: Sequence[Policy],
    tasks: Sequence[str],
    masses: Sequence[float],
    episodes: int,
    seed: int,
    scenario: Scenario = Scenario(),
    show_progress: bool = True,
    chunk: int | None = None,
) -> list[dict[str, Any]]:
    """One record per episode: ``policy``, ``task``, ``mass``, ``condition``, ``episode`` and the
    §10 metrics.

    Each cell's episodes run as one batch, or with ``chunk`` in batches of ``chunk`` episodes
    (`episode_chunks`; chunk (a, n) seeded from ``seed + a``, so episode i keeps seed + i).
    Arguments are checked as `check_arguments` says.
    """
    check_arguments(policies, tasks, masses, episodes, seed, chunk)
    chunks = episode_chunks(episodes, chunk or episodes)
    total = (
        len(chunks)
        * len(masses)
        * sum(
            round(
                (TASK_SECONDS[t] if scenario.episode_time is None else scenario.episode_time)
                / p.env_kwargs.get("agent_dt", 0.01)
            )
            for p in policies
            for t in tasks
        )
    )
    records: list[dict[str, Any]] = []
    quiet = progress_off(show_progress)
    with tqdm(total=total, unit="step", desc="evaluate", disable=quiet) as bar:
        for policy in policies:
            for task in tasks:
                for mass in masses:
                    bar.set_postfix_str(f"{policy.name} {task} {mass:g} kg")
                    metrics = [
                        m
                        for a, n in chunks
                        for m in run_episodes(
                            policy, task, mass, n, seed + a, scenario, progress=bar
                        )
                    ]
                    records += cell_records(policy, task, mass, scenario, metrics)
    return records


def check_arguments(
    policies: Sequence[Policy],
    tasks: Sequence[str],
    masses: Sequence[float],
    episodes: int,
    seed: int,
    chunk: int | None,
) -> None:
    """A TypeError or ValueError naming the argument of `evaluate` or `evaluate_ray` that is
    wrong: ``policies``, ``tasks`` and ``masses`` must be non-empty lists (not a string) of
    policies, known task names and real numbers, tasks and masses each given once;
    ``episodes`` an integer >= 1, ``seed`` one >= 0, ``chunk`` None or an integer >= 1; no
    policy may set a step of `BENCHMARK_STEPS` (`check_benchmark_steps`). (An empty list or a
    chunk of -1 returned no records; ``episodes=0`` failed inside ``range``.)"""
    for name, values, kind in (
        ("policies", policies, "policies"),
        ("tasks", tasks, "task names"),
        ("masses", masses, "masses (kg)"),
    ):
        if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
            raise TypeError(f"{name} must be a list of {kind}, got {type(values).__name__}")
        if len(values) == 0:
            raise ValueError(f"{name}: give at least one")
    unknown = [t for t in tasks if t not in TASK_SECONDS]
    if unknown:
        raise ValueError(f"tasks: unknown {unknown[0]!r}; choose from {', '.join(TASK_SECONDS)}")
    for policy in policies:  # before any cell runs
        check_benchmark_steps(policy)
    not_numbers = [m for m in masses if isinstance(m, bool) or not isinstance(m, numbers.Real)]
    if not_numbers:
        raise TypeError(f"masses must be real numbers, got {not_numbers[0]!r}")
    for name, values in (("tasks", list(tasks)), ("masses", [float(m) for m in masses])):
        if len(set(values)) < len(values):
            raise ValueError(f"{name}: each must be given once, got {values}")
    for name, value, low in (("episodes", episodes, 1), ("seed", seed, 0), ("chunk", chunk, 1)):
        if name == "chunk" and value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
        if value < low:
            raise ValueError(f"{name} must be at least {low}, not {value}")


def cell_records(
    policy: Policy, task: str, mass: float, scenario: Scenario, metrics: list[dict[str, float]]
) -> list[dict[str, Any]]:
    """The records of one cell's episodes, numbered in order; ``exploration_noise`` tells
    whether the policy's actions carried its training noise (``--stochastic``, learned policies
    only)."""
    noisy = scenario.stochastic and exploration_std(policy) is not None
    return [
        {
            "policy": policy.name,
            "task": task,
            "mass": float(mass),
            "condition": scenario.condition,
            "exploration_noise": noisy,
            "episode": i,
            **m,
        }
        for i, m in enumerate(metrics)
    ]


def episode_chunks(episodes: int, chunk: int) -> list[tuple[int, int]]:
    """(first episode, count) of each chunk of ``chunk`` episodes (the last may be shorter)."""
    return [(a, min(chunk, episodes - a)) for a in range(0, episodes, chunk)]


def run_chunk(
    policy: Policy, task: str, mass: float, count: int, first_seed: int, scenario: Scenario
) -> list[dict[str, float]]:
    """`run_episodes` on one thread of torch (a Ray task of `evaluate_ray`)."""
    set_torch_threads(1)
    return run_episodes(policy, task, mass, count, first_seed, scenario)


def evaluate_ray(
    policies: Sequence[Policy],
    tasks: Sequence[str],
    masses: Sequence[float],
    episodes: int,
    seed: int,
    scenario: Scenario = Scenario(),
    chunk: int | None = None,
) -> list[dict[str, Any]]:
    """`evaluate`'s records (with the same ``chunk``), each cell's batches run as Ray tasks on
    the cluster that `ray.init` joined, and merged in `evaluate`'s order.

    A batch's episodes are the same whichever process runs it, so the records are those of
    `evaluate` with the same ``chunk``, number for number. The split depends only on
    ``episodes`` and ``chunk``, not on the cluster.
    """
    import ray

    # The function as the package's (importable on the workers), also under python -m.
    from agents.evaluate import run_chunk

    check_arguments(policies, tasks, masses, episodes, seed, chunk)
    remote = ray.remote(num_cpus=1)(run_chunk)
    chunks = episode_chunks(episodes, chunk or episodes)
    cells = [(p, t, float(m)) for p in policies for t in tasks for m in masses]
    refs = {id(p): ray.put(p) for p in policies}
    pending = [
        [remote.remote(refs[id(p)], t, m, n, seed + a, scenario) for a, n in chunks]
        for p, t, m in cells
    ]
    records: list[dict[str, Any]] = []
    for (policy, task, mass), futures in zip(cells, pending, strict=True):
        metrics = [m for part in ray.get(futures) for m in part]
        records += cell_records(policy, task, mass, scenario, metrics)
    return records


# What identifies an episode's record; every other entry is a §10 metric.
RECORD_KEYS = ("policy", "task", "mass", "condition", "exploration_noise", "episode")


def summarise(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Means over episodes per (policy, task, mass), in the records' order (so ``terminated``
    is the share of episodes that ended early), and ``slack_episodes``: the share of slack
    episodes (``slack_events > 0``, MODEL.md §10)."""
    groups: dict[tuple[str, str, float], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["policy"], r["task"], r["mass"]), []).append(r)
    metric_names = [k for k in records[0] if k not in RECORD_KEYS]
    return [
        {
            "policy": p,
            "task": t,
            "mass": m,
            "episodes": len(rs),
            **{k: float(np.mean([r[k] for r in rs])) for k in metric_names},
            "slack_episodes": float(np.mean([r["slack_events"] > 0 for r in rs])),
        }
        for (p, t, m), rs in groups.items()
    ]


def markdown_table(summary: list[dict[str, Any]], metrics: Sequence[str] = TABLE_METRICS) -> str:
    """A markdown table of the means, rows ordered by task, mass, then policy."""
    tasks = list(dict.fromkeys(r["task"] for r in summary))
    rows = sorted(summary, key=lambda r: (tasks.index(r["task"]), r["mass"]))
    lines = [
        "| task | mass (kg) | policy | " + " | ".join(metrics) + " |",
        "|---|---|---|" + "---|" * len(metrics),
    ]
    for r in rows:
        cells = [f"{r[m]:.4g}" for m in metrics]
        lines.append(f"| {r['task']} | {r['mass']:g} | {r['policy']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def trace_mass(masses: Sequence[float]) -> float:
    """The mass the time-series figures use: the nominal one if evaluated, else the first."""
    return NOMINAL_MASS if NOMINAL_MASS in masses else masses[0]


def make_figures(
    policies: Sequence[Policy],
    tasks: Sequence[str],
    masses: Sequence[float],
    seed: int,
    out: Path,
    summary: list[dict[str, Any]],
    scenario: Scenario = Scenario(),
    show_progress: bool = True,
) -> list[Path]:
    """Per task: pose, tensions, error (and path and φ for tracking tasks); the bar chart."""
    out.mkdir(parents=True, exist_ok=True)
    mass = trace_mass(masses)
    paths: list[Path] = []
    for task in tqdm(tasks, desc="figures", disable=progress_off(show_progress)):
        traces = {p.name: record_trace(p, task, mass, seed, scenario) for p in policies}
        paths.append(plot_pose(traces, task, mass, out / f"{task}_pose.png"))
        paths.append(plot_tension(traces, task, mass, out / f"{task}_tension.png"))
        paths.append(
            plot_error(traces, task, mass, scenario.window_start, out / f"{task}_error.png")
        )
        if task in PATH_TASKS:
            paths.append(plot_path(traces, task, mass, out / f"{task}_path.png"))
            paths.append(plot_phi(traces, task, mass, out / f"{task}_phi.png"))
    paths.append(plot_bars(summary, out / "bars.png"))
    return paths


def write_outputs(
    records: list[dict[str, Any]], json_path: Path, out: Path
) -> tuple[list[dict[str, Any]], str]:
    """Write the per-episode JSON and ``out/table.md``; return the summary and the table."""
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(records, indent=1) + "\n")
    summary = summarise(records)
    table = markdown_table(summary)
    noisy = sorted({r["policy"] for r in records if r["exploration_noise"]})
    if noisy:
        table += (
            f"\nActions of {', '.join(noisy)}: the mean plus the training's exploration noise "
            "(--stochastic), not the mean action.\n"
        )
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(table)
    return summary, table


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.evaluate",
        description="Evaluate policies (baselines, zoo, checkpoints) on cablegym tasks at fixed "
        "true masses; write per-episode metrics (JSON), a table and figures.",
    )
    parser.add_argument(
        "--policies",
        type=name_list,
        default=list(BASELINES),
        help=f"comma-separated: a baseline ({', '.join(BASELINES)}), zoo (every "
        "policy in agents/zoo/), zoo:NAME, a policy directory's path, "
        "const:BASE:AX/AY/APHI (a constant residual in m/s², m/s², rad/s² over BASE's "
        "controller), smc_integral:KI (the integral SMC with integral gain KI, 1/s²), "
        "py:MODULE:NAME (a policy of one's own from an importable module; this runs its code: "
        "docs/your_controller.md) or LABEL=ITEM (ITEM's one policy, named LABEL) (default: "
        "every baseline)",
    )
    parser.add_argument(
        "--tasks",
        type=name_list,
        default=["step_x", "step_phi", "circle"],
        help=f"comma-separated, from {', '.join(TASK_SECONDS)} "
        "(default: the seed's three experiments)",
    )
    parser.add_argument(
        "--reference",
        type=Path,
        default=None,
        help="CSV (t,x,y,phi) for the custom task (default: agents/references/rounded_square.csv)",
    )
    parser.add_argument(
        "--masses",
        type=number_list,
        default=[1.5, 2.5, 3.5],
        help="comma-separated true masses, kg",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=10,
        help="episodes per policy, task and mass (default: %(default)s)",
    )
    parser.add_argument(
        "--episode-time",
        type=episode_seconds,
        default=None,
        help="episode length, s, for every task (default: each task's own)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of episode 0 (episode i: +i)")
    parser.add_argument(
        "--out",
        type=output_dir,
        default="results/eval",
        help="directory for table.md and the figures (default: %(default)s)",
    )
    parser.add_argument(
        "--json",
        type=output_file,
        default=None,
        help="per-episode metrics JSON (default: <out>/metrics.json)",
    )
    parser.add_argument(
        "--condition",
        choices=list(CONDITIONS),
        default="nominal",
        help="benchmark condition: nominal (the seed's rigid plant), elastic (elastic cables), "
        'full (elastic cables with every imperfection drawn per episode, randomize="full") or '
        'hard (randomize="hard": larger imperfections, a step wrench, a payload change and '
        "motor limits; docs/hard.md) (default: %(default)s)",
    )
    parser.add_argument(
        "--window-start",
        type=float,
        default=None,
        help=f"start of the tracking metrics' window, s (default: {WINDOW_START:g}, MODEL.md §10; "
        "0 where --episode-time is shorter)",
    )
    parser.add_argument(
        "--stochastic",
        action="store_true",
        help="learned PPO policies act with their exploration noise, as in training (episode i's "
        "draws seeded seed + i), not with their mean action (the figures' traces keep the mean "
        "action)",
    )
    parser.add_argument(
        "--target",
        choices=list(TARGETS),
        default=None,
        help="also check every policy against this research target (agents/targets.py: smc is "
        "(a), realistic is (b), taut the tension target, hard* the hard benchmark's; "
        "docs/hard.md) and write target.md",
    )
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        default=None,
        metavar="ADDR",
        help="run the episodes as Ray tasks: on the cluster at ADDR (HOST:PORT), or on a Ray "
        "started here without ADDR; the JSON is the same as a local run's (needs the scale extra)",
    )
    parser.add_argument(
        "--chunk",
        type=int,
        default=None,
        help="run each cell's episodes in batches of this many (default: one batch per cell); "
        "with --ray, one Ray task per batch. No figure depends on it: episode i keeps seed + i "
        "and a learned policy acts on fixed blocks of rows (agents.policies.INFERENCE_BLOCK)",
    )
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help="let a policy directory given by path load from SB3's model.zip and "
        f"vecnormalize.pkl where it lacks the safe format. RISK: {PICKLE_RISK}; use it only "
        "for a directory you trust (your own training run)",
    )
    args = parser.parse_args(argv)
    if not args.masses:
        parser.error("--masses: give at least one")
    for flag, values in (("--tasks", args.tasks), ("--masses", args.masses)):
        repeated = sorted({str(v) for v in values if values.count(v) > 1})
        if repeated:
            # The cell would hold its episodes twice, counted as twice as many.
            parser.error(f"{flag}: {', '.join(repeated)} given more than once")
    if args.reference is not None and "custom" not in args.tasks:
        parser.error("--reference is the custom task's trajectory: add custom to --tasks")
    if args.seed < 0:
        parser.error(f"--seed must be at least 0, not {args.seed}")
    if args.target is not None:
        # Its bounds also apply at other masses (generalisation between and beyond the
        # target's own), so the masses are not checked against it.
        target = TARGETS[args.target]
        if args.condition != target.condition:
            parser.error(
                f"--target {args.target} is judged under --condition {target.condition}, "
                f"not {args.condition}"
            )
        outside = [t for t in args.tasks if t not in target.tasks]
        if outside:
            parser.error(
                f"--target {args.target} is defined on {', '.join(target.tasks)}; "
                f"not on {', '.join(outside)}"
            )
        note_cells_beside_the_targets(args.target, target, args.tasks, args.masses)
    unknown = sorted(set(args.tasks) - set(TASK_SECONDS))
    if unknown:
        parser.error(f"unknown task(s) {', '.join(unknown)}; choose from {', '.join(TASK_SECONDS)}")
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.chunk is not None and args.chunk < 1:
        parser.error("--chunk must be at least 1")
    lengths = [
        TASK_SECONDS[t] if args.episode_time is None else args.episode_time for t in args.tasks
    ]
    if args.window_start is None:
        args.window_start = WINDOW_START
        # A smoke run's short episodes would end before the default window starts and report
        # zero error: their metrics cover the whole episode instead, and say so.
        if args.window_start >= min(lengths):
            args.window_start = 0.0
            print(
                f"note: episodes of {min(lengths):g} s end before the default metrics window "
                f"starts ({WINDOW_START:g} s); the metrics cover them from 0 s",
                file=sys.stderr,
            )
    elif not 0.0 <= args.window_start < min(lengths):
        parser.error("--window-start must be at least 0 s and shorter than every episode")
    return args


def note_cells_beside_the_targets(
    name: str, target: Target, tasks: list[str], masses: list[float]
) -> None:
    """Say on stderr where the run's cells are not the target's own: its verdict ("met in k of
    n cells") then covers the cells evaluated, not the target as it is reported."""
    left_out = [t for t in target.tasks if t not in tasks]
    left_out += [f"{m:g} kg" for m in target.masses if m not in masses]
    beyond = [f"{m:g} kg" for m in masses if m not in target.masses]
    if left_out or beyond:
        masses_text = ", ".join(f"{m:g}" for m in target.masses)
        print(
            f"note: --target {name}'s cells are {', '.join(target.tasks)} at {masses_text} kg; "
            + (f"this run leaves out {', '.join(left_out)}" if left_out else "")
            + ("; " if left_out and beyond else "")
            + (f"it adds {', '.join(beyond)}" if beyond else "")
            + ": its verdict covers the cells it evaluates",
            file=sys.stderr,
        )


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    set_torch_threads(1)
    policies = resolve_policies(args.policies, trust_pickle=args.trust_pickle)
    if args.stochastic:
        for policy in policies:
            exploration_std(policy)
    target = None if args.target is None else TARGETS[args.target]
    missing = [] if target is None else [b for b in target.baselines if b not in args.policies]
    if target is not None and missing:
        raise SystemExit(
            f"error: --target {args.target} compares with {', '.join(target.baselines)}: "
            f"add {', '.join(missing)} to --policies"
        )
    scenario = Scenario(
        args.reference, args.episode_time, args.condition, args.window_start, args.stochastic
    )
    if args.ray is None:
        records = evaluate(
            policies,
            args.tasks,
            args.masses,
            args.episodes,
            args.seed,
            scenario,
            chunk=args.chunk,
        )
    else:
        if importlib.util.find_spec("ray") is None:
            raise SystemExit('error: --ray needs Ray: pip install -e ".[scale]" (ray[tune])')
        init_ray(None if args.ray == "local" else args.ray, "--ray")
        records = evaluate_ray(
            policies,
            args.tasks,
            args.masses,
            args.episodes,
            args.seed,
            scenario,
            args.chunk,
        )
    summary, table = write_outputs(records, args.json or args.out / "metrics.json", args.out)
    if not args.no_figures:
        make_figures(
            policies,
            args.tasks,
            args.masses,
            args.seed,
            args.out,
            summary,
            scenario,
        )
    print(table)
    early = [r for r in summary if r["terminated"] > 0]
    for r in early:
        print(
            f"{r['policy']} {r['task']} {r['mass']:g} kg: {r['terminated']:.0%} of the episodes "
            "ended early (left the workspace or diverged); their tracking figures cover only "
            "the time they ran"
        )
    written = [str(args.json or args.out / "metrics.json"), str(args.out / "table.md")]
    if target is not None:
        others = [p.name for p in policies if p.name not in target.baselines]
        rows = target_rows(summary, others, target, records)
        tally = "".join(
            "\n{}: met in {} of {} cells".format(name, *cells_met(rows, name)) for name in others
        )
        check = SPREAD_NOTE + target_table(rows, target) + tally + "\n"
        (args.out / "target.md").write_text(check)
        print(f"Target check against {target.baseline}\n\n{check}")
        written.append(str(args.out / "target.md"))
    print(
        f"wrote {', '.join(written)}" + ("" if args.no_figures else f" and figures in {args.out}")
    )


if __name__ == "__main__":
    main()
