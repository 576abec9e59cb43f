"""Matplotlib rendering of the planar cable-driven robot.

`CableRobotRenderer` draws one frame of the robot as an RGB array: the frame (the convex hull
of the anchors), the anchors, the cables shaded by tension, the platform, and optionally a
reference path, a target pose and a time label. It draws off screen on one reused
`matplotlib.figure.Figure` with the Agg canvas; the static parts are drawn once and every frame
blits only the moving artists onto a saved background, so a frame costs a few milliseconds.

All lengths are in metres, angles in radians (counter-clockwise positive), tensions in newtons
and times in seconds. World frame: x to the right, y up.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import ListedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

#: Fill colour of the platform (RGB in 0..255); no other artist uses it.
PLATFORM_COLOR = (255, 127, 14)
#: Colour of a slack cable (tension <= 0), drawn dashed.
SLACK_COLOR = (214, 39, 40)
#: Colour of the target-pose marker and its heading tick.
TARGET_COLOR = (204, 0, 204)

_PLATFORM_HALF_THICKNESS = 0.025  # m, half the bar's thickness across the attachment points
_TARGET_TICK_LENGTH = 0.12  # m, length of the target's heading tick
_REFERENCE_DPI = 100.0  # dpi at a 480-pixel short side; scaled so a frame looks alike at any size
_REFERENCE_SIZE = 480.0  # px
_MIN_SIZE = 64  # px, smallest frame side
_AXES_BOX = (0.02, 0.14, 0.96, 0.85)  # robot axes in figure coordinates (left, bottom, w, h)


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _as_array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    """Return ``value`` as a finite float array of ``shape`` (``None`` matches any length).

    Raises ValueError naming ``name`` and the expected shape otherwise.
    """
    array = np.asarray(value, dtype=float)
    dims = ["K" if n is None else str(n) for n in shape]
    expected = f"({dims[0]},)" if len(dims) == 1 else f"({', '.join(dims)})"
    if array.ndim != len(shape) or any(
        n is not None and n != m for n, m in zip(shape, array.shape, strict=True)
    ):
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array


def display_backend() -> str | None:
    """The name of matplotlib's backend where it shows windows, None where it cannot (Agg,
    PDF and the other file backends, as on a machine without a display): "human" rendering
    has nothing to draw for then."""
    import matplotlib.pyplot as plt

    figure = plt.figure()
    try:
        shows = figure.canvas.required_interactive_framework is not None
    finally:
        plt.close(figure)
    return plt.get_backend() if shows else None


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """The corners of the convex hull of ``points`` (n, 2), counter-clockwise (Andrew's
    monotone chain); the frame drawn through the anchors."""
    ordered = sorted({(float(x), float(y)) for x, y in points})
    if len(ordered) <= 2:
        return np.array(ordered)

    def chain(pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in pts:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(ordered), chain(ordered[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _rotation(phi: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


class CableRobotRenderer:
    """Off-screen renderer of a planar cable robot with ``n`` cables.

    Args:
        anchors: (n, 2) frame anchor points A_i in the world frame, m.
        attachments: (n, 2) platform attachment points B_i in the platform frame, m.
        tau_max: tension at the top of the cable colour scale, N (> 0). Tensions are shaded
            from 0 N (dark purple) to ``tau_max`` (yellow-green); a cable with tension <= 0 N is
            slack and drawn dashed red.
        width: frame width, px.
        height: frame height, px.
    """

    def __init__(
        self,
        anchors: np.ndarray,
        attachments: np.ndarray,
        tau_max: float = 60.0,
        width: int = 480,
        height: int = 480,
    ) -> None:
        self._anchors = _as_array("anchors", anchors, (None, 2))
        n_cables = self._anchors.shape[0]
        if n_cables == 0:
            raise ValueError("anchors must have shape (n, 2) with n >= 1, got (0, 2)")
        self._attachments = _as_array("attachments", attachments, (n_cables, 2))
        if not (np.isfinite(tau_max) and tau_max > 0):
            raise ValueError(f"tau_max must be a positive finite number of newtons, got {tau_max}")
        for name, size in (("width", width), ("height", height)):
            if int(size) != size or size < _MIN_SIZE:
                raise ValueError(f"{name} must be an integer >= {_MIN_SIZE} pixels, got {size}")
        self._width, self._height = int(width), int(height)
        self._closed = False
        self._window: Figure | None = None
        self._image: AxesImage | None = None  # the frame shown in the window

        cmap = ListedColormap(colormaps["viridis"](np.linspace(0.0, 0.9, 256)), name="tension")
        self._tension_map = ScalarMappable(Normalize(0.0, float(tau_max), clip=True), cmap)

        # Platform outline in the platform frame: the attachments' bounding box, thickened.
        pad = np.array([0.0, _PLATFORM_HALF_THICKNESS])
        low, high = self._attachments.min(axis=0) - pad, self._attachments.max(axis=0) + pad
        self._platform_outline = np.array(
            [[low[0], low[1]], [high[0], low[1]], [high[0], high[1]], [low[0], high[1]]]
        )

        dpi = _REFERENCE_DPI * min(self._width, self._height) / _REFERENCE_SIZE
        # Half a pixel of slack: Agg truncates the figure size in pixels to an integer.
        self._figure = Figure(
            figsize=((self._width + 0.5) / dpi, (self._height + 0.5) / dpi),
            dpi=dpi,
            facecolor="white",
        )
        self._canvas = FigureCanvasAgg(self._figure)
        self._axes = self._build_static_scene()
        self._cables = [
            self._axes.add_line(Line2D([], [], linewidth=2.2, zorder=3, animated=True))
            for _ in range(n_cables)
        ]
        self._reference = self._axes.add_line(
            Line2D([], [], color="0.55", linewidth=1.0, zorder=2, animated=True)
        )
        self._platform = Polygon(
            self._platform_outline,
            closed=True,
            facecolor=_hex(PLATFORM_COLOR),
            edgecolor="0.15",
            linewidth=1.0,
            zorder=4,
            animated=True,
        )
        self._axes.add_patch(self._platform)
        self._centre = self._axes.add_line(
            Line2D([], [], marker="o", markersize=4, color="black", zorder=5, animated=True)
        )
        target = _hex(TARGET_COLOR)
        self._target_marker = self._axes.add_line(
            Line2D(
                [],
                [],
                marker="o",
                markersize=9,
                markerfacecolor="none",
                markeredgecolor=target,
                markeredgewidth=1.8,
                linestyle="none",
                zorder=6,
                animated=True,
            )
        )
        self._target_tick = self._axes.add_line(
            Line2D([], [], color=target, linewidth=1.8, zorder=6, animated=True)
        )
        self._time_label = self._axes.text(
            0.02,
            0.98,
            "",
            transform=self._axes.transAxes,
            ha="left",
            va="top",
            fontsize=9,
            family="monospace",
            zorder=7,
            animated=True,
        )
        self._dynamic = [
            self._reference,
            *self._cables,
            self._platform,
            self._centre,
            self._target_marker,
            self._target_tick,
            self._time_label,
        ]
        self._canvas.draw()  # draws everything not animated: the static background
        self._background = self._canvas.copy_from_bbox(self._figure.bbox)

    def _build_static_scene(self) -> Axes:
        """Create the axes with the frame, the anchors and the tension colour bar."""
        axes = self._figure.add_axes(_AXES_BOX)
        axes.set_axis_off()
        # The view holds the anchors and the platform at home (its attachments may reach past
        # the anchors' extent).
        extent = np.vstack([self._anchors, self._attachments])
        low, high = extent.min(axis=0), extent.max(axis=0)
        margin = 0.08 * float(np.max(high - low)) + _TARGET_TICK_LENGTH
        # Equal scale on both axes: limits in the proportion of the axes box, in pixels.
        box = np.array([_AXES_BOX[2] * self._width, _AXES_BOX[3] * self._height])
        half_span = 0.5 * box * float(np.max((high - low + 2 * margin) / box))
        centre = 0.5 * (low + high)
        axes.set_xlim(centre[0] - half_span[0], centre[0] + half_span[0])
        axes.set_ylim(centre[1] - half_span[1], centre[1] + half_span[1])
        frame = _convex_hull(self._anchors)
        axes.plot(
            np.append(frame[:, 0], frame[0, 0]),
            np.append(frame[:, 1], frame[0, 1]),
            color="0.35",
            linewidth=1.5,
            zorder=1,
        )
        axes.plot(
            self._anchors[:, 0],
            self._anchors[:, 1],
            linestyle="none",
            marker="o",
            markersize=6,
            color="black",
            zorder=6,
        )
        colorbar_axes = self._figure.add_axes((0.2, 0.06, 0.6, 0.025))
        colorbar = self._figure.colorbar(
            self._tension_map, cax=colorbar_axes, orientation="horizontal"
        )
        colorbar.set_label("cable tension (N); dashed red: slack", fontsize=8, labelpad=2)
        colorbar.ax.xaxis.set_label_position("top")
        colorbar.ax.tick_params(labelsize=7)
        return axes

    @property
    def figure(self) -> Figure:
        """The reused off-screen figure (read only; for inspection)."""
        return self._figure

    def render(
        self,
        pose: np.ndarray,
        tension: np.ndarray,
        reference_path: np.ndarray | None = None,
        target: np.ndarray | None = None,
        time: float | None = None,
    ) -> np.ndarray:
        """Draw one frame and return it as an RGB array.

        Args:
            pose: (3,) platform pose [x (m), y (m), φ (rad)].
            tension: (n,) cable tensions, N; a tension <= 0 marks the cable slack.
            reference_path: optional (K, 2) reference positions (x, y), m, drawn as a thin line.
            target: optional (3,) target pose [x (m), y (m), φ (rad)], drawn as a ring with a
                heading tick.
            time: optional simulation time, s, shown in the top-left corner.

        Returns:
            A new (height, width, 3) uint8 array.

        Raises:
            ValueError: if an argument has the wrong shape or is not finite.
            RuntimeError: if the renderer is closed.
        """
        self._check_open()
        pose = _as_array("pose", pose, (3,))
        tension = _as_array("tension", tension, (len(self._cables),))
        if reference_path is not None:
            reference_path = _as_array("reference_path", reference_path, (None, 2))
        if target is not None:
            target = _as_array("target", target, (3,))
        if time is not None and not np.isfinite(time):
            raise ValueError(f"time must be a finite number of seconds, got {time}")

        rotation = _rotation(pose[2])
        ends = pose[:2] + self._attachments @ rotation.T
        for cable, anchor, end, force in zip(
            self._cables, self._anchors, ends, tension, strict=True
        ):
            cable.set_data([anchor[0], end[0]], [anchor[1], end[1]])
            if force > 0:
                red, green, blue, _ = self._tension_map.to_rgba(force)
                cable.set_color((red, green, blue))
                cable.set_linestyle("-")
            else:
                cable.set_color(_hex(SLACK_COLOR))
                cable.set_linestyle((0, (3.0, 2.0)))
        self._platform.set_xy(pose[:2] + self._platform_outline @ rotation.T)
        self._centre.set_data([pose[0]], [pose[1]])

        self._reference.set_visible(reference_path is not None)
        if reference_path is not None:
            self._reference.set_data(reference_path[:, 0], reference_path[:, 1])
        self._target_marker.set_visible(target is not None)
        self._target_tick.set_visible(target is not None)
        if target is not None:
            tip = target[:2] + _TARGET_TICK_LENGTH * np.array(
                [np.cos(target[2]), np.sin(target[2])]
            )
            self._target_marker.set_data([target[0]], [target[1]])
            self._target_tick.set_data([target[0], tip[0]], [target[1], tip[1]])
        self._time_label.set_visible(time is not None)
        if time is not None:
            self._time_label.set_text(f"t = {time:7.3f} s")

        self._canvas.restore_region(self._background)
        for artist in self._dynamic:
            self._figure.draw_artist(artist)
        return np.asarray(self._canvas.buffer_rgba())[:, :, :3].copy()

    def show(self, frame: np.ndarray, fps: float) -> None:
        """Display ``frame`` in a matplotlib window without blocking ("human" render mode).

        Opens the window on the first call (and again if the user closed it), then updates it
        and pauses 1/fps s. Under a non-interactive backend (e.g. Agg) it does nothing.

        Args:
            frame: (H, W, 3) uint8 RGB frame, e.g. from `render`.
            fps: display rate, frames per second (> 0).

        Raises:
            ValueError: if ``frame`` is not an (H, W, 3) uint8 array or ``fps`` is not positive.
            RuntimeError: if the renderer is closed.
        """
        self._check_open()
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise ValueError(
                f"frame must be a uint8 array of shape (H, W, 3), got {frame.dtype} {frame.shape}"
            )
        if not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive finite number, got {fps}")

        import matplotlib.pyplot as plt  # only human mode needs pyplot and a GUI backend

        if (
            self._window is None
            or self._image is None
            or not plt.fignum_exists(self._window.number)
        ):
            self._window = plt.figure(figsize=(frame.shape[1] / 100, frame.shape[0] / 100))
            if self._window.canvas.manager is not None:
                self._window.canvas.manager.set_window_title("cablegym")
            axes = self._window.add_axes((0.0, 0.0, 1.0, 1.0))
            axes.set_axis_off()
            self._image = axes.imshow(frame)
        else:
            self._image.set_data(frame)
        if self._window.canvas.required_interactive_framework is not None:  # not Agg & co.
            plt.pause(1.0 / fps)

    def close(self) -> None:
        """Close the display window, if any; later calls to `render` and `show` raise."""
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window)
            self._window = self._image = None
        self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the renderer is closed")


def robot_renderer(config: dict[str, Any], size: int = 480) -> CableRobotRenderer:
    """A renderer of ``size`` px square frames of the robot of a core's ``config``: its anchors,
    attachments and ``tension_max`` (the top of the tension colours)."""
    return CableRobotRenderer(
        np.array(config["anchors"]),
        np.array(config["attachments"]),
        tau_max=config["tension_max"],
        width=size,
        height=size,
    )


def reference_path(core: Any, i: int, episode_time: float) -> np.ndarray:
    """Robot ``i``'s reference positions (400, 2) over an episode of ``episode_time`` s."""
    return core.reference_poses(i, np.linspace(0.0, episode_time, 400))[:, :2]


def draw_robot(
    renderer: CableRobotRenderer,
    core: Any,
    i: int,
    tension: np.ndarray,
    path: np.ndarray | None = None,
) -> np.ndarray:
    """Robot ``i`` of a `cablegym._core.BatchCore` as `CableRobotEnv` draws it: its pose,
    ``tension`` (N), target and time, and its `reference_path` where given."""
    pose, _, t = core.state(i)
    target = core.reference_poses(i, np.array([t]))[0]
    return renderer.render(pose, tension, reference_path=path, target=target, time=t)


def draw_robots(
    renderer: CableRobotRenderer, core: Any, tensions: np.ndarray, episode_time: float
) -> list[np.ndarray]:
    """Every robot of ``core`` as `draw_robot` draws it with its reference path over an
    episode of ``episode_time`` s, ``tensions`` (n, 4) N their last cable tensions."""
    return [
        draw_robot(renderer, core, i, tension, reference_path(core, i, episode_time))
        for i, tension in enumerate(tensions)
    ]
