"""agents.report: the committed results tables are what the committed evaluation JSON gives."""

import json

import pytest
from agents import report


def test_the_committed_tables_are_what_the_committed_results_json_gives():
    # docs/data/results.json is distilled from `python -m agents.main --full`'s output; README.md's
    # headline and docs/results.md's tables are generated from it. Regenerate with
    # `python -m agents.report results/` (after the run) or `python -m agents.report`.
    data = json.loads(report.DATA.read_text())
    for path in report.DOCUMENTS:
        assert report.MARKER.search(path.read_text()), f"{path} has no generated region"
    stale = report.write_documents(data, check=True)
    assert stale == [], f"{stale}: stale tables; rewrite them with python -m agents.report"
    # Every region is somewhere, and the headline names every learned policy.
    text = "".join(p.read_text() for p in report.DOCUMENTS)
    for name in report.REGIONS:
        assert f"<!-- results:{name} -->" in text, name
    for policy in data["learned"]:
        assert f"agents/zoo/{policy}/README.md" in report.headline(data)


def records(policy, task, mass, rmse, chattering, n=4, slack=0, energy=10.0):
    """n per-episode records with the given means (the spread alternates about them)."""
    return [
        {
            "policy": policy,
            "task": task,
            "mass": mass,
            "condition": "nominal",
            "episode": i,
            "rmse_pos_mm": rmse * (1 + 0.01 * (-1) ** i),
            "rmse_phi_mrad": 0.1,
            "max_err_pos_mm": 1.0,
            "min_tension_n": 5.0,
            "slack_events": slack if i == 0 else 0,
            "slack_time_s": 0.0,
            "chattering": chattering,
            "energy_j": energy,
            "max_tension_n": 40.0,
        }
        for i in range(n)
    ]


@pytest.fixture
def results(tmp_path):
    """A fake agents.main output: policy p beats smc_integral on the realistic plant in every
    cell but one (more chattering at 3.5 kg) and meets target (a) only on circle at 1.5 kg; on
    the tension target, smc_eso_steep meets it everywhere and p nowhere (its error is above half
    the floor baseline's), smc_integral slackens at 2.5 kg."""
    out = tmp_path / "results"
    run = {"command": "python -m agents.main --full", "full": True, "episodes": 4}
    run |= {"realistic_episodes": 4, "seed": 0, "episode_time": None}
    parts = {"seed_experiments": [], "residual": [], "realistic": []}
    for mass in (1.5, 2.5, 3.5):
        parts["seed_experiments"] += records("smc", "step_x", mass, 1.0, 0.001)
        for task in ("circle", "random", "custom"):
            parts["residual"] += records("smc", task, mass, 2.0, 0.001)
            parts["residual"] += records("smc_integral", task, mass, 0.3, 0.001)
            good = task == "circle" and mass == 1.5
            parts["residual"] += records("p", task, mass, 0.05 if good else 0.2, 0.001)
        for task in ("circle", "random"):
            parts["realistic"] += records("smc", task, mass, 3.0, 0.1)
            slack = 1 if mass == 2.5 else 0
            parts["realistic"] += records("smc_integral", task, mass, 0.4, 0.1, slack=slack)
            parts["realistic"] += records("p", task, mass, 0.38, 0.11 if mass == 3.5 else 0.099)
            parts["realistic"] += records("smc_integral_floor", task, mass, 0.5, 0.1, energy=17.0)
            parts["realistic"] += records("smc_eso_steep", task, mass, 0.1, 0.05, energy=9.5)
    for part, recs in parts.items():
        (out / part).mkdir(parents=True)
        (out / part / "metrics.json").write_text(json.dumps(recs))
    (out / "run.json").write_text(json.dumps(run))
    return out


def test_distilled_results_give_the_verdicts_and_the_headline(results):
    data = json.loads(json.dumps(report.distill(results)))  # survives the JSON round trip
    assert data["learned"] == ["p"]
    assert report.cells_met(data["target_smc"], "p") == (1, 9)
    assert report.cells_met(data["target_realistic"], "p") == (4, 6)
    missed = [r for r in data["target_realistic"] if r["failed"]]
    assert {(r["mass"], tuple(r["failed"])) for r in missed} == {(3.5, ("chattering",))}
    assert report.cells_met(data["target_taut"], "p") == (0, 6)
    assert report.cells_met(data["target_taut"], "smc_eso_steep") == (6, 6)
    assert data["taut_classical"] == ["smc_integral_floor", "smc_eso_steep"]
    rows = report.headline(data).splitlines()
    # header, rule, smc, smc_integral, smc_integral_floor, smc_eso_steep, p
    assert [r.split(" | ")[0] for r in rows[2:]] == [
        "| `smc`",
        "| `smc_integral`",
        "| `smc_integral_floor`",
        "| `smc_eso_steep`",
        "| [`p`](agents/zoo/p/README.md)",
    ]
    p_row = rows[-1].split(" | ")
    assert p_row[-3:] == [
        "**missed**: 1 of 9 cells met (fails pos in 8)",
        "**missed**: 4 of 6 cells met (fails chattering in 2)",
        "**missed**: 0 of 6 cells met (fails pos in 6, chattering in 2) |",
    ]
    # smc is (a)'s baseline, smc_integral (b)'s, the floor the tension target's
    assert rows[2].split(" | ")[-3] == "the baseline"
    assert rows[3].split(" | ")[-2] == "the baseline"
    assert rows[4].endswith("| — | — | the baseline |")
    steep = rows[5].split(" | ")
    assert steep[1] == "—"  # not run on the rigid plant
    assert steep[-1] == "**met**: 6 of 6 cells |"
    assert "Written by `python -m agents.report`" in report.provenance(data)
    assert "the full run (`--full`)" in report.provenance(data)


def test_writing_replaces_only_the_generated_regions_and_check_finds_a_stale_one(results, tmp_path):
    data = report.distill(results)
    doc = tmp_path / "doc.md"
    doc.write_text(
        "# Title\n\nkept\n\n<!-- results:headline -->\nold table\n<!-- /results:headline -->\n"
        "\nkept too\n"
    )
    assert report.write_documents(data, (doc,), check=True) == [doc]
    assert "old table" in doc.read_text()  # --check writes nothing
    assert report.write_documents(data, (doc,)) == [doc]
    text = doc.read_text()
    assert text.startswith("# Title\n\nkept\n\n<!-- results:headline -->\n| policy |")
    assert text.endswith("<!-- /results:headline -->\n\nkept too\n")
    assert "old table" not in text
    assert report.write_documents(data, (doc,), check=True) == []
    doc.write_text(text.replace("| `smc` |", "| `smc` (edited) |"))
    assert report.write_documents(data, (doc,), check=True) == [doc]


def test_an_unknown_region_is_an_error(results):
    data = report.distill(results)
    with pytest.raises(ValueError, match="unknown results region"):
        report.render_document("<!-- results:nope -->\nx\n<!-- /results:nope -->\n", data)


def test_main_runs_the_quick_evaluation_unless_full_and_says_which(capsys):
    from agents import main

    quick, full = main.parse_args([]), main.parse_args(["--full"])
    assert (quick.full, quick.realistic_episodes) == (False, main.QUICK_REALISTIC_EPISODES)
    assert (full.full, full.realistic_episodes) == (True, main.FULL_REALISTIC_EPISODES)
    assert main.parse_args(["--realistic-episodes", "7"]).realistic_episodes == 7
    assert main.run_mode(quick).startswith("Quick run: 100 episodes")
    assert main.run_mode(full).startswith("Full run (--full): 1000 episodes")
    with pytest.raises(SystemExit):
        main.parse_args(["--full", "--realistic-episodes", "7"])
    assert "--full runs 1000" in capsys.readouterr().err


def test_check_names_a_data_file_that_is_no_mapping(tmp_path):
    """A JSON list ended in an AttributeError traceback."""
    data = tmp_path / "list.json"
    data.write_text("[1, 2]")
    with pytest.raises(SystemExit, match=f"^error: {data} is not a "):
        report.main(["--check", "--data", str(data)])
