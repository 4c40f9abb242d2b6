//! The Autopilot: the whole onboard pipeline at its rates, from time-stamped inputs.
//!
//! Every 10 ms (100 Hz) [`Autopilot::update`] (the [`Pilot`] trait) takes the time, the UAV state,
//! the pad detections that arrived since the last call and the rangefinder reading; it runs the
//! car tracker (estimator every detection, predictor at 30 Hz), the state machine, the MPC tracker
//! and the SO(3) controller, and returns the attitude command for the flight controller. It is
//! exactly what the simulator runs and what the MAVLink bridge will run ("the same instances of
//! software in simulation and in the field", §10). It reads no clock and allocates nothing after
//! `new`.

use crate::ambush::{AmbushLimits, AmbushPlanner};
use crate::approach::{
    follow_setpoint, hold_course_after, matched_meeting_setpoint, meeting_point_setpoint,
};
use crate::config::{MissionConfig, SearchStrategy};
use crate::machine::{transition, MachineInputs};
use crate::phase::Phase;
use crate::pilot::{control_dt, handle_detections, Pilot, PilotInputs, PilotOutput};
use crate::stack::StackConfig;
use crate::touchdown::TouchdownDetector;
use alight_control::mpc::{MpcError, MpcSetpoint, MpcTracker, HORIZON_LEN};
use alight_control::so3::{So3Controller, So3Error};
use alight_estimation::car_estimator::CarTracker;
use alight_estimation::predictor::PredictedPoint;
use alight_msgs::{CarState, Reference, Time, UavState, Vec3};

/// The car must be too fast to follow for this long before the fast-car plan takes over, s.
const FAST_CAR_CONFIRM_S: f64 = 1.5;

/// A detection at most this old places the car for the fast-car plan, s.
const FRESH_DETECTION_S: f64 = 0.2;

/// The nominal control period, s.
pub const CONTROL_PERIOD_S: f64 = 0.01;

/// Why a pilot could not start.
#[derive(Debug, thiserror::Error)]
pub enum AutopilotError {
    /// The MPC rejected its configuration.
    #[error(transparent)]
    Mpc(#[from] MpcError),
    /// The controller rejected its configuration.
    #[error(transparent)]
    So3(#[from] So3Error),
}

/// The onboard pipeline.
pub struct Autopilot {
    config: MissionConfig,
    pad_height_m: f64,
    touchdown_height_m: f64,
    tracker: CarTracker,
    mpc: MpcTracker,
    controller: So3Controller,
    phase: Phase,
    started: bool,
    start_p: Vec3,
    setpoint: MpcSetpoint,
    offsets: [Time; HORIZON_LEN],
    last_t: Time,
    touchdown: TouchdownDetector,
    /// The fast-car plan over the known road (`fast_car_plan`), and whether it is in charge.
    ambush: Option<AmbushPlanner>,
    ambushing: bool,
    too_fast_since: Option<Time>,
    /// The MPC's horizontal acceleration limit, m/s².
    max_horizontal_accel_mps2: f64,
}

impl Autopilot {
    /// The pipeline of `stack`.
    pub fn new(stack: &StackConfig) -> Result<Self, AutopilotError> {
        Ok(Autopilot {
            config: stack.mission.clone(),
            pad_height_m: stack.pad.height_m,
            touchdown_height_m: stack.touchdown_height_m(),
            tracker: stack.car_tracker(),
            mpc: MpcTracker::new(&stack.mpc)?,
            controller: So3Controller::new(
                &stack.controller,
                stack.airframe.mass_kg,
                stack.airframe.max_thrust_n,
            )?,
            phase: Phase::Takeoff,
            started: false,
            start_p: Vec3::zeros(),
            setpoint: MpcSetpoint::hold(Vec3::zeros(), 0.0),
            offsets: MpcTracker::horizon_offsets().map(Time::from_secs_f64),
            last_t: Time::ZERO,
            touchdown: TouchdownDetector::default(),
            ambush: Self::ambush_planner(stack),
            ambushing: false,
            too_fast_since: None,
            max_horizontal_accel_mps2: stack.mpc.horizontal_max_accel_mps2,
        })
    }

    fn ambush_planner(stack: &StackConfig) -> Option<AmbushPlanner> {
        let m = &stack.mission;
        if !m.fast_car_plan {
            return None;
        }
        let track = stack.road.as_ref().and_then(|r| r.track().ok())?;
        let limits = AmbushLimits {
            max_speed_mps: stack.mpc.horizontal_max_speed_mps,
            max_accel_mps2: stack.mpc.horizontal_max_accel_mps2,
            run_in_accel_ratio: m.fast_car_run_in_accel_ratio,
            follow_lateral_accel_ratio: m.fast_car_lateral_accel_ratio,
            window_s: m.straight_lookahead_s,
        };
        let plan = AmbushPlanner::new(track, m.straight_curvature_per_m, limits);
        (plan.window_count() > 0).then_some(plan)
    }

    /// Hand the plan the car: where it is when a detection is fresh, coasted along the road
    /// between; the plan takes over above the speed threshold and hands back below 0.9 of it
    /// (the speed estimate is noisy).
    fn update_ambushing(&mut self, t: Time, estimate: Option<&CarState>) {
        let Some(plan) = self.ambush.as_mut() else {
            return;
        };
        let fresh = self
            .tracker
            .estimator()
            .last_accepted()
            .is_some_and(|last| (t - last).as_secs_f64() <= FRESH_DETECTION_S);
        if let (Some(e), true) = (estimate, fresh) {
            plan.observe(t, e);
        }
        let Some((_, _, v)) = plan.car_now(t, self.config.fast_car_coast_s) else {
            self.ambushing = false;
            self.too_fast_since = None;
            return;
        };
        if self.ambushing {
            self.ambushing = !plan.followable(v / 0.9_f64.sqrt());
            return;
        }
        // Take over only once the car has been too fast for a while: a young track's speed is
        // noisy (first estimates of a 15 km/h car reach 20 km/h).
        if plan.followable(v) {
            self.too_fast_since = None;
        } else {
            let since = *self.too_fast_since.get_or_insert(t);
            self.ambushing = (t - since).as_secs_f64() >= FAST_CAR_CONFIRM_S;
        }
    }

    /// With the plan in charge: the length of straight ahead of the car is enough to land in.
    fn window_ahead(&self, t: Time) -> bool {
        self.ambush
            .as_ref()
            .is_some_and(|plan| plan.landing_window_ahead(t, self.config.fast_car_coast_s))
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The SO(3) controller's integral terms (world, body), m/s²: what it has learnt of the
    /// disturbances (wind, imbalance).
    pub fn integral_terms(&self) -> (Vec3, Vec3) {
        self.controller.integral_terms()
    }

    /// The car tracker.
    pub fn car_tracker(&self) -> &CarTracker {
        &self.tracker
    }

    /// One 100 Hz step (also [`Pilot::update`]).
    pub fn update(&mut self, inputs: &PilotInputs) -> PilotOutput {
        let (t, uav) = (inputs.t, inputs.uav);
        let dt = control_dt(self.started, self.last_t, t, CONTROL_PERIOD_S);
        self.last_t = t;
        if !self.started {
            self.started = true;
            self.start_p = uav.p_w;
            self.mpc.reset(&Reference::hold(uav.p_w, 0.0));
        }
        let height_above_pad = uav.p_w.z - self.pad_height_m;
        let accepted = handle_detections(&mut self.tracker, inputs.detections, height_above_pad);
        self.tracker.update(t);
        let estimate = self.tracker.estimate(t);
        self.update_ambushing(t, estimate.as_ref());
        let machine = self.machine_inputs(t, uav, estimate.as_ref(), inputs.range_m);
        self.phase = transition(self.phase, &machine, &self.config);

        let reference = self.reference(t, uav, estimate.as_ref());
        if self.phase == Phase::Takeoff && uav.p_w.z < 0.3 {
            // On the ground the integrators would wind up against the ground reaction.
            self.controller.reset();
        }
        let near_roof = matches!(self.phase, Phase::Land | Phase::AscendAndRepeat)
            && uav.p_w.z - self.touchdown_height_m < self.config.touchdown_tilt_height_m;
        self.controller
            .set_tilt_limit_deg(near_roof.then_some(self.config.touchdown_max_tilt_deg));
        let command = self.controller.update(uav, &reference, dt);
        PilotOutput {
            command,
            motors_on: self.phase != Phase::Landed,
            phase: Some(self.phase),
            reference,
            car_estimate: estimate,
            accepted,
        }
    }

    fn target_point(&self) -> Vec3 {
        let c = &self.config;
        match (self.phase, c.strategy) {
            (Phase::Takeoff, SearchStrategy::Baseline) => {
                Vec3::new(self.start_p.x, self.start_p.y, c.takeoff_height_m + 0.5)
            }
            (Phase::Takeoff, SearchStrategy::Intercept) => {
                Vec3::new(self.start_p.x, self.start_p.y, c.search_point_m[2])
            }
            (_, SearchStrategy::Baseline) => Vec3::from(c.waiting_point_m),
            (_, SearchStrategy::Intercept) => Vec3::from(c.search_point_m),
        }
    }

    fn machine_inputs(
        &mut self,
        t: Time,
        uav: &UavState,
        estimate: Option<&CarState>,
        range_m: Option<f64>,
    ) -> MachineInputs {
        let aborted = matches!(self.phase, Phase::AscendAndRepeat | Phase::Failsafe);
        let strict = aborted;
        let touchdown = (self.phase == Phase::Land || aborted)
            && self.touchdown.update(
                &self.config,
                t,
                uav,
                self.touchdown_height_m,
                range_m,
                strict,
            );
        if !(self.phase == Phase::Land || aborted) {
            self.touchdown.reset();
        }
        let c = &self.config;
        let at_target = match self.phase {
            Phase::Failsafe => uav.p_w.z >= c.safe_height_m - 0.3,
            _ => (uav.p_w - self.target_point()).norm() <= c.waiting_point_tolerance_m,
        };
        let detection_age_s = self
            .tracker
            .estimator()
            .last_accepted()
            .map_or(f64::INFINITY, |last| (t - last).as_secs_f64().max(0.0));
        let (horizontal_error_m, relative_speed_mps) = match estimate {
            Some(e) => (
                (uav.p_w - e.p_w).xy().norm(),
                (uav.v_w - e.v_w()).xy().norm(),
            ),
            None => (f64::INFINITY, f64::INFINITY),
        };
        let straight_ahead = if self.ambushing {
            self.window_ahead(t)
        } else {
            (!self.config.land_only_on_straights || self.road_straight_ahead(t))
                && self.followable_ahead(t)
        };
        MachineInputs {
            height_m: uav.p_w.z,
            at_target,
            // The plan coasting the car along the road keeps it tracked until the landing.
            car_tracked: (estimate.is_some() && !self.tracker.prediction().is_empty())
                || (self.ambushing && self.phase != Phase::Land),
            detection_age_s,
            horizontal_error_m,
            relative_speed_mps,
            straight_ahead,
            touchdown,
            tilt_deg: uav.tilt_deg(),
            car_accel_mps2: estimate.map_or(0.0, |e| e.accel.abs()),
            coasting: self.ambushing,
        }
    }

    /// Whether the predicted road stays straight over the landing's look-ahead.
    fn road_straight_ahead(&self, t: Time) -> bool {
        let c = &self.config;
        !self.tracker.prediction().points().is_empty()
            && self
                .prediction_ahead(t)
                .all(|p| p.curvature.abs() < c.straight_curvature_per_m)
    }

    /// Whether the UAV can follow the predicted car over the landing's look-ahead: the lateral
    /// acceleration v²K of every point within `land_max_lateral_accel_ratio` × the MPC's
    /// horizontal limit. A car a little too fast for a loop is followed, cutting inside it, but a
    /// landing there ends beside the pad.
    fn followable_ahead(&self, t: Time) -> bool {
        let limit = self.config.land_max_lateral_accel_ratio * self.max_horizontal_accel_mps2;
        self.prediction_ahead(t)
            .all(|p| p.v_w.xy().norm_squared() * p.curvature.abs() <= limit)
    }

    /// The predicted points over the landing's look-ahead (`straight_lookahead_s` from `t`).
    fn prediction_ahead(&self, t: Time) -> impl Iterator<Item = &PredictedPoint> {
        let end = t + Time::from_secs_f64(self.config.straight_lookahead_s);
        self.tracker
            .prediction()
            .points()
            .iter()
            .filter(move |p| p.t >= t && p.t <= end)
    }

    fn reference(&mut self, t: Time, uav: &UavState, estimate: Option<&CarState>) -> Reference {
        if let Some(r) = self.run_in_reference(t, uav, estimate) {
            return r;
        }
        let c = &self.config;
        let cruise = match c.strategy {
            SearchStrategy::Baseline => c.waiting_point_m[2],
            SearchStrategy::Intercept => c.search_point_m[2],
        };
        let z_follow = match self.phase {
            Phase::AlignHorizontally => cruise,
            Phase::Descend | Phase::AlignForLanding => c.approach_height_m,
            Phase::Land => self.touchdown_height_m - c.land_target_below_roof_m,
            _ => c.safe_height_m.max(cruise),
        };
        let prediction = self.tracker.prediction();
        let matched_accel = c.approach_accel_ratio * self.max_horizontal_accel_mps2;
        let following = match self.phase {
            Phase::AlignHorizontally | Phase::Descend | Phase::AlignForLanding
                if c.approach_matched =>
            {
                matched_meeting_setpoint(
                    t,
                    &uav.p_w,
                    &uav.v_w,
                    prediction,
                    z_follow,
                    (matched_accel, self.max_horizontal_accel_mps2),
                    &self.offsets,
                    &mut self.setpoint,
                )
            }
            Phase::AlignHorizontally => meeting_point_setpoint(
                t,
                &uav.p_w,
                prediction,
                z_follow,
                &self.offsets,
                &mut self.setpoint,
            ),
            p if p.follows_car() => {
                follow_setpoint(t, prediction, z_follow, &self.offsets, &mut self.setpoint)
            }
            _ => false,
        };
        if following {
            if self.phase == Phase::Land {
                hold_course_after(c.straight_lookahead_s, &self.offsets, &mut self.setpoint);
            }
            return self.mpc.update_following(&self.setpoint);
        }
        let target = match self.phase {
            Phase::Failsafe | Phase::AscendAndRepeat => {
                Vec3::new(uav.p_w.x, uav.p_w.y, c.safe_height_m)
            }
            Phase::Landed => uav.p_w,
            _ => self.target_point(),
        };
        self.mpc.update_positioning(target, 0.0)
    }
}

impl Autopilot {
    /// The fast-car plan's set point, when it is in charge and the car is not in a window long
    /// enough to land in: hold on the next window's line, then run in along it.
    fn run_in_reference(
        &mut self,
        t: Time,
        uav: &UavState,
        estimate: Option<&CarState>,
    ) -> Option<Reference> {
        let following = matches!(
            self.phase,
            Phase::AlignHorizontally
                | Phase::Descend
                | Phase::AlignForLanding
                | Phase::AscendAndRepeat
        );
        if !self.ambushing || !following {
            return None;
        }
        if self.window_ahead(t) && estimate.is_some() {
            return None;
        }
        let c = &self.config;
        let z = match self.phase {
            Phase::AlignHorizontally => match c.strategy {
                SearchStrategy::Baseline => c.waiting_point_m[2],
                SearchStrategy::Intercept => c.search_point_m[2],
            },
            // Hold where the camera sees farther; descend to the approach height on the run-in.
            _ => c.safe_height_m.max(c.approach_height_m),
        };
        if self.phase == Phase::AscendAndRepeat && uav.p_w.z < c.approach_height_m {
            // Just aborted over the roof: climb along the car's line at its speed first (turning
            // after the car into a turn the UAV cannot follow, or toward the next window, this
            // low would tilt the legs into the roof).
            let climb = c.safe_height_m.max(c.approach_height_m);
            let (p0, v) = match estimate {
                Some(e) => (e.p_w, e.v_w()),
                None => (uav.p_w, uav.v_w),
            };
            let v = Vec3::new(v.x, v.y, 0.0);
            for (k, offset) in self.offsets.iter().enumerate() {
                let tau = offset.as_secs_f64();
                self.setpoint.p_w[k] = Vec3::new(p0.x, p0.y, climb) + v * tau;
                self.setpoint.v_w[k] = v;
                self.setpoint.a_w[k] = Vec3::zeros();
            }
            return Some(self.mpc.update_following(&self.setpoint));
        }
        let plan = self.ambush.as_mut()?;
        let car = plan.car_now(t, c.fast_car_coast_s)?;
        let run_in = plan.run_in(t, car, &uav.p_w)?;
        plan.setpoint(
            t,
            &run_in,
            car.2,
            (z, c.approach_height_m),
            &self.offsets,
            &mut self.setpoint,
        );
        Some(self.mpc.update_following(&self.setpoint))
    }
}

impl Pilot for Autopilot {
    fn update(&mut self, inputs: &PilotInputs) -> PilotOutput {
        Autopilot::update(self, inputs)
    }

    fn car_tracker(&self) -> Option<&CarTracker> {
        Some(&self.tracker)
    }

    fn mpc(&self) -> Option<&MpcTracker> {
        Some(&self.mpc)
    }
}
