//! The car: a kinematic car-like model (the model of the paper's Eq. 3, used here as ground truth)
//! driven along its road by a simple driver.
//!
//! State (x, y, φ, K, v, a). The driver steers with the road's curvature previewed over the
//! steering lag plus feedback on lateral and heading error; the curvature follows the driver's
//! command with a first-order lag (no curvature steps), the speed follows the speed profile with
//! an acceleration limit. A small seeded Gauss–Markov noise on the steering makes every lap a
//! little different. The car does not react to the UAV, so a whole trial's car motion is computed
//! once at start-up ([`CarTrajectory`]) and sampled at any time.

use crate::rng::{stream, Stream};
use crate::track::{wrap, Track, TrackKind};
use alight_msgs::road_spec::{Figure8Config, PathConfig, RoadSpec};
use alight_msgs::{check, CarState, Time, Trajectory, TrajectorySample, Vec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// One step of the speed profile: from `from_s` on, drive at `speed_kmh`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedStep {
    /// Start of this step, s from the start of the trial.
    pub from_s: f64,
    /// Speed, km/h.
    pub speed_kmh: f64,
}

/// Where on the road the car starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CarStart {
    /// A random point and direction per seed (MBZIRC rules).
    Random,
    /// At `start_arclength_m`, forward.
    Fixed,
}

/// Car and road parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CarConfig {
    /// The road.
    pub track: TrackKind,
    /// Length of a straight road, m.
    pub straight_length_m: f64,
    /// A figure 8 of any size (`track = "figure8"`).
    pub figure8: Figure8Config,
    /// A road through points, from a CSV or GeoJSON file or given inline (`track = "path"`).
    pub path: PathConfig,
    /// Speed profile (MBZIRC 2017: 15 km/h, 10 km/h after 6 min, 5 km/h after 12 min).
    pub speed_profile: Vec<SpeedStep>,
    /// Longitudinal acceleration limit, m/s².
    pub max_accel_mps2: f64,
    /// Start point policy.
    pub start: CarStart,
    /// Start arc length for [`CarStart::Fixed`], m.
    pub start_arclength_m: f64,
    /// Whether the road is known in advance (then the estimator may use the track prior).
    pub known_in_advance: bool,
    /// Height of the landing pad above the ground, m.
    pub pad_height_m: f64,
    /// Steering lag (curvature time constant), s.
    pub steering_time_constant_s: f64,
    /// Standard deviation of the driver's steering noise, 1/m.
    pub steering_noise_std_per_m: f64,
    /// Correlation time of the steering noise, s.
    pub steering_noise_time_constant_s: f64,
}

impl CarConfig {
    /// The road, as the world and (when known in advance) the stack describe it.
    pub fn road(&self) -> RoadSpec {
        RoadSpec {
            track: self.track,
            straight_length_m: self.straight_length_m,
            figure8: self.figure8.clone(),
            path: self.path.clone(),
        }
    }

    /// The road's geometry. A configuration that passed [`CarConfig::problems`] always has one;
    /// otherwise the rules' figure 8 stands in.
    pub fn track(&self) -> Track {
        self.road().track().unwrap_or_else(|_| Track::mbzirc2017())
    }
}

impl Default for CarConfig {
    fn default() -> Self {
        let kmh = |from_s: f64, speed_kmh: f64| SpeedStep { from_s, speed_kmh };
        CarConfig {
            track: TrackKind::Mbzirc2017,
            straight_length_m: 2000.0,
            figure8: Figure8Config::default(),
            path: PathConfig::default(),
            speed_profile: vec![kmh(0.0, 15.0), kmh(360.0, 10.0), kmh(720.0, 5.0)],
            max_accel_mps2: 1.0,
            start: CarStart::Random,
            start_arclength_m: 0.0,
            known_in_advance: true,
            pad_height_m: 1.5,
            steering_time_constant_s: 0.25,
            steering_noise_std_per_m: 0.002,
            steering_noise_time_constant_s: 2.0,
        }
    }
}

impl CarConfig {
    /// Problems with the values, each naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.speed_profile.is_empty() {
            out.push("car.speed_profile must have at least one step".to_string());
        }
        for (i, step) in self.speed_profile.iter().enumerate() {
            if !(0.0..=200.0).contains(&step.speed_kmh) {
                out.push(format!(
                    "car.speed_profile[{i}].speed_kmh must be in [0, 200], got {}",
                    step.speed_kmh
                ));
            }
            if i > 0 && step.from_s <= self.speed_profile[i - 1].from_s {
                out.push(format!(
                    "car.speed_profile[{i}].from_s must increase, got {}",
                    step.from_s
                ));
            }
        }
        check::positive(
            "car",
            &[
                ("max_accel_mps2", self.max_accel_mps2),
                ("steering_time_constant_s", self.steering_time_constant_s),
                (
                    "steering_noise_time_constant_s",
                    self.steering_noise_time_constant_s,
                ),
            ],
            &mut out,
        );
        // The road: a straight's length bounds its samples as the stack's does; a figure 8's
        // parameters and a path's points are checked by building the road.
        if !(self.straight_length_m > 0.0 && self.straight_length_m <= 100_000.0) {
            out.push(format!(
                "car.straight_length_m must be in (0, 100000], got {}",
                self.straight_length_m
            ));
        } else {
            out.extend(self.road().problems("car"));
        }
        if !(0.0..=5.0).contains(&self.pad_height_m) {
            out.push(format!(
                "car.pad_height_m must be in [0, 5], got {}",
                self.pad_height_m
            ));
        }
        if !(0.0..=0.05).contains(&self.steering_noise_std_per_m) {
            out.push(format!(
                "car.steering_noise_std_per_m must be in [0, 0.05], got {}",
                self.steering_noise_std_per_m
            ));
        }
        out
    }

    /// Commanded speed at time `t_s`, m/s.
    pub fn profile_speed_mps(&self, t_s: f64) -> f64 {
        let idx = self
            .speed_profile
            .partition_point(|s| s.from_s <= t_s)
            .saturating_sub(1);
        self.speed_profile
            .get(idx)
            .map_or(0.0, |s| s.speed_kmh / 3.6)
    }
}

/// The car's motion over a whole trial, at a fixed rate.
#[derive(Debug, Clone)]
pub struct CarTrajectory {
    states: Vec<CarState>,
    trajectory: Trajectory,
    period: Time,
    track: Track,
}

impl CarTrajectory {
    /// Drive the car for `duration` with the model stepped every `period`.
    pub fn simulate(config: &CarConfig, seed: u64, duration: Time, period: Time) -> Self {
        let base = config.track();
        let mut start_rng = stream(seed, Stream::CarStart);
        let (track, s0) = match config.start {
            CarStart::Fixed => (base, config.start_arclength_m),
            CarStart::Random => {
                let track = if start_rng.random::<bool>() {
                    base.reversed()
                } else {
                    base
                };
                let s0 = if track.is_closed() {
                    start_rng.random::<f64>() * track.length()
                } else {
                    // Open road: start in the first fifth so the road lasts.
                    start_rng.random::<f64>() * 0.2 * track.length()
                };
                (track, s0)
            }
        };
        let mut noise_rng = stream(seed, Stream::CarDriver);
        let dt = period.as_secs_f64();
        let p = track.point(s0);
        let (mut x, mut y, mut phi, mut k) = (p.x, p.y, p.heading, p.curvature);
        let mut v = config.profile_speed_mps(0.0);
        let mut s = s0;
        let mut noise = 0.0;
        let phi_n = (-dt / config.steering_noise_time_constant_s).exp();
        let drive_n = config.steering_noise_std_per_m * (1.0 - phi_n * phi_n).sqrt();
        let n_steps = (duration.as_nanos() / period.as_nanos()) as usize + 1;
        let mut states = Vec::with_capacity(n_steps);
        let mut samples = Vec::with_capacity(n_steps);
        let tau = config.steering_time_constant_s;
        for i in 0..n_steps {
            let t = Time(period.as_nanos() * i as i64);
            // Driver: speed toward the profile with an acceleration limit.
            let a = ((config.profile_speed_mps(t.as_secs_f64()) - v) / 0.5)
                .clamp(-config.max_accel_mps2, config.max_accel_mps2);
            // Driver: steering with preview over the lag, lateral and heading feedback, noise.
            s = track.project(x, y, s);
            let preview = track.point(s + v * tau);
            let here = track.point(s);
            let e_y = track.lateral_offset(x, y, s);
            let e_phi = wrap(phi - here.heading);
            let k_cmd = preview.curvature - 0.05 * e_y - 0.5 * e_phi + noise;
            let state = CarState {
                p_w: Vec3::new(x, y, config.pad_height_m),
                heading: phi,
                curvature: k,
                speed: v,
                accel: a,
            };
            samples.push(TrajectorySample {
                t,
                p_w: state.p_w,
                v_w: state.v_w(),
                a_w: state.a_w(),
                heading: phi,
            });
            states.push(state);
            // Integrate the car-like model over dt (midpoint heading).
            let phi_mid = phi + 0.5 * v * k * dt;
            x += v * dt * phi_mid.cos();
            y += v * dt * phi_mid.sin();
            phi = wrap(phi + v * k * dt);
            k += (1.0 - (-dt / tau).exp()) * (k_cmd - k);
            v = (v + a * dt).max(0.0);
            let n: f64 = StandardNormal.sample(&mut noise_rng);
            noise = phi_n * noise + drive_n * n;
        }
        // Time stamps increase by construction, so this cannot fail.
        let trajectory =
            Trajectory::new(samples).unwrap_or_else(|_| unreachable!("increasing time stamps"));
        CarTrajectory {
            states,
            trajectory,
            period,
            track,
        }
    }

    /// Ground truth at `t` (the stored sample at or before `t`).
    pub fn state_at(&self, t: Time) -> CarState {
        let i = (t.as_nanos().max(0) / self.period.as_nanos()) as usize;
        self.states[i.min(self.states.len() - 1)]
    }

    /// Ground truth at any `t`, interpolated (position cubic, the rest linear).
    pub fn interpolated_state(&self, t: Time) -> CarState {
        let s = self.trajectory.sample(t);
        let c = self.state_at(t);
        CarState {
            p_w: s.p_w,
            heading: s.heading,
            ..c
        }
    }

    /// The pad's trajectory (interpolated sampling at any time).
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// The road as the car drives it (reversed if it drives the other way).
    pub fn track(&self) -> &Track {
        &self.track
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn car_stays_on_the_figure_eight_at_the_profile_speed() {
        let cfg = CarConfig::default();
        for seed in 0..4 {
            let car = CarTrajectory::simulate(
                &cfg,
                seed,
                Time::from_secs_f64(120.0),
                Time::from_millis(10),
            );
            let c0 = car.state_at(Time::ZERO);
            let mut s = car.track().project_global(c0.p_w.x, c0.p_w.y);
            let mut worst = 0.0_f64;
            let mut max_lat_acc = 0.0_f64;
            for i in 0..12_000 {
                let st = car.state_at(Time::from_millis(10 * i));
                s = car.track().project(st.p_w.x, st.p_w.y, s);
                worst = worst.max(car.track().lateral_offset(st.p_w.x, st.p_w.y, s).abs());
                max_lat_acc = max_lat_acc.max(st.speed * st.speed * st.curvature.abs());
                assert!((st.speed - 15.0 / 3.6).abs() < 1e-9);
            }
            assert!(worst < 0.5, "seed {seed}: off the road by {worst} m");
            assert!(
                (max_lat_acc - 1.09).abs() < 0.25,
                "lateral acceleration {max_lat_acc}"
            );
        }
    }

    #[test]
    fn start_is_seeded_and_profile_changes_speed() {
        let cfg = CarConfig::default();
        let period = Time::from_millis(10);
        let a =
            CarTrajectory::simulate(&cfg, 3, Time::from_secs_f64(1.0), period).state_at(Time::ZERO);
        let b =
            CarTrajectory::simulate(&cfg, 3, Time::from_secs_f64(1.0), period).state_at(Time::ZERO);
        let c =
            CarTrajectory::simulate(&cfg, 4, Time::from_secs_f64(1.0), period).state_at(Time::ZERO);
        assert_eq!(a, b);
        assert_ne!(a.p_w, c.p_w);
        let car = CarTrajectory::simulate(&cfg, 1, Time::from_secs_f64(370.0), period);
        assert!((car.state_at(Time::from_secs_f64(369.0)).speed - 10.0 / 3.6).abs() < 1e-6);
    }
}
