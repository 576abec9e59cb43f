"""`CableRobotVectorEnv`: a native Gymnasium vector environment over one Rust batch."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cablegym import _core
from cablegym.config import (
    OPTION_DEFAULTS,
    _check_integer,
    check_option_names,
    env_options,
    new_core,
    own_options,
    pose_rows,
    resolve_aliases,
    seed_array,
    unseeded,
    validate_action,
)
from cablegym.core_io import decode_info, new_info_rows, single_spaces

if TYPE_CHECKING:
    # Imported where first drawn (`render`), as in cablegym.env: `import cablegym` then does
    # not import matplotlib.
    from cablegym.rendering import CableRobotRenderer

_MODES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}


#: Most sub-envs `CableRobotVectorEnv.render_tiles` draws (the first ones), in a near-square grid.
MAX_RENDER_TILES = 16
#: Side of one sub-env's tile, px (a batch of one robot, and `render`'s frames, are twice this).
RENDER_TILE_SIZE = 240

# Gymnasium's "_key" masks, one per entry of the decoded info.
_MASK_KEYS = tuple(f"_{k}" for k in decode_info(new_info_rows(1)))


def parse_autoreset_mode(value: Any) -> AutoresetMode:
    """``value`` as an `AutoresetMode`: a member, its value (``"SameStep"``) or its name in any
    case (``"same_step"``)."""
    if isinstance(value, AutoresetMode):
        return value
    if not isinstance(value, str):
        raise TypeError(
            f"autoreset_mode must be an AutoresetMode or a str, got {type(value).__name__}"
        )
    for mode in AutoresetMode:
        if value == mode.value or value.upper() == mode.name:
            return mode
    names = ", ".join(f"{m.name} ({m.value!r})" for m in AutoresetMode)
    raise _core.UnknownChoiceError(f"autoreset_mode must be one of {names}, got {value!r}")


class CableRobotVectorEnv(VectorEnv):
    """``num_envs`` cable robots stepped together in Rust (GIL released, split across threads).

    Takes every keyword argument of `cablegym.CableRobotEnv` (see its docstring for the
    description, spaces, rewards and episode end), plus:

    | Parameter        | Type          | Default     | Description |
    |------------------|---------------|-------------|-------------|
    | `num_envs`       | int           | 1           | Robots in the batch (4–14 KB each; one the allocator refuses is an InvalidParameterError naming it). |
    | `autoreset_mode` | AutoresetMode | `NEXT_STEP` | Gymnasium's autoreset mode (`NEXT_STEP`, `SAME_STEP` or `DISABLED`; a str names one by its value, `"SameStep"`, or its name in any case, `"same_step"`). |
    | `num_threads`    | int           | 0           | Worker threads, at most 1024 (0: one per core). Results do not depend on it. |
    | `render_mode`    | str or None   | None        | `"rgb_array"`: `render()` returns one frame per sub-env, `render_tiles()` one image of the first 16 (see each). |
    | `max_episode_steps` | int or None | None       | truncate after this many steps too (an integer >= 1; a `max_episode_steps` keyword of `gym.make_vec` lands here). |

    Sub-env i of a batch reset with seed s behaves exactly as a `CableRobotEnv` reset with seed
    s + i. ``info`` holds arrays with a leading batch axis (with Gymnasium's ``_key`` masks) and,
    for the episodes that ended, ``info["episode_metrics"]`` (a dict of such arrays); with
    ``SAME_STEP``, ``info["final_obs"]`` and ``info["final_info"]`` carry the last step of the
    episodes that ended (``episode_metrics`` then sits in ``final_info``) and ``info`` the reset
    state. Pickling and `copy.deepcopy` copy the whole batch (its `snapshot`): the copy steps on
    exactly as the original would.
    """

    metadata = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": ["rgb_array"],
        "render_fps": 100,
    }

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        num_threads: int = 0,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ) -> None:
        check_option_names(kwargs, "CableRobotVectorEnv.__init__")
        kwargs = resolve_aliases(own_options(kwargs), stacklevel=2)
        if max_episode_steps is not None:
            _check_integer("max_episode_steps", max_episode_steps, "an integer >= 1 or None")
            # Refused here: it becomes episode_time, whose error would name the wrong option.
            if max_episode_steps < 1:
                raise _core.InvalidParameterError(
                    f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}"
                )
            # As with gym.make's TimeLimit: whichever of the two limits comes first truncates.
            agent_dt = kwargs.get("agent_dt", OPTION_DEFAULTS["agent_dt"])
            steps_time = int(max_episode_steps) * agent_dt
            episode_time = kwargs.get("episode_time", OPTION_DEFAULTS["episode_time"])
            kwargs["episode_time"] = min(episode_time, steps_time)
        mode = parse_autoreset_mode(autoreset_mode)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._options = env_options(**kwargs)
        # What rebuilds this env when it is unpickled or copied (`__setstate__`).
        self._init_args = {
            "num_envs": num_envs,
            "autoreset_mode": mode,
            "num_threads": num_threads,
            "render_mode": render_mode,
            **kwargs,
        }
        self._core = new_core(num_envs, None, num_threads, self._options)
        self.num_envs = int(num_envs)
        self.metadata = {**self.metadata, "render_fps": 1.0 / self._options["agent_dt"]}
        self.single_observation_space, self.single_action_space = single_spaces(self._core)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.render_mode = render_mode
        self._mode = _MODES[mode]
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        # By frame size: render's full frames and render_tiles' tiles.
        self._renderers: dict[int, CableRobotRenderer] = {}
        self._last_info = new_info_rows(self.num_envs)
        # Observations of every sub-env, so that a first reset with a reset_mask has the others'.
        self._obs = np.zeros((self.num_envs, self._core.obs_dim), dtype=np.float32)
        self._core.reset(self._obs, self._last_info)

    @property
    def core(self) -> Any:
        """The underlying `cablegym._core.BatchCore`."""
        return self._core

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all sub-envs (or those in ``options["reset_mask"]``); seed s gives s + i to i,
        a list gives sub-env i its entry (None: its stream continues, as with ``seed=None``).

        Besides ``reset_mask`` (a bool array of shape (num_envs,)), ``options`` may hold per-sub-env
        overrides for the episodes that start: ``"mass"``, the true masses (num_envs,), kg (a
        number sets every sub-env's), and
        ``"init_pose"``, absolute starting poses (num_envs, 3), m, m, rad, inside ``workspace``
        (one pose (3,) sets every sub-env's),
        each replacing that episode's draw (still drawn, so the streams stay aligned; NaN, or a
        row of NaN, keeps the draw). Only the entries of the sub-envs being reset are read.
        Other per-episode option overrides are `CableRobotEnv.reset`'s.
        """
        seeds = seed_array(seed, self.num_envs)
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"reset options must be a dict or None, got {type(options).__name__}")
        # Gymnasium's np_random follows an integer seed (a numpy one too; seed_array has
        # checked it), not a list of per-sub-env seeds.
        super().reset(seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        options = options or {}
        for key in options:
            if key not in ("reset_mask", "mass", "init_pose"):
                raise ValueError(
                    f"CableRobotVectorEnv.reset options: unknown key {key!r}; the keys are "
                    "'reset_mask', 'mass' and 'init_pose' (other per-episode option overrides "
                    "are CableRobotEnv.reset's)"
                )
        mask = None
        if "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)"
                )
        mass = None
        if "mass" in options:
            mass = self._masses(options["mass"])
        pose = None
        if "init_pose" in options:
            pose = pose_rows("init_pose", options["init_pose"], self.num_envs)
        obs = self._obs.copy()
        rows = self._last_info.copy()
        continuing = unseeded(seed, self.num_envs)
        if continuing is None:
            self._core.reset(obs, rows, seeds=seeds, mask=mask, mass=mass, init_pose=pose)
        else:
            # A None in the seed list: that sub-env's stream continues, as with seed=None. Two
            # resets, so the batch is put back should the second refuse its sub-envs' options.
            chosen = np.ones(self.num_envs, dtype=bool) if mask is None else mask
            before = self._core.snapshot()
            try:
                for part, part_seeds in (
                    (chosen & ~continuing, seeds),
                    (chosen & continuing, None),
                ):
                    if part.any():
                        self._core.reset(
                            obs, rows, seeds=part_seeds, mask=part, mass=mass, init_pose=pose
                        )
            except Exception:
                self._core.restore(before)
                raise
        self._needs_reset[:] = False if mask is None else self._needs_reset & ~mask
        # The env keeps its own copies: the caller may change the arrays it is given.
        self._obs, self._last_info = obs.copy(), rows.copy()
        reset = np.ones(self.num_envs, dtype=bool) if mask is None else mask
        return obs, decode_info(rows) | self._masks(reset)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-env by one agent step (``agent_dt``) with ``actions`` in [-1, 1]."""
        actions = validate_action(actions, self.action_space.shape)
        n, d = self.num_envs, self._core.obs_dim
        obs = np.empty((n, d), dtype=np.float32)
        reward = np.empty(n, dtype=np.float32)
        terminated = np.empty(n, dtype=bool)
        truncated = np.empty(n, dtype=bool)
        rows = new_info_rows(n)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._needs_reset.any():
            raise RuntimeError(
                "step() on sub-envs whose episode ended with autoreset DISABLED: reset them with "
                "options={'reset_mask': ...} first"
            )
        # SAME_STEP resets the finished robots after the step (as Gymnasium does), so that their
        # obs and info are the reset ones and final_obs/final_info hold the last step's.
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        mode = "disabled" if same_step else self._mode
        unused = np.empty((n, d), dtype=np.float32)
        self._core.step(actions, mode, obs, unused, reward, terminated, truncated, rows)
        done = terminated | truncated
        every = np.ones(n, dtype=bool)
        info: dict[str, Any] = decode_info(rows) | self._masks(every) | self._metrics(done)
        if same_step and done.any():
            final = np.full(n, None, dtype=object)
            for i in np.flatnonzero(done):
                final[i] = obs[i].copy()
            final_info = info | self._masks(done)
            rows = rows.copy()
            self._core.reset(obs, rows, mask=done)
            info = decode_info(rows) | self._masks(every)
            info["final_obs"], info["_final_obs"] = final, done.copy()
            info["final_info"], info["_final_info"] = final_info, done.copy()
        if self.autoreset_mode == AutoresetMode.DISABLED:
            self._needs_reset |= done
        self._obs, self._last_info = obs.copy(), rows.copy()
        return obs, reward, terminated, truncated, info

    def __getstate__(self) -> dict[str, Any]:
        # The Rust batch does not pickle; its snapshot does, and the constructor's arguments
        # rebuild the rest.
        return {
            "init": self._init_args,
            "snapshot": self.snapshot(),
            "spec": self.__dict__.get("spec"),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state["init"])  # type: ignore[misc]
        self.restore(state["snapshot"])
        if state["spec"] is not None:
            self.spec = state["spec"]

    def snapshot(self) -> dict[str, Any]:
        """The full state (picklable): every robot's state, draws, clock, random streams and
        metrics, and which sub-envs await a reset. `restore` continues from it exactly."""
        return {
            "core": self._core.snapshot(),
            "needs_reset": self._needs_reset.copy(),
            "obs": self._obs.copy(),
            "info": self._last_info.copy(),
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Continue from a `snapshot` of a CableRobotVectorEnv with the same options and
        ``num_envs`` (``num_threads`` and ``autoreset_mode`` may differ).

        Raises `cablegym.InvalidParameterError` or `cablegym.InvalidShapeError` for anything
        else, leaving the env as it was.
        """
        if not isinstance(state, dict) or set(state) != {"core", "needs_reset", "obs", "info"}:
            raise TypeError("state must be a dict returned by CableRobotVectorEnv.snapshot()")
        self._core.restore(state["core"])
        self._needs_reset = np.array(state["needs_reset"], dtype=bool)
        self._obs = np.array(state["obs"], dtype=np.float32)
        self._last_info = np.array(state["info"], dtype=np.float64)

    def episode_metrics(self, i: int) -> dict[str, float] | None:
        """MODEL.md §10 metrics of sub-env i's last finished episode (None before one ends)."""
        return self._core.episode_metrics(i)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Each sub-env's ``name``, as `gymnasium.vector.SyncVectorEnv.call` gives it over
        `CableRobotEnv` sub-envs: ``"episode_metrics"`` (each sub-env's own, called without
        arguments), or an attribute the sub-envs share: ``"observation_space"`` and
        ``"action_space"`` (a sub-env's, the ``single_`` ones), ``"render_mode"``. The sub-envs
        are rows of one Rust batch, so their other methods (reset, step, render) act on all of
        them at once: AttributeError for any other name, TypeError for arguments."""
        shared = {
            "observation_space": self.single_observation_space,
            "action_space": self.single_action_space,
            "render_mode": self.render_mode,
        }
        if name != "episode_metrics" and name not in shared:
            raise AttributeError(
                f"CableRobotVectorEnv.call: the sub-envs have no attribute {name!r} of their own "
                "(they are rows of one Rust batch; reset, step and render act on all of them); "
                f"call takes 'episode_metrics', {', '.join(map(repr, shared))}"
            )
        if args or kwargs:
            raise TypeError(f"call({name!r}) takes no arguments")
        if name == "episode_metrics":
            return tuple(self.episode_metrics(i) for i in range(self.num_envs))
        return (shared[name],) * self.num_envs

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Each sub-env's attribute ``name``, as `call` gives it."""
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Refused (AttributeError): the sub-envs' options are fixed at construction; a
        per-episode ``mass`` or ``init_pose`` is ``reset(options=...)``'s."""
        raise AttributeError(
            f"CableRobotVectorEnv sub-envs have no settable attribute {name!r}: the options are "
            "fixed at construction (reset(options={'mass': ..., 'init_pose': ...}) sets an "
            "episode's mass or start)"
        )

    def render(self) -> tuple[np.ndarray, ...] | None:
        """In ``"rgb_array"`` mode, one frame per sub-env, as Gymnasium's vector envs give them
        (so that its vector ``RecordVideo`` records them): frame i is what a `CableRobotEnv` in
        sub-env i's state draws (RGB uint8, 480 × 480 × 3: pose, cable tensions, reference path,
        target, time). Drawing costs a few milliseconds per frame; `render_tiles` draws an
        overview of the first few sub-envs in one image. None in any other mode.
        """
        if self.render_mode != "rgb_array":
            return None
        from cablegym.rendering import draw_robots

        renderer = self._frame_renderer(2 * RENDER_TILE_SIZE)
        tensions = decode_info(self._last_info)["tension"]
        return tuple(draw_robots(renderer, self._core, tensions, self._options["episode_time"]))

    def render_tiles(self) -> np.ndarray | None:
        """In ``"rgb_array"`` mode, one RGB image (uint8, rows × columns × 3) tiling the first
        min(num_envs, `MAX_RENDER_TILES` = 16) sub-envs row by row in a near-square grid (4 × 4
        for 16), each a `RENDER_TILE_SIZE` = 240 px square frame (pose, cable tensions, target,
        time); empty cells of the grid are white. A batch of one robot gives one 480 px frame.
        None in any other mode.
        """
        if self.render_mode != "rgb_array":
            return None
        from cablegym.rendering import draw_robot

        count = min(self.num_envs, MAX_RENDER_TILES)
        size = 2 * RENDER_TILE_SIZE if count == 1 else RENDER_TILE_SIZE
        renderer = self._frame_renderer(size)
        columns = math.ceil(math.sqrt(count))
        rows = math.ceil(count / columns)
        image = np.full((rows * size, columns * size, 3), 255, dtype=np.uint8)
        tensions = decode_info(self._last_info)["tension"]
        for i in range(count):
            frame = draw_robot(renderer, self._core, i, tensions[i])
            r, c = divmod(i, columns)
            image[r * size : (r + 1) * size, c * size : (c + 1) * size] = frame
        return image

    def _frame_renderer(self, size: int) -> CableRobotRenderer:
        """The renderer of ``size`` px square frames of this env's robot (made on first use)."""
        renderer = self._renderers.get(size)
        if renderer is None:
            from cablegym.rendering import robot_renderer

            renderer = self._renderers[size] = robot_renderer(self._core.config, size)
        return renderer

    def close_extras(self, **kwargs: Any) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers = {}

    def _masses(self, value: Any) -> np.ndarray:
        """reset's ``options["mass"]`` as a (num_envs,) float64 array; a number is every
        sub-env's (as ``options={"mass": 3.0}`` is a single env's)."""
        expected = f"a number or an array of shape (num_envs,) = ({self.num_envs},)"
        try:
            mass = np.asarray(value)
        except (TypeError, ValueError):  # a ragged list
            raise TypeError(f"option mass must be {expected} of numbers") from None
        if mass.dtype.kind not in "fiu":
            raise TypeError(f"option mass must be {expected} of numbers, got dtype {mass.dtype}")
        if mass.ndim == 0:
            mass = np.full(self.num_envs, mass)
        if mass.shape != (self.num_envs,):
            raise _core.InvalidShapeError(f"option mass must be {expected}, got shape {mass.shape}")
        return np.ascontiguousarray(mass, dtype=np.float64)

    def _masks(self, mask: np.ndarray) -> dict[str, np.ndarray]:
        # One array per key, as Gymnasium's own vector envs give them: a caller that edits one
        # mask must not edit the others (or the reset_mask it passed).
        return {key: mask.copy() for key in _MASK_KEYS}

    def _metrics(self, done: np.ndarray) -> dict[str, Any]:
        """``episode_metrics`` of the finished episodes, batched as Gymnasium batches a dict."""
        if not done.any():
            return {}
        batched: dict[str, np.ndarray] = {}
        for i in np.flatnonzero(done):
            for k, v in self._core.episode_metrics(int(i)).items():
                batched.setdefault(k, np.zeros(self.num_envs, dtype=type(v)))[i] = v
        return {
            "episode_metrics": batched | {f"_{k}": done.copy() for k in batched},
            "_episode_metrics": done.copy(),
        }
