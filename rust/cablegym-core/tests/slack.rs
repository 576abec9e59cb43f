//! One definition of slack for every plant (MODEL.md §10): a cable is slack at a physics step
//! when `τ_i ≤ 0`; `slack_events` counts entries into slack at physics-step resolution and
//! `slack_time_s` the time with any cable slack.

mod common;
use common::holding;

use cablegym_core::closed_loop::{ClosedLoop, Command};
use cablegym_core::controller::TensionFeedback;
use cablegym_core::metrics::{MetricsRecorder, SettleBand};
use cablegym_core::params::RobotParams;
use cablegym_core::plant::{Plant, PlantKind, SlackSteps, State};
use cablegym_core::reference::Reference;
use cablegym_core::{Vec3, Vec4};

const BAND: SettleBand = SettleBand {
    pos_band: f64::INFINITY,
    phi_band: f64::INFINITY,
};

#[test]
fn slack_steps_count_entries_per_cable_and_compose_across_advances() {
    let mut s = SlackSteps::default();
    for mask in [0b0000, 0b0001, 0b0001, 0b0011, 0b0000, 0b0100] {
        s.push(mask);
    }
    // Entries after the first step: cable 0 at step 1, cable 1 at step 3, cable 2 at step 5.
    assert_eq!(s.entries, 3);
    assert_eq!((s.slack_steps, s.steps, s.first, s.last), (4, 6, 0, 0b0100));
    // A first step with cable 0 slack is an entry unless cable 0 was slack just before.
    let mut t = SlackSteps::default();
    t.push(0b0001);
    assert_eq!(t.entries_after(0b0000), 1);
    assert_eq!(t.entries_after(0b0001), 0);
    assert_eq!(SlackSteps::default().entries_after(0b1111), 0);
    assert_eq!(SlackSteps::mask(&[1.0, 0.0, -2.0, f64::NAN]), 0b1110);
}

#[test]
fn an_elastic_cable_paid_out_registers_slack_events_and_time() {
    let p = RobotParams::default();
    let (tension, mut u) = holding(&p, Vec3::zeros());
    let mut plant = Plant::new(p.clone(), PlantKind::Elastic).unwrap();
    let state = State::platform(Vec3::zeros(), Vec3::zeros());
    plant.pretension(&state, &tension);
    // Drive drum 0 hard to pay its cable out (u > 0 winds in): the cable goes slack for real,
    // with τ_0 = 0 exactly, never below.
    u[0] = -1.0;
    let mut lp = ClosedLoop::new(plant, None, 1e-3, 2);
    lp.state = state;
    let mut recorder = MetricsRecorder::new(0.0, BAND, p.tau_min);
    let reference = Reference::Step(Vec3::zeros());
    let command = Command {
        torque: u,
        ..Command::default()
    };
    let mut slack_steps = 0;
    let mut zero_at_tick_start = 0;
    let mut min_tension = f64::INFINITY;
    for _ in 0..40 {
        let t = lp.time;
        let tick = lp.tick(&reference, &command);
        recorder.record(t, 1e-3, &tick);
        assert_eq!(tick.slack.steps, 2);
        slack_steps += tick.slack.slack_steps;
        zero_at_tick_start += u32::from(tick.tension[0] == 0.0);
        min_tension = min_tension.min(tick.tension.min());
    }
    let m = recorder.finish();
    assert_eq!(min_tension, 0.0, "an elastic cable never pushes");
    assert!(zero_at_tick_start > 0);
    assert!(m.slack_events >= 1, "{m:?}");
    assert!(slack_steps >= 2 * zero_at_tick_start - 1);
    // Slack time is the physics steps with a slack cable times their length (0.5 ms).
    assert!(
        (m.slack_time_s - f64::from(slack_steps) * 5e-4).abs() < 1e-12,
        "{m:?}"
    );
    assert!(m.slack_time_s > 0.0 && m.slack_time_s <= 0.04, "{m:?}");
}

#[test]
fn a_held_elastic_robot_has_no_slack() {
    let p = RobotParams::default();
    let (tension, u) = holding(&p, Vec3::zeros());
    let mut plant = Plant::new(p.clone(), PlantKind::Elastic).unwrap();
    let state = State::platform(Vec3::zeros(), Vec3::zeros());
    plant.pretension(&state, &tension);
    let (eval, _) = plant.evaluate_and_advance(&state, &u, 1e-3, 4);
    assert_eq!(eval.slack, {
        let mut s = SlackSteps::default();
        (0..4).for_each(|_| s.push(0));
        s
    });
}

#[test]
fn rigid_plants_count_a_negative_tension_as_slack() {
    for kind in [PlantKind::Rigid, PlantKind::Paper] {
        let p = RobotParams::default();
        let (_, mut u) = holding(&p, Vec3::zeros());
        // Unwinding motor 2 makes the rigid model need a pushing cable 2: τ_2 < 0.
        u[2] = -1.0;
        let plant = Plant::new(p, kind).unwrap();
        let state = State::platform(Vec3::zeros(), Vec3::zeros());
        let (eval, _) = plant.evaluate_and_advance(&state, &u, 1e-3, 2);
        assert!(eval.tension[2] < 0.0, "{kind:?}: {}", eval.tension);
        assert_eq!(eval.slack.first & 0b0100, 0b0100, "{kind:?}");
        assert_eq!(eval.slack.steps, 2);
        assert!(eval.slack.slack_steps >= 1);
        let mut lp = ClosedLoop::new(plant, None, 1e-3, 2);
        let command = Command {
            torque: u,
            ..Command::default()
        };
        let tick = lp.tick(&Reference::Step(Vec3::zeros()), &command);
        assert_eq!(tick.slack, eval.slack);
        let mut recorder = MetricsRecorder::new(0.0, BAND, 5.0);
        let entries = recorder.record(0.0, 1e-3, &tick);
        assert!(entries >= 1);
        assert_eq!(recorder.finish().slack_events, u64::from(entries));
    }
}

#[test]
fn tension_feedback_raises_the_floor_on_a_deficit_and_decays_after() {
    let mut f = TensionFeedback::new(100.0, 0.5);
    // A slack cable (0 N against a 5 N floor) for 10 ms at 1 kHz: about 100·5·0.01 = 5 N.
    for _ in 0..10 {
        f.observe(&Vec4::new(0.0, 10.0, 10.0, 10.0), 5.0, 60.0, 1e-3);
    }
    assert!((f.raise - 5.0).abs() < 0.1, "{}", f.raise);
    let peak = f.raise;
    // Taut again: the raise decays by exp(−t/T).
    for _ in 0..500 {
        f.observe(&Vec4::repeat(20.0), 5.0, 60.0, 1e-3);
    }
    assert!(
        (f.raise - peak * (-1.0f64).exp()).abs() < 1e-9,
        "{}",
        f.raise
    );
    // Never above τ_max − τ_min.
    for _ in 0..10_000 {
        f.observe(&Vec4::zeros(), 5.0, 60.0, 1e-3);
    }
    assert!(f.raise <= 55.0 && f.raise > 50.0, "{}", f.raise);
}
