//! The robot's parameters (MODEL.md §2–§3), validated on construction.

use crate::error::{positive, positive_at_most, within, Error, Result};
use crate::Vec2;
use serde::{Deserialize, Serialize};

/// Standard gravity used throughout, m/s² (MODEL.md §1).
pub const STANDARD_GRAVITY: f64 = 9.8;

/// The largest platform mass any parameter set may have, kg.
pub const MAX_MASS: f64 = 1000.0;

/// The largest |coordinate| of an anchor or an attachment point, m (the env's `anchors` and
/// `attachments` options and the model's parameters alike).
pub const MAX_COORDINATE: f64 = 100.0;

/// Drum speed over which the Coulomb friction's sign is smoothed, rad/s.
pub const COULOMB_SMOOTHING: f64 = 0.01;

/// Frame anchors `A_i` of the KNTU robot in the world frame, m (MODEL.md §2).
pub const KNTU_ANCHORS: [[f64; 2]; 4] =
    [[-1.05, 1.12], [1.05, 1.12], [-1.05, -1.12], [1.05, -1.12]];

/// Cable attachment points `B_i` on the platform, in the platform frame, m (MODEL.md §2).
pub const KNTU_ATTACHMENTS: [[f64; 2]; 4] =
    [[-0.155, 0.0], [0.155, 0.0], [-0.155, 0.0], [0.155, 0.0]];

/// Physical parameters of one robot. Build with [`RobotParams::default`] and change fields, then
/// call [`RobotParams::validate`] (every constructor in this crate that takes parameters does).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotParams {
    /// Platform (end-effector plus load) mass `m`, kg. Default 2.5 (the seed's nominal mass).
    pub mass: f64,
    /// Platform moment of inertia about z through P, `I_z`, kg·m². Default 0.05 (MODEL.md §3).
    pub inertia: f64,
    /// Drum-side motor inertia `I_m`, kg·m². Default 2.43e-4 (seed eq. (5)).
    pub motor_inertia: f64,
    /// Drum radius `r`, m. Default 0.035.
    pub drum_radius: f64,
    /// Viscous motor friction `D`, N·m·s/rad. Default 0 (the seed ignores it).
    pub viscous_friction: f64,
    /// Coulomb motor friction `C`, N·m: a torque `C·sign(q̇)` opposing each drum's rotation
    /// (smoothed as `C·tanh(q̇/0.01 rad/s)` so that RK4 sees a continuous force). Default 0.
    pub coulomb_friction: f64,
    /// Whether gravity acts along −y (vertical plane). Default `true`; `false` is the
    /// horizontal-table variant.
    pub gravity: bool,
    /// Frame anchors `A_i`, m, world frame. Default [`KNTU_ANCHORS`].
    pub anchors: [Vec2; 4],
    /// Attachment points `B_i`, m, platform frame. Default [`KNTU_ATTACHMENTS`].
    pub attachments: [Vec2; 4],
    /// Lower tension bound `τ_min` kept by the tension distribution, N. Default 5 N: enough margin
    /// that the ±1 kg model error of the seed's experiments keeps every cable taut (MODEL.md §7).
    pub tau_min: f64,
    /// Upper tension bound `τ_max`, N. Default 60 N (the CASPR KNTU force limit).
    pub tau_max: f64,
    /// Axial stiffness `EA` of the elastic plant's cables, N (the stiffness of cable i is
    /// `EA/ℓ_i`). Default 1e5 N, a 1–1.5 mm steel or UHMWPE cable: its drum mode is at 95 Hz.
    pub cable_stiffness: f64,
    /// Damping of the elastic plant's cables, N·s/m. Default 50: a damping ratio of 0.21 for
    /// the drum mode at the home pose (`c / 2√(k I_m/r²)`). Below about 0.2 the seed's
    /// boundary-layer SMC, run at 1 kHz on the rigid model, destabilises that 95 Hz mode.
    pub cable_damping: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            mass: 2.5,
            inertia: 0.05,
            motor_inertia: 2.43e-4,
            drum_radius: 0.035,
            viscous_friction: 0.0,
            coulomb_friction: 0.0,
            gravity: true,
            anchors: KNTU_ANCHORS.map(|a| Vec2::new(a[0], a[1])),
            attachments: KNTU_ATTACHMENTS.map(|b| Vec2::new(b[0], b[1])),
            tau_min: 5.0,
            tau_max: 60.0,
            cable_stiffness: 1e5,
            cable_damping: 50.0,
        }
    }
}

impl RobotParams {
    /// The parameters with a different `mass`, validated.
    pub fn with_mass(&self, mass: f64) -> Result<Self> {
        let p = RobotParams {
            mass,
            ..self.clone()
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks every field; the error names the first invalid one.
    pub fn validate(&self) -> Result<()> {
        // The upper bounds are far beyond any cable robot; they keep every product in the
        // dynamics finite (the fuzzers found overflows to NaN past them).
        positive_at_most("mass", self.mass, MAX_MASS)?;
        positive_at_most("inertia", self.inertia, 100.0)?;
        positive_at_most("motor_inertia", self.motor_inertia, 1.0)?;
        within("drum_radius", self.drum_radius, 1e-3, 1.0)?;
        within("viscous_friction", self.viscous_friction, 0.0, 10.0)?;
        within("coulomb_friction", self.coulomb_friction, 0.0, 10.0)?;
        positive("tau_min", self.tau_min)?;
        positive("tau_max", self.tau_max)?;
        within("cable_stiffness", self.cable_stiffness, 1e2, 1e10)?;
        within("cable_damping", self.cable_damping, 0.0, 1e6)?;
        if self.tau_max <= self.tau_min {
            return Err(Error::invalid("tau_max", self.tau_max, "a value > tau_min"));
        }
        let coordinates =
            format!("a point with coordinates in [-{MAX_COORDINATE}, {MAX_COORDINATE}]");
        let within_frame = |p: &Vec2| p.iter().all(|c| c.abs() <= MAX_COORDINATE);
        for (i, a) in self.anchors.iter().enumerate() {
            if !within_frame(a) {
                return Err(Error::invalid(
                    &format!("anchors[{i}]"),
                    format!("{:?}", a.as_slice()),
                    &coordinates,
                ));
            }
        }
        for (i, b) in self.attachments.iter().enumerate() {
            if !within_frame(b) {
                return Err(Error::invalid(
                    &format!("attachments[{i}]"),
                    format!("{:?}", b.as_slice()),
                    &coordinates,
                ));
            }
            if (self.anchors[i] - b).norm() < 1e-6 {
                return Err(Error::invalid(
                    &format!("attachments[{i}]"),
                    format!("{:?}", b.as_slice()),
                    "a point away from its anchor at the home pose",
                ));
            }
        }
        Ok(())
    }

    /// Gravity acceleration in use, m/s²: [`STANDARD_GRAVITY`] or 0.
    pub fn g(&self) -> f64 {
        if self.gravity {
            STANDARD_GRAVITY
        } else {
            0.0
        }
    }

    /// The Coulomb friction torque on a drum turning at `q̇` rad/s, N·m (smoothed sign).
    #[inline]
    pub fn coulomb_torque(&self, drum_speed: f64) -> f64 {
        coulomb_torque(self.coulomb_friction, drum_speed)
    }

    /// The drum inertia reflected to one cable, `I_m / r²`, kg.
    pub fn reflected_inertia(&self) -> f64 {
        self.motor_inertia / (self.drum_radius * self.drum_radius)
    }
}

/// The smoothed Coulomb friction torque `C tanh(q̇/ε)` of a drum with friction `friction` N·m
/// turning at `drum_speed` rad/s, N·m (exactly 0 without friction).
#[inline]
pub fn coulomb_torque(friction: f64, drum_speed: f64) -> f64 {
    if friction > 0.0 {
        friction * (drum_speed / COULOMB_SMOOTHING).tanh()
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_reflected_inertia_matches_model() {
        let p = RobotParams::default();
        p.validate().unwrap();
        assert!((p.reflected_inertia() - 0.198).abs() < 5e-4);
    }

    #[test]
    fn invalid_fields_are_named() {
        let cases: Vec<(&str, RobotParams)> = vec![
            (
                "mass",
                RobotParams {
                    mass: -1.0,
                    ..Default::default()
                },
            ),
            (
                "inertia",
                RobotParams {
                    inertia: 0.0,
                    ..Default::default()
                },
            ),
            (
                "motor_inertia",
                RobotParams {
                    motor_inertia: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "drum_radius",
                RobotParams {
                    drum_radius: f64::INFINITY,
                    ..Default::default()
                },
            ),
            (
                "viscous_friction",
                RobotParams {
                    viscous_friction: -0.1,
                    ..Default::default()
                },
            ),
            (
                "tau_max",
                RobotParams {
                    tau_max: 4.0,
                    ..Default::default()
                },
            ),
        ];
        for (field, p) in cases {
            match p.validate() {
                Err(Error::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: expected an error, got {other:?}"),
            }
        }
    }
}
