"""Convert a policy directory in SB3's pickled format to the safe format, and check it.

    python -m agents.export runs/ppo_random_0 agents/zoo/NAME --trust-pickle

Reads SRC's model.zip, vecnormalize.pkl and config.yml (this UNPICKLES them: a crafted file
runs arbitrary code as it loads, so convert only a directory one trusts, such as one's own
training run; hence the required ``--trust-pickle``) and writes OUT's policy.safetensors,
vecnormalize.json and config.yml (`agents.policy_format`), copying command.txt, timing.json,
numerics.json, selection.md and README.md beside them where SRC has them. OUT may be SRC. It
then loads OUT the safe way and compares its actions with those of SB3's model (``model.predict`` on
``VecNormalize.normalize_obs``, run on the same blocks of rows,
`agents.policies.predict_in_blocks`) on the observations of ``--envs`` sub-envs of the policy's
own training env (seeded from ``--seed``) over ``--steps`` agent steps under the policy's
actions, each carrying its own state and given the same episode starts (a recurrent policy's
LSTM state): they must be equal bit for bit, or it exits with an error.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecNormalize

from agents.common import make_sb3_env, reports_bad_input, set_torch_threads
from agents.policies import LearnedPolicy, predict_in_blocks
from agents.policy_format import (
    PICKLE_RISK,
    ObsNormalizer,
    destination_problem,
    load_safe,
    load_sb3,
    save_safe,
)
from agents.train import RUN_RECORD_FILES

# The run's record beside the weights, its selection and its model card.
PROVENANCE_FILES = (*RUN_RECORD_FILES, "selection.md", "README.md")


def compare_rollout(
    model: BaseAlgorithm,
    vecnormalize: VecNormalize,
    policy: LearnedPolicy,
    envs: int,
    steps: int,
    seed: int,
) -> tuple[int, int]:
    """How many of the observations of ``policy``'s own training env (``envs`` sub-envs,
    sub-env i seeded ``seed`` + i, run by ``policy``'s deterministic actions over ``steps``
    steps) get different actions from SB3's ``model`` (on the same blocks of rows), and how many
    there were. Each carries its own state from step to step, and both get the same episode
    starts."""
    env = make_sb3_env(envs, **policy.env_kwargs)
    env.seed(seed)
    obs = env.reset()
    starts = np.ones(envs, dtype=bool)
    theirs: Any = None
    ours: Any = None
    different = 0
    for step in range(steps + 1):
        expected, theirs = predict_in_blocks(
            model.predict, vecnormalize.normalize_obs(obs), theirs, starts, deterministic=True
        )
        actions, ours = policy.predict(obs, ours, starts, deterministic=True)
        different += differing_rows(np.asarray(expected), actions)
        if step < steps:
            obs, _, starts, _ = env.step(actions)
    env.close()
    return different, envs * (steps + 1)


def differing_rows(a: np.ndarray, b: np.ndarray) -> int:
    """How many rows of two action batches differ in any bit (all of them if the shapes or
    dtypes differ)."""
    if a.dtype != b.dtype or a.shape != b.shape:
        return len(a)
    return int(np.count_nonzero(np.any(a.view(np.uint8) != b.view(np.uint8), axis=-1)))


def export(source: Path, dest: Path, envs: int = 64, steps: int = 20, seed: int = 0) -> int:
    """Write ``source``'s pickled policy to ``dest`` in the safe format (see the module's
    docstring); return the number of observations compared. Raises ValueError if the safe
    copy acts differently from SB3's model on any of them."""
    model, vecnormalize, config = load_sb3(source)
    normalizer = ObsNormalizer.from_vecnormalize(vecnormalize)
    save_safe(dest, model.policy, normalizer, config)
    if dest.resolve() != source.resolve():
        for name in PROVENANCE_FILES:
            if (source / name).is_file():
                shutil.copy2(source / name, dest / name)
    policy, safe_normalizer, safe_config = load_safe(dest)
    copy = LearnedPolicy(dest.name, policy, safe_normalizer, safe_config)
    different, compared = compare_rollout(model, vecnormalize, copy, envs, steps, seed)
    if different:
        raise ValueError(
            f"{dest}: the safe copy's actions differ from {source}'s SB3 model's on "
            f"{different} of {compared} observations"
        )
    return compared


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.export",
        description="Convert an SB3 policy directory (model.zip, vecnormalize.pkl, config.yml) "
        "to the safe format (policy.safetensors, vecnormalize.json, config.yml) and check that "
        "the copy acts bit for bit as the original.",
    )
    parser.add_argument("source", type=Path, help="the SB3 policy directory (a run, a checkpoint)")
    parser.add_argument("dest", type=Path, help="the directory to write (may be SOURCE)")
    parser.add_argument(
        "--trust-pickle",
        action="store_true",
        help=f"required: SOURCE is unpickled. RISK: {PICKLE_RISK}; convert only a directory "
        "you trust (your own training run)",
    )
    parser.add_argument(
        "--envs", type=int, default=64, help="sub-envs of the check (default: %(default)s)"
    )
    parser.add_argument(
        "--steps", type=int, default=20, help="agent steps of the check (default: %(default)s)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the check's sub-env 0")
    args = parser.parse_args(argv)
    if not args.trust_pickle:
        parser.error(f"--trust-pickle is required: {PICKLE_RISK}")
    if args.envs < 1 or args.steps < 0:
        parser.error("--envs must be at least 1 and --steps at least 0")
    if args.seed < 0:  # refused here, before DEST is written, not by the env after
        parser.error(f"--seed must be at least 0, not {args.seed}")
    # Converting in place (DEST = SOURCE) adds the safe files beside SB3's; any other
    # directory that holds a policy would be left half replaced.
    if args.dest.resolve() != args.source.resolve():
        problem = destination_problem(args.dest)
        if problem:
            parser.error(f"DEST: {problem}")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    set_torch_threads(1)
    n = export(args.source, args.dest, args.envs, args.steps, args.seed)
    print(f"wrote {args.dest}: actions equal to {args.source}'s bit for bit on {n} observations")


if __name__ == "__main__":
    main()
