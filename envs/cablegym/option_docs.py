"""The Arguments table of `CableRobotEnv`'s docstring, generated from `OPTION_SPECS`.

    python -m cablegym.option_docs

rewrites the table in envs/cablegym/env.py; tests/test_docs_and_defaults.py checks that the
committed docstring holds what this module generates.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from cablegym.config import OPTION_SPECS


def _number(x: float) -> str:
    """``x`` as a table shows it: 0.05, 60, 1e4, 1e-5, ∞."""
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x == 0 or 1e-3 <= abs(x) < 1e4:
        return f"{x:g}"
    mantissa, exponent = f"{x:e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def _valid(spec: dict[str, Any]) -> str | None:
    """The bounds of each of the option's numbers, in words."""
    if spec["bounds"] is None:
        return None
    lo, hi, lo_open, hi_open = spec["bounds"]
    if math.isinf(hi) and hi_open:
        if math.isinf(lo):
            return "finite"
        if lo == 0:
            return "> 0" if lo_open else "≥ 0"
    return f"in {'(' if lo_open else '['}{_number(lo)}, {_number(hi)}{')' if hi_open else ']'}"


_TYPES = {
    "choice": "str",
    "number": "float",
    "integer": "int",
    "bool": "bool",
    "triple": "float or 3 floats",
    "pair": "(float, float)",
    "range": "float or (float, float)",
    "rows": "array, path or None",
    "points": "4 points (x, y)",
}


def _literal(value: Any) -> str:
    return f'"{value}"' if isinstance(value, str) else repr(value)


def arguments_table() -> list[str]:
    """The rows of the Arguments table of `CableRobotEnv`'s docstring: one per `OPTION_SPECS`
    entry, then ``render_mode``; the description is the option's doc line with its unit, the
    valid range of each of its numbers, and whether it is drawn per episode.
    ``python -m cablegym.option_docs`` writes them into env.py; a test checks that they are
    there."""
    rows = [
        "| Parameter | Type | Default | Description |",
        "|-----------|------|---------|-------------|",
    ]
    for spec in OPTION_SPECS:
        kind = _TYPES[spec["kind"]]
        if spec["none_default"] and spec["kind"] == "choice":
            kind = "str or None"
        notes = [n for n in (spec["unit"], _valid(spec)) if n]
        if spec["per_episode"]:
            notes.append(
                "(lo, hi): drawn per episode" if spec["kind"] == "range" else "per episode"
            )
        description = spec["doc"] + (f" ({'; '.join(notes)})" if notes else "") + "."
        default = _literal(spec["default"])
        rows.append(f"| `{spec['name']}` | {kind} | `{default}` | {description} |")
    rows.append(
        '| `render_mode` | str or None | `None` | `"rgb_array"` (`render()` returns the frame) or '
        '`"human"` (a matplotlib window; without a display it warns once and draws nothing). |'
    )
    return rows


def write_arguments_table(path: Path) -> bool:
    """Replace the Arguments table in the docstring of ``path`` (env.py) with `arguments_table`;
    whether it changed."""
    text = path.read_text()
    head, rest = text.split("    ## Arguments\n", 1)
    table, tail = rest.split("\n\n", 1)
    new = "\n".join(f"    {row}" for row in arguments_table())
    path.write_text(f"{head}    ## Arguments\n{new}\n\n{tail}")
    return new != table


if __name__ == "__main__":
    target = Path(__file__).with_name("env.py")
    print(f"{target}: {'rewritten' if write_arguments_table(target) else 'unchanged'}")
