//! Helpers shared by the integration tests.

use cablegym_core::kinematics::Kinematics;
use cablegym_core::params::RobotParams;
use cablegym_core::tension::distribute;
use cablegym_core::{Vec3, Vec4};

/// The tensions and torques that hold the platform still at `pose`.
pub fn holding(p: &RobotParams, pose: Vec3) -> (Vec4, Vec4) {
    let k = Kinematics::at(p, &pose);
    let d = distribute(
        p,
        &k.jacobian,
        &Vec4::zeros(),
        &Vec3::zeros(),
        &Vec3::zeros(),
    );
    (d.tension, d.u)
}
