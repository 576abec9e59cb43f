//! # cablegym-core
//!
//! The physics of the KNTU planar cable-driven parallel robot (3 DOF, 4 cables, one degree of
//! actuation redundancy), its tension distribution, the seed paper's controllers and
//! experiments, and batched stepping of many robots. Everything is in SI units and follows the
//! project's physics reference, `MODEL.md` at the repository's root (the § numbers in these docs
//! refer to it).
//!
//! This crate has no Python dependency; the `cablegym-py` crate only converts types.
//!
//! ## Quickstart
//!
//! A [`batch::Batch`] of robots under one [`env::EnvConfig`] (the options of the Python
//! environment, checked by `validate`), reset with one seed per robot and stepped with a zero
//! residual, which is the base sliding mode controller alone:
//!
//! ```
//! use cablegym_core::batch::{Autoreset, Batch, INFO_DIM, INFO_TIME};
//! use cablegym_core::env::{EnvConfig, Task};
//!
//! let task = Task::parse("circle", None)?;
//! let cfg = EnvConfig { task, episode_time: 1.0, ..EnvConfig::default() };
//! let (n, seed, threads) = (4, 0, 1);
//! let mut batch = Batch::new(cfg, n, seed, threads)?;
//! let mut out = batch.buffers();
//! batch.reset(Some(&[0, 1, 2, 3]), None, &mut out.obs, &mut out.info)?;
//! let zero = vec![0.0_f32; n * batch.config().action_dim()];
//! while !out.truncated[0] {
//!     batch.step_into(&zero, Autoreset::Disabled, &mut out)?;
//! }
//! assert!((out.info[INFO_TIME] - 1.0).abs() < 1e-9); // robot 0's row of INFO_DIM entries
//! assert_eq!(out.info.len(), n * INFO_DIM);
//! let metrics = batch.episode_metrics(0).expect("the episode ended");
//! assert!(metrics.rmse_pos_mm.is_finite() && metrics.slack_events == 0);
//! # Ok::<(), cablegym_core::Error>(())
//! ```
//!
//! [`experiment::run`] runs the seed's experiments, [`plant::simulate`] the open-loop plant
//! and [`tension::distribute`] the tension distribution alone.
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
