"""Figures of an evaluation: the analogues of the seed's Figures 3–9 and a metrics bar chart.

Every figure compares the policies on the same axes. Time series are one episode each, at agent
step resolution (10 ms), from t = 0; the tracking metrics' window (after ``window_start``) is
marked on the error plot.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cablegym import _core

# Which of the seed's figures each experiment's plots stand for.
SEED_FIGURES = {
    "step_x": "seed Figs. 3-4",
    "step_phi": "seed Figs. 5-6",
    "circle": "seed Figs. 7-9",
}


@dataclass
class Trace:
    """One episode: ``time`` (T,), ``pose`` and ``reference`` (T, 3), ``tension`` (T, 4)."""

    time: np.ndarray
    pose: np.ndarray
    reference: np.ndarray
    tension: np.ndarray


def _figure(
    nrows: int, ncols: int, figsize: tuple[float, float], **kwargs: Any
) -> tuple[Figure, Any]:
    """A figure on its own Agg canvas (no pyplot state) and its axes."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def _colors(names: list[str]) -> dict[str, tuple[float, ...]]:
    cmap = matplotlib.colormaps["tab10"]
    return {name: cmap(i % 10) for i, name in enumerate(names)}


def _title(task: str, mass: float, what: str) -> str:
    seed = SEED_FIGURES.get(task)
    return f"{task}, m = {mass:g} kg: {what}" + (f" ({seed})" if seed else "")


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def plot_pose(traces: dict[str, Trace], task: str, mass: float, path: Path) -> Path:
    """x, y and φ against time with the reference."""
    fig, axes = _figure(3, 1, figsize=(8, 7), sharex=True)
    colors = _colors(list(traces))
    labels = ("x (m)", "y (m)", "φ (rad)")
    first = next(iter(traces.values()))
    for k, ax in enumerate(axes):
        ax.plot(first.time, first.reference[:, k], "k--", lw=1.2, label="reference")
        for name, tr in traces.items():
            ax.plot(tr.time, tr.pose[:, k], color=colors[name], lw=1.0, label=name)
        ax.set_ylabel(labels[k])
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(_title(task, mass, "pose"))
    axes[-1].set_xlabel("t (s)")
    return _save(fig, path)


def plot_tension(traces: dict[str, Trace], task: str, mass: float, path: Path) -> Path:
    """The four cable tensions against time, with the tension floor."""
    fig, axes = _figure(2, 2, figsize=(9, 6), sharex=True)
    colors = _colors(list(traces))
    for i, ax in enumerate(axes.flat):
        for name, tr in traces.items():
            ax.plot(tr.time, tr.tension[:, i], color=colors[name], lw=1.0, label=name)
        ax.axhline(_core.TAU_MIN, color="k", ls=":", lw=1.0, label="τ_min")
        ax.set_ylabel(f"τ{i + 1} (N)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(_title(task, mass, "cable tensions"))
    return _save(fig, path)


def plot_path(traces: dict[str, Trace], task: str, mass: float, path: Path) -> Path:
    """The path in the plane (y against x) with the reference's."""
    fig, ax = _figure(1, 1, figsize=(6, 6))
    colors = _colors(list(traces))
    first = next(iter(traces.values()))
    ax.plot(first.reference[:, 0], first.reference[:, 1], "k--", lw=1.2, label="reference")
    for name, tr in traces.items():
        ax.plot(tr.pose[:, 0], tr.pose[:, 1], color=colors[name], lw=1.0, label=name)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(_title(task, mass, "path"))
    return _save(fig, path)


def plot_phi(traces: dict[str, Trace], task: str, mass: float, path: Path) -> Path:
    """φ against time, in mrad, with the reference."""
    fig, ax = _figure(1, 1, figsize=(8, 3.5))
    colors = _colors(list(traces))
    first = next(iter(traces.values()))
    ax.plot(first.time, 1e3 * first.reference[:, 2], "k--", lw=1.2, label="reference")
    for name, tr in traces.items():
        ax.plot(tr.time, 1e3 * tr.pose[:, 2], color=colors[name], lw=1.0, label=name)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("φ (mrad)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3)
    ax.set_title(_title(task, mass, "orientation"))
    return _save(fig, path)


def plot_error(
    traces: dict[str, Trace], task: str, mass: float, window_start: float, path: Path
) -> Path:
    """The position error |e_xy| in mm against time (log scale), metrics window marked."""
    fig, ax = _figure(1, 1, figsize=(8, 3.5))
    colors = _colors(list(traces))
    for name, tr in traces.items():
        err = 1e3 * np.hypot(*(tr.reference[:, :2] - tr.pose[:, :2]).T)
        ax.semilogy(tr.time, np.maximum(err, 1e-6), color=colors[name], lw=1.0, label=name)
    ax.axvline(window_start, color="k", ls=":", lw=1.0, label="metrics window starts")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("|e_xy| (mm)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncol=3)
    ax.set_title(_title(task, mass, "position error"))
    return _save(fig, path)


def plot_bars(
    summary: list[dict[str, object]],
    path: Path,
    metrics: tuple[str, ...] = ("rmse_pos_mm", "chattering"),
) -> Path:
    """Mean ``metrics`` per policy (bars) and mass (groups), one column per task, log scale."""
    tasks = list(dict.fromkeys(str(r["task"]) for r in summary))
    policies = list(dict.fromkeys(str(r["policy"]) for r in summary))
    masses = sorted({float(r["mass"]) for r in summary})  # type: ignore[arg-type]
    colors = _colors(policies)
    fig, axes = _figure(
        len(metrics), len(tasks), figsize=(3.6 * len(tasks), 3.2 * len(metrics)), squeeze=False
    )
    width = 0.8 / len(policies)
    value = {(r["policy"], r["task"], r["mass"], m): r[m] for r in summary for m in metrics}
    for row, metric in enumerate(metrics):
        for col, task in enumerate(tasks):
            ax = axes[row, col]
            for j, name in enumerate(policies):
                ys = [float(value.get((name, task, m, metric), np.nan)) for m in masses]  # type: ignore[arg-type]
                xs = np.arange(len(masses)) + (j - (len(policies) - 1) / 2) * width
                ax.bar(xs, np.maximum(ys, 1e-9), width, color=colors[name], label=name)
            ax.set_yscale("log")
            ax.set_xticks(np.arange(len(masses)), [f"{m:g} kg" for m in masses])
            ax.set_title(f"{task}: {metric}", fontsize=10)
            ax.grid(alpha=0.3, axis="y", which="both")
    axes[0, 0].legend(fontsize=7)
    return _save(fig, path)
