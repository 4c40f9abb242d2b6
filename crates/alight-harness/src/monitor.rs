//! The task's metrics, watched tick by tick (allocation-free): the hover error, the step's
//! speeds, accelerations, overshoot and settling, the follow error.

use crate::scenario::{Scenario, Task};
use alight_control::mpc::AxisBounds;
use alight_msgs::{Reference, Time, Vec3};
use alight_sim::car::CarTrajectory;
use std::collections::BTreeMap;

/// Per-task bookkeeping.
#[derive(Debug, Clone)]
pub enum Monitor {
    /// The mission's metrics are its outcome and phases (the trial keeps them).
    Mission,
    /// 3-D error from the held point after the settling time.
    Hover {
        /// The held point.
        target: Vec3,
        /// Counting from here.
        settle: Time,
        /// Σ e².
        sum_sq: f64,
        /// Samples.
        n: u64,
    },
    /// The positioning move.
    Step(StepMonitor),
    /// The follow error.
    Follow(FollowMonitor),
}

/// The step task's bookkeeping.
#[derive(Debug, Clone)]
pub struct StepMonitor {
    start: Vec3,
    target: Vec3,
    command_at: Time,
    band: f64,
    bounds: [AxisBounds; 3],
    max_speed: f64,
    max_accel: f64,
    max_speed_ratio: f64,
    max_accel_ratio: f64,
    uav_max_speed: f64,
    overshoot: f64,
    last_outside: Option<Time>,
}

/// The follow task's bookkeeping.
#[derive(Debug, Clone)]
pub struct FollowMonitor {
    within: f64,
    counting: bool,
    sum_sq: f64,
    max: f64,
    n: u64,
}

/// |x| over the bound on its side of zero.
fn ratio(x: f64, lo: f64, hi: f64) -> f64 {
    if x >= 0.0 {
        x / hi
    } else {
        x / lo
    }
}

impl Monitor {
    /// The monitor of the scenario's task.
    pub fn new(scenario: &Scenario) -> Self {
        match scenario.task {
            Task::Mission => Monitor::Mission,
            Task::Hover => Monitor::Hover {
                target: Vec3::from(scenario.hover.position_m),
                settle: Time::from_secs_f64(scenario.hover.settle_s),
                sum_sq: 0.0,
                n: 0,
            },
            Task::Step => {
                let c = &scenario.step;
                Monitor::Step(StepMonitor {
                    start: Vec3::from(c.start_m),
                    target: Vec3::from(c.target_m),
                    command_at: Time::from_secs_f64(c.command_at_s),
                    band: c.settle_band_m,
                    bounds: scenario.mpc.axis_bounds(),
                    max_speed: 0.0,
                    max_accel: 0.0,
                    max_speed_ratio: 0.0,
                    max_accel_ratio: 0.0,
                    uav_max_speed: 0.0,
                    overshoot: 0.0,
                    last_outside: None,
                })
            }
            Task::Follow => Monitor::Follow(FollowMonitor {
                within: scenario.follow.count_within_m,
                counting: false,
                sum_sq: 0.0,
                max: 0.0,
                n: 0,
            }),
        }
    }

    /// Watch the state at `t`: the UAV at `p` moving at `v`, the pilot's `reference`.
    pub fn observe(
        &mut self,
        t: Time,
        p: &Vec3,
        v: &Vec3,
        reference: &Reference,
        car: &CarTrajectory,
    ) {
        match self {
            Monitor::Mission => {}
            Monitor::Hover {
                target,
                settle,
                sum_sq,
                n,
            } => {
                if t >= *settle {
                    *sum_sq += (p - *target).norm_squared();
                    *n += 1;
                }
            }
            Monitor::Step(m) => {
                let r = reference;
                m.max_speed = m.max_speed.max(r.v_w.norm());
                m.max_accel = m.max_accel.max(r.a_w.norm());
                for axis in 0..3 {
                    let b = &m.bounds[axis];
                    m.max_speed_ratio = m.max_speed_ratio.max(ratio(r.v_w[axis], b.v_min, b.v_max));
                    m.max_accel_ratio = m.max_accel_ratio.max(ratio(r.a_w[axis], b.a_min, b.a_max));
                }
                m.uav_max_speed = m.uav_max_speed.max(v.norm());
                if t >= m.command_at {
                    let dir = (m.target - m.start).normalize();
                    m.overshoot = m.overshoot.max((p - m.target).dot(&dir));
                    if (p - m.target).norm() > m.band {
                        m.last_outside = Some(t);
                    }
                }
            }
            Monitor::Follow(m) => {
                let c = car.state_at(t);
                let e = (p.xy() - c.p_w.xy()).norm();
                m.counting |= e <= m.within;
                if m.counting {
                    m.sum_sq += e * e;
                    m.max = m.max.max(e);
                    m.n += 1;
                }
            }
        }
    }

    /// The task's metrics, the UAV ending at `p` after `period`-long control periods.
    pub fn metrics(&self, p: &Vec3, period: Time, out: &mut BTreeMap<String, Option<f64>>) {
        let mut put = |k: &str, v: Option<f64>| {
            out.insert(k.to_string(), v);
        };
        match self {
            Monitor::Mission => {}
            Monitor::Hover { sum_sq, n, .. } => {
                put("rms_error_m", (*n > 0).then(|| (sum_sq / *n as f64).sqrt()));
            }
            Monitor::Step(m) => {
                put("max_speed_mps", Some(m.max_speed));
                put("max_accel_mps2", Some(m.max_accel));
                put("max_speed_ratio", Some(m.max_speed_ratio));
                put("max_accel_ratio", Some(m.max_accel_ratio));
                put("uav_max_speed_mps", Some(m.uav_max_speed));
                put("overshoot_m", Some(m.overshoot.max(0.0)));
                let settled = (p - m.target).norm() <= m.band;
                let settle = match m.last_outside {
                    _ if !settled => None,
                    None => Some(0.0),
                    Some(last) => Some((last + period - m.command_at).as_secs_f64()),
                };
                put("settle_time_s", settle);
            }
            Monitor::Follow(m) => {
                put(
                    "follow_rms_error_m",
                    (m.n > 0).then(|| (m.sum_sq / m.n as f64).sqrt()),
                );
                put("follow_max_error_m", (m.n > 0).then_some(m.max));
            }
        }
    }
}
