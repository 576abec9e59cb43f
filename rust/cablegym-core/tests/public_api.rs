//! Bad input through the lower-level public API (laws, plants, tasks, options) is an error
//! naming what is wrong, or a bounded result: never a panic (found by driving each item under
//! `catch_unwind` with out-of-range values).

use cablegym_core::batch::Batch;
use cablegym_core::controller::{IntegralGains, Law, PidGains, SmcGains};
use cablegym_core::env::{EnvConfig, Task};
use cablegym_core::options::Value;
use cablegym_core::params::RobotParams;
use cablegym_core::plant::{Plant, PlantKind};
use cablegym_core::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn a_law_with_a_negative_or_nan_integral_limit_commands_without_panicking() {
    let e = Vec3::new(0.01, -0.02, 0.003);
    for limit in [-1.0, f64::NAN] {
        let mut laws = [
            Law::Pid {
                gains: PidGains {
                    integral_limit: Vec3::repeat(limit),
                    ..PidGains::default()
                },
                integral: Vec3::zeros(),
            },
            Law::SmcIntegral {
                gains: SmcGains::boundary_layer(),
                integral_gains: IntegralGains {
                    integral_limit: Vec3::repeat(limit),
                    ..IntegralGains::default()
                },
                integral: Vec3::zeros(),
            },
        ];
        for law in &mut laws {
            // It panicked in f64::clamp (min > max, or NaN); such a bound holds the integral at 0.
            let command = law.command(&e, &Vec3::zeros(), &Vec3::zeros(), 0.001);
            assert!(command.iter().all(|v| v.is_finite()), "{command}");
            let (Law::Pid { integral, .. } | Law::SmcIntegral { integral, .. }) = law else {
                unreachable!()
            };
            assert_eq!(*integral, Vec3::zeros());
        }
    }
}

#[test]
fn a_random_task_below_its_lowest_frequency_draws_at_that_frequency() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // 0.01 Hz is below RANDOM_MIN_FREQUENCY (0.05): the draw's range was empty and panicked.
    let reference = Task::Random.reference(&mut rng, 0.01, &Vec3::repeat(0.5));
    let pose = reference.sample(7.0).pose;
    assert!(
        pose.iter().all(|v| v.is_finite() && v.abs() <= 0.25),
        "{pose}"
    );
}

#[test]
fn a_plants_mass_is_changed_within_the_masses_its_parameters_take() {
    let mut plant = Plant::new(RobotParams::default(), PlantKind::Rigid).unwrap();
    let refused = plant.set_mass(1e300).unwrap_err().to_string();
    assert!(
        refused.contains("mass") && refused.contains("1000"),
        "{refused}"
    );
    assert!(RobotParams::default().with_mass(1e300).is_err());
    plant.set_mass(1000.0).unwrap();
}

#[test]
fn timing_no_steps_is_an_error_naming_steps() {
    let mut batch = Batch::new(EnvConfig::default(), 2, 0, 1).unwrap();
    let refused = batch.time_steps(&[0.0; 6], 0).unwrap_err().to_string();
    assert!(refused.contains("steps"), "{refused}");
    assert!(batch.time_steps(&[0.0; 6], 2).unwrap() > 0.0);
}

#[test]
fn setting_the_reference_option_says_where_the_waypoints_go() {
    let mut cfg = EnvConfig::default();
    let refused = cfg
        .set("reference", Value::Numbers(vec![0.0; 4]))
        .unwrap_err()
        .to_string();
    assert!(refused.contains("Task::Custom"), "{refused}");
}
