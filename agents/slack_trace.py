"""One slack episode of the realistic plant, under a baseline and under another policy.

`find_slack_episode` runs a baseline's episodes of one cell (random references at one true mass
under ``--condition full``) and returns the first one in which a cable goes slack (MODEL.md §10);
`slack_trace` replays that episode under each policy, with the share of each agent step's
physics steps that had a slack cable; `plot_slack_traces` draws the four tensions against time,
one panel per policy, with the slack steps shaded.

    python -m agents.slack_trace --policies smc_integral,zoo:NAME --mass 2.5 --out FIG.png
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.baselines import Policy
from agents.common import make_trace_env, name_list, output_file, policy_steps, reports_bad_input
from agents.evaluate import Scenario, eval_env_kwargs, run_episodes
from agents.plots import _figure, _save
from agents.policies import resolve_policies

SCENARIO = Scenario(condition="full")


@dataclass
class SlackTrace:
    """One episode at agent-step resolution: ``time`` (T,), ``tension`` (T, 4) N, ``slack``
    (T,) the share of the step's physics steps with a slack cable, and the episode's
    ``slack_events``."""

    time: np.ndarray
    tension: np.ndarray
    slack: np.ndarray
    slack_events: int


def find_slack_episode(
    policy: Policy,
    task: str,
    mass: float,
    seed: int,
    episodes: int,
    scenario: Scenario = SCENARIO,
) -> int | None:
    """The seed of the first of ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...) of
    ``policy`` with a slack event, or None."""
    metrics = run_episodes(policy, task, mass, episodes, seed, scenario)
    events = [m["slack_events"] for m in metrics]
    slack = [i for i, e in enumerate(events) if e]
    return seed + slack[0] if slack else None


def slack_trace(
    policy: Policy, task: str, mass: float, seed: int, scenario: Scenario = SCENARIO
) -> SlackTrace:
    """The episode of seed ``seed`` under ``policy``."""
    env = make_trace_env(**eval_env_kwargs(policy, task, mass, scenario))
    obs, info = env.reset(seed=seed)
    times, tensions, slack = [0.0], [np.array(info["tension"][0])], [0.0]
    events = 0
    for step in policy_steps(env, policy, obs):
        times.append(float(step.info["time"][0]))
        tensions.append(np.array(step.info["tension"][0]))
        slack.append(float(step.info["reward_slack"][0]))
        events += int(step.info["slack_events"][0])
    env.close()
    return SlackTrace(np.array(times), np.array(tensions), np.array(slack), events)


def plot_slack_traces(
    traces: dict[str, SlackTrace], title: str, path: Path, window: tuple[float, float] | None = None
) -> Path:
    """The four tensions against time, one panel per policy; steps with slack shaded."""
    fig, axes = _figure(len(traces), 1, figsize=(9, 2.6 * len(traces)), sharex=True, squeeze=False)
    for ax, (name, tr) in zip(axes[:, 0], traces.items(), strict=True):
        for i in range(4):
            ax.plot(tr.time, tr.tension[:, i], lw=1.0, label=f"τ{i + 1}")
        for t in tr.time[tr.slack > 0]:
            ax.axvspan(t - 0.01, t, color="red", alpha=0.25, lw=0)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel("tension (N)")
        ax.set_title(f"{name}: {tr.slack_events} slack events", fontsize=9)
        ax.grid(alpha=0.3)
        if window is not None:
            ax.set_xlim(*window)
    axes[0, 0].legend(fontsize=8, ncol=4)
    axes[-1, 0].set_xlabel("t (s); red: agent steps with a slack cable")
    fig.suptitle(title)
    return _save(fig, path)


def slack_figure(
    policies: list[Policy],
    task: str,
    mass: float,
    seed: int,
    episodes: int,
    path: Path,
    episode_time: float | None = None,
) -> tuple[Path | None, int | None]:
    """The figure of the first slack episode of ``policies[0]`` (searched among ``episodes``
    from ``seed``; ``episode_time`` s long, default the task's own) under every policy;
    (None, None) when it has none."""
    scenario = Scenario(episode_time=episode_time, condition="full")
    found = find_slack_episode(policies[0], task, mass, seed, episodes, scenario)
    if found is None:
        return None, None
    traces = {p.name: slack_trace(p, task, mass, found, scenario) for p in policies}
    slack_times = traces[policies[0].name].time[traces[policies[0].name].slack > 0]
    window = (max(0.0, slack_times[0] - 0.5), slack_times[0] + 1.0)
    path.parent.mkdir(parents=True, exist_ok=True)
    title = f"{task}, m = {mass:g} kg, realistic plant, episode seed {found}: cable tensions"
    return plot_slack_traces(traces, title, path, window), found


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m agents.slack_trace",
        description="Plot the tensions of the first slack episode of the first policy, "
        "replayed under every policy.",
    )
    parser.add_argument(
        "--policies",
        type=name_list,
        default="smc_integral,smc_integral_floor",
        help="comma-separated policies as agents.evaluate names them; the first one's slack "
        "episode is replayed under each (default: %(default)s)",
    )
    parser.add_argument(
        "--task", default="random", help="the reference task (default: %(default)s)"
    )
    parser.add_argument(
        "--mass", type=float, default=2.5, help="true platform mass, kg (default: %(default)s)"
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of episode 0 of the search (default: 0)"
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=64,
        help="episodes searched for a slack one (default: %(default)s)",
    )
    parser.add_argument(
        "--out",
        type=output_file,
        default="results/slack_episode.png",
        help="the figure (default: %(default)s)",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if not args.mass > 0:
        parser.error("--mass must be positive (kg)")
    policies = resolve_policies(args.policies)
    path, found = slack_figure(policies, args.task, args.mass, args.seed, args.episodes, args.out)
    if path is None:
        print(f"{policies[0].name} has no slack episode among {args.episodes} from {args.seed}")
    else:
        print(f"episode seed {found}: wrote {path}")


if __name__ == "__main__":
    main()
