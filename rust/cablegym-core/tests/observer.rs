//! The disturbance observer in the closed loop (`cablegym_core::observer`): on the rigid plant
//! with a mass the controller's model does not know, it estimates the lumped disturbance the
//! plain SMC leaves to its switching term, and it shrinks the SMC's error to the bound its
//! estimation lag allows.

use cablegym_core::closed_loop::{ClosedLoop, Command};
use cablegym_core::controller::{BaseController, Law, SmcGains};
use cablegym_core::kinematics::Kinematics;
use cablegym_core::observer::{mass_estimate, DisturbanceObserver};
use cablegym_core::params::RobotParams;
use cablegym_core::plant::{Plant, PlantKind, State};
use cablegym_core::reference::{Circle, Reference};
use cablegym_core::Vec3;

const TRUE_MASS: f64 = 3.5;
const BANDWIDTH: f64 = 40.0;
const BOUNDARY: f64 = 0.1;

/// The plain boundary-layer SMC (`observer` None) or the observer SMC, on the rigid plant at
/// `TRUE_MASS` (the model keeps 2.5 kg), at 1 kHz from rest at home.
fn robot(observer: bool) -> ClosedLoop {
    robot_of_mass(TRUE_MASS, observer.then_some(BANDWIDTH))
}

/// [`robot`] at a true mass of `mass` kg, with an observer of `bandwidth` rad/s if any.
fn robot_of_mass(mass: f64, bandwidth: Option<f64>) -> ClosedLoop {
    let nominal = RobotParams::default();
    let plant = Plant::new(nominal.with_mass(mass).unwrap(), PlantKind::Rigid).unwrap();
    let law = match bandwidth {
        Some(_) => Law::by_name("smc")
            .unwrap()
            .with_boundary_layer(Vec3::repeat(BOUNDARY)),
        None => Law::by_name("smc").unwrap(),
    };
    let mut c = BaseController::new(law, Plant::new(nominal, PlantKind::Rigid).unwrap());
    c.observer = bandwidth.map(|w| DisturbanceObserver::new(w, 0));
    let mut lp = ClosedLoop::new(plant, Some(c), 1e-3, 2);
    lp.state = State::platform(Vec3::zeros(), Vec3::zeros());
    lp
}

/// The disturbance estimate of `lp`'s observer.
fn estimate(lp: &ClosedLoop) -> Vec3 {
    let c = lp.controller.as_ref().unwrap();
    c.observer.as_ref().unwrap().disturbance()
}

#[test]
fn the_observer_estimates_the_disturbance_the_plain_smc_holds_against() {
    // Holding still at home, the plain SMC's command is all switching term: K·S/Φ = −d, the
    // lumped disturbance of the 1 kg mass error (gravity on the unmodelled mass).
    let hold = Reference::Step(Vec3::zeros());
    let mut smc = robot(false);
    let mut last = Vec3::zeros();
    for _ in 0..3000 {
        last = smc.tick(&hold, &Command::default()).law_cmd;
    }
    let d = -last;
    assert!(
        d.y < -3.0 && d.y > -4.5,
        "the mass error's disturbance in y: {d}"
    );
    let mut eso = robot(true);
    for _ in 0..3000 {
        eso.tick(&hold, &Command::default());
    }
    let d_hat = estimate(&eso);
    assert!((d_hat - d).norm() < 1e-3 * d.norm(), "d̂ = {d_hat}, d = {d}");
    // With the disturbance cancelled nothing is left for the surface: no steady error, where
    // the plain SMC keeps S = Φd/K, an error of Φ|d|/(KΛ) ≈ 3 mm in y.
    assert!(eso.state.pose.norm() < 1e-6, "{}", eso.state.pose);
    assert!(smc.state.pose.y.abs() > 1e-3, "{}", smc.state.pose);
}

#[test]
fn on_the_circle_the_observer_smc_stays_within_its_lag_bound_far_below_the_plain_smc() {
    let circle = Circle {
        phase: -std::f64::consts::FRAC_PI_2,
        centre: cablegym_core::Vec2::new(0.0, 0.2),
        ..Circle::seed()
    };
    let reference = Reference::Circle(circle);
    let worst = |mut lp: ClosedLoop| {
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            let t = lp.time;
            let e = lp.tick(&reference, &Command::default()).error;
            if t >= 3.0 {
                worst = worst.max(e.x.abs()).max(e.y.abs());
            }
        }
        worst
    };
    let (smc, eso) = (worst(robot(false)), worst(robot(true)));
    // Inside the boundary layer Ṡ = −(K/Φ)S + δ, δ = d − d̂, so |S| ≤ Φδ/K and |e| ≤ |S|/Λ. The
    // disturbance follows the reference's acceleration through the mass error, so it varies at
    // ḋ ≈ (ΔM/M)·RΩ³ and the observer lags it by δ = 2ḋ/ω. Coupling, the drums' inertia in the
    // effective mass and the 1 ms sampling are allowed for by a factor 4.
    let gains = SmcGains::boundary_layer();
    let omega = 2.0 * std::f64::consts::PI / circle.period;
    let ddot = (TRUE_MASS - 2.5) / TRUE_MASS * circle.radius * omega.powi(3);
    let lag = 2.0 * ddot / BANDWIDTH;
    let bound = 4.0 * BOUNDARY * lag / (gains.k.x.min(gains.k.y) * gains.lambda.x);
    assert!(eso < bound, "observer SMC: {eso} m, bound {bound} m");
    assert!(eso < 0.05 * smc, "observer SMC {eso} m, plain SMC {smc} m");
}

/// Guards the doc of `cablegym_core::observer` (and docs/hard_classical.md): the planner models
/// the drums' reflected inertia `m_r`, so the observer's mass estimate is not the true mass but
/// `m₀ (m + m_r)/(m₀ + m_r)`, pulled toward the nominal `m₀`; a bandwidth schedule's masses are
/// in those terms.
#[test]
fn the_mass_estimate_holding_still_is_pulled_toward_the_nominal_mass_by_the_drums_inertia() {
    let nominal = RobotParams::default();
    let k = Kinematics::at(&nominal, &Vec3::zeros());
    let reflected_y = nominal.reflected_inertia() * k.jacobian.column(1).norm_squared();
    assert!((reflected_y - 0.484).abs() < 1e-3, "{reflected_y} kg");
    for mass in [0.5, 1.5, 4.0] {
        let mut lp = robot_of_mass(mass, Some(80.0));
        lp.hold_in_equilibrium();
        let hold = Reference::Step(Vec3::zeros());
        let mut law_y = 0.0;
        for _ in 0..3000 {
            law_y = lp.tick(&hold, &Command::default()).law_cmd.y;
        }
        let d_y = estimate(&lp).y;
        let read = mass_estimate(nominal.mass, nominal.g(), d_y, law_y).unwrap();
        let expected = nominal.mass * (mass + reflected_y) / (nominal.mass + reflected_y);
        assert!(
            (read - expected).abs() < 1e-3 * expected,
            "{mass} kg: estimate {read}, expected {expected}"
        );
        // Not the true mass: 0.82 kg for 0.5, 3.76 kg for 4.0.
        assert!((read - mass).abs() > 0.05, "{mass} kg read as {read}");
    }
}
