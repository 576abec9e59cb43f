//! One control tick of a robot: reference, base controller, tension distribution and plant. The
//! seed's experiments and the batched environment both step through this, so the closed loop
//! exists once.

use crate::controller::BaseController;
use crate::plant::{Plant, State};
use crate::reference::{RefSample, Reference};
use crate::tension::distribute;
use crate::{Vec3, Vec4};

/// What is added to (or replaces) the base controller's output during a tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Task-space acceleration added to the base law's command before distribution, m/s², rad/s².
    pub residual_acc: Vec3,
    /// Motor torques added after distribution (the whole command without a base controller), N·m.
    pub torque: Vec4,
}

/// What happened during one tick.
#[derive(Debug, Clone, Copy)]
pub struct Tick {
    /// The reference at the start of the tick.
    pub reference: RefSample,
    /// Tracking error `X_d − X` at the start of the tick.
    pub error: Vec3,
    /// Applied motor torques, N·m.
    pub u: Vec4,
    /// True cable tensions at the start of the tick, N.
    pub tension: Vec4,
    /// Drum speeds at the start of the tick, rad/s.
    pub drum_speed: Vec4,
    /// Whether the tension distribution met its bounds (always true without a base controller).
    pub feasible: bool,
}

/// A robot under control: true plant, optional base controller, state and clock.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// The plant with the true parameters.
    pub plant: Plant,
    /// The base controller on the nominal model; `None` applies [`Command::torque`] alone.
    pub controller: Option<BaseController>,
    /// The current state.
    pub state: State,
    /// The current time, s.
    pub time: f64,
    /// Control period, s.
    pub control_dt: f64,
    /// RK4 substeps per control period.
    pub substeps: usize,
}

impl ClosedLoop {
    /// Puts the elastic plant's cables in static equilibrium at the current pose, each carrying
    /// the tension that holds the true platform still (the distribution of §7 with the plant's
    /// true parameters). No effect on the rigid plants, whose tensions follow from the torques.
    pub fn hold_in_equilibrium(&mut self) {
        let (j, jdx) = self.plant.jacobian_terms(&self.state);
        let hold = distribute(
            self.plant.params(),
            &j,
            &jdx,
            &self.state.vel,
            &Vec3::zeros(),
        );
        let state = self.state;
        self.plant.pretension(&state, &hold.tension);
    }

    /// Runs one control period with `command` and advances the plant.
    pub fn tick(&mut self, reference: &Reference, command: &Command) -> Tick {
        let r = reference.sample(self.time);
        let (u, feasible) = match self.controller.as_mut() {
            Some(c) => {
                let out = c.compute(&self.state, &r, &command.residual_acc, self.control_dt);
                (
                    out.distribution.u + command.torque,
                    out.distribution.feasible,
                )
            }
            None => (command.torque, true),
        };
        let eval = self.plant.evaluate(&self.state, &u);
        let tick = Tick {
            reference: r,
            error: r.pose - self.state.pose,
            u,
            tension: eval.tension,
            drum_speed: eval.drum_speed,
            feasible,
        };
        self.state = self
            .plant
            .advance(&self.state, &u, self.control_dt, self.substeps);
        self.time += self.control_dt;
        tick
    }
}
