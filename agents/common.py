"""What the agents' programs share: tasks, environment construction, YAML and torch settings."""

from __future__ import annotations

import argparse
import functools
import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from gymnasium.vector import AutoresetMode

from cablegym.config import OPTION_SPECS
from cablegym.sb3 import CableRobotVecEnv
from cablegym.vector_env import CableRobotVectorEnv

if TYPE_CHECKING:
    from agents.baselines import Policy

AGENTS_DIR = Path(__file__).resolve().parent
ZOO_DIR = AGENTS_DIR / "zoo"
CONFIG_DIR = AGENTS_DIR / "configs"
DEFAULT_REFERENCE = AGENTS_DIR / "references" / "rounded_square.csv"
# Named shipped references, run as the env's custom task (the hard benchmark's figure-eights,
# agents/references/figure_eight.py).
REFERENCE_TASKS: dict[str, Path] = {
    "figure8_8s": AGENTS_DIR / "references" / "figure_eight_8s.csv",
    "figure8_4s": AGENTS_DIR / "references" / "figure_eight_4s.csv",
}

# Named variants of an env task, each its env options: the random task on sinusoids up to
# 0.5 Hz (the default draws up to 0.3 Hz), the frequency of the fast figure-eight's y term, so
# that validation cells (agents.targets' TARGET_HARD_VALIDATION_FAST) reach the hard
# benchmark's speeds without its trajectories.
TASK_VARIANTS: dict[str, dict[str, Any]] = {
    "random_fast": {"task": "random", "random_max_frequency": 0.5},
}

# Each task's natural episode length, s: the seed's 5 s steps, 10 s for the tracking tasks.
TASK_SECONDS: dict[str, float] = {
    "step_x": 5.0,
    "step_phi": 5.0,
    "circle": 10.0,
    "random": 10.0,
    "custom": 10.0,
    **dict.fromkeys(REFERENCE_TASKS, 10.0),
    **dict.fromkeys(TASK_VARIANTS, 10.0),
}
SEED_EXPERIMENTS = ("step_x", "step_phi", "circle")
TRACKING_TASKS = ("circle", "random", "custom")
# The tasks whose path is drawn in the evaluation's figures.
PATH_TASKS = (*TRACKING_TASKS, *REFERENCE_TASKS, *TASK_VARIANTS)

# The env options that define what a policy's observation and action mean (or, for the base
# controller, the policy itself): a policy carries these into evaluation. Everything else (task,
# mass, plant, noise, randomisation, reward, and the 1 kHz control tick and 0.5 ms physics step
# that chattering and the plant's accuracy are measured at) is set by the evaluation, the same
# for every policy.
POLICY_OPTION_KEYS = (
    "base",
    "integral_gain",
    "action",
    "agent_dt",
    "residual_scale",
    "residual_rate",
    "action_filter_time",
    "residual_torque_scale",
    "torque_scale",
    "integral_time",
    "observe_base_command",
    "observe_delay_evidence",
    "history_length",
    "tension_min",
    "pretension",
    "tension_feedback_gain",
    "tension_feedback_time",
    "boundary_layer",
    "switching_gain",
    "sliding_slope",
    "observer_bandwidth",
    "observer_delay",
    "observer_delay_action",
    "observer_delay_dither",
    "observer_delay_confidence",
    "observer_bandwidth_heavy",
    "observer_schedule_masses",
    "observer_mass_adaptation",
    "observer_adapted_mass_min",
    "observer_ignores_residual",
    "friction_compensation",
)


def make_sb3_env(num_envs: int, **env_kwargs: Any) -> CableRobotVecEnv:
    """A `CableRobotVecEnv` with ``env_kwargs``, one Rust thread per core, and info dicts only at
    episode ends (training and evaluation read nothing else)."""
    return CableRobotVecEnv(num_envs, step_info=False, **env_kwargs)


def make_trace_env(**env_kwargs: Any) -> CableRobotVectorEnv:
    """A one-robot `CableRobotVectorEnv` that stops at the episode's end (for time series)."""
    return CableRobotVectorEnv(
        1, autoreset_mode=AutoresetMode.DISABLED, num_threads=1, **env_kwargs
    )


@dataclass(frozen=True)
class PolicyStep:
    """One step of `policy_steps`: what the env returned, and which sub-envs it counts."""

    obs: np.ndarray
    info: dict[str, Any]
    # The sub-envs still in their first episode before this step, and those it ends.
    running: np.ndarray
    ending: np.ndarray


def policy_steps(env: CableRobotVectorEnv, policy: Policy, obs: np.ndarray) -> Iterator[PolicyStep]:
    """Step ``env``, just reset to ``obs``, under ``policy``'s mean actions (a recurrent policy's
    state carried, reset at the first step) until every sub-env's first episode has ended. An
    episode that ends early is reset on the next step by the env's autoreset (or the env stops:
    `make_trace_env`), which the steps' ``running`` leaves out."""
    n = env.num_envs
    state: Any = None
    starts = np.ones(n, dtype=bool)
    running = np.ones(n, dtype=bool)
    while running.any():
        actions, state = policy.predict(obs, state=state, episode_start=starts, deterministic=True)
        obs, _, terminated, truncated, info = env.step(actions)
        starts = np.zeros(n, dtype=bool)
        done = terminated | truncated
        yield PolicyStep(obs, info, running.copy(), running & done)
        running &= ~done


# Benchmark conditions: the seed's rigid plant, elastic cables, and elastic cables with every
# imperfection drawn per episode (`randomize="full"`; the true mass stays the evaluated one).
CONDITIONS: dict[str, dict[str, Any]] = {
    "nominal": {"plant": "rigid"},
    "elastic": {"plant": "elastic"},
    "full": {"plant": "elastic", "randomize": "full"},
    "hard": {"plant": "elastic", "randomize": "hard"},
}


def task_options(task: str, reference: Path | None = None) -> dict[str, Any]:
    """The env options that select ``task``: a task of `REFERENCE_TASKS` is the custom task on its
    own CSV, one of `TASK_VARIANTS` its options, and the custom task reads ``reference``
    (default: the shipped rounded square)."""
    if task not in TASK_SECONDS:
        raise ValueError(f"unknown task {task!r}; choose from {', '.join(TASK_SECONDS)}")
    if task == "custom":
        return {
            "task": task,
            "reference": str(DEFAULT_REFERENCE if reference is None else reference),
        }
    if task in REFERENCE_TASKS:
        return {"task": "custom", "reference": str(REFERENCE_TASKS[task])}
    if task in TASK_VARIANTS:
        return dict(TASK_VARIANTS[task])
    return {"task": task}


def task_kwargs(
    task: str,
    mass: float,
    *,
    reference: Path | None = None,
    episode_time: float | None = None,
    condition: str = "nominal",
    window_start: float = 1.0,
) -> dict[str, Any]:
    """Env options for evaluating ``task`` at a fixed true ``mass`` (kg) under ``condition``.

    ``episode_time`` defaults to the task's natural length; ``reference`` (a CSV) is used by the
    custom task only and defaults to the shipped rounded square; a task of `REFERENCE_TASKS` is
    the custom task on its own CSV; the tracking metrics cover t >= ``window_start`` (s).
    """
    options = task_options(task, reference)
    if condition not in CONDITIONS:
        raise ValueError(f"unknown condition {condition!r}; choose from {', '.join(CONDITIONS)}")
    return {
        **options,
        # Explicit, so that a randomization preset cannot redraw the mass.
        "mass": float(mass),
        "episode_time": TASK_SECONDS[task] if episode_time is None else float(episode_time),
        "metrics_window_start": float(window_start),
        **CONDITIONS[condition],
    }


# The largest seed of a training run: SB3 seeds NumPy's global generator, which takes seeds
# below 2**32 (`agents.train_config.check_seed`, `parse_seeds`).
MAX_SEED = 2**32 - 1


def parse_seeds(text: str) -> list[int]:
    """``"0-15"``, ``"3"`` or ``"0,2,5-7"`` as a list of seeds."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part[1:]:
                lo, hi = part.split("-", 1)
                if int(hi) < int(lo):
                    raise ValueError
                seeds += range(int(lo), int(hi) + 1)
            else:
                seeds.append(int(part))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--seeds: expected seeds such as 0-15 or 0,2,5-7, got {text!r}"
            ) from None
    # A training run's seed range: checked here, not by each trial.
    outside = [s for s in seeds if not 0 <= s <= MAX_SEED]
    if outside:
        raise argparse.ArgumentTypeError(f"--seeds: {outside[0]} is not in [0, 2**32 - 1]")
    return list(dict.fromkeys(seeds))


def reports_bad_input(
    main: Callable[[Sequence[str] | None], None],
) -> Callable[[Sequence[str] | None], None]:
    """A program's ``main`` that reports bad input in one line, ``error: ...`` (exit status 1),
    instead of a traceback: a ValueError (cablegym's errors name the option and its range), a
    path that is missing or of the wrong kind (OSError), YAML that does not parse."""

    @functools.wraps(main)
    def checked(argv: Sequence[str] | None = None) -> None:
        try:
            main(argv)
        except (ValueError, OSError, yaml.YAMLError) as err:
            # A note says where it happened (`agents.evaluate.run_episodes`: which policy and cell).
            where = "".join(f" ({note})" for note in getattr(err, "__notes__", ()))
            raise SystemExit(f"error: {err}{where}") from None

    return checked


def _writable_place(path: Path) -> None:
    """Raise ArgumentTypeError unless ``path`` (made with its missing parents) can be written:
    its nearest existing ancestor must be a directory this process may write in."""
    place = path
    while not place.exists() and place != place.parent:
        place = place.parent
    if place != path and not place.is_dir():
        raise argparse.ArgumentTypeError(f"cannot make {path}: {place} is a file")
    if place.is_dir() and not os.access(place, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write in {place}")


def output_file(text: str) -> Path:
    """An argparse ``type`` for a file a program writes when it ends: refused at once, not after
    the work, where it cannot be written (a directory there, a file in the way of its folder)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory; expected a file")
    _writable_place(path)
    return path


def output_dir(text: str) -> Path:
    """An argparse ``type`` for a directory a program writes into: refused at once where a file
    is there or in the way, or where it cannot be written."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a file; expected a directory")
    _writable_place(path)
    return path


def positive_int_list(text: str) -> list[int]:
    """An argparse ``type``: comma-separated positive integers (``"16,64"``); argparse's error
    names the option."""
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated positive integers, got {text!r}"
        )
    return values


def name_list(text: str) -> list[str]:
    """An argparse ``type`` for comma-separated names (``--policies pid,smc``, ``--tasks``):
    spaces around each are dropped; an empty one (``pid,,smc``, a trailing comma, nothing at
    all) is refused, naming the option, rather than read as fewer names."""
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(
            f"expected comma-separated names, none empty, got {text!r}"
        )
    return names


def number_list(text: str) -> list[float]:
    """An argparse ``type``: the numbers of a comma-separated value (``"5,7.5,10"``; nothing at
    all is none), an empty or non-numeric item refused as `name_list` refuses an empty name."""
    if not text.strip():
        return []
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}"
        ) from None


def episode_seconds(text: str) -> float:
    """An argparse ``type`` for ``--episode-time``: a positive, finite number of seconds within
    the env's ``episode_time`` range (an infinite one failed converting to a step count)."""
    (high,) = [s["bounds"][1] for s in OPTION_SPECS if s["name"] == "episode_time"]
    try:
        seconds = float(text)
    except ValueError:
        seconds = math.nan
    if not 0 < seconds <= high:
        raise argparse.ArgumentTypeError(
            f"expected a number of seconds in (0, {high:g}], got {text!r}"
        )
    return seconds


def scores_table(
    scores: dict[str, dict[str, float]],
    columns: list[tuple[str, str, str]],
    chosen: set[str],
) -> str:
    """A tuning program's candidates as a markdown table: one row per ``{name: score}``, a
    column per ``(header, key, format spec)`` and a last column marking the ``chosen``."""
    lines = [
        "| candidate | " + " | ".join(h for h, _, _ in columns) + " | chosen |",
        "|---|" + "---|" * len(columns) + "---|",
    ]
    for name, s in scores.items():
        cells = " | ".join(format(s[key], spec) for _, key, spec in columns)
        lines.append(f"| {name} | {cells} | {'yes' if name in chosen else ''} |")
    return "\n".join(lines) + "\n"


def print_and_write(text: str, path: Path | None) -> None:
    """Print a program's result ``text`` and, where ``path`` is given, also write it there
    (making its folder)."""
    print(text)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def load_yaml(path: Path) -> dict[str, Any]:
    """A YAML mapping from ``path``."""
    with Path(path).open() as f:
        data = yaml.safe_load(f)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a YAML mapping at the top level")
    return data


def save_yaml(data: dict[str, Any], path: Path) -> None:
    """Write ``data`` to ``path`` as block-style YAML, keys in their given order."""
    with Path(path).open("w") as f:
        yaml.safe_dump(data, f, sort_keys=False, default_flow_style=None)


def set_torch_threads(threads: int) -> None:
    """Limit torch's intra-op threads (on 2 cores the Rust batch and torch take turns)."""
    import torch

    torch.set_num_threads(max(1, int(threads)))


def cpu_model() -> str:
    """The CPU's model as the kernel names it (``platform.processor()`` elsewhere)."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    import platform

    return platform.processor()


def numerics() -> dict[str, str]:
    """What fixes a training run's floating-point results besides the code and the command: the
    numerical libraries' versions, the CPU kernels torch dispatches to and the CPU they run on
    (its math libraries take other paths on another vendor's CPU of the same capability: with the
    same three versions and AVX-512, the prefix retrained on an AMD EPYC differed from a reference
    written on another CPU by 3e-6). `agents.train` writes it beside every model it saves
    (``numerics.json``): the same command retrains a model bit for bit where these are equal."""
    import stable_baselines3
    import torch

    return {
        "torch": torch.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "numpy": np.__version__,
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "cpu_model": cpu_model(),
    }
