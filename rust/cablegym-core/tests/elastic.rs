//! The elastic-cable plant (MODEL.md §5): static stretch, real slack, energy, convergence to the
//! rigid plant, and the rigid-designed SMC on it.

mod common;
use common::holding;

use cablegym_core::closed_loop::{ClosedLoop, Command};
use cablegym_core::controller::{BaseController, Law};
use cablegym_core::experiment::{run, Experiment, ExperimentConfig};
use cablegym_core::kinematics::Kinematics;
use cablegym_core::params::RobotParams;
use cablegym_core::plant::{Plant, PlantKind, State};
use cablegym_core::reference::{Circle, Reference};
use cablegym_core::{Vec3, Vec4};

fn elastic(params: RobotParams) -> Plant {
    Plant::new(params, PlantKind::Elastic).unwrap()
}

#[test]
fn static_stretch_equals_tension_over_stiffness_and_holds_still() {
    let p = RobotParams::default();
    let pose = Vec3::new(0.1, -0.05, 0.05);
    let (tension, u) = holding(&p, pose);
    let mut plant = elastic(p.clone());
    let s = State::platform(pose, Vec3::zeros());
    plant.pretension(&s, &tension);
    // The drums balance the cables' pull r τ (1 + ε/2), ε = τ/EA (see `Plant::evaluate`).
    let balance = tension.map(|t| p.drum_radius * t * (1.0 + 0.5 * t / p.cable_stiffness));
    assert!(
        (balance - u).norm() < 1e-3 * u.norm(),
        "holding torques {u} vs {balance}"
    );
    let e = plant.evaluate(&s, &balance);
    assert!(
        (e.tension - tension).norm() < 1e-9,
        "{} vs {tension}",
        e.tension
    );
    assert!(
        e.acc.norm() < 1e-9 && e.drum_acc.norm() < 1e-6,
        "{} {}",
        e.acc,
        e.drum_acc
    );
    // δ = τ/k with k = EA/ℓ: the stretch is L − ℓ, and ℓ = L − δ.
    let lengths = Kinematics::at(&p, &pose).lengths;
    for i in 0..4 {
        let free = lengths[i] * p.cable_stiffness / (p.cable_stiffness + tension[i]);
        let stretch = lengths[i] - free;
        assert!((stretch - tension[i] / (p.cable_stiffness / free)).abs() < 1e-15);
    }
}

#[test]
fn a_paid_out_cable_carries_exactly_zero_tension_and_takes_up_again() {
    let p = RobotParams::default();
    let (tension, u) = holding(&p, Vec3::zeros());
    let mut plant = elastic(p);
    let mut s = State::default();
    plant.pretension(&s, &tension);
    // Cable 3 (lower left): unwind its drum for 50 ms, then wind it back in.
    let mut pay_out = u;
    pay_out[2] = -0.3;
    let mut slack_seen = false;
    for _ in 0..100 {
        s = plant.advance(&s, &pay_out, 5e-4, 1);
        slack_seen |= plant.evaluate(&s, &pay_out).tension[2] == 0.0;
    }
    assert!(slack_seen, "cable 3 should go slack");
    assert_eq!(plant.evaluate(&s, &pay_out).tension[2], 0.0);
    let mut wind_in = u;
    wind_in[2] = 0.6;
    let mut taut_again = false;
    for _ in 0..2000 {
        s = plant.advance(&s, &wind_in, 5e-4, 1);
        taut_again |= plant.evaluate(&s, &wind_in).tension[2] > 1.0;
        if taut_again {
            break;
        }
    }
    assert!(taut_again, "cable 3 should take up tension again");
}

/// Total energy including the constant motor torques' potential `u·q` (the drums feel −u).
fn total_energy(plant: &Plant, s: &State, u: &Vec4) -> f64 {
    plant.energy(s) + u.dot(&s.drum)
}

fn oscillate(damping: f64) -> Vec<f64> {
    let p = RobotParams {
        cable_damping: damping,
        viscous_friction: 0.0,
        ..Default::default()
    };
    let (tension, u) = holding(&p, Vec3::zeros());
    let mut plant = elastic(p);
    let mut s = State::platform(Vec3::zeros(), Vec3::new(0.02, -0.03, 0.1));
    plant.pretension(&State::default(), &tension);
    let mut energies = vec![total_energy(&plant, &s, &u)];
    for _ in 0..40 {
        s = plant.advance(&s, &u, 0.05, 200);
        energies.push(total_energy(&plant, &s, &u));
    }
    energies
}

#[test]
fn energy_is_conserved_without_damping_and_decays_with_it() {
    let free = oscillate(0.0);
    let drift = free.iter().map(|e| (e - free[0]).abs()).fold(0.0, f64::max);
    let swing = 0.5 * 2.5 * (0.02f64.powi(2) + 0.03f64.powi(2));
    assert!(drift < 1e-6 * swing.max(1.0), "undamped drift {drift} J");
    // Under constant torques the drums can turn with the platform without stretching the cables,
    // so only part of the initial energy is in modes the cable damping reaches.
    let damped = oscillate(50.0);
    assert!(
        damped.windows(2).all(|w| w[1] <= w[0] + 1e-12),
        "{damped:?}"
    );
    assert!(
        damped[0] - damped.last().unwrap() > 0.1 * swing,
        "{damped:?}"
    );
}

/// The circle under the rigid-designed SMC for 3 s, returning the platform path.
fn circle_path(kind: PlantKind, stiffness: f64, substeps: usize) -> Vec<Vec3> {
    // The damping ratio of the drum mode is kept at the default's (c ∝ √EA).
    let p = RobotParams {
        cable_stiffness: stiffness,
        cable_damping: 50.0 * (stiffness / 1e5).sqrt(),
        ..Default::default()
    };
    let controller = BaseController::new(
        Law::by_name("smc").unwrap(),
        Plant::new(RobotParams::default(), PlantKind::Rigid).unwrap(),
    );
    let mut lp = ClosedLoop::new(
        Plant::new(p, kind).unwrap(),
        Some(controller),
        1e-3,
        substeps,
    );
    lp.hold_in_equilibrium();
    let r = Reference::Circle(Circle::seed());
    (0..3000)
        .map(|_| lp.tick(&r, &Command::default()))
        .map(|t| t.reference.pose - t.error)
        .collect()
}

#[test]
fn elastic_plant_converges_to_the_rigid_plant_as_ea_grows() {
    let rigid = circle_path(PlantKind::Rigid, 1e5, 2);
    let gap = |ea: f64, substeps: usize| {
        let path = circle_path(PlantKind::Elastic, ea, substeps);
        path.iter()
            .zip(&rigid)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    };
    let gaps = [gap(1e5, 4), gap(1e6, 8), gap(1e7, 24)];
    assert!(gaps[0] > gaps[1] && gaps[1] > gaps[2], "{gaps:?}");
    assert!(gaps[2] < 0.2 * gaps[0], "{gaps:?}");
}

/// The figures are in docs/results.md; this guards that the rigid-designed boundary-layer SMC keeps
/// tracking the seed's circle on the default elastic plant with every cable taut.
#[test]
fn rigid_designed_smc_tracks_the_circle_on_the_default_elastic_plant() {
    let mut cfg = ExperimentConfig::new(Experiment::Circle);
    cfg.plant = PlantKind::Elastic;
    let m = run(&cfg).unwrap().metrics;
    assert!(m.rmse_pos_mm < 2.0 && m.max_err_pos_mm < 10.0, "{m:?}");
    assert!(m.min_tension_n > 0.0, "{m:?}");
}

#[test]
fn too_coarse_a_step_for_the_elastic_plant_is_an_error() {
    let mut cfg = ExperimentConfig::new(Experiment::Circle);
    cfg.plant = PlantKind::Elastic;
    cfg.control_dt = 0.01;
    cfg.substeps = 1;
    let e = run(&cfg).unwrap_err().to_string();
    assert!(e.contains("substeps") && e.contains("elastic"), "{e}");
}
