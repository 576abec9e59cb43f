//! The plant and tension distribution against independent references: finite differences,
//! energy, the seed's printed Jacobian, and RK4's convergence order.

use cablegym_core::kinematics::Kinematics;
use cablegym_core::params::RobotParams;
use cablegym_core::plant::{Plant, PlantKind, State};
use cablegym_core::tension::{distribute, null_vector};
use cablegym_core::{Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_pose(rng: &mut ChaCha8Rng) -> Vec3 {
    Vec3::new(
        rng.random_range(-0.3..0.3),
        rng.random_range(-0.3..0.3),
        rng.random_range(-0.3..0.3),
    )
}

fn random_vel(rng: &mut ChaCha8Rng) -> Vec3 {
    Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-2.0..2.0),
    )
}

#[test]
fn jacobian_matches_finite_differences_of_cable_lengths() {
    let p = RobotParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let h = 1e-6;
    for _ in 0..200 {
        let x = random_pose(&mut rng);
        let j = Kinematics::at(&p, &x).jacobian;
        for c in 0..3 {
            let dx = Vec3::from_fn(|i, _| if i == c { h } else { 0.0 });
            let fd = (Kinematics::at(&p, &(x + dx)).lengths
                - Kinematics::at(&p, &(x - dx)).lengths)
                / (2.0 * h);
            assert!(
                (fd - j.column(c)).norm() < 1e-8,
                "column {c} at {x}: {fd} vs {}",
                j.column(c)
            );
        }
    }
}

#[test]
fn jdot_xdot_matches_finite_differences_of_j_along_the_motion() {
    let p = RobotParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let h = 1e-6;
    for _ in 0..200 {
        let (x, v) = (random_pose(&mut rng), random_vel(&mut rng));
        let k = Kinematics::at(&p, &x);
        let jp = Kinematics::at(&p, &(x + v * h)).jacobian;
        let jm = Kinematics::at(&p, &(x - v * h)).jacobian;
        let fd = (jp - jm) * v / (2.0 * h);
        let exact = k.jdot_xdot(&v);
        assert!(
            (fd - exact).norm() < 1e-6 * (1.0 + exact.norm()),
            "{fd} vs {exact}"
        );
    }
}

#[test]
fn null_vector_is_positive_and_in_the_kernel_across_the_workspace() {
    let p = RobotParams::default();
    let steps = [-0.3, -0.15, 0.0, 0.15, 0.3];
    for &x in &steps {
        for &y in &steps {
            for &phi in &[-0.3, 0.0, 0.3] {
                let j = Kinematics::at(&p, &Vec3::new(x, y, phi)).jacobian;
                let n = null_vector(&j).unwrap_or_else(|| panic!("no positive n at {x},{y},{phi}"));
                assert!((j.transpose() * n).norm() < 1e-12);
                assert!(n.iter().all(|&v| v > 0.05), "{n}");
            }
        }
    }
}

fn horizontal_plant() -> Plant {
    Plant::new(
        RobotParams {
            gravity: false,
            ..Default::default()
        },
        PlantKind::Rigid,
    )
    .unwrap()
}

#[test]
fn energy_is_conserved_without_torque_or_friction() {
    // Gravity off: with gravity and u = 0 the platform falls out of the frame within 2 s.
    let plant = horizontal_plant();
    let mut s = State::platform(Vec3::new(0.05, -0.02, 0.1), Vec3::new(0.12, -0.08, 0.3));
    let e0 = plant.energy(&s);
    for _ in 0..2000 {
        s = plant.rk4_step(&s, &Vec4::zeros(), 1e-3);
    }
    let drift = (plant.energy(&s) - e0).abs() / e0;
    assert!(drift < 1e-8, "relative energy drift {drift}");
    assert!(
        s.pose.xy().norm() > 0.1,
        "the platform should have moved: {}",
        s.pose
    );
}

#[test]
fn energy_with_gravity_is_conserved_during_a_short_fall() {
    let plant = Plant::new(RobotParams::default(), PlantKind::Rigid).unwrap();
    let mut s = State::platform(Vec3::zeros(), Vec3::new(0.2, 0.0, -0.5));
    let e0 = plant.energy(&s);
    for _ in 0..300 {
        s = plant.rk4_step(&s, &Vec4::zeros(), 1e-3);
    }
    assert!(s.pose.y < -0.2, "it should fall: {}", s.pose);
    assert!(
        (plant.energy(&s) - e0).abs() < 1e-7,
        "{} vs {e0}",
        plant.energy(&s)
    );
}

#[test]
fn rk4_error_falls_sixteen_fold_when_the_step_halves() {
    let plant = horizontal_plant();
    let s0 = State::platform(Vec3::new(0.05, -0.02, 0.1), Vec3::new(0.4, -0.3, 1.0));
    let u = Vec4::new(0.3, 0.1, 0.2, 0.25);
    let run = |dt: f64| plant.advance(&s0, &u, 0.5, (0.5 / dt).round() as usize);
    let truth = run(1e-4);
    let err = |dt: f64| {
        let s = run(dt);
        ((s.pose - truth.pose).norm_squared() + (s.vel - truth.vel).norm_squared()).sqrt()
    };
    let (e1, e2, e3) = (err(0.02), err(0.01), err(0.005));
    for ratio in [e1 / e2, e2 / e3] {
        assert!(
            (13.0..19.0).contains(&ratio),
            "ratios {} {}",
            e1 / e2,
            e2 / e3
        );
    }
}

#[test]
fn distribution_puts_the_slackest_cable_at_the_floor_and_delivers_the_command() {
    let p = RobotParams::default();
    let plant = Plant::new(p.clone(), PlantKind::Rigid).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let pose = Vec3::new(
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
        );
        let vel = random_vel(&mut rng) * 0.5;
        let acc = Vec3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-5.0..5.0),
        );
        let k = Kinematics::at(&p, &pose);
        let d = distribute(&p, &k.jacobian, &k.jdot_xdot(&vel), &vel, &acc);
        assert!(d.feasible, "at {pose} with {acc}: {}", d.tension);
        assert!((d.tension.min() - p.tau_min).abs() < 1e-9, "{}", d.tension);
        // The model itself, driven by u, must accelerate as commanded with those tensions.
        let eval = plant.evaluate(&State::platform(pose, vel), &d.u);
        assert!((eval.acc - acc).norm() < 1e-9, "{} vs {acc}", eval.acc);
        assert!((eval.tension - d.tension).norm() < 1e-9);
    }
}

#[test]
fn distribution_feeds_forward_the_models_drum_friction() {
    // A model with viscous and Coulomb friction, driven by the torques distributed on it,
    // accelerates as commanded: the torques cancel both frictions at the drums' speeds.
    let p = RobotParams {
        viscous_friction: 0.003,
        coulomb_friction: 0.03,
        ..RobotParams::default()
    };
    let plant = Plant::new(p.clone(), PlantKind::Rigid).unwrap();
    let frictionless = Plant::new(RobotParams::default(), PlantKind::Rigid).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..200 {
        let pose = random_pose(&mut rng) * 0.5;
        let vel = random_vel(&mut rng) * 0.5;
        let acc = random_vel(&mut rng);
        let k = Kinematics::at(&p, &pose);
        let d = distribute(&p, &k.jacobian, &k.jdot_xdot(&vel), &vel, &acc);
        let state = State::platform(pose, vel);
        let eval = plant.evaluate(&state, &d.u);
        assert!((eval.acc - acc).norm() < 1e-9, "{} vs {acc}", eval.acc);
        // Without the friction the same torques accelerate otherwise.
        assert!((frictionless.evaluate(&state, &d.u).acc - acc).norm() > 1e-3);
    }
}

#[test]
fn distribution_at_rest_at_home_matches_model_erratum_5() {
    // MODEL.md §6.5: minimum-norm tensions (7.84, 7.84, −7.84, −7.84) N shifted along n = ½·1.
    let p = RobotParams::default();
    let k = Kinematics::at(&p, &Vec3::zeros());
    let d = distribute(
        &p,
        &k.jacobian,
        &Vec4::zeros(),
        &Vec3::zeros(),
        &Vec3::zeros(),
    );
    let want = Vec4::new(7.84 + 12.84, 7.84 + 12.84, 5.0, 5.0);
    assert!((d.tension - want).norm() < 0.02, "{}", d.tension);
}

#[test]
fn infeasible_command_is_reported_and_keeps_cables_taut() {
    let p = RobotParams::default();
    let k = Kinematics::at(&p, &Vec3::zeros());
    let d = distribute(
        &p,
        &k.jacobian,
        &Vec4::zeros(),
        &Vec3::zeros(),
        &Vec3::new(80.0, 0.0, 0.0),
    );
    assert!(!d.feasible);
    assert!(
        d.tension.min() >= p.tau_min - 1e-9 && d.tension.max() <= p.tau_max + 1e-9,
        "{}",
        d.tension
    );
}
