//! The seam between the stack and whatever flies it: a [`Pilot`] takes the time, the UAV state
//! the stack believes, the pad detections that arrived and the rangefinder reading every control
//! period and returns the attitude command for the flight controller.
//!
//! The [`Autopilot`](crate::Autopilot) (the landing mission) is one pilot; the hover, step and
//! follow pilots of [`crate::pilots`] are small ones for testing pieces of the stack. The trial
//! loop of the harness, and later the MAVLink bridge, drive any of them the same way.

use crate::phase::Phase;
use alight_control::mpc::MpcTracker;
use alight_estimation::car_estimator::CarTracker;
use alight_msgs::{AttitudeCommand, CarState, PadDetection, Reference, Time, UavState};

/// Most detections a pilot reports on per period (the bits of [`PilotOutput::accepted`]).
pub const MAX_DETECTIONS_PER_PERIOD: usize = 32;

/// Inputs of one control period.
#[derive(Debug, Clone, Copy)]
pub struct PilotInputs<'a> {
    /// Now.
    pub t: Time,
    /// The UAV state as the stack believes it.
    pub uav: &'a UavState,
    /// Pad detections that arrived since the last period, in arrival order (at most
    /// [`MAX_DETECTIONS_PER_PERIOD`] are looked at).
    pub detections: &'a [PadDetection],
    /// Rangefinder distance along −b3, m (`None`: no return).
    pub range_m: Option<f64>,
}

/// Output of one control period.
#[derive(Debug, Clone, Copy)]
pub struct PilotOutput {
    /// The attitude target for the flight controller.
    pub command: AttitudeCommand,
    /// Whether the motors run (false after touchdown: motors off).
    pub motors_on: bool,
    /// The mission phase after this period (`None` for pilots without phases).
    pub phase: Option<Phase>,
    /// The reference the controller tracked (the MPC's virtual UAV).
    pub reference: Reference,
    /// The car estimate at `t`, when tracking.
    pub car_estimate: Option<CarState>,
    /// Bit `i` set: `detections[i]` was accepted by the car estimator.
    pub accepted: u32,
}

/// Something that flies the UAV one control period at a time.
pub trait Pilot {
    /// One control period. Allocates nothing, reads no clock.
    fn update(&mut self, inputs: &PilotInputs) -> PilotOutput;

    /// The pilot's car tracker, if it has one.
    fn car_tracker(&self) -> Option<&CarTracker> {
        None
    }

    /// The pilot's MPC tracker (its last solution is the planned horizon), if it has one.
    fn mpc(&self) -> Option<&MpcTracker> {
        None
    }
}

/// Hand `detections` to `tracker` at `height_above_pad_m`; bit `i` of the result is set when the
/// estimator accepted detection `i`.
pub fn handle_detections(
    tracker: &mut CarTracker,
    detections: &[PadDetection],
    height_above_pad_m: f64,
) -> u32 {
    let mut accepted = 0u32;
    for (i, d) in detections
        .iter()
        .take(MAX_DETECTIONS_PER_PERIOD)
        .enumerate()
    {
        let before = tracker.estimator().stats().accepted;
        tracker.handle(d, height_above_pad_m);
        if tracker.estimator().stats().accepted > before {
            accepted |= 1 << i;
        }
    }
    accepted
}

/// The controller's time step from the last update's time: the nominal `period` at the first
/// call, and never below 1 ms (a repeated or reordered time stamp must not divide by zero).
pub fn control_dt(started: bool, last: Time, now: Time, period: f64) -> f64 {
    if started {
        (now - last).as_secs_f64().max(1e-3)
    } else {
        period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dt_guard_holds() {
        let t = Time::from_millis;
        assert_eq!(control_dt(false, t(0), t(500), 0.01), 0.01);
        assert!((control_dt(true, t(100), t(110), 0.01) - 0.01).abs() < 1e-12);
        assert_eq!(control_dt(true, t(100), t(100), 0.01), 1e-3);
        assert_eq!(control_dt(true, t(100), t(90), 0.01), 1e-3);
        assert!((control_dt(true, t(100), t(150), 0.01) - 0.05).abs() < 1e-12);
    }
}
