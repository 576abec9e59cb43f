"""agents.tune: the integral gain's grid, its table and the rule that chooses from it."""

import json
import math
from collections import defaultdict

import numpy as np
import pytest
from agents import tune


def test_the_rule_refuses_a_gain_over_the_bound_however_low_its_mean():
    steady = tune.GainScore(10.0, [1.0, 1.0], [1.0], [0.1])
    sharp_but_failing = tune.GainScore(64.0, [0.01, 30.0], [0.01], [0.1])
    assert sharp_but_failing.geometric_mean < steady.geometric_mean
    assert tune.choose([steady, sharp_but_failing], bound=5.0) is steady
    assert tune.choose([sharp_but_failing], bound=5.0) is None


def test_a_tiny_tuning_run_chooses_what_its_metrics_say(tmp_path, capsys):
    tune.main(
        ["--gains", "6.25,40", "--rigid-episodes", "1", "--full-episodes", "2"]
        + ["--out", str(tmp_path), "--no-progress-bar"]
    )
    records = json.loads((tmp_path / "metrics.json").read_text())
    cells = defaultdict(list)
    for r in records:
        cells[(r["policy"], r["condition"], r["task"], r["mass"])].append(r["rmse_pos_mm"])
    assert len(cells) == 2 * (len(tune.RIGID_TASKS) * 5 + len(tune.FULL_TASKS) * 3)
    means = defaultdict(list)
    for (policy, _, _, _), values in cells.items():
        means[policy].append(float(np.mean(values)))
    valid = {p: v for p, v in means.items() if max(v) < 5.0}
    best = min(valid, key=lambda p: np.mean(np.log(valid[p])))
    text = (tmp_path / "tuning.md").read_text()
    assert f"chosen: Λ_I = {best.split(':')[1]} 1/s²" in text
    assert text in capsys.readouterr().out
    geo = math.exp(np.mean(np.log(means["smc_integral:40"])))
    assert "| 40 |" in text and f"{geo:.4g}" in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--gains", "40,40"], "each gain once"),
        (["--gains", ""], "at least one gain"),
        (["--full-episodes", "0"], "at least 1"),
        (["--bound", "0"], "positive"),
    ],
)
def test_bad_arguments_are_refused_by_name(argv, message, capsys):
    with pytest.raises(SystemExit):
        tune.parse_args(argv)
    assert message in capsys.readouterr().err


def test_a_gain_out_of_range_exits_naming_it():
    with pytest.raises(SystemExit, match="--gains: invalid integral_gain = -1"):
        tune.main(["--gains", "-1"])
