"""Write the results tables of docs/results.md and README.md from evaluation JSON.

    python -m agents.report results/          # distil results/ into docs/data/results.json,
                                              # then write the tables
    python -m agents.report                   # write the tables from docs/data/results.json
    python -m agents.report --check           # exit 1 where a committed table differs

``results/`` is what ``python -m agents.main --full --out results`` writes: ``run.json`` (its
command and episode counts) and the per-episode records of each part
(``seed_experiments/``, ``residual/``, ``realistic/``, each ``metrics.json``). Distilling keeps
what the tables need and is small enough to commit: each part's means per policy, task and
mass (`agents.evaluate.summarise`) and the target checks with their paired standard errors
(`agents.targets.target_rows`, computed from the per-episode records). The tables are then a
function of that file alone, so a test can hold the committed documents to it.

A document holds generated regions between marker comments,
``<!-- results:NAME -->`` and ``<!-- /results:NAME -->``; writing replaces what lies between
them and leaves the rest of the file as it is. The regions are `REGIONS`' names.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from agents.common import reports_bad_input
from agents.evaluate import markdown_table, summarise
from agents.targets import (
    SPREAD_NOTE,
    TARGET_REALISTIC,
    TARGET_SMC,
    TARGET_TAUT,
    TAUT_CHECKED_BASELINES,
    Target,
    cells_met,
    target_rows,
    target_table,
)

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "results.json"
DOCUMENTS = (ROOT / "README.md", ROOT / "docs" / "results.md")
FIGURE = ROOT / "docs" / "results.png"  # written beside the tables, not compared (matplotlib)
PARTS = ("seed_experiments", "residual", "realistic")
COMPARED = ("smc", "smc_integral")  # the baselines agents.main compares the learned ones with
# Each target's key in the distilled file: the part it is checked on and the classical
# controllers checked beside the learned policies.
CHECKS: dict[str, tuple[str, Target, tuple[str, ...]]] = {
    "target_smc": ("residual", TARGET_SMC, ()),
    "target_realistic": ("realistic", TARGET_REALISTIC, ()),
    "target_taut": ("realistic", TARGET_TAUT, TAUT_CHECKED_BASELINES),
}
FORMAT = "cablegym-results/1"
MARKER = re.compile(r"<!-- results:([a-z_-]+) -->\n(.*?)<!-- /results:\1 -->", re.DOTALL)


def distill(results: Path) -> dict[str, Any]:
    """What the tables need from an agents.main output directory ``results``."""
    run = json.loads((results / "run.json").read_text())
    data: dict[str, Any] = {"format": FORMAT, "run": run, "parts": {}}
    records_of = {}
    for part in PARTS:
        records = json.loads((results / part / "metrics.json").read_text())
        records_of[part] = records
        data["parts"][part] = summarise(records)
    policies = list(dict.fromkeys(r["policy"] for r in data["parts"]["residual"]))
    data["learned"] = [p for p in policies if p not in COMPARED]
    realistic = {r["policy"] for r in data["parts"]["realistic"]}
    # The headline's rows for the tension target's baseline and the classical controllers it is
    # checked for.
    shown = (TARGET_TAUT.baseline, *TAUT_CHECKED_BASELINES)
    data["taut_classical"] = [p for p in shown if p in realistic]
    for key, (part, target, classical) in CHECKS.items():
        summary = data["parts"][part]
        checked = data["learned"] + list(classical)
        data[key] = target_rows(summary, checked, target, records_of[part])
    return data


def _mean(summary: list[dict[str, Any]], policy: str, metric: str, digits: str) -> str:
    """The mean of ``metric`` over ``policy``'s cells, formatted; "—" where it did not run."""
    values = [r[metric] for r in summary if r["policy"] == policy]
    return f"{sum(values) / len(values):{digits}}" if values else "—"


def _verdict(rows: list[dict[str, Any]], policy: str, target: Target) -> str:
    if policy == target.baseline:
        return "the baseline"
    met, total = cells_met(rows, policy)
    if total == 0:
        return "—"
    if met == total:
        return f"**met**: {total} of {total} cells"
    failed: dict[str, int] = {}
    for r in rows:
        if r["policy"] == policy:
            for check in r["failed"]:
                failed[check] = failed.get(check, 0) + 1
    fails = ", ".join(f"{check} in {n}" for check, n in failed.items())
    return f"**missed**: {met} of {total} cells met (fails {fails})"


def headline(data: dict[str, Any]) -> str:
    """The shipped policies against smc, smc_integral and the observer SMCs: means over each
    benchmark's cells and the three targets' verdicts."""
    rigid, realistic = data["parts"]["residual"], data["parts"]["realistic"]
    n_rigid = len({(r["task"], r["mass"]) for r in rigid})
    n_real = len({(r["task"], r["mass"]) for r in realistic})
    lines = [
        f"| policy | rigid plant: rmse_pos_mm (mean of {n_rigid} cells) "
        f"| realistic plant: rmse_pos_mm (mean of {n_real} cells) | realistic plant: chattering "
        "| realistic plant: slack episodes "
        "| target (a): against smc, rigid plant | target (b): against smc_integral, realistic "
        f"plant | tension target: against {TARGET_TAUT.baseline}, realistic plant |",
        "|---|---|---|---|---|---|---|---|",
    ]
    classical = [*COMPARED, *data["taut_classical"]]
    for policy in [*classical, *data["learned"]]:
        name = (
            f"`{policy}`" if policy in classical else f"[`{policy}`](agents/zoo/{policy}/README.md)"
        )
        lines.append(
            f"| {name} | {_mean(rigid, policy, 'rmse_pos_mm', '.3g')} "
            f"| {_mean(realistic, policy, 'rmse_pos_mm', '.3g')} "
            f"| {_mean(realistic, policy, 'chattering', '.4g')} "
            f"| {_mean(realistic, policy, 'slack_episodes', '.1%')} "
            f"| {_verdict(data['target_smc'], policy, TARGET_SMC)} "
            f"| {_verdict(data['target_realistic'], policy, TARGET_REALISTIC)} "
            f"| {_verdict(data['target_taut'], policy, TARGET_TAUT)} |"
        )
    return "\n".join(lines) + "\n"


def provenance(data: dict[str, Any]) -> str:
    run = data["run"]
    mode = (
        "the full run (`--full`)"
        if run["full"]
        else "a quick run (no `--full`: its target (b) verdicts are indicative)"
    )
    return (
        f"Written by `python -m agents.report` from `docs/data/results.json`, distilled from "
        f"the output of `{run['command']}`, {mode}: {run['episodes']} episodes per policy, task "
        f"and mass on the rigid plant and {run['realistic_episodes']} on the realistic plant "
        f"(sub-env i seeded {run['seed']} + i).\n"
    )


def _target(data: dict[str, Any], key: str) -> str:
    return SPREAD_NOTE + target_table(data[key], CHECKS[key][1])


# Each region's renderer: the distilled data to the markdown between its markers.
REGIONS: dict[str, Callable[[dict[str, Any]], str]] = {
    "provenance": provenance,
    "headline": headline,
    "seed_experiments": lambda d: markdown_table(d["parts"]["seed_experiments"]),
    "residual": lambda d: markdown_table(d["parts"]["residual"]),
    "target_smc": lambda d: _target(d, "target_smc"),
    "realistic": lambda d: markdown_table(d["parts"]["realistic"]),
    "target_realistic": lambda d: _target(d, "target_realistic"),
    "target_taut": lambda d: _target(d, "target_taut"),
}


def render_document(text: str, data: dict[str, Any], relative_to: str = "") -> str:
    """``text`` with every generated region rewritten from ``data``; ``relative_to`` is the
    prefix that turns the repository's root-relative links into the document's ("../" in
    docs/)."""
    names = MARKER.findall(text)
    unknown = sorted({n for n, _ in names} - set(REGIONS))
    if unknown:
        raise ValueError(f"unknown results region(s) {unknown}; known: {sorted(REGIONS)}")

    def replace(match: re.Match[str]) -> str:
        body = REGIONS[match.group(1)](data).replace("](agents/", f"]({relative_to}agents/")
        return f"<!-- results:{match.group(1)} -->\n{body}<!-- /results:{match.group(1)} -->"

    return MARKER.sub(replace, text)


def write_documents(
    data: dict[str, Any], documents: tuple[Path, ...] = DOCUMENTS, check: bool = False
) -> list[Path]:
    """Rewrite the generated regions of ``documents`` (with ``check``, only compare); returns the
    documents whose committed text differs from what ``data`` gives."""
    stale = []
    for path in documents:
        text = path.read_text()
        where = path.resolve()
        prefix = (
            "../" * (len(where.relative_to(ROOT).parts) - 1) if where.is_relative_to(ROOT) else ""
        )
        new = render_document(text, data, prefix)
        if new != text:
            stale.append(path)
            if not check:
                path.write_text(new)
    return stale


def plot_realistic(data: dict[str, Any], path: Path) -> Path:
    """Target (b)'s ratios per cell (each learned policy's rmse_pos_mm and chattering over
    smc_integral's, ± two paired standard errors), the bound at 1."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = data["target_realistic"]
    cells = list(dict.fromkeys((r["task"], r["mass"]) for r in rows))
    fig = Figure(figsize=(8.0, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2, sharey=False)
    width = 0.8 / max(len(data["learned"]), 1)
    x = np.arange(len(cells))
    tallest = 1.2
    for ax, (key, spread, label) in zip(
        axes,
        (
            ("pos_ratio", "pos_spread", "rmse_pos_mm / smc_integral's"),
            ("chatter_ratio", "chatter_spread", "chattering / smc_integral's"),
        ),
        strict=True,
    ):
        for i, policy in enumerate(data["learned"]):
            mine = {(r["task"], r["mass"]): r for r in rows if r["policy"] == policy}
            values = [mine[c][key] for c in cells]
            errors = [mine[c][spread] or 0.0 for c in cells]
            tallest = max(tallest, *(v + e for v, e in zip(values, errors, strict=True)))
            ax.bar(
                x + (i - (len(data["learned"]) - 1) / 2) * width,
                values,
                width,
                yerr=errors,
                capsize=2,
                label=policy,
            )
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xticks(x, [f"{t}\n{m:g} kg" for t, m in cells], fontsize=8)
        ax.set_ylabel(label)
        ax.set_ylim(0.0, tallest * 1.05)  # from 0: a ratio far below 1 stays visible
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="outside lower center", ncols=4)
    n = data["run"]["realistic_episodes"]
    fig.suptitle(
        f"Target (b) on the realistic plant: below 1 beats smc_integral ({n} episodes per cell)",
        fontsize=10,
    )
    fig.savefig(path, dpi=110)
    return path


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m agents.report",
        description="Write the results tables of README.md and docs/results.md from the "
        "evaluation JSON (docs/data/results.json, or an agents.main output directory).",
    )
    parser.add_argument(
        "results",
        nargs="?",
        type=Path,
        default=None,
        help="an agents.main output directory to distil into --data first (e.g. results/)",
    )
    parser.add_argument(
        "--data",
        type=Path,
        default=DATA,
        help="the distilled results file (default: docs/data/results.json)",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 if a document's generated tables differ from --data's",
    )
    args = parser.parse_args(argv)
    if args.check and args.results is not None:
        parser.error("--check compares with --data; it takes no results directory")
    return args


@reports_bad_input
def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    if args.results is not None:
        data = distill(args.results)
        args.data.parent.mkdir(parents=True, exist_ok=True)
        args.data.write_text(json.dumps(data, indent=1) + "\n")
        print(f"wrote {args.data}")
    data = json.loads(args.data.read_text())
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SystemExit(f"error: {args.data} is not a {FORMAT} file")
    stale = write_documents(data, check=args.check)
    if not args.check:
        print(f"wrote {plot_realistic(data, FIGURE).relative_to(ROOT)}")
    for path in stale:
        print(f"{'differs' if args.check else 'wrote'}: {path.relative_to(ROOT)}")
    if args.check and stale:
        print("run: python -m agents.report", file=sys.stderr)
        raise SystemExit(1)


if __name__ == "__main__":
    main()
