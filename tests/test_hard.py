"""The hard benchmark (`randomize="hard"`, ``--condition hard``, the figure-eight references) and
its strongest classical baseline, the SMC with an extended-state observer (`smc_eso`)."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest
from agents import ablation, delay_probe, evaluate, tune_observer
from agents.baselines import BASELINES, ObserverSmc
from agents.common import REFERENCE_TASKS, task_kwargs, task_options
from agents.evaluate import Scenario, run_episodes
from agents.references import figure_eight
from agents.targets import TARGET_HARD, TARGETS
from agents.tune_observer import choose

import cablegym
from cablegym import _core
from cablegym.config import RANDOMIZE_PRESETS, env_options
from helpers import assert_episode_the_same_for_any_batch_and_threads, peak_reference_speed


def test_the_hard_preset_is_a_valid_config_harder_than_full_in_every_shared_range():
    hard, full = RANDOMIZE_PRESETS["hard"], RANDOMIZE_PRESETS["full"]
    _core.validate_config(env_options(randomize="hard"))
    for key in ("mass", "payload_change", "measurement_delay", "disturbance_wrench"):
        assert np.ptp(np.atleast_1d(hard[key])) >= np.ptp(np.atleast_1d(full[key])) or (
            np.max(np.abs(hard[key])) > np.max(np.abs(full[key]))
        ), key
    assert max(hard["cable_stiffness"]) <= min(full["cable_stiffness"])
    assert np.isfinite(hard["torque_limit"]) and np.isfinite(hard["torque_rate_limit"])
    # An explicit option wins over the preset.
    assert env_options(randomize="hard", mass=2.0)["mass"] == 2.0


def test_the_figure_eights_are_what_their_generator_writes():
    for period in figure_eight.PERIODS:
        path = figure_eight.csv_path(period)
        assert REFERENCE_TASKS[f"figure8_{period:g}s"] == path
        rows = np.loadtxt(path, delimiter=",", skiprows=1)
        np.testing.assert_allclose(rows, figure_eight.reference_rows(period), atol=1e-9)
        # It starts and ends at home at rest.
        np.testing.assert_allclose(rows[0, 1:], 0.0, atol=1e-12)
        np.testing.assert_allclose(rows[-1, 1:], 0.0, atol=1e-12)
    kwargs = task_kwargs("figure8_4s", 2.0, condition="hard")
    assert kwargs["task"] == "custom" and kwargs["reference"].endswith("figure_eight_4s.csv")
    assert kwargs["plant"] == "elastic" and kwargs["randomize"] == "hard"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"observer_bandwidth": -1.0}, r"observer_bandwidth"),
        ({"observer_bandwidth": 600.0}, r"observer_bandwidth.*500"),
        ({"observer_bandwidth": 40.0, "base": "none", "action": "torque"}, "observer_bandwidth"),
        ({"observer_delay": 0.003}, "observer_delay.*observer_bandwidth > 0"),
        ({"observer_bandwidth": 40.0, "observer_delay": 0.1}, "observer_delay"),
        ({"observer_ignores_residual": True}, "observer_ignores_residual.*observer_bandwidth > 0"),
        ({"friction_compensation": -0.01}, r"friction_compensation.*\[0, 10\]"),
        ({"friction_compensation": 0.02, "base": "none", "action": "torque"}, "friction_comp"),
        ({"observer_bandwidth_heavy": 240.0}, "observer_bandwidth_heavy.*observer_bandwidth > 0"),
        ({"observer_bandwidth": 80.0, "observer_bandwidth_heavy": 40.0}, r"heavy.*\[80, 500\]"),
        ({"observer_bandwidth": 80.0, "observer_bandwidth_heavy": 600.0}, "heavy.*500"),
        ({"observer_schedule_masses": (2.5, 2.0)}, "observer_schedule_masses.*light < heavy"),
        ({"observer_schedule_masses": (0.0, 2.0)}, "observer_schedule_masses"),
        ({"observer_delay_action": 0.002}, "observer_delay_action.*observer_bandwidth > 0"),
        ({"observer_bandwidth": 40.0, "observer_delay_action": -0.001}, "observer_delay_action"),
        ({"observer_bandwidth": 40.0, "observer_delay_action": 0.1}, r"delay_action.*0\.05"),
        (
            {
                "observer_bandwidth": 40.0,
                "observer_delay_action": 0.002,
                "action": "residual_torque",
            },
            "observer_delay_action.*residual_rate",
        ),
        ({"observe_delay_evidence": True}, "observe_delay_evidence.*observer_bandwidth > 0"),
        ({"observer_delay_dither": 0.05}, "observer_delay_dither.*observer_bandwidth > 0"),
        ({"observer_bandwidth": 40.0, "observer_delay_dither": -0.1}, "observer_delay_dither"),
        ({"observer_bandwidth": 40.0, "observer_delay_dither": 2.0}, r"delay_dither.*\[0, 1\]"),
        (
            {"observer_bandwidth": 40.0, "observer_delay_confidence": 10.0},
            "observer_delay_confidence.*observer_delay_dither > 0",
        ),
        (
            {
                "observer_bandwidth": 40.0,
                "observer_delay_dither": 0.05,
                "observer_delay_confidence": -1.0,
            },
            "observer_delay_confidence",
        ),
        (
            {
                "observer_bandwidth": 40.0,
                "observer_delay_dither": 0.05,
                "observer_delay_action": 0.004,
            },
            "observer_delay_dither.*observer_delay_action",
        ),
        (
            {
                "observer_bandwidth": 40.0,
                "observer_delay_dither": 0.05,
                "control_dt": 0.0002,
                "physics_dt": 0.0001,
            },
            r"observer_delay_dither.*control_dt ≥ 0\.00025",
        ),
        ({"boundary_layer": 0.0}, "boundary_layer"),
        ({"boundary_layer": (0.1, 0.1, 20.0)}, "boundary_layer"),
        ({"sliding_slope": 0.0}, r"sliding_slope.*\[0\.1, 100\]"),
        ({"switching_gain": (2.0, -5.0, 2.0)}, "switching_gain"),
    ],
)
def test_bad_observer_options_are_errors_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cablegym.CableRobotEnv(**kwargs)


def delayed_figure_eight(action: list[float], **kwargs) -> tuple[float, dict]:
    """The return and the metrics of a figure-eight at 4 kg under `randomize="hard"` with the
    sensors 5 ms late, the base smc_eso_sched_hard's, under a constant ``action``."""
    options = task_kwargs("figure8_8s", 4.0, condition="hard", episode_time=3.0)
    base = BASELINES["smc_eso_sched_hard"].env_kwargs
    env = cablegym.CableRobotEnv(**(options | base | {"measurement_delay": 0.005} | kwargs))
    env.reset(seed=3)
    total, done = 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env.step(np.array(action, dtype=np.float32))
        total, done = total + reward, terminated or truncated
    env.close()
    return total, info["episode_metrics"]


def test_the_observer_delay_action_sets_the_delay_the_observer_assumes():
    """a_d = 0.5 at 4 ms per unit: the observer assumes 3 + 2 = 5 ms, exactly as if told 5 ms;
    a_d = 0 keeps the base's 3 ms, which tracks worse against the 5 ms sensors."""
    _, told = delayed_figure_eight([0.0, 0.0, 0.0], observer_delay=0.005)
    _, own = delayed_figure_eight([0.0, 0.0, 0.0])
    _, chosen = delayed_figure_eight([0.0, 0.0, 0.0, 0.5], observer_delay_action=0.004)
    _, zero = delayed_figure_eight([0.0, 0.0, 0.0, 0.0], observer_delay_action=0.004)
    assert chosen == told and zero == own
    assert told["rmse_pos_mm"] < 0.7 * own["rmse_pos_mm"]
    # After the pretension entry when there is one.
    env = cablegym.CableRobotEnv(
        observer_bandwidth=40.0, pretension=5.0, observer_delay_action=0.004
    )
    assert env.action_space.shape == (5,)
    env.close()


def test_the_info_reports_the_true_delay_and_the_one_the_observer_assumes():
    env = cablegym.CableRobotEnv(
        **BASELINES["smc_eso_sched_hard"].env_kwargs,
        plant="elastic",
        randomize="hard",
        observer_delay_action=0.004,
    )
    true_delays = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        assert info["observer_delay"] == pytest.approx(0.003)
        for a_d, assumed in ((0.5, 0.005), (-0.25, 0.002), (0.0, 0.003)):
            _, _, _, _, info = env.step(np.array([0.0, 0.0, 0.0, a_d], dtype=np.float32))
            assert info["observer_delay"] == pytest.approx(assumed)
        true_delays.add(round(info["measurement_delay"] * 1e3, 9))
    env.close()
    # The preset draws 2-5 ms, rounded to the 1 ms control ticks.
    assert true_delays <= {2.0, 3.0, 4.0, 5.0} and len(true_delays) >= 3
    plain = cablegym.CableRobotEnv()
    assert plain.reset(seed=0)[1]["observer_delay"] == 0.0
    assert plain.reset(seed=0)[1]["measurement_delay"] == 0.0
    plain.close()


IDENTIFYING = BASELINES["smc_eso_id_hard"].env_kwargs


def test_the_dithered_observer_identifies_the_sensors_delay_and_assumes_it_from_half_a_second():
    env = cablegym.CableRobotEnv(
        **IDENTIFYING, **task_kwargs("figure8_8s", 2.75, condition="hard", episode_time=1.5)
    )
    identified = []
    for seed in range(16):
        _, info = env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
            done = terminated or truncated
            if info["time"] < 0.5 - 1e-9:
                assert info["observer_delay"] == pytest.approx(0.003)
        identified.append((info["observer_delay"], info["measurement_delay"]))
    env.close()
    assumed, true = np.array(identified).T
    assert len(set(np.round(true, 6))) >= 3
    np.testing.assert_allclose(assumed, true, atol=1e-9)


def test_identifying_the_delay_tracks_a_late_figure_eight_nearly_as_if_told():
    """5 ms late sensors at 4 kg: the fixed 3 ms observer tracks worse than one told 5 ms; the
    identifying one, told nothing, within 10 % of it."""
    _, told = delayed_figure_eight([0.0, 0.0, 0.0], observer_delay=0.005)
    _, own = delayed_figure_eight([0.0, 0.0, 0.0])
    _, identified = delayed_figure_eight([0.0, 0.0, 0.0], observer_delay_dither=0.05)
    assert identified["rmse_pos_mm"] < 0.75 * own["rmse_pos_mm"]
    assert identified["rmse_pos_mm"] < 1.1 * told["rmse_pos_mm"]


def test_the_dither_is_the_same_for_an_episode_whatever_the_batch_and_the_threads():
    kwargs = IDENTIFYING | task_kwargs("random", 2.0, condition="hard", episode_time=1.0)
    assert_episode_the_same_for_any_batch_and_threads(kwargs, seed=40)


def test_identifying_the_delay_beats_the_scheduled_observer_at_both_ends_of_the_masses():
    """smc_eso_id_hard against smc_eso_sched_hard, the same controller assuming 3 ms, on
    validation-style episodes (seed 7000) of the random task: less error at 1.5 and 4.0 kg
    (0.97× and 0.87×: more at 4.0 kg, where the heavy bandwidth makes the delay matter), no slack
    episode."""
    scenario = Scenario(condition="hard")
    for mass, bound in ((1.5, 0.99), (4.0, 0.92)):
        runs = {
            name: run_episodes(BASELINES[name], "random", mass, 8, 7000, scenario)
            for name in ("smc_eso_sched_hard", "smc_eso_id_hard")
        }
        rmse = {name: np.mean([m["rmse_pos_mm"] for m in ms]) for name, ms in runs.items()}
        assert rmse["smc_eso_id_hard"] < bound * rmse["smc_eso_sched_hard"], (mass, rmse)
        assert all(m["slack_events"] == 0 for m in runs["smc_eso_id_hard"])


def test_a_confident_identifier_keeps_its_assumption_where_velocity_noise_buries_the_dither():
    """0.3 mm/s of velocity noise at 4.0 kg (validation-style seeds): the identifier misreads the
    delay and tracks far worse than the fixed 3 ms; with observer_delay_confidence it reads
    none, keeps 3 ms and tracks about as the fixed observer does. Without noise the gate
    changes little."""
    whole = ablation.conditions("hard")["hard"]
    noise = {"velocity_noise": (0.0003, 0.0003, 0.0006)}
    gate = {"observer_delay_confidence": 10.0}

    def rmse(name: str, **extra) -> float:
        options = whole | {k: v for k, v in extra.items() if k == "velocity_noise"}
        policy = BASELINES[name].env_kwargs | {k: v for k, v in extra.items() if k in gate}
        return ablation.run_condition(policy, options, 8, 7000, 1.0, 10.0, {"mass": 4.0})[
            "rmse_pos_mm"
        ]

    fixed = rmse("smc_eso_sched_hard", **noise)
    assert rmse("smc_eso_id_hard", **noise) > 1.3 * fixed
    assert rmse("smc_eso_id_hard", **noise, **gate) < 1.1 * fixed
    clean = rmse("smc_eso_id_hard")
    assert rmse("smc_eso_id_hard", **gate) == pytest.approx(clean, rel=0.05)


def test_a_snapshot_mid_identification_continues_exactly():
    """Restored at 0.3 s (the regression under way, no estimate yet), a fresh env steps the
    dither, the identification and the episode exactly as the original does."""
    kwargs = IDENTIFYING | task_kwargs("random", 2.0, condition="hard", episode_time=1.0)
    zeros = np.zeros((2, 3), dtype=np.float32)
    original = cablegym.CableRobotVectorEnv(2, **kwargs)
    original.reset(seed=11)
    for _ in range(30):
        original.step(zeros)
    state = pickle.loads(pickle.dumps(original.snapshot()))
    resumed = cablegym.CableRobotVectorEnv(2, **kwargs)
    resumed.restore(state)
    for _ in range(70):
        expected, got = original.step(zeros), resumed.step(zeros)
        np.testing.assert_array_equal(expected[0], got[0])
        np.testing.assert_array_equal(expected[4]["observer_delay"], got[4]["observer_delay"])
    np.testing.assert_allclose(got[4]["observer_delay"], got[4]["measurement_delay"])
    original.close()
    resumed.close()


def test_the_magnitude_penalty_leaves_the_observer_delay_entry_out():
    """a_d = 0.1 (3.4 ms, still 3 ticks) changes nothing in the dynamics, and with the smoothness
    penalty off, nothing in the return: the magnitude penalty does not count it."""
    weights = {"action_weight": 1.0, "smooth_weight": 0.0, "observer_delay_action": 0.004}
    still, metrics = delayed_figure_eight([0.0, 0.0, 0.0, 0.0], **weights)
    nudged, nudged_metrics = delayed_figure_eight([0.0, 0.0, 0.0, 0.1], **weights)
    assert nudged_metrics == metrics and nudged == still
    # The residual's entries do count.
    assert delayed_figure_eight([0.1, 0.0, 0.0, 0.0], **weights)[0] < still


def steady_x_error_mm(residual_x: float, **kwargs) -> float:
    """The observer SMC's x error (mm) after 3 s of holding home on the rigid plant, under a
    constant residual ``residual_x`` (m/s²)."""
    env = cablegym.CableRobotEnv(
        task="step_x", base="smc", observer_bandwidth=80.0, residual_scale=1.0, **kwargs
    )
    env.reset(seed=0)
    for _ in range(300):
        obs, *_ = env.step(np.array([residual_x, 0.0, 0.0], dtype=np.float32))
    env.close()
    return 1e3 * 0.01 * float(obs[0])


def test_an_observer_that_ignores_the_residual_cancels_its_steady_part():
    """observer_ignores_residual: the observer counts the residual as disturbance, so a constant
    residual leaves the error of a zero one; by default the residual is a command that moves the
    robot (the sliding surface balances 0.5 m/s² with about 1 mm of error)."""
    still = steady_x_error_mm(0.0)
    assert steady_x_error_mm(0.0, observer_ignores_residual=True) == still
    assert abs(steady_x_error_mm(0.5) - still) > 0.5
    assert steady_x_error_mm(0.5, observer_ignores_residual=True) == pytest.approx(still, abs=1e-3)


@pytest.mark.parametrize(
    "spec",
    [
        "smc_eso:40/0.1",
        "smc_eso:a/0.1/0",
        "smc_eso:40/0.1/100",
        "smc_eso:40/0/0",
        "smc_eso:40/0.1/0/10",
        "smc_eso:40/0.1/0/0/2",
        "smc_eso:40/0.1/0/10/-1",
        "smc_eso:40/0.1/0/10/2/-0.01",
        "smc_eso:40/0.1/0/10/2/0.01/0",
        "smc_eso:40/0.1/0/10/2/0.01/6/1",
        "smc_eso:80-240@2/0.1/3",
        "smc_eso:80-20@2-2.5/0.1/3",
        "smc_eso:80-240@2.5-2/0.1/3",
        "smc_eso:80/0.1/3~x",
        "smc_eso:80/0.1/3~-0.05",
        "smc_eso:80/0.1~0.05/3",
    ],
)
def test_bad_observer_specs_are_value_errors(spec):
    names = "smc_eso|observer|boundary_layer|sliding_slope|switching|friction|tension_min"
    with pytest.raises(ValueError, match=names):
        ObserverSmc.parse(spec)


def test_the_observer_baseline_is_named_and_parsed_alike():
    chosen = BASELINES["smc_eso"]
    kw = chosen.env_kwargs
    same = ObserverSmc.parse(
        f"smc_eso:{kw['observer_bandwidth']:g}/{kw['boundary_layer']:g}/"
        f"{kw['observer_delay'] * 1000:g}"
    )
    assert same.env_kwargs == kw and kw["base"] == "smc"


def test_a_scheduled_observer_spec_names_its_schedule_and_sets_both_options():
    policy = ObserverSmc.parse("smc_eso:80-240@2-2.5/0.1/3/20/4/0.025/6")
    assert policy.name == "smc_eso:80-240@2-2.5/0.1/3/20/4/0.025/6"
    kw = policy.env_kwargs
    assert kw["observer_bandwidth"] == 80.0 and kw["observer_bandwidth_heavy"] == 240.0
    assert kw["observer_schedule_masses"] == (2.0, 2.5)
    assert BASELINES["smc_eso_sched_hard"].name == "smc_eso_sched_hard"
    cablegym.CableRobotEnv(**kw).close()


def test_an_identifying_observer_spec_names_its_dither_and_sets_the_option():
    policy = ObserverSmc.parse("smc_eso:80-320@1.6-2/0.1/3~0.05/20/4/0.025/12")
    assert policy.name == "smc_eso:80-320@1.6-2/0.1/3~0.05/20/4/0.025/12"
    assert policy.env_kwargs == BASELINES["smc_eso_id_hard"].env_kwargs
    assert policy.env_kwargs["observer_delay_dither"] == 0.05
    assert policy.env_kwargs["observer_delay"] == 0.003
    assert "dither of 0.05 m/s²" in policy.description
    assert "observer_delay_dither" not in ObserverSmc.parse("smc_eso:80/0.1/3").env_kwargs


def test_the_scheduled_observer_raises_its_bandwidth_on_a_heavy_platform_only():
    """smc_eso_sched_hard: at 4.0 kg on the slow figure-eight under `hard` its observer's
    bandwidth rises and it tracks with less error than smc_eso_hard at 80 rad/s; at 1.5 kg
    (estimated below 1.6 kg until a payload is added) it tracks within 10 % of it."""
    base = {"hard": BASELINES["smc_eso_hard"], "sched": BASELINES["smc_eso_sched_hard"]}
    whole = ablation.conditions("hard")["hard"]
    err = {
        (name, mass): ablation.run_condition(
            p.env_kwargs, whole, 6, 2000, 1.0, 10.0, task_options("figure8_8s") | {"mass": mass}
        )["rmse_pos_mm"]
        for name, p in base.items()
        for mass in (1.5, 4.0)
    }
    assert err["sched", 4.0] < 0.8 * err["hard", 4.0]
    assert err["sched", 1.5] == pytest.approx(err["hard", 1.5], rel=0.1)


def test_the_five_field_observer_spec_steepens_x_and_phi_only():
    policy = ObserverSmc.parse("smc_eso:160/0.05/1/10/2")
    assert policy.name == "smc_eso:160/0.05/1/10/2"
    kw = policy.env_kwargs
    assert kw["sliding_slope"] == (10.0, 5.0, 10.0)
    assert kw["switching_gain"] == (4.0, 5.0, 4.0)
    assert kw["boundary_layer"] == (0.1, 0.05, 0.1)
    assert kw["observer_delay"] == pytest.approx(0.001)
    # The three-field spec leaves the slope and the gain at the env's defaults.
    three = ObserverSmc.parse("smc_eso:1/1/1").env_kwargs
    assert not {"sliding_slope", "switching_gain"} & set(three)
    # A zero action of the env with these options is this policy (a valid configuration).
    cablegym.CableRobotEnv(**kw).close()


def test_the_six_field_observer_spec_feeds_forward_its_friction():
    policy = ObserverSmc.parse("smc_eso:80/0.1/3.5/20/4/0.02")
    assert policy.name == "smc_eso:80/0.1/3.5/20/4/0.02"
    five = ObserverSmc.parse("smc_eso:80/0.1/3.5/20/4").env_kwargs
    assert policy.env_kwargs == five | {"friction_compensation": 0.02}
    assert "friction_compensation" not in five
    floor = ObserverSmc.parse("smc_eso:80/0.1/3.5/20/4/0.02/6")
    assert floor.env_kwargs == policy.env_kwargs | {"tension_min": 6.0}


def rigid_circle_rmse_mm(**kwargs) -> float:
    """The boundary-layer SMC's rmse_pos_mm over one circle on the rigid plant."""
    env = cablegym.CableRobotEnv(task="circle", base="smc", **kwargs)
    env.reset(seed=0)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
    env.close()
    return info["episode_metrics"]["rmse_pos_mm"]


def test_friction_compensation_cancels_the_drums_coulomb_friction():
    """With the true friction fed forward the SMC tracks as on a plant without friction; with
    none, with twice it (which a sign error would give), or on a plant without friction, it
    does not."""
    clean = rigid_circle_rmse_mm()
    assert rigid_circle_rmse_mm(coulomb_friction=0.02) > 1.5 * clean
    compensated = rigid_circle_rmse_mm(coulomb_friction=0.02, friction_compensation=0.02)
    assert compensated == pytest.approx(clean, rel=0.01)
    assert rigid_circle_rmse_mm(coulomb_friction=0.02, friction_compensation=0.04) > 1.3 * clean
    assert rigid_circle_rmse_mm(friction_compensation=0.02) > 1.3 * clean


def test_the_observer_smc_cuts_the_integral_smcs_error_on_the_hard_benchmark():
    # Validation-style episodes (seed 7000, used by no reported table) of the random task at
    # both ends of the hard mass range: the observer cancels the load, delay and wrench errors
    # that the integral SMC only integrates away.
    scenario = Scenario(condition="hard")
    for mass in (1.5, 4.0):
        rmse = {
            name: np.mean(
                [
                    m["rmse_pos_mm"]
                    for m in run_episodes(BASELINES[name], "random", mass, 8, 7000, scenario)
                ]
            )
            for name in ("smc_integral", "smc_eso")
        }
        assert rmse["smc_eso"] < 0.2 * rmse["smc_integral"], (mass, rmse)


def test_the_hard_target_is_defined_on_the_strongest_observer_smc():
    # TARGET_HARD's baseline is the strongest classical controller on the hard benchmark: on
    # validation-style episodes (seed 7000, used by no reported table) the steepened observer
    # SMC tracks better than the unsteepened one at both ends of the mass range, feeding
    # forward the drums' friction removes a third of its φ error, assuming 3 ms instead of
    # the 4 ticks 3.5 ms rounds to tracks better still, and scheduling its observer's bandwidth
    # on the estimated mass better again at 4.0 kg and no worse at 1.5 kg, none with a slack
    # episode; identifying the delay is better still (below).
    assert TARGET_HARD.baseline == "smc_eso_id_hard"
    steep = BASELINES["smc_eso_steep_hard"]
    assert steep.env_kwargs == ObserverSmc.parse("smc_eso:80/0.1/3.5/20/4").env_kwargs
    fc = BASELINES["smc_eso_fc_hard"]
    assert fc.env_kwargs == ObserverSmc.parse("smc_eso:80/0.1/3.5/20/4/0.025/6").env_kwargs
    best = BASELINES["smc_eso_hard"]
    assert best.env_kwargs == ObserverSmc.parse("smc_eso:80/0.1/3/20/4/0.025/6").env_kwargs
    scenario = Scenario(condition="hard")
    sched = BASELINES["smc_eso_sched_hard"]
    parsed = ObserverSmc.parse("smc_eso:80-320@1.6-2/0.1/3/20/4/0.025/6")
    assert sched.env_kwargs == parsed.env_kwargs
    names = (
        "smc_eso",
        "smc_eso_steep_hard",
        "smc_eso_fc_hard",
        "smc_eso_hard",
        "smc_eso_sched_hard",
    )
    for mass in (1.5, 4.0):
        runs = {
            name: run_episodes(BASELINES[name], "random", mass, 8, 7000, scenario) for name in names
        }
        rmse = {name: np.mean([m["rmse_pos_mm"] for m in ms]) for name, ms in runs.items()}
        phi = {name: np.mean([m["rmse_phi_mrad"] for m in ms]) for name, ms in runs.items()}
        assert rmse["smc_eso_steep_hard"] < 0.8 * rmse["smc_eso"], (mass, rmse)
        assert rmse["smc_eso_fc_hard"] < rmse["smc_eso_steep_hard"], (mass, rmse)
        assert phi["smc_eso_fc_hard"] < 0.75 * phi["smc_eso_steep_hard"], (mass, phi)
        assert rmse["smc_eso_hard"] < rmse["smc_eso_fc_hard"], (mass, rmse)
        bound = 0.8 if mass == 4.0 else 1.02
        assert rmse["smc_eso_sched_hard"] < bound * rmse["smc_eso_hard"], (mass, rmse)
        for name in names[1:]:
            assert all(m["slack_events"] == 0 for m in runs[name]), name


def test_the_fast_random_task_moves_faster_than_the_random_task_from_the_same_seed():
    # random_fast draws the same amplitudes with frequencies up to 0.5 Hz instead of 0.3 Hz.
    for seed in (5000, 5001, 5002):
        fast, default = (
            peak_reference_speed(seed, **task_options(task)) for task in ("random_fast", "random")
        )
        assert fast > 1.2 * default, seed


def test_the_fast_validation_target_judges_hard_validation_and_the_fast_random_cells(tmp_path):
    fast, plain = TARGETS["hard_validation_fast"], TARGETS["hard_validation"]
    assert (fast.baseline, fast.pos_ratio, fast.masses) == (
        plain.baseline,
        plain.pos_ratio,
        plain.masses,
    )
    out = tmp_path / "fast"
    evaluate.main(
        ["--policies", "smc_eso_id_hard,smc_eso_sched_hard", "--tasks", "random,random_fast"]
        + ["--masses", "2.0", "--episodes", "2", "--episode-time", "2", "--condition", "hard"]
        + ["--seed", "5000", "--target", "hard_validation_fast", "--no-figures", "--out", str(out)]
    )
    records = json.loads((out / "metrics.json").read_text())
    assert {r["task"] for r in records} == {"random", "random_fast"}
    by_task = {
        task: [
            r["rmse_pos_mm"]
            for r in records
            if r["task"] == task and r["policy"] == "smc_eso_id_hard"
        ]
        for task in ("random", "random_fast")
    }
    # The same seeds, a different reference: the episodes differ.
    assert by_task["random"] != by_task["random_fast"]
    assert "random_fast" in (out / "table.md").read_text()


def test_a_hard_evaluation_on_a_figure_eight_runs_from_the_cli(tmp_path):
    out = tmp_path / "hard"
    evaluate.main(
        ["--policies", "smc_integral,smc_eso", "--tasks", "figure8_4s", "--masses", "2.0"]
        + ["--episodes", "2", "--episode-time", "3", "--condition", "hard", "--seed", "2000"]
        + ["--no-figures", "--out", str(out)]
    )
    records = json.loads((out / "metrics.json").read_text())
    assert {r["task"] for r in records} == {"figure8_4s"}
    assert {r["condition"] for r in records} == {"hard"}
    assert all(np.isfinite(r["rmse_pos_mm"]) for r in records)


def test_the_observer_tuning_rule_prefers_no_slack_then_the_lowest_error():
    scores = {
        "a": {"slack_episodes": 0.0, "rmse_pos_mm": 0.5},
        "b": {"slack_episodes": 0.0, "rmse_pos_mm": 0.4},
        "c": {"slack_episodes": 1.0, "rmse_pos_mm": 0.1},
    }
    assert choose(scores) == "b"
    assert choose({"c": scores["c"], "d": {"slack_episodes": 2.0, "rmse_pos_mm": 0.01}}) == "c"


def test_tune_observer_runs_the_steepened_candidates_on_the_tension_targets_cells(tmp_path, capsys):
    out = tmp_path / "tuning.md"
    tune_observer.main(
        ["--condition", "full", "--bandwidths", "120", "--boundaries", "0.05"]
        + ["--delays-ms", "1", "--steep", "10/2", "--episodes", "1", "--out", str(out)]
    )
    text = out.read_text()
    # One row per candidate, the three-field law and its steepened form, of 6 cells' episodes.
    assert "| smc_eso:120/0.05/1 |" in text and "| smc_eso:120/0.05/1/10/2 |" in text
    assert "slack episodes (of 6)" in text
    # The steep law closes the circle's start offset before the window opens (docs/tension.md).
    assert "chosen: smc_eso:120/0.05/1/10/2\n" in text
    assert text in capsys.readouterr().out


def test_tune_observer_runs_each_candidate_with_each_bandwidth_schedule(tmp_path):
    out = tmp_path / "tuning.md"
    tune_observer.main(
        ["--condition", "full", "--bandwidths", "80", "--boundaries", "0.1", "--delays-ms", "3"]
        + ["--schedules", "160@2-2.5,240@1.6-2", "--episodes", "1", "--out", str(out)]
    )
    rows = [line.split(" | ")[0] for line in out.read_text().splitlines() if "| smc_eso:" in line]
    assert rows == [
        "| smc_eso:80/0.1/3",
        "| smc_eso:80-160@2-2.5/0.1/3",
        "| smc_eso:80-240@1.6-2/0.1/3",
    ]


@pytest.mark.parametrize("schedule", ["240", "240@2", "x@2-2.5"])
def test_tune_observer_refuses_a_malformed_schedule(schedule, capsys):
    with pytest.raises(SystemExit):
        tune_observer.main(["--schedules", schedule])
    assert "--schedules takes W1@M0-M1" in capsys.readouterr().err


@pytest.mark.parametrize("steep", ["10", "10/2/3", "a/2"])
def test_tune_observer_refuses_a_malformed_steepness(steep, capsys):
    with pytest.raises(SystemExit):
        tune_observer.main(["--steep", steep])
    assert "--steep takes L/C pairs" in capsys.readouterr().err


def test_the_error_budget_puts_the_observer_smcs_phi_error_on_coulomb_friction_not_on_noise():
    """agents.ablation --preset hard --metric tracking: on the slow figure-eight, leaving the drums'
    Coulomb friction out of `hard` removes most of smc_eso_steep_hard's φ error, leaving the pose
    noise out changes its error by little (docs/hard_classical.md's error budget)."""
    conditions = ablation.conditions("hard")
    assert conditions["hard"] == {
        k: v for k, v in RANDOMIZE_PRESETS["hard"].items() if k != "plant"
    }
    assert "torque_limit" not in conditions["hard − motor"]
    assert "cable_damping" not in conditions["hard − stiffness"]
    task = task_options("figure8_8s") | {"mass": 2.75}
    base = BASELINES["smc_eso_steep_hard"].env_kwargs
    r = {
        name: ablation.run_condition(base, conditions[name], 8, 2000, 1.0, 10.0, task)
        for name in ("hard", "hard − coulomb", "hard − noise")
    }
    assert r["hard − coulomb"]["rmse_phi_mrad"] < 0.5 * r["hard"]["rmse_phi_mrad"]
    assert r["hard − coulomb"]["rmse_pos_mm"] < r["hard"]["rmse_pos_mm"]
    assert r["hard − noise"]["rmse_pos_mm"] == pytest.approx(r["hard"]["rmse_pos_mm"], rel=0.05)
    assert all(v["rmse_pos_mm_2se"] > 0 for v in r.values())


def test_the_tracking_ablation_writes_a_row_per_task_and_condition(tmp_path, capsys):
    out = tmp_path / "budget.md"
    ablation.main(
        ["--preset", "hard", "--metric", "tracking", "--policies", "smc_eso", "--tasks",
         "figure8_8s,figure8_4s", "--mass", "2.75", "--episodes", "2", "--episode-time", "2",
         "--delays-ms", "2", "--out", str(out)]
    )  # fmt: skip
    text = out.read_text()
    assert text.startswith("# Tracking-error ablation")
    rows = [line for line in text.splitlines() if line.startswith("| figure8_")]
    assert len(rows) == 2 * (len(ablation.conditions("hard")) + 4)
    assert "| figure8_8s | hard, delay 2 ms, observer told | " in text
    assert "| figure8_4s | hard − coulomb | " in text
    assert "smc_eso: rmse_phi_mrad" in capsys.readouterr().out


def test_an_observer_told_the_true_delay_removes_most_of_the_delays_error():
    """agents.ablation --delays-ms: with the delay as the cables' only imperfection, most of the
    steepened observer SMC's error at a 2 ms delay is its assumed 3.5 ms; told 3.5 ms, it
    tracks exactly as with its own assumption."""
    rows = ablation.delay_conditions("hard", [2.0, 3.5])
    base = BASELINES["smc_eso_steep_hard"].env_kwargs
    task = task_options("figure8_4s") | {"mass": 2.75}
    r = {
        name: ablation.run_condition(base, rows[name], 4, 2000, 1.0, 4.0, task)
        for name in rows
        if name.startswith("elastic cables")
    }
    assumed = r["elastic cables + delay 2 ms"]["rmse_pos_mm"]
    told = r["elastic cables + delay 2 ms, observer told"]["rmse_pos_mm"]
    assert told < 0.2 * assumed
    assert r["elastic cables + delay 3.5 ms, observer told"] == r["elastic cables + delay 3.5 ms"]
    assert rows["hard, delay 2 ms"]["measurement_delay"] == 0.002
    assert "observer_delay" not in rows["hard, delay 2 ms"]


def test_the_ablation_leaves_several_groups_out_and_tells_the_delay_there():
    """agents.ablation --without wrench+payload: the preset without both step disturbances, and
    with each fixed delay told to the observer; smc_eso_hard tracks better without the steps."""
    removed = ablation.removal_conditions("hard", [["wrench", "payload"]])
    options = removed["hard − wrench − payload"]
    assert "disturbance_wrench" not in options and "payload_change" not in options
    assert options["coulomb_friction"] == RANDOMIZE_PRESETS["hard"]["coulomb_friction"]
    rows = ablation.delay_conditions("hard", [2.0], [["wrench", "payload"]])
    told = rows["hard − wrench − payload, delay 2 ms, observer told"]
    assert told == options | {"measurement_delay": 0.002, "observer_delay": 0.002}
    base = BASELINES["smc_eso_hard"].env_kwargs
    task = task_options("figure8_8s") | {"mass": 2.75}
    whole = ablation.conditions("hard")["hard"]
    r = {
        name: ablation.run_condition(base, o, 6, 2000, 1.0, 10.0, task)
        for name, o in (("hard", whole), ("without", options))
    }
    assert r["without"]["rmse_pos_mm"] < r["hard"]["rmse_pos_mm"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--preset", "hard", "--without", "wrench+spin"], "no group spin in the hard preset"),
        (["--policies", "smc_eso", "--delays-ms", "60"], "[0, 50] ms"),
        (["--policies", "smc_eso", "--delays-ms", "2,x"], "comma-separated numbers"),
        (["--policies", "smc_eso,smc", "--delays-ms", "2"], "smc have none"),
        (["--tasks", "spiral"], "unknown task"),
        (["--mass", "0"], "--mass must be positive"),
        (["--metric", "energy"], "invalid choice"),
        (["--preset", "nominal"], "invalid choice"),
    ],
)
def test_the_ablation_refuses_bad_arguments_naming_them(argv, message, capsys):
    with pytest.raises(SystemExit):
        ablation.parse_args(argv)
    assert message in capsys.readouterr().err


class _FixedDelayPolicy:
    """smc_eso_sched_hard with an observer delay action held at ``a_d``."""

    name = "fixed_delay"

    def __init__(self, a_d: float) -> None:
        self.env_kwargs = BASELINES["smc_eso_sched_hard"].env_kwargs | {
            "observer_delay_action": 0.004
        }
        self.a_d = a_d

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        actions = np.zeros((len(obs), 4), dtype=np.float32)
        actions[:, 3] = self.a_d
        return actions, None


def test_the_delay_probe_reports_the_delay_each_policy_assumes_per_true_delay():
    base = delay_probe.assumed_delays(BASELINES["smc_eso_sched_hard"], "figure8_4s", 2.75, 12, 7)
    assert set(base) <= {2.0, 3.0, 4.0, 5.0} and len(base) >= 2
    assert sum(n for _, n in base.values()) == 12
    assert all(assumed == pytest.approx(3.0) for assumed, _ in base.values())
    held = delay_probe.assumed_delays(_FixedDelayPolicy(0.5), "figure8_4s", 2.75, 12, 7)
    assert held.keys() == base.keys()
    assert all(assumed == pytest.approx(5.0) for assumed, _ in held.values())
    table = delay_probe.markdown_table({"smc_eso_sched_hard": base})
    assert "| smc_eso_sched_hard |" in table and "3.00 |" in table
    # With the evidence: the fast band's implied delay grows with the sensors' at 1.5 kg.
    seen = delay_probe.assumed_delays(
        BASELINES["smc_eso_sched_hard"], "figure8_4s", 1.5, 12, 7, evidence=True
    )
    fast = {d: values[2] for d, values in seen.items()}
    assert all(len(values) == 4 for values in seen.values())
    assert fast[max(fast)] > fast[min(fast)]
    assert "fast band implies" in delay_probe.markdown_table({"smc_eso_sched_hard": seen})


def delay_evidence_after(seconds: float, delay: float) -> tuple[np.ndarray, np.ndarray]:
    """The delay-evidence entries (fast band, slow band) of smc_eso_sched_hard's observation at
    1 s and after ``seconds`` on a figure-eight at 1.5 kg under `randomize="hard"`, the sensors
    ``delay`` s late."""
    options = task_kwargs("figure8_8s", 1.5, condition="hard")
    base = BASELINES["smc_eso_sched_hard"].env_kwargs
    env = cablegym.CableRobotEnv(
        **(options | base | {"measurement_delay": delay, "observe_delay_evidence": True})
    )
    obs, _ = env.reset(seed=4)
    assert env.observation_space.shape == (25 + 3 + 2,)
    entries = []
    for step in range(int(seconds / 0.01)):
        obs, *_ = env.step(np.zeros(3, dtype=np.float32))
        if step in (98, int(seconds / 0.01) - 1):
            entries.append(obs[28:30].copy())
    env.close()
    return entries[0], entries[1]


def test_the_delay_evidence_grows_with_the_sensors_delay():
    """0 (the observer's own 3 ms) for the first second; then the fast band's estimate of a
    5 ms delay is longer than that of a 2 ms one (docs/hard_classical.md: it reads the cables' lag
    as more delay, so it is no exact measurement)."""
    early_short, short = delay_evidence_after(4.0, 0.002)
    early_long, long = delay_evidence_after(4.0, 0.005)
    assert np.all(early_short == 0.0) and np.all(early_long == 0.0)
    # Entries are (implied − 3 ms)/5 ms.
    assert long[0] - short[0] > 1.0 / 5.0
