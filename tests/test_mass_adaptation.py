"""The observer SMC planning on the mass its observer estimates (``observer_mass_adaptation``)."""

from __future__ import annotations

import pytest
from agents import tune_observer
from agents.baselines import BASELINES, ObserverSmc
from agents.common import task_kwargs
from agents.evaluate import Scenario, run_episodes

import cablegym
from helpers import assert_episode_the_same_for_any_batch_and_threads

ADAPTING = "smc_eso:80-320@1.6-2+0.1/0.1/3~0.05/20/4/0.025/12"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"observer_mass_adaptation": 0.1}, "observer_mass_adaptation.*observer_bandwidth"),
        ({"observer_bandwidth": 80.0, "observer_mass_adaptation": -0.1}, "observer_mass_adapt"),
        ({"observer_bandwidth": 80.0, "observer_mass_adaptation": 200.0}, r"\[0, 100\]"),
        (
            {"observer_bandwidth": 80.0, "observer_adapted_mass_min": 2.5},
            "observer_adapted_mass_min.*observer_mass_adaptation > 0",
        ),
        (
            {
                "observer_bandwidth": 80.0,
                "observer_mass_adaptation": 0.1,
                "observer_adapted_mass_min": 8.0,
            },
            r"observer_adapted_mass_min.*7\.5",
        ),
    ],
)
def test_bad_mass_adaptations_are_errors_naming_the_option(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cablegym.CableRobotEnv(**kwargs)


def test_the_grammar_names_a_mass_adaptation_and_round_trips():
    policy = ObserverSmc.parse(ADAPTING)
    assert policy.name == ADAPTING
    assert policy.env_kwargs["observer_mass_adaptation"] == 0.1
    assert "planning on the mass it estimates" in policy.description
    assert "observer_mass_adaptation" not in BASELINES["smc_eso_id_hard"].env_kwargs
    heavy_only = ObserverSmc.parse("smc_eso:80+0.1^2.5/0.1/3")
    assert heavy_only.name == "smc_eso:80+0.1^2.5/0.1/3"
    assert heavy_only.env_kwargs["observer_adapted_mass_min"] == 2.5
    assert "at least 2.5 kg" in heavy_only.description
    with pytest.raises(ValueError, match=r"mass adaptation \+T"):
        ObserverSmc.parse("smc_eso:80+x/0.1/3")


def test_a_payload_dropped_from_a_light_platform_starts_no_limit_cycle():
    """Regression: on the hard benchmark's test episode 59 of the slow figure-eight at 1.5 kg
    (seed 2059: 5 ms delay, 1.16 kg of payload dropped at 3.25 s, leaving 0.34 kg), planning on
    the nominal 2.5 kg multiplies the loop's gain by 7.4 and `smc_eso_id_hard` oscillates at
    up to 81 N for the rest of the episode; planning on the estimated mass it tracks."""
    scenario = Scenario(condition="hard")
    errors = {
        name: run_episodes(policy, "figure8_8s", 1.5, 1, 2059, scenario)[0]
        for name, policy in (
            ("nominal", BASELINES["smc_eso_id_hard"]),
            ("adapted", ObserverSmc.parse(ADAPTING)),
        )
    }
    assert errors["nominal"]["rmse_pos_mm"] > 2.0
    assert errors["nominal"]["max_tension_n"] > 70.0
    assert errors["adapted"]["rmse_pos_mm"] < 1.0
    assert errors["adapted"]["max_tension_n"] < 40.0


def test_the_adaptation_is_the_same_for_an_episode_whatever_the_batch_and_the_threads():
    kwargs = ObserverSmc.parse(ADAPTING).env_kwargs | task_kwargs(
        "random", 1.5, condition="hard", episode_time=2.0
    )
    assert_episode_the_same_for_any_batch_and_threads(kwargs, seed=40)


def test_tune_observer_runs_each_candidate_with_each_mass_adaptation(tmp_path):
    out = tmp_path / "tuning.md"
    tune_observer.main(
        ["--condition", "full", "--bandwidths", "80", "--boundaries", "0.1", "--delays-ms", "3"]
        + ["--mass-adaptations", "0.1,0.2^2.5", "--episodes", "1", "--out", str(out)]
    )
    rows = [line.split(" | ")[0] for line in out.read_text().splitlines() if "| smc_eso:" in line]
    assert rows == ["| smc_eso:80/0.1/3", "| smc_eso:80+0.1/0.1/3", "| smc_eso:80+0.2^2.5/0.1/3"]


@pytest.mark.parametrize("adaptation", ["x", "0.1^", "0.1^2^3"])
def test_tune_observer_refuses_a_malformed_mass_adaptation(adaptation, capsys):
    with pytest.raises(SystemExit):
        tune_observer.main(["--mass-adaptations", adaptation])
    assert "--mass-adaptations takes T or T^M" in capsys.readouterr().err


def test_tune_observer_confirms_its_best_candidates_on_more_episodes(tmp_path):
    """--confirm 2 reruns the two best of three on --confirm-episodes per cell and chooses there:
    the second table holds those two, counted over the larger run's episodes."""
    out = tmp_path / "tuning.md"
    tune_observer.main(
        ["--condition", "full", "--bandwidths", "20,80,160", "--boundaries", "0.1"]
        + ["--delays-ms", "3", "--episodes", "1", "--confirm", "2", "--confirm-episodes", "2"]
        + ["--out", str(out)]
    )
    first, confirmed = out.read_text().split("confirmed on 2 episodes per cell")
    ranked = sorted(
        (line.split(" | ") for line in first.splitlines() if "| smc_eso:" in line),
        key=lambda row: (float(row[1]), float(row[2])),
    )
    finalists = [row[0] for row in ranked[:2]]
    rows = [line.split(" | ") for line in confirmed.splitlines() if "| smc_eso:" in line]
    assert sorted(row[0] for row in rows) == sorted(finalists)
    assert "of 12)" in confirmed  # 6 cells × 2 episodes
    chosen = confirmed.strip().splitlines()[-1].removeprefix("chosen: ")
    assert f"| {chosen}" in finalists
