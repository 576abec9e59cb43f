"""Train a config over seeds (and a grid of overrides) as Ray Tune trials, and pick the best.

    python -m agents.sweep --config agents/configs/ppo_realistic_basecmd_lin.yml --seeds 0-15 \\
        [--grid hyperparameters.learning_rate=lin_3e-4,lin_1e-4 ...] [--address ADDR] \\
        [--out runs/sweep] [--total-timesteps N] [--checkpoint-every N] [--target realistic] \\
        [--episodes 100] [--val-seed 5000] [--episode-time S] [--cpus-per-trial 1]

Each trial is one `agents.train` run of the config with a seed and one combination of the grid
(``KEY=V1,V2``: KEY a dotted path into the config, each value read as YAML). A trial trains to
each checkpoint in turn (``agents.train --stop-after``, then ``--resume``), judges the
checkpoint by ``--target`` on validation episodes as `agents.select` does (`checkpoint_score`)
and reports it to Tune with the checkpoint. ASHA (``ray.tune.schedulers.ASHAScheduler``) stops
trials whose score trails at the same step. A trial restarted by Tune continues from its last
reported checkpoint, and a sweep whose driver died continues with the same command
(``Tuner.restore`` of ``OUT/sweep``). Among every reported checkpoint of every trial,
`agents.select.best` chooses the winner, which is written to ``OUT/best/`` in the safe format;
``OUT/results.md`` holds the trials' table.

Needs the ``scale`` extra (``pip install -e ".[scale]"``). ``--address`` joins a running Ray
cluster (``ray start --head`` on one machine, ``ray start --address HEAD:PORT`` on the others);
without it, Ray starts on this machine. ``--out`` must be a path that every node can write
(Tune's storage path).
"""

from __future__ import annotations

import argparse
import copy
import shlex
import shutil
import sys
from pathlib import Path
from typing import Any

import yaml

from agents.baselines import BASELINES
from agents.common import (
    episode_seconds,
    load_yaml,
    output_dir,
    parse_seeds,
    reports_bad_input,
    set_torch_threads,
)
from agents.evaluate import Scenario, evaluate, summarise
from agents.policies import load_policy_dir
from agents.policy_format import PICKLE_RISK
from agents.ray_setup import init_ray
from agents.select import DEFAULT_SEED, Candidate, best, copy_policy, judge
from agents.targets import MASSES, TARGETS
from agents.train import latest_checkpoint, resolve_config
from agents.train_config import check_train_config

EXPERIMENT = "sweep"
FINAL = "final"


def parse_grid(text: str) -> tuple[str, list[Any]]:
    """``KEY=V1,V2`` as (KEY, [V1, V2]), each value read as YAML."""
    key, sep, values = text.partition("=")
    if not sep or not key.strip() or not values.strip():
        raise argparse.ArgumentTypeError(f"--grid: expected KEY=V1,V2,..., got {text!r}")
    return key.strip(), [yaml.safe_load(v) for v in values.split(",")]


def apply_overrides(config: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``config`` with each dotted KEY of ``overrides`` set (its parents must be mappings)."""
    config = copy.deepcopy(config)
    for key, value in overrides.items():
        *parents, leaf = key.split(".")
        node = config
        for name in parents:
            node = node.setdefault(name, {})
            if not isinstance(node, dict):
                raise ValueError(f"--grid {key}: {name} is not a mapping in the config")
        node[leaf] = value
    return config


def candidate_score(c: Candidate) -> float:
    """One number that orders candidates as `agents.select.best` does (higher is better):
    cells met, then fewer cells with slack, then the smaller worst ratio."""
    ratio = c.worst_ratio / (1.0 + c.worst_ratio)  # in [0, 1), increasing
    return c.cells_met - (c.slack_cells + ratio) / (c.cells + 1)


def checkpoint_score(
    path: Path, name: str, target_name: str, episodes: int, seed: int, episode_time: float | None
) -> Candidate:
    """The checkpoint (policy directory) ``path`` judged by the target, as `agents.select`
    judges a candidate: the target's baselines and the policy on its tasks at `MASSES`."""
    target = TARGETS[target_name]
    policy = load_policy_dir(path, name)
    scenario = Scenario(episode_time=episode_time, condition=target.condition)
    records = evaluate(
        [*(BASELINES[b] for b in target.baselines), policy],
        target.tasks,
        list(MASSES),
        episodes,
        seed,
        scenario,
        show_progress=False,
    )
    return judge([(name, path, policy)], summarise(records), target)[0]


def run_trial(config: dict[str, Any], sweep: dict[str, Any]) -> None:
    """Tune's function trainable: train ``config`` checkpoint by checkpoint, reporting each."""
    from ray import tune

    from agents import train

    set_torch_threads(int(config.get("torch_threads", 1)))
    run = Path(tune.get_context().get_trial_dir()) / "run"
    restored = tune.get_checkpoint()
    done = 0
    if restored is not None:
        # Rebuild the run from the last reported checkpoint (it may have been on another node).
        shutil.rmtree(run, ignore_errors=True)
        with restored.as_directory() as ckpt:
            meta = load_yaml(Path(ckpt) / "sweep.yml")
            if meta["name"] == FINAL:
                return
            shutil.copytree(ckpt, run / "checkpoints" / meta["name"])
            shutil.copy2(Path(ckpt) / "config.yml", run / "config.yml")
        done = int(meta["step"])
    else:
        # A retried trial that failed before its first report starts its run again.
        shutil.rmtree(run, ignore_errors=True)
        run.mkdir(parents=True, exist_ok=True)
        config_path = run.parent / "trial_config.yml"
        with config_path.open("w") as f:
            yaml.safe_dump(config, f, sort_keys=False)
    total, every = int(config["total_timesteps"]), int(config["checkpoint_every"])
    while True:
        milestone = (done // every + 1) * every
        last = milestone >= total
        if done == 0 and restored is None:
            argv = ["--algo", config["algo"], "--config", str(config_path)]
            argv += ["--seed", str(config["seed"]), "--out", str(run)]
            # A config's init_from unpickles that run: only where the sweep was told to trust it.
            argv += ["--trust-pickle"] if sweep["trust_pickle"] else []
        else:
            # The trial's own run, which this loop wrote: its pickles are trusted.
            argv = ["--resume", str(run), "--trust-pickle"]
        argv += ["--no-progress-bar"] + ([] if last else ["--stop-after", str(milestone)])
        train.main(argv)
        if last:
            name, path, step = FINAL, run / FINAL, total
            path.mkdir(exist_ok=True)
            for file in run.iterdir():
                if file.is_file():
                    shutil.copy2(file, path / file.name)
        else:
            path = latest_checkpoint(run)
            name, step = path.name, int(path.name.removeprefix("step_"))
        judged = checkpoint_score(
            path,
            name,
            sweep["target"],
            sweep["episodes"],
            sweep["val_seed"],
            sweep["episode_time"],
        )
        with (path / "sweep.yml").open("w") as f:
            yaml.safe_dump({"name": name, "step": step}, f)
        tune.report(
            {
                "score": candidate_score(judged),
                "step": step,
                "candidate": name,
                "cells_met": judged.cells_met,
                "cells": judged.cells,
                "slack_cells": judged.slack_cells,
                "worst_ratio": judged.worst_ratio,
                "missed": "; ".join(judged.missed),
            },
            checkpoint=tune.Checkpoint.from_directory(str(path)),
        )
        if last:
            return
        done = step


def trial(space: dict[str, Any], base: dict[str, Any], sweep: dict[str, Any]) -> None:
    """One trial: ``base`` with the trial's overrides and seed (``space``), by `run_trial`."""
    config = apply_overrides(base, space["overrides"])
    config["seed"] = int(space["seed"])
    run_trial(config, sweep)


def param_space(seeds: list[int], grid: list[tuple[str, list[Any]]]) -> dict[str, Any]:
    """Tune's param_space: the seeds and the grid, each a grid search."""
    from ray import tune

    return {
        "seed": tune.grid_search(seeds),
        "overrides": {key: tune.grid_search(values) for key, values in grid},
    }


def results_table(rows: list[dict[str, Any]], chosen: Candidate | None) -> str:
    """The trials as a markdown table: each trial's last report and its best checkpoint."""
    keys = sorted({k for r in rows for k in r["overrides"]})
    head = ["trial", "seed", *keys, "steps", "status", "best checkpoint", "cells met"]
    head += ["cells with slack", "worst ratio", "chosen"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        c: Candidate | None = r["best"]
        mark = "yes" if chosen is not None and c is chosen else ""
        cells = [r["trial"], str(r["seed"]), *(str(r["overrides"].get(k, "")) for k in keys)]
        cells += [str(r["steps"]), r["status"]]
        if c is None:
            cells += ["", "", "", "", ""]
        else:
            cells += [
                c.name.split("/", 1)[1],
                f"{c.cells_met} of {c.cells}",
                str(c.slack_cells),
                f"{c.worst_ratio:.4f}",
                mark,
            ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def by_step(item: tuple[int, Candidate]) -> int:
    return item[0]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.sweep",
        description="Run agents.train over seeds and a grid as Ray Tune trials (ASHA on the "
        "validation score of each checkpoint); choose the best checkpoint by agents.select's rule.",
    )
    parser.add_argument("--config", type=Path, required=True, help="agents.train YAML config")
    parser.add_argument(
        "--seeds", type=parse_seeds, default=[0], help="seeds, e.g. 0-15 (default: 0)"
    )
    parser.add_argument(
        "--grid",
        type=parse_grid,
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="also search these values of the config's dotted KEY (repeatable)",
    )
    parser.add_argument(
        "--address", default=None, help="Ray cluster address HOST:PORT (default: start Ray here)"
    )
    parser.add_argument(
        "--out",
        type=output_dir,
        default="runs/sweep",
        help="directory of the sweep (Tune's storage; results.md, best/) (default: %(default)s)",
    )
    parser.add_argument(
        "--total-timesteps", type=int, default=None, help="override the config's total_timesteps"
    )
    parser.add_argument(
        "--checkpoint-every",
        type=int,
        default=None,
        help="override the config's checkpoint_every (the steps between reports)",
    )
    parser.add_argument(
        "--target",
        choices=list(TARGETS),
        default="realistic",
        help="research target that judges checkpoints (default: %(default)s)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=100,
        help="validation episodes per cell (default: %(default)s)",
    )
    parser.add_argument(
        "--val-seed",
        type=int,
        default=DEFAULT_SEED,
        help="seed of validation episode 0 (default: %(default)s, as agents.select)",
    )
    parser.add_argument(
        "--episode-time",
        type=episode_seconds,
        default=None,
        help="validation episode length, s, for a quick smoke run (default: each task's own)",
    )
    parser.add_argument(
        "--cpus-per-trial", type=float, default=1.0, help="Ray CPUs per trial (default: 1)"
    )
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help=f"let a config's init_from unpickle that run's files. RISK: {PICKLE_RISK}; use it "
        "only for a run you trained yourself",
    )
    args = parser.parse_args(argv)
    for name in ("total_timesteps", "checkpoint_every", "episodes"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1, not {value}")
    if not args.cpus_per_trial > 0:
        parser.error(f"--cpus-per-trial must be positive, not {args.cpus_per_trial}")
    if not args.config.is_file():
        parser.error(f"--config: no such file {args.config}")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    try:
        from ray import tune
        from ray.tune.schedulers import ASHAScheduler
    except ImportError:
        raise SystemExit(
            'error: agents.sweep needs Ray: pip install -e ".[scale]" (ray[tune])'
        ) from None
    raw = load_yaml(args.config)
    algo = str(raw.get("algo", "")).lower()
    if not algo:
        raise SystemExit(f"error: --config {args.config} names no algo")
    base = resolve_config(raw, algo, 0, None, args.total_timesteps)
    if args.checkpoint_every is not None:
        base["checkpoint_every"] = args.checkpoint_every
    if not base.get("checkpoint_every"):
        raise SystemExit("error: the sweep reports at checkpoints: set --checkpoint-every")
    # Each grid value must make a config train accepts (a misspelt KEY, a value out of range),
    # checked here rather than in the first trial that draws it.
    for key, values in args.grid:
        for value in values:
            check_train_config(apply_overrides(base, {key: value}), algo)
    sweep = {
        "target": args.target,
        "episodes": args.episodes,
        "val_seed": args.val_seed,
        "episode_time": args.episode_time,
        "trust_pickle": args.trust_pickle,
    }

    # The trainable as the package's function (importable on the workers), also under -m.
    from agents.sweep import trial

    init_ray(args.address)
    out = args.out.resolve()
    experiment = out / EXPERIMENT
    resources = tune.with_resources(
        tune.with_parameters(trial, base=base, sweep=sweep), {"cpu": args.cpus_per_trial}
    )
    if tune.Tuner.can_restore(str(experiment)):
        print(f"continuing the sweep in {experiment}")
        tuner = tune.Tuner.restore(
            str(experiment), trainable=resources, resume_unfinished=True, resume_errored=True
        )
    else:
        scheduler = ASHAScheduler(
            time_attr="step",
            max_t=int(base["total_timesteps"]),
            grace_period=int(base["checkpoint_every"]),
            reduction_factor=2,
        )
        tuner = tune.Tuner(
            resources,
            param_space=param_space(args.seeds, args.grid),
            tune_config=tune.TuneConfig(metric="score", mode="max", scheduler=scheduler),
            run_config=tune.RunConfig(
                name=EXPERIMENT,
                storage_path=str(out),
                checkpoint_config=tune.CheckpointConfig(num_to_keep=None),
                failure_config=tune.FailureConfig(max_failures=1),
                verbose=1,
            ),
        )
    grid = tuner.fit()
    rows, candidates = [], []
    for result in sorted(grid, key=lambda r: Path(r.path).name):
        space = result.config
        name = Path(result.path).name
        trial_best = None
        for checkpoint, metrics in result.best_checkpoints or []:
            c = Candidate(
                f"{name}/{metrics['candidate']}",
                Path(checkpoint.path),
                int(metrics["cells_met"]),
                int(metrics["cells"]),
                float(metrics["worst_ratio"]),
                tuple(m for m in str(metrics["missed"]).split("; ") if m),
                int(metrics["slack_cells"]),
            )
            candidates.append((int(metrics["step"]), c))
        mine = [c for _, c in sorted(candidates, key=by_step) if c.name.startswith(f"{name}/")]
        if mine:
            trial_best = best(mine)
        last = result.metrics or {}
        rows.append(
            {
                "trial": name,
                "seed": space["seed"],
                "overrides": space.get("overrides", {}),
                "steps": last.get("step", 0),
                "status": "error"
                if result.error
                else ("done" if last.get("candidate") == FINAL else "stopped by ASHA"),
                "best": trial_best,
            }
        )
    chosen = best([c for _, c in sorted(candidates, key=by_step)]) if candidates else None
    if chosen is not None:
        # The winner is the chosen trial's own best; mark that object in the table.
        for r in rows:
            if r["best"] is not None and r["best"].name == chosen.name:
                r["best"] = chosen
    command = shlex.join(
        ["python", "-m", "agents.sweep", *(sys.argv[1:] if argv is None else argv)]
    )
    table = results_table(rows, chosen)
    text = (
        f"Command: `{command}`. Checkpoints judged by target {args.target!r} on {args.episodes} "
        f"validation episodes per cell from seed {args.val_seed}.\n\n{table}"
    )
    (out / "results.md").write_text(text)
    print(table)
    if chosen is None:
        raise SystemExit("error: no trial reported a checkpoint")
    copy_policy(chosen.path, out / "best")
    (out / "best" / "selection.md").write_text(f"Chosen: `{chosen.name}`.\n\n{text}")
    print(f"chosen: {chosen.name}; written to {out / 'best'}")


if __name__ == "__main__":
    main()
