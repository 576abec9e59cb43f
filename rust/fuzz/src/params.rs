//! `RobotParams::validate`: never panics, accepts exactly the parameters an independent reading of
//! its documented rules accepts, and names an invalid field in its error.

use crate::real::Real;
use arbitrary::Arbitrary;
use cablegym_core::params::{RobotParams, KNTU_ANCHORS, KNTU_ATTACHMENTS, MAX_COORDINATE};
use cablegym_core::plant::{Plant, PlantKind};
use cablegym_core::{Error, Vec2};

/// Every field of [`RobotParams`], each relative to its default.
#[derive(Arbitrary, Debug, Clone)]
pub struct ParamsInput {
    mass: Real,
    inertia: Real,
    motor_inertia: Real,
    drum_radius: Real,
    viscous_friction: Real,
    coulomb_friction: Real,
    gravity: bool,
    anchors: [[Real; 2]; 4],
    attachments: [[Real; 2]; 4],
    tau_min: Real,
    tau_max: Real,
    cable_stiffness: Real,
    cable_damping: Real,
}

impl ParamsInput {
    /// The parameters (not validated).
    pub fn params(&self) -> RobotParams {
        let d = RobotParams::default();
        let points = |input: &[[Real; 2]; 4], nominal: &[[f64; 2]; 4]| {
            [0, 1, 2, 3].map(|i| {
                Vec2::new(
                    input[i][0].value(nominal[i][0]),
                    input[i][1].value(nominal[i][1]),
                )
            })
        };
        RobotParams {
            mass: self.mass.value(d.mass),
            inertia: self.inertia.value(d.inertia),
            motor_inertia: self.motor_inertia.value(d.motor_inertia),
            drum_radius: self.drum_radius.value(d.drum_radius),
            viscous_friction: self.viscous_friction.value(d.viscous_friction),
            coulomb_friction: self.coulomb_friction.value(d.coulomb_friction),
            gravity: self.gravity,
            anchors: points(&self.anchors, &KNTU_ANCHORS),
            attachments: points(&self.attachments, &KNTU_ATTACHMENTS),
            tau_min: self.tau_min.value(d.tau_min),
            tau_max: self.tau_max.value(d.tau_max),
            cable_stiffness: self.cable_stiffness.value(d.cable_stiffness),
            cable_damping: self.cable_damping.value(d.cable_damping),
        }
    }
}

/// The fields of `p` that break a rule of the `RobotParams` docs, written out independently of
/// `validate`: masses, inertias, radius, frictions, stiffness and damping within their documented
/// bounds (mass (0, 1000] kg, inertia (0, 100] kg·m², motor inertia (0, 1] kg·m², drum radius
/// [1 mm, 1 m], frictions [0, 10], EA [1e2, 1e10] N, damping [0, 1e6] N·s/m); positive tension
/// bounds with `tau_max > tau_min`; points with coordinates within ±`MAX_COORDINATE` (100 m),
/// each attachment away (≥ 1 µm) from its anchor at the home pose.
pub fn violations(p: &RobotParams) -> Vec<String> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let between = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
    let up_to = |v: f64, hi: f64| positive(v) && v <= hi;
    let mut bad = Vec::new();
    for (name, ok) in [
        ("mass", up_to(p.mass, 1000.0)),
        ("inertia", up_to(p.inertia, 100.0)),
        ("motor_inertia", up_to(p.motor_inertia, 1.0)),
        ("drum_radius", between(p.drum_radius, 1e-3, 1.0)),
        ("viscous_friction", between(p.viscous_friction, 0.0, 10.0)),
        ("coulomb_friction", between(p.coulomb_friction, 0.0, 10.0)),
        ("tau_min", positive(p.tau_min)),
        ("tau_max", positive(p.tau_max) && p.tau_max > p.tau_min),
        ("cable_stiffness", between(p.cable_stiffness, 1e2, 1e10)),
        ("cable_damping", between(p.cable_damping, 0.0, 1e6)),
    ] {
        if !ok {
            bad.push(name.to_string());
        }
    }
    let in_frame = |v: &Vec2| v.x.abs() <= MAX_COORDINATE && v.y.abs() <= MAX_COORDINATE;
    for (i, (a, b)) in p.anchors.iter().zip(&p.attachments).enumerate() {
        if !in_frame(a) {
            bad.push(format!("anchors[{i}]"));
        }
        if !in_frame(b) || (in_frame(a) && (a - b).norm() < 1e-6) {
            bad.push(format!("attachments[{i}]"));
        }
    }
    bad
}

/// The property: `validate` is `Ok` exactly when [`violations`] finds nothing; an error is an
/// `InvalidParameter` naming one of the violated fields, in its message too; valid parameters
/// build every plant.
pub fn check(p: &RobotParams) {
    let bad = violations(p);
    match p.validate() {
        Ok(()) => {
            assert!(
                bad.is_empty(),
                "validate accepted {p:?}, which breaks {bad:?}"
            );
            for kind in [PlantKind::Rigid, PlantKind::Paper, PlantKind::Elastic] {
                if let Err(e) = Plant::new(p.clone(), kind) {
                    panic!("valid {p:?} but Plant::new({kind:?}) failed: {e}");
                }
            }
        }
        Err(e) => {
            let Error::InvalidParameter { field, .. } = &e else {
                panic!("validate of {p:?} returned {e:?}, not InvalidParameter");
            };
            assert!(
                bad.contains(field),
                "validate blamed {field:?} for {p:?}, but the broken fields are {bad:?}"
            );
            let message = e.to_string();
            assert!(
                message.contains(field.as_str()),
                "message {message:?} does not name {field:?}"
            );
        }
    }
}
