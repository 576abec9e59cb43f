//! The seed's experiments with the seed's controllers: positive tensions, accurate tracking at the
//! nominal mass, bounded error at ±1 kg, and sign-SMC chattering.

use cablegym_core::experiment::{run, Experiment, ExperimentConfig, ExperimentResult};
use cablegym_core::metrics::FLOOR_TOLERANCE;

fn experiment(e: Experiment, controller: &str, mass: f64) -> ExperimentResult {
    let mut cfg = ExperimentConfig::new(e);
    cfg.controller = controller.to_string();
    cfg.mass = mass;
    cfg.record_trace = true;
    let r = run(&cfg).unwrap();
    assert!(!r.diverged);
    r
}

#[test]
fn smc_at_nominal_mass_keeps_the_floor_and_ends_on_target() {
    for e in Experiment::ALL {
        let r = experiment(e, "smc", 2.5);
        assert!(
            r.metrics.min_tension_n >= 5.0 - FLOOR_TOLERANCE,
            "{e:?}: {:?}",
            r.metrics
        );
        assert_eq!(r.metrics.slack_events, 0);
        let tr = r.trace.unwrap();
        let err = tr.reference.last().unwrap() - tr.pose.last().unwrap();
        assert!(
            err.xy().norm() < 1e-3,
            "{e:?}: final position error {} m",
            err.xy().norm()
        );
        assert!(
            err.z.abs() < 1e-3,
            "{e:?}: final orientation error {} rad",
            err.z
        );
    }
}

/// The bound stated in docs/results.md: with |Δm| = 1 kg the boundary-layer SMC tracks within 5 mm RMS
/// and 10 mm peak after the first second, with every cable taut.
#[test]
fn smc_with_one_kilogram_model_error_stays_taut_and_bounded() {
    for e in Experiment::ALL {
        for mass in [1.5, 3.5] {
            let m = experiment(e, "smc", mass).metrics;
            assert!(
                m.min_tension_n > 0.0 && m.slack_events == 0,
                "{e:?} {mass}: {m:?}"
            );
            assert!(
                m.rmse_pos_mm < 5.0 && m.max_err_pos_mm < 10.0,
                "{e:?} {mass}: {m:?}"
            );
            assert!(m.rmse_phi_mrad < 10.0, "{e:?} {mass}: {m:?}");
        }
    }
}

#[test]
fn pure_sign_smc_chatters_more_than_the_boundary_layer() {
    for e in Experiment::ALL {
        let sign = experiment(e, "smc_sign", 2.5).metrics.chattering;
        let layer = experiment(e, "smc", 2.5).metrics.chattering;
        assert!(
            sign > 100.0 * layer,
            "{e:?}: sign {sign} vs boundary layer {layer}"
        );
    }
}

#[test]
fn pid_follows_the_circle_with_positive_tensions() {
    let m = experiment(Experiment::Circle, "pid", 2.5).metrics;
    assert!(m.min_tension_n > 0.0 && m.rmse_pos_mm < 10.0, "{m:?}");
}

#[test]
fn unknown_controller_is_an_error_listing_the_valid_ones() {
    let mut cfg = ExperimentConfig::new(Experiment::Circle);
    cfg.controller = "lqr".into();
    let e = run(&cfg).unwrap_err().to_string();
    assert!(e.contains("smc, smc_sign, pid"), "{e}");
}

#[test]
fn invalid_mass_is_an_error_naming_the_field() {
    let mut cfg = ExperimentConfig::new(Experiment::StepX);
    cfg.mass = -1.0;
    assert!(run(&cfg).unwrap_err().to_string().contains("mass"));
}

#[test]
fn integral_gain_reaches_the_smc_integral_controller_and_no_other() {
    let rmse = |controller: &str, gain: f64| {
        let mut cfg = ExperimentConfig::new(Experiment::StepX);
        cfg.controller = controller.into();
        cfg.mass = 1.5;
        cfg.integral_gain = cablegym_core::Vec3::repeat(gain);
        run(&cfg).unwrap().metrics.rmse_pos_mm
    };
    assert!(rmse("smc_integral", 6.25) > 2.0 * rmse("smc_integral", 40.0));
    assert_eq!(rmse("smc", 6.25), rmse("smc", 40.0));
    let mut cfg = ExperimentConfig::new(Experiment::StepX);
    cfg.integral_gain = cablegym_core::Vec3::new(40.0, f64::NAN, 40.0);
    assert!(run(&cfg).unwrap_err().to_string().contains("integral_gain"));
}

/// What the integral term is for: the boundary-layer SMC keeps a steady error under a load
/// mismatch (its switching term can only act through `S ≠ 0`), the integral SMC removes it.
#[test]
fn smc_integral_removes_the_steady_error_a_load_mismatch_leaves_to_smc() {
    for mass in [1.5, 3.5] {
        let final_error = |controller: &str| {
            let tr = experiment(Experiment::StepX, controller, mass)
                .trace
                .unwrap();
            (tr.reference.last().unwrap() - tr.pose.last().unwrap())
                .xy()
                .norm()
        };
        let (smc, integral) = (final_error("smc"), final_error("smc_integral"));
        assert!(smc > 1e-3, "{mass} kg: smc's steady error is {smc} m");
        assert!(
            integral < smc / 100.0,
            "{mass} kg: smc_integral {integral} m against smc {smc} m"
        );
    }
}
