"""What acting on fixed blocks of rows costs: µs per `LearnedPolicy.predict` call, in blocks
(`agents.policies.predict_in_blocks`) against one call of SB3's ``predict`` on the whole batch.

    python -m agents.bench_inference [--policies zoo:ppo_hard_id,zoo:rppo_hard_id] \\
        [--rows 1,100,1000] [--blocks 64,256,1024] [--seconds 0.5] [--out FILE]

Each policy is a learned policy as `agents.evaluate`'s ``--policies`` names one (``zoo:NAME``,
a policy directory, ``LABEL=ITEM``); its network runs on one torch thread (as `agents.evaluate`
runs it) on random normalised observations with fresh states, each figure the mean over
repeated calls for ``--seconds``. Prints a markdown table, with each block
size's time over one call's in the same run; ``--out FILE`` also writes it, with the command.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from agents.common import (
    name_list,
    output_file,
    positive_int_list,
    reports_bad_input,
    set_torch_threads,
)
from agents.policies import INFERENCE_BLOCK, LearnedPolicy, predict_in_blocks, resolve_policies


def seconds_per_call(call: Callable[[], Any], seconds: float) -> float:
    """Mean wall seconds of ``call()`` over repeated calls for at least ``seconds`` (after one
    call to warm up)."""
    call()
    calls, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds or calls == 0:
        call()
        calls += 1
    return elapsed / calls


def timings(
    policy: LearnedPolicy, rows: int, blocks: list[int], seconds: float
) -> tuple[float, list[float]]:
    """Seconds per call of SB3's ``predict`` on ``rows`` observations at once, and in each of
    ``blocks``."""
    size = policy.policy.observation_space.shape[0]
    obs = np.random.default_rng(0).normal(size=(rows, size)).astype(np.float32)
    starts = np.ones(rows, dtype=bool)
    predict = policy.policy.predict
    whole = seconds_per_call(lambda: predict(obs, None, starts, True), seconds)
    in_blocks = [
        seconds_per_call(
            lambda b=b: predict_in_blocks(predict, obs, None, starts, True, b), seconds
        )
        for b in blocks
    ]
    return whole, in_blocks


def table(policies: list[LearnedPolicy], rows: list[int], blocks: list[int], seconds: float) -> str:
    header = ["policy", "rows", "one call (µs)"] + [
        f"blocks of {b} (µs){' (default)' if b == INFERENCE_BLOCK else ''}" for b in blocks
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for policy in policies:
        for n in rows:
            whole, in_blocks = timings(policy, n, blocks, seconds)
            cells = [f"{t * 1e6:,.0f} ({t / whole:.2f}×)" for t in in_blocks]
            row = [policy.name, str(n), f"{whole * 1e6:,.0f}", *cells]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.bench_inference", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--policies",
        type=name_list,
        default="zoo:ppo_hard_id,zoo:rppo_hard_id",
        help="learned policies, comma-separated, as agents.evaluate names them "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--rows",
        type=positive_int_list,
        default=[1, 100, 1000],
        help="batch sizes (default: 1,100,1000)",
    )
    parser.add_argument(
        "--blocks",
        type=positive_int_list,
        default=[64, INFERENCE_BLOCK, 1024],
        help=f"block sizes (default: 64,{INFERENCE_BLOCK},1024)",
    )
    parser.add_argument(
        "--seconds", type=float, default=0.5, help="time per figure, s (default: %(default)s)"
    )
    parser.add_argument(
        "--out", type=output_file, help="also write the table, with the command, here"
    )
    args = parser.parse_args(argv)
    if not args.seconds > 0:
        parser.error(f"--seconds must be > 0, got {args.seconds}")
    try:
        args.policies = resolve_policies(args.policies)
    except (ValueError, FileNotFoundError) as err:
        parser.error(f"--policies: {err}")
    classical = [p.name for p in args.policies if not isinstance(p, LearnedPolicy)]
    if classical:
        parser.error(f"--policies: {', '.join(classical)} has no network to time")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    set_torch_threads(1)
    text = table(args.policies, args.rows, args.blocks, args.seconds)
    print(text, end="")
    if args.out is not None:
        given = sys.argv[1:] if argv is None else argv
        command = shlex.join(["python", "-m", "agents.bench_inference", *given])
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(f"Command: `{command}`\n\n{text}")


if __name__ == "__main__":
    main()
