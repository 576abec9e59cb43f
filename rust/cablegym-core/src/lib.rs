//! # cablegym-core
//!
//! The physics of the KNTU planar cable-driven parallel robot (3 DOF, 4 cables, one degree of
//! actuation redundancy), its tension distribution, the seed paper's controllers and
//! experiments, and batched stepping of many robots. Everything is in SI units and follows the
//! project's physics reference, `MODEL.md` at the repository's root (the § numbers in these docs
//! refer to it).
//!
//! This crate has no Python dependency; the `cablegym-py` crate only converts types.
#![warn(missing_docs)]

pub mod batch;
pub mod closed_loop;
pub mod controller;
pub mod env;
pub mod error;
pub mod experiment;
pub mod identify;
pub mod kinematics;
pub mod lanes;
pub mod metrics;
pub mod observer;
pub mod options;
pub mod params;
pub mod plant;
pub mod reference;
pub mod tension;

pub use error::{Error, Result};

/// A 2-vector of `f64` (planar points, m).
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 3-vector of `f64`: a pose `[x, y, φ]` (m, m, rad) or its derivatives.
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 4-vector of `f64`: one value per cable (tensions, torques, lengths).
pub type Vec4 = nalgebra::Vector4<f64>;
/// The 4×3 cable Jacobian `J` with `L̇ = J Ẋ`.
pub type Jacobian = nalgebra::Matrix4x3<f64>;
