"""Writes ``rounded_square.csv``: the custom evaluation reference, unlike the training task's.

One lap, in 10 s, of a 0.25 m square with 5 cm rounded corners whose left side passes through
home (x ∈ [0, 0.25] m, y ∈ [−0.125, 0.125] m), counter-clockwise from home going down; the
speed ramps up and down smoothly over the first and last second (≈ 0.1 m/s cruising, corner
acceleration ≈ 0.2 m/s²), and φ = 0.08 sin(2π·0.3 t) rad times the same ramp. Unlike the
random task's sums of sinusoids it has straight runs, curvature jumps and x up to 0.25 m off
centre. Rows every 20 ms; run ``python -m agents.references.rounded_square`` to regenerate.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

SIDE, RADIUS, DURATION, RAMP, STEP = 0.25, 0.05, 10.0, 1.0, 0.02
CSV = Path(__file__).with_name("rounded_square.csv")


def smoothstep(u: np.ndarray) -> np.ndarray:
    """The quintic 0 → 1 ramp with zero first and second derivatives at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def path_point(s: float) -> tuple[float, float]:
    """The point at arc length ``s`` (m) along the lap from home."""
    straight, half = SIDE - 2 * RADIUS, SIDE / 2
    quarter = np.pi * RADIUS / 2
    # (length, start point, unit direction) for lines; (length, centre, start angle) for arcs.
    pieces: list[tuple[str, float, tuple[float, float], tuple[float, float] | float]] = [
        ("line", straight / 2, (0.0, 0.0), (0.0, -1.0)),
        ("arc", quarter, (RADIUS, -straight / 2), np.pi),
        ("line", straight, (RADIUS, -half), (1.0, 0.0)),
        ("arc", quarter, (SIDE - RADIUS, -straight / 2), 1.5 * np.pi),
        ("line", straight, (SIDE, -straight / 2), (0.0, 1.0)),
        ("arc", quarter, (SIDE - RADIUS, straight / 2), 0.0),
        ("line", straight, (SIDE - RADIUS, half), (-1.0, 0.0)),
        ("arc", quarter, (RADIUS, straight / 2), 0.5 * np.pi),
        ("line", straight / 2, (0.0, straight / 2), (0.0, -1.0)),
    ]
    for kind, length, (px, py), how in pieces:
        if s <= length:
            if kind == "line":
                dx, dy = how  # type: ignore[misc]
                return px + dx * s, py + dy * s
            angle = float(how) + s / RADIUS  # type: ignore[arg-type]
            return px + RADIUS * np.cos(angle), py + RADIUS * np.sin(angle)
        s -= length
    return 0.0, 0.0


def reference_rows() -> np.ndarray:
    """Rows ``[t, x, y, phi]`` of the reference."""
    lap = 4 * (SIDE - 2 * RADIUS) + 2 * np.pi * RADIUS
    fine = np.linspace(0.0, DURATION, 100_001)
    ramp = smoothstep(fine / RAMP) * smoothstep((DURATION - fine) / RAMP)
    arc = np.cumsum(ramp)
    arc *= lap / arc[-1]
    t = np.round(np.arange(0.0, DURATION + STEP / 2, STEP), 9)
    xy = np.array([path_point(float(s)) for s in np.interp(t, fine, arc)])
    envelope = smoothstep(t / RAMP) * smoothstep((DURATION - t) / RAMP)
    phi = 0.08 * np.sin(2 * np.pi * 0.3 * t) * envelope
    return np.column_stack([t, xy, phi])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=CSV, help="CSV to write (default: %(default)s)")
    args = parser.parse_args()
    np.savetxt(
        args.out, reference_rows(), delimiter=",", header="t,x,y,phi", comments="", fmt="%.9f"
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
