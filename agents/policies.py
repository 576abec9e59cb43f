"""Learned policies saved as a policy directory, and the ``--policies`` names of evaluation.

A policy directory holds a policy in the safe format of `agents.policy_format`
(``policy.safetensors``, ``vecnormalize.json``, ``config.yml``), which loads without running
any code from the files; ``command.txt`` says how it was trained. `agents.train` writes it into
every run and checkpoint, beside SB3's own ``model.zip`` and ``vecnormalize.pkl`` (which
``--resume`` and ``--init-from`` read); agents/zoo/NAME/ holds only the safe files and a model
card (agents/zoo/README.md).

SB3's files unpickle when loaded, and a crafted one runs arbitrary code: they are read only with
``trust_pickle=True`` (the programs' ``--trust-pickle``), for directories one trusts;
``python -m agents.export`` converts such a directory to the safe format.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.policies import BasePolicy

from agents.baselines import (
    BASELINES,
    ConstantResidual,
    IntegralSmc,
    ObserverSmc,
    Policy,
    TensionAwareSmc,
)
from agents.common import ZOO_DIR
from agents.own_policies import PREFIX as OWN_PREFIX
from agents.own_policies import load_own_policy
from agents.policy_format import (
    ALGOS,
    PICKLE_FILES,
    PICKLE_RISK,
    RECURRENT_ALGOS,
    SAFE_FILES,
    SB3_FILES,
    ObsNormalizer,
    UnsafePolicyError,
    load_safe,
    load_sb3,
    missing,
)

__all__ = [
    "ALGOS",
    "INFERENCE_BLOCK",
    "POLICY_FILES",
    "LearnedPolicy",
    "UnsafePolicyError",
    "load_policy_dir",
    "predict_in_blocks",
]
POLICY_FILES = SAFE_FILES

# Rows per call of a policy network. Torch picks its kernels by the batch's shape (an LSTM's by
# the thread count too), and they round differently (a batch of one or two rows differs from a
# larger one by up to 1e-7), so an action would depend on how many observations came with it; an
# episode at the edge of slack amplifies that. On blocks of a fixed size, padded, a row's action
# is the same in any batch, at any position in it: an episode run alone repeats its row of a
# larger evaluation. 256 rows keep the cost within 2.5x one call's from 1 to 1000 rows (SB3's
# predict costs about 0.2 ms a call whatever the rows; `python -m agents.bench_inference`).
INFERENCE_BLOCK = 256

Predict = Callable[[np.ndarray, Any, "np.ndarray | None", bool], tuple[np.ndarray, Any]]


def predict_in_blocks(
    predict: Predict,
    obs: np.ndarray,
    state: tuple[np.ndarray, ...] | None = None,
    episode_start: np.ndarray | None = None,
    deterministic: bool = True,
    block: int = INFERENCE_BLOCK,
) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
    """SB3's ``predict`` (a policy's or a model's) on rows ``obs`` run ``block`` rows at a time,
    the last block padded with copies of the last row (a fresh state, an episode start): the
    actions, and a recurrent policy's LSTM state (``(hidden, cell)``, each ``(layers, rows,
    size)``; None for a policy without one). A single observation gives a single action.
    ValueError for a ``block`` below 1, or a state or ``episode_start`` with another row count
    than ``obs`` (each row's state goes with its observation)."""
    if isinstance(block, bool) or not isinstance(block, int) or block < 1:
        raise ValueError(f"block must be an integer >= 1, not {block!r}")
    obs = np.asarray(obs)
    if obs.ndim == 1:
        actions, state = predict_in_blocks(
            predict, obs[None], state, episode_start, deterministic, block
        )
        return actions[0], state
    rows = len(obs)
    counts = [(f"state[{i}]", np.shape(s)[1]) for i, s in enumerate(state or ()) if np.ndim(s) == 3]
    if episode_start is not None:
        counts.append(("episode_start", len(np.asarray(episode_start))))
    for name, count in counts:
        if count != rows:
            raise ValueError(f"{name} has {count} rows, obs has {rows}")
    if rows == 0:
        return predict(obs, state, episode_start, deterministic)
    padded = -rows % block
    obs = np.concatenate([obs, np.repeat(obs[-1:], padded, axis=0)])
    if state is not None:
        state = tuple(np.pad(s, ((0, 0), (0, padded), (0, 0))) for s in state)
    if episode_start is not None:
        episode_start = np.concatenate([episode_start, np.ones(padded, dtype=bool)])
    actions, states = [], []
    for a in range(0, rows + padded, block):
        rows_of = slice(a, a + block)
        action, next_state = predict(
            obs[rows_of],
            None if state is None else tuple(s[:, rows_of] for s in state),
            None if episode_start is None else episode_start[rows_of],
            deterministic,
        )
        actions.append(action)
        states.append(next_state)
    if states[0] is None:
        return np.concatenate(actions)[:rows], None
    joined = tuple(np.concatenate(parts, axis=1)[:, :rows] for parts in zip(*states, strict=True))
    return np.concatenate(actions)[:rows], joined


class LearnedPolicy:
    """An SB3 policy network with its frozen VecNormalize statistics, acting on raw observations.

    ``predict`` normalises the observation with the saved statistics (as VecNormalize does with
    ``training=False``) and calls the network's ``predict``, as SB3's model ``predict`` does, on
    blocks of `INFERENCE_BLOCK` rows (`predict_in_blocks`: a row's action does not depend on the
    batch it came in);
    ``env_kwargs`` are the training env's options, ``config`` the training configuration. A
    recurrent policy (``recurrent``) returns its LSTM state with the actions: pass it back with
    the next observation, and ``episode_start`` (true where an episode has just begun, which
    resets that row's state), as with SB3's recurrent models; the others return None.
    """

    def __init__(
        self,
        name: str,
        policy: BasePolicy,
        normalizer: ObsNormalizer,
        config: dict[str, Any],
    ) -> None:
        self.name = name
        self.policy = policy
        self.normalizer = normalizer
        self.config = config
        self.env_kwargs: dict[str, Any] = dict(config.get("env", {}))
        self.recurrent = str(config.get("algo", "")).lower() in RECURRENT_ALGOS

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The policy's action for raw (unnormalised) observations ``obs``, and its state.

        ``obs`` is one observation (obs_dim,) or rows (n, obs_dim) of finite numbers; ValueError
        otherwise.
        """
        obs = np.asarray(obs, dtype=np.float32)
        # Checked here, before the normalisation and the network, whose own errors (numpy's
        # broadcasting, torch's distribution constraints) name neither the observation nor the
        # shape it should have.
        (obs_dim,) = self.normalizer.obs_mean.shape
        if obs.shape[-1:] != (obs_dim,) or obs.ndim > 2:
            raise ValueError(
                f"observation must have shape (n, {obs_dim}) or ({obs_dim},), got {obs.shape}"
            )
        if not np.isfinite(obs).all():
            raise ValueError(
                f"observation must be finite, of shape (n, {obs_dim}); it has NaN or inf"
            )
        normalised = self.normalizer.normalize(obs)
        # Only an LSTM has a state to carry (SB3's other policies hand back whatever they get).
        state = state if self.recurrent else None
        return predict_in_blocks(
            self.policy.predict, normalised, state, episode_start, deterministic
        )


def is_policy_dir(path: Path, trust_pickle: bool = False) -> bool:
    """Whether ``path`` is a directory with every file of a safe-format policy (or, with
    ``trust_pickle``, of SB3's pickled format)."""
    if not path.is_dir():
        return False
    return not missing(path, SAFE_FILES) or (trust_pickle and not missing(path, SB3_FILES))


def load_policy_dir(
    path: Path | str, name: str | None = None, *, trust_pickle: bool = False
) -> LearnedPolicy:
    """The policy saved in directory ``path`` (named ``name``, default the directory's name).

    The safe format is read whenever it is there; SB3's model.zip and vecnormalize.pkl only
    where it is not and ``trust_pickle`` is set. Raises `UnsafePolicyError` for a directory that
    holds only the pickled files, FileNotFoundError for an incomplete one.
    """
    path = Path(path)
    name = name or path.resolve().name
    if not missing(path, SAFE_FILES) or not trust_pickle:
        if missing(path, SAFE_FILES) and not missing(path, SB3_FILES):
            raise UnsafePolicyError(
                f"{path} holds a policy only as {' and '.join(PICKLE_FILES)}, which this refuses "
                f"to load: {PICKLE_RISK}. If you trust the directory (your own training run), "
                f"convert it with `python -m agents.export {path} OUT_DIR --trust-pickle` or "
                "pass --trust-pickle"
            )
        policy, normalizer, config = load_safe(path)
        return LearnedPolicy(name, policy, normalizer, config)
    model, vecnormalize, config = load_sb3(path)
    return LearnedPolicy(name, model.policy, ObsNormalizer.from_vecnormalize(vecnormalize), config)


def zoo_dirs(zoo: Path | None = None) -> list[Path]:
    """The policy directories under ``zoo`` (default agents/zoo/), sorted by name: those with
    the safe format's files and those with SB3's (which `load_policy_dir` then refuses)."""
    zoo = ZOO_DIR if zoo is None else zoo
    if not zoo.is_dir():
        return []
    return sorted(p for p in zoo.iterdir() if is_policy_dir(p, trust_pickle=True))


def resolve_policies(
    specs: list[str], zoo: Path | None = None, *, trust_pickle: bool = False
) -> list[Policy]:
    """The policies named by ``--policies`` items.

    An item is a baseline name, ``zoo`` (every policy under ``zoo``, default agents/zoo/),
    ``zoo:NAME``, the path of a policy directory, ``const:BASE:AX/AY/APHI`` (a constant
    residual over a baseline's controller, `agents.baselines.ConstantResidual`) or
    ``smc_integral:KI`` (the integral SMC with integral gain KI,
    `agents.baselines.IntegralSmc`), ``smc_integral_floor:T`` or ``smc_integral_tfb:G``
    (`agents.baselines.TensionAwareSmc`), ``smc_eso:W/PHI/D`` (the observer SMC,
    `agents.baselines.ObserverSmc`), ``py:MODULE:NAME`` (a policy of one's own in Python code,
    `agents.own_policies`: importing MODULE runs it), or ``LABEL=ITEM``: the one policy ITEM
    names, called LABEL in the tables (two checkpoints ``runs/a/checkpoints/step_N`` and
    ``runs/b/checkpoints/step_N`` are otherwise both ``step_N``). Every policy directory loads
    in the safe format; a path's may load from SB3's pickled files where ``trust_pickle`` is
    set, the zoo's never. Raises ValueError for an unknown item, an empty zoo, a repeated name
    or a LABEL that is not a name or names ``zoo`` (`UnsafePolicyError` for a directory with
    only pickled files), FileNotFoundError for an incomplete policy directory.
    """
    if isinstance(specs, str):
        raise TypeError(f"specs must be a list of policy names, not the string {specs!r}")
    zoo = ZOO_DIR if zoo is None else zoo
    policies: list[Policy] = []
    for spec in specs:
        label, renamed = split_label(spec)
        if label is not None:
            (policy,) = resolve_one(renamed, zoo, trust_pickle=trust_pickle, label=label)
            # A copy, so that the shared BASELINES entry keeps its own name.
            policy = copy.copy(policy)
            policy.name = label
            policies.append(policy)
        elif spec in BASELINES:
            policies.append(BASELINES[spec])
        elif spec == "zoo":
            dirs = zoo_dirs(zoo)
            if not dirs:
                raise ValueError(
                    f"--policies zoo: {zoo} holds no policy (a policy is a folder with "
                    f"{', '.join(POLICY_FILES)}; see {zoo / 'README.md'})"
                )
            policies.extend(load_policy_dir(d) for d in dirs)
        elif spec.startswith("const:"):
            policies.append(ConstantResidual.parse(spec))
        elif spec.startswith("smc_integral:"):
            policies.append(IntegralSmc.parse(spec))
        elif spec.startswith(tuple(f"{k}:" for k in TensionAwareSmc.KINDS)):
            policies.append(TensionAwareSmc.parse(spec))
        elif spec.startswith(f"{ObserverSmc.PREFIX}:"):
            policies.append(ObserverSmc.parse(spec))
        elif spec.startswith("zoo:"):
            policies.append(load_policy_dir(zoo / spec.removeprefix("zoo:")))
        elif spec.startswith(OWN_PREFIX):
            policies.append(load_own_policy(spec))
        elif Path(spec).is_dir():
            policies.append(load_policy_dir(spec, trust_pickle=trust_pickle))
        else:
            raise ValueError(
                f"unknown policy {spec!r}: use {', '.join(BASELINES)}, zoo, zoo:NAME, "
                "const:BASE:AX/AY/APHI, smc_integral:KI, smc_eso:W/PHI/D[/L/C[/F[/T]]], "
                "py:MODULE:NAME (one's own, from Python code) or the path of a policy directory "
                f"({', '.join(POLICY_FILES)})"
            )
    names = [p.name for p in policies]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(
            f"policy names must be distinct; repeated: {', '.join(repeated)} (name each one: "
            "LABEL=ITEM, e.g. a=runs/x/checkpoints/step_8192)"
        )
    return policies


# A label is what `agents.evaluate` writes as a policy's name: a word that no other item form
# starts with (no ':' or path separator), so ``a=b`` is a label only where ``a`` is one.
LABEL_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_.+-]*")


def split_label(spec: str) -> tuple[str | None, str]:
    """``(LABEL, ITEM)`` for a ``LABEL=ITEM`` item, else ``(None, spec)``. A path that exists
    as it is stays a path, even with an ``=`` in it."""
    label, sep, rest = spec.partition("=")
    if not sep or Path(spec).is_dir() or not LABEL_PATTERN.fullmatch(label):
        return None, spec
    if not rest:
        raise ValueError(f"--policies {spec!r}: LABEL=ITEM needs an item after '='")
    return label, rest


def resolve_one(spec: str, zoo: Path, *, trust_pickle: bool, label: str) -> list[Policy]:
    """The single policy that item ``spec`` names (for ``LABEL=spec``)."""
    if spec == "zoo" or split_label(spec)[0] is not None:
        raise ValueError(
            f"--policies {label}={spec}: LABEL=ITEM names one policy; {spec!r} is not one item "
            "(use zoo:NAME, a baseline or a policy directory)"
        )
    return resolve_policies([spec], zoo, trust_pickle=trust_pickle)
