//! Small pilots that exercise pieces of the stack: holding a point ([`PositionPilot`] for the
//! hover task), a positioning move ([`PositionPilot::step`]) and following the car
//! ([`FollowPilot`]) on its true future trajectory or on the car predictor's. They run the same
//! MPC tracker and SO(3) controller as the [`Autopilot`](crate::Autopilot).

use crate::approach::follow_setpoint;
use crate::autopilot::{AutopilotError, CONTROL_PERIOD_S};
use crate::pilot::{control_dt, handle_detections, Pilot, PilotInputs, PilotOutput};
use crate::stack::StackConfig;
use alight_control::mpc::{MpcSetpoint, MpcTracker, HORIZON_LEN};
use alight_control::so3::So3Controller;
use alight_estimation::car_estimator::CarTracker;
use alight_msgs::{Reference, Time, Trajectory, Vec3};

/// The MPC tracker and the SO(3) controller, as every pilot runs them.
struct Control {
    mpc: MpcTracker,
    controller: So3Controller,
    started: bool,
    last_t: Time,
}

impl Control {
    fn new(stack: &StackConfig, initial: &Reference) -> Result<Self, AutopilotError> {
        let mut mpc = MpcTracker::new(&stack.mpc)?;
        mpc.reset(initial);
        Ok(Control {
            mpc,
            controller: So3Controller::new(
                &stack.controller,
                stack.airframe.mass_kg,
                stack.airframe.max_thrust_n,
            )?,
            started: false,
            last_t: Time::ZERO,
        })
    }

    /// The controller's step for `inputs` after the reference is known.
    fn output(&mut self, inputs: &PilotInputs, reference: Reference) -> PilotOutput {
        let dt = control_dt(self.started, self.last_t, inputs.t, CONTROL_PERIOD_S);
        self.started = true;
        self.last_t = inputs.t;
        let command = self.controller.update(inputs.uav, &reference, dt);
        PilotOutput {
            command,
            motors_on: true,
            phase: None,
            reference,
            car_estimate: None,
            accepted: 0,
        }
    }
}

/// Hold a point, or move from one to another at a given time (the MPC's positioning mode).
pub struct PositionPilot {
    control: Control,
    first: Vec3,
    then: Option<(Time, Vec3)>,
}

impl PositionPilot {
    /// Hold `point`, starting at rest there.
    pub fn hover(stack: &StackConfig, point: Vec3) -> Result<Self, AutopilotError> {
        Ok(PositionPilot {
            control: Control::new(stack, &Reference::hold(point, 0.0))?,
            first: point,
            then: None,
        })
    }

    /// Hold `start` (starting at rest there) until `at`, then move to `target`.
    pub fn step(
        stack: &StackConfig,
        start: Vec3,
        target: Vec3,
        at: Time,
    ) -> Result<Self, AutopilotError> {
        Ok(PositionPilot {
            control: Control::new(stack, &Reference::hold(start, 0.0))?,
            first: start,
            then: Some((at, target)),
        })
    }

    /// The point held at `t`.
    pub fn goal(&self, t: Time) -> Vec3 {
        match self.then {
            Some((at, target)) if t >= at => target,
            _ => self.first,
        }
    }
}

impl Pilot for PositionPilot {
    fn update(&mut self, inputs: &PilotInputs) -> PilotOutput {
        let goal = self.goal(inputs.t);
        let reference = self.control.mpc.update_positioning(goal, 0.0);
        self.control.output(inputs, reference)
    }

    fn mpc(&self) -> Option<&MpcTracker> {
        Some(&self.control.mpc)
    }
}

/// What the follow pilot follows.
pub enum FollowTarget {
    /// The car's true future trajectory (given by whoever knows it: a simulation).
    Truth(Trajectory),
    /// The car predictor's trajectory, from the detections.
    Estimated(Box<CarTracker>),
}

/// Follow the car at a fixed altitude.
pub struct FollowPilot {
    control: Control,
    target: FollowTarget,
    altitude_m: f64,
    pad_height_m: f64,
    offsets: [Time; HORIZON_LEN],
    setpoint: MpcSetpoint,
    reference: Reference,
}

impl FollowPilot {
    /// Follow `target` at `altitude_m`, starting from `initial` (the MPC's virtual UAV).
    pub fn new(
        stack: &StackConfig,
        target: FollowTarget,
        altitude_m: f64,
        initial: &Reference,
    ) -> Result<Self, AutopilotError> {
        Ok(FollowPilot {
            control: Control::new(stack, initial)?,
            target,
            altitude_m,
            pad_height_m: stack.pad.height_m,
            offsets: MpcTracker::horizon_offsets().map(Time::from_secs_f64),
            setpoint: MpcSetpoint::hold(initial.p_w, 0.0),
            reference: *initial,
        })
    }

    /// A car tracker for the estimated target, from the stack's estimator, pad and road.
    pub fn tracker(stack: &StackConfig) -> CarTracker {
        stack.car_tracker()
    }

    /// Fill the set point from the target; false if it has nothing to follow yet.
    fn fill_setpoint(&mut self, t: Time) -> bool {
        let z = self.altitude_m;
        match &self.target {
            FollowTarget::Truth(traj) => {
                for k in 0..HORIZON_LEN {
                    let s = traj.sample(t + self.offsets[k]);
                    self.setpoint.p_w[k] = Vec3::new(s.p_w.x, s.p_w.y, z);
                    self.setpoint.v_w[k] = Vec3::new(s.v_w.x, s.v_w.y, 0.0);
                    self.setpoint.a_w[k] = Vec3::new(s.a_w.x, s.a_w.y, 0.0);
                }
                true
            }
            FollowTarget::Estimated(tracker) => {
                let prediction = tracker.prediction();
                !prediction.is_empty()
                    && follow_setpoint(t, prediction, z, &self.offsets, &mut self.setpoint)
            }
        }
    }
}

impl Pilot for FollowPilot {
    fn update(&mut self, inputs: &PilotInputs) -> PilotOutput {
        let t = inputs.t;
        let mut accepted = 0;
        if let FollowTarget::Estimated(tracker) = &mut self.target {
            let height = inputs.uav.p_w.z - self.pad_height_m;
            accepted = handle_detections(tracker, inputs.detections, height);
            tracker.update(t);
        }
        if !self.fill_setpoint(t) {
            // No prediction yet (or the car is lost): glide on at the reference's velocity at
            // the follow altitude.
            let r = &self.reference;
            for k in 0..HORIZON_LEN {
                let tau = self.offsets[k].as_secs_f64();
                let p = r.p_w + r.v_w * tau;
                self.setpoint.p_w[k] = Vec3::new(p.x, p.y, self.altitude_m);
                self.setpoint.v_w[k] = Vec3::new(r.v_w.x, r.v_w.y, 0.0);
                self.setpoint.a_w[k] = Vec3::zeros();
            }
        }
        self.reference = self.control.mpc.update_following(&self.setpoint);
        let mut out = self.control.output(inputs, self.reference);
        out.accepted = accepted;
        out.car_estimate = self.car_tracker().and_then(|tr| tr.estimate(t));
        out
    }

    fn car_tracker(&self) -> Option<&CarTracker> {
        match &self.target {
            FollowTarget::Estimated(t) => Some(t),
            FollowTarget::Truth(_) => None,
        }
    }

    fn mpc(&self) -> Option<&MpcTracker> {
        Some(&self.control.mpc)
    }
}
