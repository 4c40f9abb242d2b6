//! UAV state estimation (§7): one smooth, reliable state from the flight controller's odometry,
//! the RTK receiver and the rangefinder.
//!
//! - **Horizontal** (§7.1, Eq. 6–9): the estimate follows the flight controller's position
//!   *increments*, turned into the world's orientation by the estimated compass offset, so it
//!   adds no drift of its own and follows the flight controller's relative motion through RTK
//!   outages; RTK fixed (and float, with its larger σ) corrects an offset through the LKF, applied
//!   through a slew limit. An EKF reset (the reset counter changes) is not an increment.
//! - **Compass offset**: the angle between the RTK track and the flight controller's track over
//!   a few metres of travel, filtered.
//! - **Vertical** (§7.2): the flight controller's (barometric) height by the same increments,
//!   corrected by RTK fixed only, by the rangefinder when the caller says it sees the ground, and
//!   by the detector's height above the pad (the ring's apparent size; §7.2's vision height)
//!   when the caller says the detection is the pad it lands on; every source is gated, and a run of outliers switches it off for a while (anomaly
//!   detection).
//! - **Velocity**: a complementary filter: the estimated position's derivative below
//!   `velocity_tau_s`, the flight controller's velocity above, so it is smooth and consistent
//!   with the position it reports.
//! - **Late measurements** are applied at their own time through a short history of the
//!   flight-controller track ([`channel`] says why this is exact for Eq. 6's model).
//!
//! After [`UavEstimator::new`] nothing allocates; it reads no clock.

pub mod channel;
pub mod config;

pub use channel::{Gate, OffsetChannel, SourceHealth, Verdict};
pub use config::{UavEstimatorConfig, UavStateSource};

use alight_msgs::{FcOdometry, GnssFix, GpsFixType, Quat, Time, UavState, Vec3};

/// Which vertical sources the caller allows now (the state machine's phase decides: §7.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VerticalSources {
    /// RTK height (fixed only).
    pub rtk: bool,
    /// The rangefinder, reading the ground (false while the car may be below).
    pub rangefinder: bool,
    /// The detector's height above the pad (the landing phases, a detection of the tracked car).
    pub vision: bool,
}

impl Default for VerticalSources {
    fn default() -> Self {
        VerticalSources {
            rtk: true,
            rangefinder: true,
            vision: false,
        }
    }
}

/// The detector's height of the UAV above the pad (§7.2's vision height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisionHeight {
    /// When the image was exposed.
    pub t_capture: Time,
    /// The UAV centre's height above the pattern, m.
    pub height_above_pad_m: f64,
    /// The pad's height above the ground (the stack's belief), m.
    pub pad_height_m: f64,
}

/// The estimator's health: what it used and what it switched off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavEstimateHealth {
    /// The last RTK fix type.
    pub rtk_fix: GpsFixType,
    /// Horizontal RTK corrections.
    pub rtk_horizontal: SourceHealth,
    /// Vertical RTK corrections.
    pub rtk_vertical: SourceHealth,
    /// Rangefinder corrections.
    pub rangefinder: SourceHealth,
    /// The detector's height corrections.
    pub vision: SourceHealth,
    /// The estimated compass offset, rad.
    pub yaw_offset_rad: f64,
    /// EKF resets seen.
    pub fc_resets: u32,
    /// Age of the newest flight-controller message, s.
    pub fc_age_s: f64,
}

/// The fused estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavEstimate {
    /// The state, world frame.
    pub state: UavState,
    /// The sources.
    pub health: UavEstimateHealth,
}

const HISTORY_CAPACITY: usize = 256;

/// One point of the flight controller's track in the world's orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TrackPoint {
    t: Time,
    /// The integrated, de-rotated track (Eq. 9 without the offset).
    q: Vec3,
}

/// §7's UAV state estimator.
#[derive(Debug, Clone)]
pub struct UavEstimator {
    config: UavEstimatorConfig,
    channels: [OffsetChannel; 3],
    history: [TrackPoint; HISTORY_CAPACITY],
    head: usize,
    len: usize,
    last_fc: Option<FcOdometry>,
    track: Vec3,
    yaw_offset: f64,
    yaw_anchor: Option<(Vec3, Vec3)>,
    velocity_lp: Vec3,
    fc_velocity_lp: Vec3,
    last_position: Option<(Time, Vec3)>,
    last_t: Option<Time>,
    health: UavEstimateHealth,
    start: Vec3,
}

fn rot_z(angle: f64, v: &Vec3) -> Vec3 {
    let (s, c) = angle.sin_cos();
    Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

impl UavEstimator {
    /// An estimator that starts at `start` (the take-off point, world frame) until the first
    /// RTK fix corrects it.
    pub fn new(config: &UavEstimatorConfig, start: Vec3) -> Self {
        let rw = config.offset_random_walk_m_per_sqrt_s;
        let empty = TrackPoint {
            t: Time::ZERO,
            q: Vec3::zeros(),
        };
        UavEstimator {
            config: config.clone(),
            channels: [
                OffsetChannel::new(rw),
                OffsetChannel::new(rw),
                OffsetChannel::new(rw),
            ],
            history: [empty; HISTORY_CAPACITY],
            head: 0,
            len: 0,
            last_fc: None,
            track: Vec3::zeros(),
            yaw_offset: 0.0,
            yaw_anchor: None,
            velocity_lp: Vec3::zeros(),
            fc_velocity_lp: Vec3::zeros(),
            last_position: None,
            last_t: None,
            health: UavEstimateHealth {
                rtk_fix: GpsFixType::NoFix,
                rtk_horizontal: SourceHealth::default(),
                rtk_vertical: SourceHealth::default(),
                rangefinder: SourceHealth::default(),
                vision: SourceHealth::default(),
                yaw_offset_rad: 0.0,
                fc_resets: 0,
                fc_age_s: f64::INFINITY,
            },
            start,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &UavEstimatorConfig {
        &self.config
    }

    fn gate(&self) -> Gate {
        Gate {
            sigma: self.config.gate_sigma,
            rejections: self.config.anomaly_rejections,
            hold_s: self.config.anomaly_hold_s,
            max_innovation_m: f64::INFINITY,
        }
    }

    /// Whether the flight controller has spoken yet.
    pub fn has_odometry(&self) -> bool {
        self.last_fc.is_some()
    }

    fn push_history(&mut self, point: TrackPoint) {
        let i = (self.head + self.len) % HISTORY_CAPACITY;
        self.history[i] = point;
        if self.len < HISTORY_CAPACITY {
            self.len += 1;
        } else {
            self.head = (self.head + 1) % HISTORY_CAPACITY;
        }
    }

    /// The de-rotated track at `t` (linear between points; `None` older than the history).
    fn track_at(&self, t: Time) -> Option<Vec3> {
        if self.len == 0 {
            return None;
        }
        let at = |k: usize| self.history[(self.head + k) % HISTORY_CAPACITY];
        let newest = at(self.len - 1);
        if t >= newest.t {
            return Some(newest.q);
        }
        if t < at(0).t {
            return None;
        }
        for k in (0..self.len - 1).rev() {
            let (a, b) = (at(k), at(k + 1));
            if t >= a.t {
                let span = (b.t - a.t).as_secs_f64();
                let u = if span > 0.0 {
                    (t - a.t).as_secs_f64() / span
                } else {
                    1.0
                };
                return Some(a.q + (b.q - a.q) * u);
            }
        }
        None
    }

    /// Take one flight-controller message (Eq. 8–9).
    pub fn odometry(&mut self, m: &FcOdometry) {
        if let Some(last) = self.last_fc {
            if m.t <= last.t {
                return; // out of order or repeated: the increments must not run backwards
            }
            let increment = if m.reset_counter != last.reset_counter {
                // An EKF reset jumped the position: the velocity stands in for the increment.
                self.health.fc_resets += 1;
                last.v_fc * (m.t - last.t).as_secs_f64()
            } else {
                m.p_fc - last.p_fc
            };
            self.track += rot_z(-self.yaw_offset, &increment);
        } else {
            // The first message: the track starts where the UAV is believed to start.
            self.track = Vec3::zeros();
            for (axis, ch) in self.channels.iter_mut().enumerate() {
                if !ch.initialised() {
                    ch.start_at(self.start[axis], 0.25);
                }
            }
        }
        self.last_fc = Some(*m);
        self.push_history(TrackPoint {
            t: m.t,
            q: self.track,
        });
    }

    /// Take one RTK fix (late: applied at its own time); its height only with `vertical`.
    pub fn rtk(&mut self, fix: &GnssFix, now: Time, vertical: bool) {
        self.health.rtk_fix = fix.fix;
        if !fix.fix.has_position() || fix.fix < GpsFixType::RtkFloat {
            return; // DGPS and 3-D fixes are no better than the flight controller's own GPS
        }
        let Some(track) = self.track_at(fix.t) else {
            return;
        };
        let Some(fc) = self.last_fc else {
            return;
        };
        // The antenna's offset with the attitude the flight controller reports (de-rotated).
        let q_wb = Quat::from_euler_angles(0.0, 0.0, -self.yaw_offset) * fc.q_fcb;
        let p = fix.p_w - q_wb * Vec3::from(self.config.rtk_lever_arm_m);
        self.measure_yaw(&p, &track);
        let gate = self.gate();
        let t_s = now.as_secs_f64();
        let [sh, sv] = fix.sigma_m;
        for axis in 0..2 {
            let ch = &mut self.channels[axis];
            let health = &mut self.health.rtk_horizontal;
            let was = health.active(t_s);
            ch.correct(p[axis] - track[axis], sh, &gate, health, t_s);
            if was && !health.active(t_s) {
                ch.reopen(1.0);
            }
        }
        if vertical && fix.fix == GpsFixType::RtkFixed {
            let ch = &mut self.channels[2];
            let health = &mut self.health.rtk_vertical;
            ch.correct(p.z - track.z, sv, &gate, health, t_s);
        }
    }

    /// The compass offset from the RTK track against the flight controller's (de-rotated) track.
    fn measure_yaw(&mut self, rtk: &Vec3, track: &Vec3) {
        let Some((a_rtk, a_track)) = self.yaw_anchor else {
            self.yaw_anchor = Some((*rtk, *track));
            return;
        };
        let (d_rtk, d_track) = ((rtk - a_rtk).xy(), (track - a_track).xy());
        if d_rtk.norm() < self.config.yaw_baseline_m {
            return;
        }
        self.yaw_anchor = Some((*rtk, *track));
        let ratio = d_track.norm() / d_rtk.norm();
        if !(0.8..1.25).contains(&ratio) {
            return; // the tracks disagree in length (a reset, an RTK jump): not an angle
        }
        let error = (d_track.x * d_rtk.y - d_track.y * d_rtk.x).atan2(d_track.dot(&d_rtk));
        self.yaw_offset -= self.config.yaw_gain * error;
        self.health.yaw_offset_rad = self.yaw_offset;
    }

    /// Take one rangefinder reading (m along −b3), if the caller says it sees the ground.
    fn rangefinder(&mut self, range_m: f64, now: Time) {
        let Some(fc) = self.last_fc else {
            return;
        };
        let down = -(fc.q_fcb * Vec3::z());
        if down.z > -0.5 {
            return; // tilted past 60°: not a height
        }
        let height = -down.z * (range_m + self.config.rangefinder_offset_m);
        let gate = Gate {
            max_innovation_m: self.config.rangefinder_max_jump_m,
            ..self.gate()
        };
        let sigma = self.config.rangefinder_sigma_m;
        let t_s = now.as_secs_f64();
        let track = self.track_at(now).unwrap_or(self.track);
        self.channels[2].correct(
            height - track.z,
            sigma,
            &gate,
            &mut self.health.rangefinder,
            t_s,
        );
    }

    /// Take one detector height (late: applied at its exposure time). 1-σ:
    /// `vision_height_sigma` of the height, at least `vision_height_min_sigma_m`; a step beyond
    /// `vision_height_max_jump_m` is an outlier (a false detection, a mis-measured ring).
    fn vision_height(&mut self, v: &VisionHeight, now: Time) {
        let (height_m, t_capture, pad_height_m) =
            (v.height_above_pad_m, v.t_capture, v.pad_height_m);
        let c = &self.config;
        if !(height_m.is_finite() && height_m > 0.0 && height_m <= c.vision_height_max_m) {
            return;
        }
        let Some(track) = self.track_at(t_capture) else {
            return;
        };
        let gate = Gate {
            max_innovation_m: c.vision_height_max_jump_m,
            ..self.gate()
        };
        let sigma = (c.vision_height_sigma * height_m).max(c.vision_height_min_sigma_m);
        self.channels[2].correct(
            pad_height_m + height_m - track.z,
            sigma,
            &gate,
            &mut self.health.vision,
            now.as_secs_f64(),
        );
    }

    /// One control period at `now`: the odometry and fixes that arrived, the rangefinder's
    /// reading, the detector's heights, the vertical sources allowed; the estimate at `now`
    /// (`None` before the flight controller's first message).
    pub fn update(
        &mut self,
        now: Time,
        odometry: &[FcOdometry],
        fixes: &[GnssFix],
        range_m: Option<f64>,
        vision: &[VisionHeight],
        sources: VerticalSources,
    ) -> Option<UavEstimate> {
        for m in odometry {
            self.odometry(m);
        }
        let dt = self
            .last_t
            .map_or(0.0, |l| (now - l).as_secs_f64().max(0.0));
        self.last_t = Some(now);
        for ch in &mut self.channels {
            ch.predict(dt);
        }
        for f in fixes {
            self.rtk(f, now, sources.rtk);
        }
        if let (Some(r), true) = (range_m, sources.rangefinder) {
            self.rangefinder(r, now);
        }
        if sources.vision {
            for v in vision {
                self.vision_height(v, now);
            }
        }
        let c = &self.config;
        for ch in &mut self.channels {
            ch.slew(dt, c.slew_rate_mps, c.slew_step_m);
        }
        let fc = self.last_fc?;
        let age = (now - fc.t).as_secs_f64().max(0.0);
        self.health.fc_age_s = age;
        let v_fc = rot_z(-self.yaw_offset, &fc.v_fc);
        // The newest odometry is `age` old: carry it to now on its velocity.
        let p =
            Vec3::from_fn(|axis, _| self.track[axis] + self.channels[axis].applied()) + v_fc * age;
        let tau = c.velocity_tau_s;
        if let Some((t0, p0)) = self.last_position {
            let step = (now - t0).as_secs_f64();
            if step > 0.0 {
                let a = step / (tau + step);
                self.velocity_lp += ((p - p0) / step - self.velocity_lp) * a;
                self.fc_velocity_lp += (v_fc - self.fc_velocity_lp) * a;
            }
        } else {
            self.velocity_lp = v_fc;
            self.fc_velocity_lp = v_fc;
        }
        self.last_position = Some((now, p));
        let v = self.velocity_lp + (v_fc - self.fc_velocity_lp);
        // The attitude too is carried to now, on the body rate.
        let q_fcb = fc.q_fcb * Quat::from_scaled_axis(fc.omega_b * age);
        let q_wb = Quat::from_euler_angles(0.0, 0.0, -self.yaw_offset) * q_fcb;
        Some(UavEstimate {
            state: UavState {
                p_w: p,
                v_w: v,
                q_wb,
                omega_b: fc.omega_b,
            },
            health: self.health,
        })
    }
}
