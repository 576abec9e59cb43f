"""Writes ``figure_eight_8s.csv`` and ``figure_eight_4s.csv``: figure-eights with rotation, the
`hard` benchmark's evaluation references, unlike the training task's.

x = 0.2 sin(2πt/T) m, y = 0.1 sin(4πt/T) m, φ = 0.15 sin(2πt/T) rad about home, at periods
T = 8 s and 4 s, each amplitude times a quintic ramp over the first two seconds (so the
reference starts at home at rest) and over the last two. At T = 4 s the platform moves at up to
0.44 m/s with accelerations up to 1.3 m/s² (the random training task reaches 0.5 m/s and
0.9 m/s²); at T = 8 s, 0.22 m/s and 0.53 m/s². Unlike the training task's sums of sinusoids the
path crosses itself and y runs at twice x's frequency. Rows every 10 ms over 10 s; run
``python -m agents.references.figure_eight`` to regenerate.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from agents.references.rounded_square import smoothstep

DURATION, RAMP, STEP = 10.0, 2.0, 0.01
AMPLITUDE = (0.2, 0.1, 0.15)
PERIODS = (8.0, 4.0)
HERE = Path(__file__).parent


def csv_path(period: float) -> Path:
    """The CSV of the figure-eight of period ``period`` s."""
    return HERE / f"figure_eight_{period:g}s.csv"


def reference_rows(period: float) -> np.ndarray:
    """Rows ``[t, x, y, phi]`` of the figure-eight of period ``period`` s."""
    t = np.round(np.arange(0.0, DURATION + STEP / 2, STEP), 9)
    envelope = smoothstep(t / RAMP) * smoothstep((DURATION - t) / RAMP)
    w = 2 * np.pi / period
    ax, ay, aphi = AMPLITUDE
    x = ax * np.sin(w * t) * envelope
    y = ay * np.sin(2 * w * t) * envelope
    phi = aphi * np.sin(w * t) * envelope
    return np.column_stack([t, x, y, phi])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dir", type=Path, default=HERE, help="folder (default: %(default)s)")
    args = parser.parse_args()
    for period in PERIODS:
        out = args.dir / csv_path(period).name
        np.savetxt(
            out, reference_rows(period), delimiter=",", header="t,x,y,phi", comments="", fmt="%.9f"
        )
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
