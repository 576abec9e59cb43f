"""agents.bench_inference: the table of inference in blocks against one call, at tiny settings
(no timing is asserted)."""

import pytest
from agents import bench_inference

from helpers import markdown_rows


def test_one_row_per_policy_and_batch_with_each_block_against_one_call(tmp_path, capsys):
    out = tmp_path / "inference.md"
    argv = ["--rows", "1,70", "--blocks", "16,256", "--seconds", "0.001", "--out", str(out)]
    bench_inference.main(argv)
    text = out.read_text()
    assert text.startswith("Command: `python -m agents.bench_inference --rows 1,70")
    assert text.split("\n\n", 1)[1] in capsys.readouterr().out
    rows = markdown_rows(text)
    assert [(r["policy"], r["rows"]) for r in rows] == [
        ("ppo_hard_id", "1"),
        ("ppo_hard_id", "70"),
        ("rppo_hard_id", "1"),
        ("rppo_hard_id", "70"),
    ]
    for r in rows:
        whole = float(r["one call (µs)"].replace(",", ""))
        for column in ("blocks of 16 (µs)", "blocks of 256 (µs) (default)"):
            micros, ratio = r[column].removesuffix("×)").split(" (")
            assert float(ratio) == pytest.approx(float(micros.replace(",", "")) / whole, rel=0.02)


@pytest.mark.parametrize(
    "argv",
    [
        ["--rows", "0"],
        ["--blocks", "8,-1"],
        ["--seconds", "0"],
        ["--policies", "zoo:ppo_hard_id,smc"],
    ],
)
def test_a_count_below_one_no_time_or_a_policy_without_a_network_is_refused(argv, capsys):
    with pytest.raises(SystemExit):
        bench_inference.parse_args(argv)
    assert argv[0] in capsys.readouterr().err
