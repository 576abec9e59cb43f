"""Which measurement delay a policy's observer assumes, against the episode's true one.

`assumed_delays` runs ``--episodes`` episodes of one cell side by side (deterministic actions)
and, for each true measurement delay the episodes drew (``info["measurement_delay"]``), the mean
delay the base controller's observer assumed over the metrics window (``info["observer_delay"]``):
a policy with an observer delay action (``observer_delay_action``) that identified the delay
would assume it. A baseline assumes its own throughout.

    python -m agents.delay_probe --policies smc_eso_sched_hard,NAME=RUN_DIR --task figure8_8s \\
        --mass 4.0 --episodes 100 --seed 2000
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from agents.baselines import Policy
from agents.common import CONDITIONS, TASK_SECONDS, name_list, policy_steps, reports_bad_input
from agents.evaluate import WINDOW_START, Scenario, eval_env_kwargs
from agents.policies import resolve_policies
from cablegym.vector_env import CableRobotVectorEnv

# The hard benchmark, the condition whose preset draws the delay (2-5 ms).
HARD = Scenario(condition="hard")


# An evidence entry is the implied delay less the observer's own, over this (ms).
EVIDENCE_SCALE_MS = 5.0


def evidence_slice(obs_dim: int, action_dim: int, history_length: int) -> slice:
    """Where the delay evidence's two entries lie in an observation: just before the history's
    ``history_length`` entries of 3 + ``action_dim`` (`cablegym.env` Observation Space)."""
    end = obs_dim - history_length * (3 + action_dim)
    return slice(end - 2, end)


def assumed_delays(
    policy: Policy,
    task: str,
    mass: float,
    episodes: int,
    seed: int,
    scenario: Scenario = HARD,
    evidence: bool = False,
) -> dict[float, tuple[float, ...]]:
    """For each true measurement delay (ms) of ``episodes`` episodes (seeds ``seed``, ...): the
    mean delay (ms) the observer assumed after the steps from ``scenario.window_start`` on, the
    number of episodes and, with ``evidence``, the mean delay (ms) each band of the delay
    evidence implies at the episodes' end."""
    kwargs = eval_env_kwargs(policy, task, mass, scenario)
    if evidence:
        kwargs["observe_delay_evidence"] = True
    # Episodes that end are reset on the next step (autoreset), which `running` leaves out.
    env = CableRobotVectorEnv(episodes, **kwargs)
    entries = evidence_slice(
        env.single_observation_space.shape[0],
        env.single_action_space.shape[0],
        int(kwargs.get("history_length", 0)),
    )
    own_ms = 1e3 * float(kwargs.get("observer_delay", 0.0))
    implied = np.zeros((episodes, 2))
    obs, info = env.reset(seed=seed)
    true_ms = np.round(info["measurement_delay"] * 1e3, 6)
    total, count = np.zeros(episodes), np.zeros(episodes)
    for step in policy_steps(env, policy, obs):
        counted = step.running & (step.info["time"] > scenario.window_start)
        total += np.where(counted, step.info["observer_delay"] * 1e3, 0.0)
        count += counted
        if evidence:
            # The final observation of an ending episode is the one it returns with the flags.
            implied[step.ending] = own_ms + EVIDENCE_SCALE_MS * step.obs[step.ending][:, entries]
    env.close()
    mean = total / np.maximum(count, 1)
    out: dict[float, tuple[float, ...]] = {}
    for d in np.unique(true_ms):
        rows = true_ms == d
        out[float(d)] = (float(mean[rows].mean()), int(rows.sum()))
        if evidence:
            out[float(d)] += tuple(float(v) for v in implied[rows].mean(axis=0))
    return out


def markdown_table(rows: dict[str, dict[float, tuple[float, ...]]]) -> str:
    """One row per policy and true delay: the episode count, the mean assumed delay and, where
    measured, the delay each band of the evidence implies."""
    evidence = any(len(v) > 2 for delays in rows.values() for v in delays.values())
    head = "| policy | true delay (ms) | episodes | mean assumed delay (ms) |"
    rule = "|---|---|---|---|"
    if evidence:
        head += " fast band implies (ms) | slow band implies (ms) |"
        rule += "---|---|"
    lines = [head, rule]
    for name, delays in rows.items():
        for d, (assumed, n, *implied) in delays.items():
            line = f"| {name} | {d:g} | {n} | {assumed:.2f} |"
            lines.append(line + "".join(f" {v:.2f} |" for v in implied))
    return "\n".join(lines)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.delay_probe",
        description="The mean delay a policy's observer assumes, per true measurement delay.",
    )
    parser.add_argument(
        "--policies", type=name_list, required=True, help="comma-separated, as agents.evaluate"
    )
    parser.add_argument("--task", default="figure8_8s", choices=sorted(TASK_SECONDS))
    parser.add_argument("--mass", type=float, default=4.0, help="true mass, kg")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=2000)
    parser.add_argument("--condition", default="hard", choices=sorted(CONDITIONS))
    parser.add_argument(
        "--evidence",
        action="store_true",
        help="observe the delay evidence and report the delay each band implies at the end",
    )
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    return args


@reports_bad_input
def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    scenario = Scenario(condition=args.condition, window_start=WINDOW_START)
    rows = {
        policy.name: assumed_delays(
            policy, args.task, args.mass, args.episodes, args.seed, scenario, args.evidence
        )
        for policy in resolve_policies(args.policies)
    }
    print(markdown_table(rows))


if __name__ == "__main__":
    main()
