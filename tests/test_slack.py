"""Slack on every plant (MODEL.md §10: a cable is slack at a physics step when τ ≤ 0), the
tension-aware options (`tension_min`, `pretension`, the tension feedback) and the slack reward."""

from __future__ import annotations

import numpy as np
import pytest
from agents import ablation, slack_trace
from agents.baselines import BASELINES
from agents.evaluate import Scenario, run_episodes
from agents.targets import TARGETS, target_rows, target_table
from agents.tune_tension import choose
from gymnasium.vector import AutoresetMode

import cablegym
from cablegym import _core
from cablegym.config import RANDOMIZE_PRESETS
from cablegym.vector_env import CableRobotVectorEnv


def run_batch(n: int, seed: int, **kwargs):
    """Zero-residual episodes side by side to their end: per-step infos (a sub-env's entries
    after its episode ended hold NaN tensions and no slack) and final metrics."""
    env = CableRobotVectorEnv(n, autoreset_mode=AutoresetMode.NEXT_STEP, **kwargs)
    env.reset(seed=seed)
    actions = np.zeros((n, env.single_action_space.shape[0]), dtype=np.float32)
    infos, metrics = [], {}
    done = np.zeros(n, dtype=bool)
    while not done.all():
        _, _, terminated, truncated, info = env.step(actions)
        step = {k: np.array(info[k]) for k in ("tension", "slack_events", "slack_time_s")}
        step["tension"][done] = np.nan
        step["slack_events"][done] = 0
        step["slack_time_s"][done] = 0.0
        infos.append(step)
        ended = (terminated | truncated) & ~done
        for k, v in info.get("episode_metrics", {}).items():
            metrics.setdefault(k, np.zeros(n))[ended] = np.asarray(v)[ended]
        done |= terminated | truncated
    env.close()
    return infos, metrics


def test_slack_metrics_agree_with_the_per_step_tensions_on_the_realistic_plant():
    # Random references on the realistic plant under the integral SMC, from reset(seed=5): the
    # example on which an agent-step tension reading of exactly 0 N showed slack that a count of
    # negative tensions could not see.
    n = 64
    infos, m = run_batch(
        n, 5, plant="elastic", randomize="full", task="random", base="smc_integral"
    )
    step_events = sum(i["slack_events"] for i in infos)
    step_time = sum(i["slack_time_s"] for i in infos)
    np.testing.assert_array_equal(step_events, m["slack_events"])
    np.testing.assert_allclose(step_time, m["slack_time_s"], atol=1e-12)
    slack_episode = m["slack_events"] > 0
    # Every tension reading of 0 N before the last step is the state at the next step's first
    # physics step, so it is counted as slack.
    zero_read = np.any([(i["tension"] <= 0).any(axis=1) for i in infos[:-1]], axis=0)
    assert zero_read.any()
    assert not (zero_read & ~slack_episode).any()
    # The metric's own minimum tension of 0 N (at a control tick) is a slack episode too, and
    # slack time goes with the events.
    assert not ((m["min_tension_n"] <= 0) & ~slack_episode).any()
    assert ((m["slack_time_s"] > 0) == slack_episode).all()
    assert 0 < slack_episode.sum() < n


def test_a_rigid_cable_asked_to_push_is_slack_and_ends_the_episode_on_request():
    env = cablegym.CableRobotEnv(action="torque", base="none", terminate_on_slack=True)
    env.reset(seed=0)
    # Full unwinding torque on motor 0 while the others hold: the rigid model needs τ_0 < 0.
    _, _, terminated, _, info = env.step(np.array([-1.0, 0.3, 0.3, 0.3], dtype=np.float32))
    assert info["tension"][0] < 0 or info["slack_events"] > 0
    assert info["slack_events"] >= 1 and info["slack_time_s"] > 0
    assert terminated and info["termination_reason"] == "slack"
    assert info["episode_metrics"]["slack_events"] >= 1


def test_the_slack_reward_is_the_share_of_slack_physics_steps():
    env = cablegym.CableRobotEnv(
        plant="elastic", action="torque", base="none", slack_weight=3.0, tension_weight=0.0
    )
    env.reset(seed=0)
    shares = []
    for _ in range(5):
        _, reward, _, _, info = env.step(np.array([-1.0, 0.5, 0.5, 0.5], dtype=np.float32))
        share = info["reward_slack"]
        assert share == pytest.approx(info["slack_time_s"] / 0.01, abs=1e-12)
        expected = info["reward_tracking"] - 0.01 * info["reward_smooth"] - 3.0 * share
        assert reward == pytest.approx(expected, rel=1e-5, abs=1e-5)
        shares.append(share)
    assert 0 < max(shares) <= 1


@pytest.mark.parametrize("value", [0.0, 1e-300, -1.0, 2e6, float("nan")])
def test_tension_min_outside_its_range_is_an_error_naming_it(value):
    with pytest.raises(_core.InvalidParameterError, match=r"tension_min.*\[0\.001, 1e\+?6\)"):
        cablegym.CableRobotEnv(tension_min=value)


@pytest.mark.parametrize("value", [60.0, 75.0])
def test_tension_min_at_or_above_tension_max_is_refused_naming_both(value):
    with pytest.raises(_core.InvalidParameterError, match="tension_min .*below tension_max = 60 N"):
        cablegym.CableRobotEnv(tension_min=value)
    cablegym.CableRobotEnv(tension_min=value, tension_max=120.0)  # a stronger robot's floor


def test_tension_max_caps_the_planned_tensions():
    # The integral SMC's circle at 3.5 kg plans peaks up to 51 N under the default 60 N.
    def peak(**kwargs):
        metrics = cablegym.run_experiment("circle", "smc_integral", 3.5)["metrics"]
        env = cablegym.CableRobotEnv(task="circle", base="smc_integral", mass=3.5, **kwargs)
        env.reset(seed=0)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
            done = terminated or truncated
        return metrics["max_tension_n"], info["episode_metrics"]["max_tension_n"]

    experiment, default = peak()
    assert default == pytest.approx(experiment)
    _, capped = peak(tension_max=40.0)
    # The plan stays within 40 N; the plant's 1 kg heavier platform pulls up to 2 N past it.
    assert capped <= 40.0 + 3.0 and capped < default - 5.0


def test_a_higher_planning_floor_raises_the_tensions():
    def min_tension(floor: float) -> float:
        env = cablegym.CableRobotEnv(task="circle", tension_min=floor)
        env.reset(seed=0)
        low = np.inf
        for _ in range(300):
            _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
            low = min(low, info["tension"].min())
        return low

    # On the rigid plant at the nominal mass the slackest cable sits at the floor.
    assert min_tension(5.0) == pytest.approx(5.0, abs=0.5)
    assert min_tension(15.0) == pytest.approx(15.0, abs=0.5)


def test_the_pretension_action_adds_internal_tension_without_moving_the_platform():
    kwargs = {"task": "step_x", "pretension": 20.0}
    env = cablegym.CableRobotEnv(**kwargs)
    assert env.action_space.shape == (4,)
    assert env.observation_space.shape == (25 + 4,)
    rows = {}
    for a_p in (-1.0, 0.0, 0.5):
        env.reset(seed=0)
        for _ in range(200):
            _, _, _, _, info = env.step(np.array([0, 0, 0, a_p], dtype=np.float32))
        rows[a_p] = (info["tension"].copy(), info["tracking_error"].copy())
    # a_p <= 0 adds nothing: the same run; a_p = 0.5 raises the floor by 10 N.
    np.testing.assert_array_equal(rows[-1.0][0], rows[0.0][0])
    assert rows[0.5][0].min() == pytest.approx(rows[0.0][0].min() + 10.0, abs=0.5)
    np.testing.assert_allclose(rows[0.5][1], rows[0.0][1], atol=2e-4)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"pretension": -1.0}, "pretension"),
        ({"pretension": 56.0}, "pretension"),
        ({"pretension": 50.0, "tension_min": 15.0}, "pretension"),
        ({"pretension": 5.0, "action": "residual_torque"}, "pretension"),
        ({"tension_feedback_gain": -1.0}, "tension_feedback_gain"),
        ({"tension_feedback_time": 0.0}, "tension_feedback_time"),
    ],
)
def test_bad_tension_options_are_errors_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cablegym.CableRobotEnv(**kwargs)


def test_tension_feedback_cuts_slack_on_the_realistic_plant():
    kwargs = {"plant": "elastic", "randomize": "full", "task": "random", "base": "smc_integral"}
    _, plain = run_batch(32, 5, **kwargs)
    _, fed = run_batch(32, 5, tension_feedback_gain=200.0, **kwargs)
    assert plain["slack_time_s"].sum() > 0
    assert fed["slack_time_s"].sum() < 0.5 * plain["slack_time_s"].sum()


def test_the_steep_observer_smc_closes_the_circles_start_offset_before_the_metrics_window():
    # The circle starts 0.2 m from the platform. The observer SMC approaches at K/Λ = 0.4 m/s and
    # then decays at Λ = 5 1/s, so millimetres remain when the metrics' window opens at 1 s; the
    # steep one (Λ = 10 in x and φ, twice K and Φ there) has closed the offset by then, and keeps
    # the cables taut. Validation-style episodes (seed 7000, used by no reported table).
    scenario = Scenario(condition="full")
    runs = {
        name: run_episodes(BASELINES[name], "circle", 2.5, 8, 7000, scenario)
        for name in ("smc_integral_floor", "smc_eso", "smc_eso_steep")
    }
    rmse = {name: np.mean([m["rmse_pos_mm"] for m in ms]) for name, ms in runs.items()}
    assert rmse["smc_eso_steep"] < 0.5 * rmse["smc_eso"], rmse
    assert rmse["smc_eso_steep"] < 0.5 * rmse["smc_integral_floor"], rmse
    assert all(m["slack_events"] == 0 for m in runs["smc_eso_steep"])


def test_the_ablation_covers_the_full_preset_and_counts_slack_by_window():
    conditions = ablation.conditions()
    assert conditions["elastic cables alone"] == {}
    assert conditions["full"] == RANDOMIZE_PRESETS["full"]
    for group, keys in ablation.GROUPS.items():
        assert set(conditions[f"+ {group}"]) == set(keys)
        assert not set(conditions[f"full − {group}"]) & set(keys)
    base = {"base": "smc_integral", "action": "residual"}
    r = ablation.run_condition(base, conditions["full"], 16, 5, 1.0, 10.0)
    assert r["slack_episodes"] > 0
    assert max(r["slack_early"], r["slack_late"]) <= r["slack_episodes"]
    assert r["slack_episodes"] <= r["slack_early"] + r["slack_late"]
    assert r["slack_time_ms"] > 0


def test_the_tension_tuning_rule_prefers_no_slack_then_least_energy():
    scores = {
        "a": {"slack_episodes": 0.0, "energy_j": 5.0},
        "b": {"slack_episodes": 0.0, "energy_j": 4.0},
        "c": {"slack_episodes": 2.0, "energy_j": 1.0},
    }
    assert choose(scores) == "b"
    assert choose({"c": scores["c"], "d": {"slack_episodes": 1.0, "energy_j": 9.0}}) == "d"


def test_the_taut_target_checks_energy_against_the_plain_integral_smc_and_the_peak():
    def row(policy, rmse=1.0, energy=50.0, slack=0.0, peak=50.0):
        return {
            "policy": policy,
            "task": "random",
            "mass": 2.5,
            "rmse_pos_mm": rmse,
            "rmse_phi_mrad": 1.0,
            "chattering": 1e-3,
            "slack_episodes": slack,
            "energy_j": energy,
            "max_tension_n": peak,
        }

    summary = [
        row("smc_integral_floor", energy=80.0),
        row("smc_integral", energy=50.0),
        row("good", rmse=0.5, energy=55.0),
        row("hungry", rmse=0.4, energy=55.5),
        row("slacky", rmse=0.4, slack=0.001),
        row("peaky", rmse=0.4, peak=60.5),
        row("close", rmse=0.51),
    ]
    target = TARGETS["taut"]
    assert target.baselines == ("smc_integral_floor", "smc_integral")
    rows = target_rows(summary, ["good", "hungry", "slacky", "peaky", "close"], target)
    failed = {r["policy"]: r["failed"] for r in rows}
    assert failed == {
        "good": [],
        "hungry": ["energy"],
        "slacky": ["slack"],
        "peaky": ["peak tension"],
        "close": ["pos"],
    }
    table = target_table(rows, target)
    assert "energy_j / smc_integral (≤ 1.1)" in table and "| 1.1 |" in table


def test_the_slack_figure_replays_a_slack_episode_of_the_baseline_under_each_policy(tmp_path):
    policies = [BASELINES["smc_integral"], BASELINES["smc_integral_floor"]]
    found = slack_trace.find_slack_episode(policies[0], "random", 2.5, 0, 8)
    assert found is not None and 0 <= found < 8
    plain = slack_trace.slack_trace(policies[0], "random", 2.5, found)
    floor = slack_trace.slack_trace(policies[1], "random", 2.5, found)
    # The replay is the same episode: it has slack under the baseline, as found.
    assert plain.slack_events > 0 and plain.slack.max() > 0
    assert floor.slack_events < plain.slack_events
    assert plain.tension.shape == (1001, 4) and plain.time[-1] == pytest.approx(10.0)
    path, seed = slack_trace.slack_figure(policies, "random", 2.5, 0, 8, tmp_path / "s.png")
    assert seed == found and path is not None and path.stat().st_size > 10_000


def test_select_prefers_fewer_cells_with_slack_before_the_ratios():
    from pathlib import Path

    from agents.select import Candidate, best

    early = Candidate("step_1", Path("a"), 0, 6, 1.0, (), slack_cells=2)
    late = Candidate("final", Path("b"), 0, 6, 3.0, (), slack_cells=0)
    assert best([early, late]) is late
    assert (
        best([early, Candidate("final", Path("c"), 1, 6, 9.0, (), slack_cells=5)]).name == "final"
    )
