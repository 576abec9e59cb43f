"""`CableRobotVecEnv`: a stable-baselines3 VecEnv over the Rust batch (no Python sub-envs)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from cablegym import _core
from cablegym.config import (
    _check_integer,
    check_option_names,
    env_options,
    new_core,
    own_options,
    pose_rows,
    resolve_aliases,
    seed_array,
    validate_action,
)
from cablegym.core_io import decode_info, new_info_rows, single_info, single_spaces
from cablegym.model import check_real

if TYPE_CHECKING:
    # Imported where first drawn (`get_images`): SB3 training never imports matplotlib.
    from cablegym.rendering import CableRobotRenderer

# The sub-envs' own methods that `CableRobotVecEnv.env_method` calls once per index: the
# VecEnv's methods of these names take the sub-env's index.
_SUB_ENV_METHODS = ("episode_metrics",)

# The keys of SB3's per-sub-env reset options (`set_options`) that the batch takes.
_RESET_OPTION_KEYS = ("mass", "init_pose")


class CableRobotVecEnv(VecEnv):
    """``num_envs`` cable robots as one stable-baselines3 VecEnv.

    Takes every keyword argument of `cablegym.CableRobotEnv`, plus ``num_threads`` (at most
    1024; 0: one per core) and ``step_info`` (default True: every step's info dicts hold
    ``"tension"`` and ``"tracking_error"``, and ``"reward_base"`` where
    ``reward_relative_to_base`` is set; False leaves them empty except at episode ends, which
    saves building SB3's per-env dicts every step, for learners that read only episode ends;
    docs/performance.md measures it). Episodes reset in the step that ends them:
    ``info["terminal_observation"]`` holds the last observation, ``info["TimeLimit.truncated"]``
    tells truncation from termination, ``info["termination_reason"]``,
    ``info["episode_metrics"]``, ``info["mass"]`` (the episode's true mass, kg, at its end) and
    ``info["time"]`` (its length, s) describe the episode (so that ``VecMonitor(env,
    info_keywords=("mass",))`` logs them), and ``reset_infos[i]`` becomes the new episode's
    first info, as in SB3's own VecEnvs (every key of `CableRobotEnv.reset`'s info, whatever
    ``step_info``). Every step returns fresh arrays. ``set_options`` takes, per sub-env, a
    ``"mass"`` (kg) and an ``"init_pose"`` ((x, y, phi) inside ``workspace``) for the next
    ``reset()`` alone, as `CableRobotEnv.reset`'s options do (a dict: every sub-env's; a list:
    one dict per sub-env); other keys are refused, and the options are used once, refused or
    not. ``seed(s)`` makes
    sub-env i behave as `CableRobotEnv` seeded s + i (s an integer, with 0 <= s and
    s + num_envs - 1 < 2**64, checked by ``seed`` itself).

    The sub-envs are rows of one Rust batch, not Python envs, so SB3's per-sub-env calls mean:
    ``env_method(name, indices=...)`` calls a sub-env's own method once per index, with no
    arguments; the only one is ``"episode_metrics"`` (sub-env i's, as ``episode_metrics(i)``).
    ``reset``, ``step``, ``seed`` and the other methods act on the whole batch, so env_method
    refuses them (AttributeError) rather than run them once per index. ``get_attr(name,
    indices)`` gives this VecEnv's attribute once per index (the sub-envs share every option
    and space); ``set_attr`` raises AttributeError (the options are fixed at construction).
    With ``render_mode="rgb_array"``, ``get_images()`` gives each sub-env's frame as
    `CableRobotEnv` draws it (480 × 480 RGB, a few milliseconds each) and SB3's ``render()``
    tiles them (and ``VecVideoRecorder`` records them); with the default None it draws nothing
    (``get_images`` gives None per sub-env). Pickling and `copy.deepcopy` copy the
    whole batch (its `snapshot`, the pending seeds): the copy steps on as the original would.
    """

    def __init__(
        self,
        num_envs: int = 1,
        *,
        num_threads: int = 0,
        step_info: bool = True,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        if not isinstance(step_info, bool):
            raise TypeError(f"step_info must be a bool, got {type(step_info).__name__}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        check_option_names(env_kwargs, "CableRobotVecEnv.__init__")
        env_kwargs = resolve_aliases(own_options(env_kwargs), stacklevel=2)
        # Not `_options`: SB3's VecEnv keeps its per-env reset options there.
        self._env_options = env_options(**env_kwargs)
        self._core = new_core(num_envs, None, num_threads, self._env_options)
        obs_space, act_space = single_spaces(self._core)
        self.render_mode = render_mode  # read by VecEnv.__init__ (which warns without it)
        super().__init__(int(num_envs), obs_space, act_space)
        # SB3's VecVideoRecorder takes the frame rate from here (30 fps without it).
        self.metadata = {**self.metadata, "render_fps": 1.0 / self._env_options["agent_dt"]}
        # Each sub-env's last tensions, for get_images (kept only where it draws).
        self._tension = np.zeros((self.num_envs, 4))
        self._renderer: CableRobotRenderer | None = None
        self._actions: np.ndarray | None = None
        self._step_info = step_info
        self._info_base_reward = bool(self._env_options["reward_relative_to_base"])
        self.env_kwargs = dict(env_kwargs)
        self._num_threads = num_threads

    @property
    def core(self) -> Any:
        """The underlying `cablegym._core.BatchCore`."""
        return self._core

    def reset(self) -> np.ndarray:
        mass, init_pose = self._reset_overrides()
        obs = np.zeros((self.num_envs, self._core.obs_dim), dtype=np.float32)
        rows = new_info_rows(self.num_envs)
        seeds = None if self._seeds[0] is None else seed_array(list(self._seeds), self.num_envs)
        self._core.reset(obs, rows, seeds=seeds, mass=mass, init_pose=init_pose)
        self._reset_seeds()
        self.reset_infos = [single_info(row) for row in rows]
        if self.render_mode is not None:
            self._tension = decode_info(rows)["tension"].copy()
        return obs

    def _reset_overrides(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The pending `set_options` as the core's per-robot overrides (mass (n,) and init_pose
        (n, 3), NaN where a sub-env keeps its draw), or None where no sub-env sets one; the
        options are cleared first, so that a refused set stops no later reset."""
        options = self._options
        self._reset_options()
        n = self.num_envs
        if not isinstance(options, list) or len(options) != n:
            raise TypeError(f"set_options takes a dict or a list of {n} dicts (one per sub-env)")
        # As DummyVecEnv passes them: an empty or None entry is no options.
        options = [entry or {} for entry in options]
        for i, entry in enumerate(options):
            if not isinstance(entry, dict):
                raise TypeError(
                    f"set_options: sub-env {i}'s options must be a dict, got {type(entry).__name__}"
                )
            unknown = sorted(set(entry) - set(_RESET_OPTION_KEYS))
            if unknown:
                raise ValueError(
                    f"set_options: unknown key {unknown[0]!r} for sub-env {i}; CableRobotVecEnv "
                    "takes 'mass' and 'init_pose' (other per-episode option overrides are "
                    "CableRobotEnv.reset's)"
                )

        # NaN is the core's "keep the draw"; here, as in CableRobotEnv.reset, leaving the key
        # out keeps it, so a NaN given is a mistake.
        def refuse_nan(name: str, value: np.ndarray) -> None:
            if np.isnan(value).any():
                raise _core.InvalidParameterError(f"set_options: {name} must be finite, got NaN")

        mass = pose = None
        if any("mass" in entry for entry in options):
            mass = np.full(n, np.nan)
            for i, entry in enumerate(options):
                if "mass" in entry:
                    if isinstance(entry["mass"], (tuple, list)):
                        raise TypeError(
                            "set_options: mass must be a number per sub-env (a range drawn per "
                            "episode is the constructor's mass, or CableRobotEnv.reset's)"
                        )
                    check_real("mass", entry["mass"])
                    mass[i] = entry["mass"]
                    refuse_nan("mass", mass[i])
        if any("init_pose" in entry for entry in options):
            pose = np.full((n, 3), np.nan)
            for i, entry in enumerate(options):
                if "init_pose" in entry:
                    pose[i] = pose_rows("init_pose", entry["init_pose"], 1)[0]
                    refuse_nan("init_pose", pose[i])
        return mass, pose

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = validate_action(actions, (self.num_envs, *self.action_space.shape))

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        n, d = self.num_envs, self._core.obs_dim
        obs = np.empty((n, d), dtype=np.float32)
        unused = np.empty((n, d), dtype=np.float32)
        reward = np.empty(n, dtype=np.float32)
        terminated = np.empty(n, dtype=bool)
        truncated = np.empty(n, dtype=bool)
        rows = new_info_rows(n)
        # The finished robots are reset after the step (the vector env's SAME_STEP), so that
        # reset_infos get their new episodes' first info, as SB3's own VecEnvs refresh them.
        self._core.step(self._actions, "disabled", obs, unused, reward, terminated, truncated, rows)
        self._actions = None
        decoded = decode_info(rows)
        infos = self._step_infos(decoded)
        dones = terminated | truncated
        ended = np.flatnonzero(dones)
        final_obs = obs[ended]
        for k, i in enumerate(ended):
            infos[i]["terminal_observation"] = final_obs[k]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["termination_reason"] = str(decoded["termination_reason"][i])
            infos[i]["episode_metrics"] = self._core.episode_metrics(int(i))
            # The episode's own true mass and length, for VecMonitor(info_keywords=...).
            infos[i]["mass"] = float(decoded["mass"][i])
            infos[i]["time"] = float(decoded["time"][i])
        if ended.size:
            reset_rows = rows.copy()
            self._core.reset(obs, reset_rows, mask=dones)
            for i in ended:
                self.reset_infos[i] = single_info(reset_rows[i])
            rows = reset_rows
        if self.render_mode is not None:
            self._tension = decode_info(rows)["tension"].copy()
        return obs, reward, dones, infos

    def _step_infos(self, decoded: dict[str, np.ndarray]) -> list[dict[str, Any]]:
        """One info dict per row of ``decoded`` where ``step_info``: its tension and tracking
        error, and the base-alone shadow's reward under ``reward_relative_to_base``."""
        if not self._step_info:
            return [{} for _ in range(len(decoded["time"]))]
        tension, error = decoded["tension"], decoded["tracking_error"]
        infos = [{"tension": t, "tracking_error": e} for t, e in zip(tension, error, strict=True)]
        if self._info_base_reward:
            for info, base in zip(infos, decoded["reward_base"], strict=True):
                info["reward_base"] = float(base)
        return infos

    def close(self) -> None:
        """Closes the renderer, if any (the batch lives in Rust and is freed with this object)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seeds ``seed + i`` for sub-env i at the next reset (None: a random ``seed``).

        TypeError unless ``seed`` is an integer (not a bool) or None, ValueError
        (`cablegym.InvalidParameterError`) unless 0 <= seed and seed + num_envs - 1 < 2**64:
        refused here, leaving the pending seeds as they were, rather than at the next reset.
        """
        if seed is not None:
            seed_array(seed, self.num_envs)  # raises for a bad seed
            # A Python int: np.int64 + i could overflow in SB3's seed + i.
            seed = int(seed)
        return super().seed(seed)

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        """SB3's indices (None: all, an int, or a list of ints), each checked to be a sub-env:
        TypeError for a non-integer, IndexError outside [0, num_envs)."""
        checked = list(super()._get_indices(indices))
        for i in checked:
            _check_integer("indices", i, f"None, an integer or integers in [0, {self.num_envs})")
            if not 0 <= i < self.num_envs:
                raise IndexError(
                    f"indices: sub-env {i} out of range; valid indices are 0..{self.num_envs - 1}"
                )
        return [int(i) for i in checked]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        indices = self._get_indices(indices)
        # Read once: the sub-envs share this VecEnv's attributes.
        value = getattr(self, attr_name)
        return [value for _ in indices]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"CableRobotVecEnv sub-envs have no settable attribute {attr_name!r}")

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Sub-env i's ``method_name()`` for each index i: only ``"episode_metrics"`` (see the
        class docstring)."""
        if method_name not in _SUB_ENV_METHODS:
            raise AttributeError(
                f"CableRobotVecEnv.env_method: the sub-envs have no method {method_name!r} of "
                "their own; they are rows of one Rust batch, so reset, step, seed and the other "
                "methods act on all of them at once (call them on the VecEnv). env_method takes "
                f"{', '.join(map(repr, _SUB_ENV_METHODS))}"
            )
        if method_args or method_kwargs:
            raise TypeError(
                f"env_method({method_name!r}) takes no arguments (each sub-env's own "
                f"{method_name}() is called, for each of indices), got {len(method_args)} "
                f"positional and {len(method_kwargs)} keyword"
            )
        method = getattr(self, method_name)  # the VecEnv's own, which takes the sub-env's index
        return [method(i) for i in self._get_indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode is None:
            return [None for _ in range(self.num_envs)]
        from cablegym.rendering import draw_robots, robot_renderer

        if self._renderer is None:
            self._renderer = robot_renderer(self._core.config)
        return draw_robots(
            self._renderer, self._core, self._tension, self._env_options["episode_time"]
        )

    def __getstate__(self) -> dict[str, Any]:
        # The Rust batch does not pickle; its snapshot does, and the constructor's arguments
        # rebuild the rest. Pickling and copy.deepcopy therefore copy the whole batch, with
        # SB3's pending seeds and reset infos.
        return {
            "init": {
                "num_envs": self.num_envs,
                "num_threads": self._num_threads,
                "step_info": self._step_info,
                "render_mode": self.render_mode,
                **self.env_kwargs,
            },
            "snapshot": self.snapshot(),
            "seeds": list(self._seeds),
            "reset_infos": self.reset_infos,
            "tension": self._tension.copy(),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state["init"])  # type: ignore[misc]
        self.restore(state["snapshot"])
        self._seeds = state["seeds"]
        self.reset_infos = state["reset_infos"]
        self._tension = state["tension"]

    def snapshot(self) -> bytes:
        """Every robot's state, episode draws, clock, random streams and metrics, as bytes.

        With `restore`, a training resumed from a checkpoint steps exactly as the interrupted one
        would have. Take it between steps (not between ``step_async`` and ``step_wait``).
        """
        if self._actions is not None:
            raise RuntimeError("snapshot() between step_async() and step_wait()")
        return self._core.snapshot()

    def restore(self, state: bytes) -> None:
        """Continue from a `snapshot` of a CableRobotVecEnv with the same options and
        ``num_envs`` (``num_threads`` may differ); pending seeds are dropped. The snapshot holds
        no cable tensions: `get_images` draws this env's last ones until the next step.

        Raises `cablegym.InvalidParameterError` or `cablegym.InvalidShapeError` for anything
        else, leaving the env as it was.
        """
        self._core.restore(state)
        self._actions = None
        self._reset_seeds()

    def episode_metrics(self, i: int) -> dict[str, float] | None:
        """MODEL.md §10 metrics of sub-env i's last finished episode (None before one ends)."""
        return self._core.episode_metrics(i)
