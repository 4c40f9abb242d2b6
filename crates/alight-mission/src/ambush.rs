//! A plan for a car the UAV cannot follow everywhere: wait beside the road's next straight and
//! run in along it, so the UAV is co-moving with the car when the car enters the straight.
//!
//! Following the car through a turn of curvature κ at speed v needs the lateral acceleration
//! v²κ; with the horizontal limit a_max the UAV cuts inside every turn where v²κ > a_max and
//! falls behind (the rules' 16 m loops: 18.5 km/h at 1.65 m/s²). The straights stay followable.
//! Where the road is known (the track prior), the plan:
//!
//! 1. finds the road's *windows* once, at start-up: maximal stretches where |κ| stays below the
//!    mission's `straight_curvature_per_m` (either direction of travel);
//! 2. at each step, from the car estimate (position, heading, speed v), picks the first window
//!    ahead of the car that is long enough to land in (v · `straight_lookahead_s`) and whose
//!    run-in the UAV can still reach in time;
//! 3. builds the MPC set point: hold at P₀ = S − d v²/(2a) on the window's line (S the window's
//!    start, d its direction of travel, a = `ambush_run_in_accel_ratio` · a_max) until the car is
//!    v/a from S, then accelerate along d at a so the set point meets the car at S with the car's
//!    velocity; from S on, the car itself along the window.
//!
//! Inside a window the ordinary following set point applies. The set point is feasible for the
//! MPC by construction (acceleration a ≤ a_max, speed v), so the run-in ends co-moving.

use alight_control::mpc::{MpcSetpoint, HORIZON_LEN};
use alight_msgs::road::Track;
use alight_msgs::{CarState, Time, Vec3};

/// One straight stretch of road, in the road's own arc length (increasing s).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    start_m: f64,
    end_m: f64,
}

impl Window {
    fn length(&self) -> f64 {
        self.end_m - self.start_m
    }
}

/// Where the run-in of the chosen window is, for the machine and for logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunIn {
    /// The window's start S, world, m.
    pub start_w: Vec3,
    /// Direction of travel along the window (unit, horizontal).
    pub direction_w: Vec3,
    /// When the car reaches S.
    pub t_start: Time,
}

/// The plan's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbushLimits {
    /// Horizontal speed limit of the MPC, m/s.
    pub max_speed_mps: f64,
    /// Horizontal acceleration limit of the MPC, m/s².
    pub max_accel_mps2: f64,
    /// The run-in's acceleration as a fraction of `max_accel_mps2`.
    pub run_in_accel_ratio: f64,
    /// Following counts as feasible while v²κ_max ≤ this × `max_accel_mps2`.
    pub follow_lateral_accel_ratio: f64,
    /// A window must last this long at the car's speed, s.
    pub window_s: f64,
}

/// The plan over one known road.
#[derive(Debug, Clone)]
pub struct AmbushPlanner {
    track: Track,
    windows: Vec<Window>,
    max_curvature: f64,
    limits: AmbushLimits,
    s_hint: Option<f64>,
    /// The car where it was last seen: time, arc length, direction along s, speed.
    last_seen: Option<(Time, f64, f64, f64)>,
    /// The window chosen (its start's arc length and the direction), and the car's distance to
    /// it when last asked: kept while the car closes in, so the plan does not change its mind
    /// during the run-in.
    chosen: Option<(f64, f64, f64)>,
}

/// Sample spacing of the window search, m.
const SCAN_STEP_M: f64 = 0.25;
/// Shortest window kept, m.
const MIN_WINDOW_M: f64 = 5.0;

impl AmbushPlanner {
    /// The plan for `track`; stretches with |κ| < `straight_curvature` are windows.
    pub fn new(track: Track, straight_curvature: f64, limits: AmbushLimits) -> Self {
        let n = (track.length() / SCAN_STEP_M).ceil().max(1.0) as usize;
        let straight: Vec<bool> = (0..n)
            .map(|i| track.point(i as f64 * SCAN_STEP_M).curvature.abs() < straight_curvature)
            .collect();
        let max_curvature = track.sharpest_turn().map_or(0.0, |(_, k)| k.abs());
        let mut windows = Vec::new();
        let mut i = 0;
        while i < n {
            if straight[i] {
                let j = (i..n).find(|&j| !straight[j]).unwrap_or(n);
                windows.push(Window {
                    start_m: i as f64 * SCAN_STEP_M,
                    end_m: (j as f64 * SCAN_STEP_M).min(track.length()),
                });
                i = j;
            } else {
                i += 1;
            }
        }
        // On a loop a straight through s = 0 is one window.
        if track.is_closed() && windows.len() > 1 {
            let (first, last) = (windows[0], windows[windows.len() - 1]);
            if first.start_m == 0.0 && (track.length() - last.end_m) < 2.0 * SCAN_STEP_M {
                windows.pop();
                windows[0] = Window {
                    start_m: last.start_m,
                    end_m: track.length() + first.end_m,
                };
            }
        }
        windows.retain(|w| w.length() >= MIN_WINDOW_M);
        AmbushPlanner {
            track,
            windows,
            max_curvature,
            limits,
            s_hint: None,
            last_seen: None,
            chosen: None,
        }
    }

    /// Whether the UAV can follow a car at `speed` over the whole road.
    pub fn followable(&self, speed_mps: f64) -> bool {
        let l = &self.limits;
        speed_mps * speed_mps * self.max_curvature
            <= l.follow_lateral_accel_ratio * l.max_accel_mps2
    }

    /// Take the car estimate when it rests on a fresh detection; between detections the plan
    /// coasts the car along the road at its last speed (the UKF alone would coast it straight
    /// off the road through a turn it cannot see).
    pub fn observe(&mut self, now: Time, car: &CarState) {
        let (s, dir) = self.locate(car);
        self.last_seen = Some((now, s, dir, car.speed));
    }

    /// The car now (arc length, direction, speed), coasted along the road from where it was
    /// last seen, if that was at most `max_age_s` ago.
    pub fn car_now(&self, now: Time, max_age_s: f64) -> Option<(f64, f64, f64)> {
        let (t, s, dir, v) = self.last_seen?;
        let age = (now - t).as_secs_f64();
        if !(0.0..=max_age_s).contains(&age) {
            return None;
        }
        Some((self.track.normalize(s + dir * v * age), dir, v))
    }

    /// Number of windows on the road.
    pub fn window_count(&self) -> usize {
        self.windows.len()
    }

    /// Arc length of the car and its direction along the road (+1 with s, −1 against).
    fn locate(&mut self, car: &CarState) -> (f64, f64) {
        let (x, y) = (car.p_w.x, car.p_w.y);
        let s = match self.s_hint {
            Some(h) => {
                let s = self.track.project(x, y, h);
                if self.track.lateral_offset(x, y, s).abs() > 3.0 {
                    self.track.project_global_aligned(x, y, car.heading)
                } else {
                    s
                }
            }
            None => self.track.project_global_aligned(x, y, car.heading),
        };
        self.s_hint = Some(s);
        let tangent = self.track.point(s).heading;
        let dir = if (car.heading - tangent).cos() >= 0.0 {
            1.0
        } else {
            -1.0
        };
        (s, dir)
    }

    /// Distance ahead of the car (direction `dir`) to arc length `target`, m, or None when an
    /// open road ends first.
    fn ahead(&self, s: f64, dir: f64, target: f64) -> Option<f64> {
        let d = (target - s) * dir;
        if self.track.is_closed() {
            Some(d.rem_euclid(self.track.length()))
        } else if d >= 0.0 {
            Some(d)
        } else {
            None
        }
    }

    /// Whether the car now (coasted at most `max_age_s`) is in a window with enough of it ahead
    /// to land in (its speed × the limits' `window_s`).
    pub fn landing_window_ahead(&self, now: Time, max_age_s: f64) -> bool {
        self.car_now(now, max_age_s).is_some_and(|(s, dir, v)| {
            self.window_ahead_m(s, dir) >= v.max(1.0) * self.limits.window_s
        })
    }

    /// How much of the window the car (at arc length `s`, direction `dir`) is in lies ahead of
    /// it, m (0 outside the windows).
    pub fn window_ahead_m(&self, s: f64, dir: f64) -> f64 {
        let len = self.track.length();
        let closed = self.track.is_closed();
        self.windows
            .iter()
            .filter_map(|w| {
                // The car's s in the window's range (a closed road's windows may pass s = L).
                let candidates = if closed { [s, s + len] } else { [s, f64::NAN] };
                candidates
                    .into_iter()
                    .find(|&c| c >= w.start_m && c <= w.end_m)
                    .map(|c| {
                        if dir > 0.0 {
                            w.end_m - c
                        } else {
                            c - w.start_m
                        }
                    })
            })
            .fold(0.0, f64::max)
    }

    /// The run-in to take now, if the plan has one: the window chosen before while the car is
    /// still closing in on it; otherwise the first window ahead long enough to land in whose
    /// hold point P₀ the UAV at `uav_p` can still reach before the run-in starts (or, if none
    /// can be reached, the first window ahead).
    pub fn run_in(&mut self, now: Time, car: (f64, f64, f64), uav_p: &Vec3) -> Option<RunIn> {
        let (s, dir, v) = car;
        let v = v.max(1.0);
        let l = self.limits;
        let need = v * l.window_s;
        let a = (l.run_in_accel_ratio * l.max_accel_mps2).max(1e-3);
        let run_in_s = v / a;
        let len = self.track.length().max(1e-9);
        let chosen = self.chosen;
        // (arc length of the window's start, distance to it, the run-in)
        let mut reachable: Option<(f64, f64, RunIn)> = None;
        let mut nearest: Option<(f64, f64, RunIn)> = None;
        for w in self.windows.iter().filter(|w| w.length() >= need) {
            // Travelling with s the window starts at start_m, against s at end_m.
            let start = (if dir > 0.0 { w.start_m } else { w.end_m }).rem_euclid(len);
            let Some(distance) = self.ahead(s, dir, start) else {
                continue;
            };
            let p = self.track.point(start);
            let heading = if dir > 0.0 {
                p.heading
            } else {
                p.heading + std::f64::consts::PI
            };
            let d = Vec3::new(heading.cos(), heading.sin(), 0.0);
            let start_w = Vec3::new(p.x, p.y, 0.0);
            let t_to_start = distance / v;
            let run_in = RunIn {
                start_w,
                direction_w: d,
                t_start: now + Time::from_secs_f64(t_to_start),
            };
            if let Some((c_start, c_dir, c_distance)) = chosen {
                if c_dir == dir && (c_start - start).abs() < 1e-6 && distance <= c_distance + 1.0 {
                    self.chosen = Some((start, dir, distance));
                    return Some(run_in);
                }
            }
            let hold = start_w - d * (v * v / (2.0 * a));
            let to_hold = (hold - uav_p).xy().norm();
            // Time to fly there: accelerate and cruise (the braking overlaps the hold).
            let (vm, am) = (l.max_speed_mps, l.max_accel_mps2);
            let fly_s = if to_hold <= vm * vm / (2.0 * am) {
                (2.0 * to_hold / am).sqrt()
            } else {
                to_hold / vm + 0.5 * vm / am
            };
            if nearest.as_ref().is_none_or(|(_, dn, _)| distance < *dn) {
                nearest = Some((start, distance, run_in));
            }
            if fly_s <= t_to_start - run_in_s
                && reachable.as_ref().is_none_or(|(_, dr, _)| distance < *dr)
            {
                reachable = Some((start, distance, run_in));
            }
        }
        let (start, distance, run_in) = reachable.or(nearest)?;
        self.chosen = Some((start, dir, distance));
        Some(run_in)
    }

    /// Fill `out` with the run-in's set point (see the module's description): at height
    /// `z.0` while it holds, `z.1` from the run-in's start on.
    pub fn setpoint(
        &self,
        now: Time,
        run_in: &RunIn,
        car_speed_mps: f64,
        z: (f64, f64),
        offsets: &[Time; HORIZON_LEN],
        out: &mut MpcSetpoint,
    ) {
        let v = car_speed_mps.max(1.0);
        let a = (self.limits.run_in_accel_ratio * self.limits.max_accel_mps2).max(1e-3);
        let run_in_s = v / a;
        let d = run_in.direction_w;
        let s0 = Vec3::new(run_in.start_w.x, run_in.start_w.y, 0.0);
        for (k, offset) in offsets.iter().enumerate() {
            // Time until the car reaches S, s (negative: past it).
            let tau = (run_in.t_start - (now + *offset)).as_secs_f64();
            let (along, speed, accel) = if tau <= 0.0 {
                (v * -tau, v, 0.0)
            } else if tau <= run_in_s {
                (-(v * tau - 0.5 * a * tau * tau), v - a * tau, a)
            } else {
                (-(v * v) / (2.0 * a), 0.0, 0.0)
            };
            let height = if tau > run_in_s { z.0 } else { z.1 };
            out.p_w[k] = s0 + d * along + Vec3::new(0.0, 0.0, height);
            out.v_w[k] = d * speed;
            out.a_w[k] = d * accel;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_control::mpc::MpcTracker;

    fn limits() -> AmbushLimits {
        AmbushLimits {
            max_speed_mps: 7.0,
            max_accel_mps2: 1.65,
            run_in_accel_ratio: 0.8,
            follow_lateral_accel_ratio: 1.0,
            window_s: 3.5,
        }
    }

    fn car(track: &Track, s: f64, reverse: bool, speed: f64) -> CarState {
        let p = track.point(s);
        CarState {
            p_w: Vec3::new(p.x, p.y, 1.5),
            heading: if reverse {
                p.heading + std::f64::consts::PI
            } else {
                p.heading
            },
            curvature: 0.0,
            speed,
            accel: 0.0,
        }
    }

    #[test]
    fn the_figure8_has_two_straights_and_a_fast_car_is_not_followable() {
        let plan = AmbushPlanner::new(Track::mbzirc2017(), 0.02, limits());
        assert_eq!(plan.window_count(), 2);
        for w in &plan.windows {
            let expected = Track::mbzirc2017()
                .figure8_geometry()
                .map(|g| g.straight_length_m());
            assert!((w.length() - expected.unwrap_or(0.0)).abs() < 1.0, "{w:?}");
        }
        // 15 km/h: v²/R = 1.09 m/s² ≤ 1.65; 25 km/h: 3.0 m/s².
        assert!(plan.followable(15.0 / 3.6));
        assert!(!plan.followable(25.0 / 3.6));
    }

    #[test]
    fn the_run_in_meets_the_car_at_the_window_start_with_its_velocity() {
        let track = Track::mbzirc2017();
        let mut plan = AmbushPlanner::new(track.clone(), 0.02, limits());
        let v = 25.0 / 3.6;
        for reverse in [false, true] {
            // The car in a loop, 45 m before a straight in its direction of travel, the UAV at
            // the straight's hold point.
            let w = plan.windows[0];
            let s = if reverse {
                w.end_m + 45.0
            } else {
                w.start_m - 45.0
            };
            let c = car(&track, s.rem_euclid(track.length()), reverse, v);
            let now = Time::from_secs_f64(100.0);
            plan.observe(now, &c);
            let start = if reverse { w.end_m } else { w.start_m };
            let p = track.point(start);
            let heading = if reverse {
                p.heading + std::f64::consts::PI
            } else {
                p.heading
            };
            let d = Vec3::new(heading.cos(), heading.sin(), 0.0);
            let uav = Vec3::new(p.x, p.y, 6.0) - d * (v * v / (2.0 * 0.8 * 1.65));
            let here = plan.car_now(now, 10.0).expect("seen");
            let r = plan.run_in(now, here, &uav).expect("a run-in");
            assert!(
                (r.start_w - Vec3::new(p.x, p.y, 0.0)).norm() < 0.5,
                "{reverse}"
            );
            assert!((r.direction_w - d).norm() < 1e-6);
            assert!(((r.t_start - now).as_secs_f64() - 45.0 / v).abs() < 0.2);
            let offsets = MpcTracker::horizon_offsets().map(Time::from_secs_f64);
            let mut out = MpcSetpoint::hold(Vec3::zeros(), 0.0);
            plan.setpoint(now, &r, v, (4.0, 4.0), &offsets, &mut out);
            let a = 0.8 * 1.65;
            for (k, o) in offsets.iter().enumerate() {
                let tau = (r.t_start - (now + *o)).as_secs_f64();
                // Never faster than the car, never harder than the run-in's acceleration, and
                // on the window's line.
                assert!(out.v_w[k].norm() <= v + 1e-9);
                assert!(out.a_w[k].norm() <= a + 1e-9);
                let rel = out.p_w[k] - Vec3::new(p.x, p.y, 4.0);
                assert!(rel.cross(&r.direction_w).norm() < 1e-6, "{k}");
                if tau < 0.0 {
                    assert!((out.v_w[k] - r.direction_w * v).norm() < 1e-9);
                }
            }
            // Continuity at S: the set point reaches S with the car's velocity.
            let eps = Time::from_secs_f64(1e-3);
            let mut near = MpcSetpoint::hold(Vec3::zeros(), 0.0);
            plan.setpoint(
                r.t_start - eps,
                &r,
                v,
                (6.0, 4.0),
                &[Time::ZERO; HORIZON_LEN],
                &mut near,
            );
            assert!((near.p_w[0] - Vec3::new(p.x, p.y, 4.0)).norm() < 0.01);
            assert!((near.v_w[0] - r.direction_w * v).norm() < 0.01);
        }
    }

    #[test]
    fn inside_a_window_the_length_ahead_is_measured_in_the_direction_of_travel() {
        let track = Track::mbzirc2017();
        let mut plan = AmbushPlanner::new(track.clone(), 0.02, limits());
        let w = plan.windows[0];
        let s = w.start_m + 5.0;
        let t0 = Time::from_secs_f64(10.0);
        let mut ahead_of = |c: CarState, after_s: f64| {
            plan.observe(t0, &c);
            let (s, dir, _) = plan
                .car_now(t0 + Time::from_secs_f64(after_s), 30.0)
                .expect("coasted");
            plan.window_ahead_m(s, dir)
        };
        let ahead = ahead_of(car(&track, s, false, 5.0), 0.0);
        assert!((ahead - (w.length() - 5.0)).abs() < 0.5, "{ahead}");
        let back = ahead_of(car(&track, s, true, 5.0), 0.0);
        assert!((back - 5.0).abs() < 0.5, "{back}");
        // Coasted 2 s at 5 m/s along the road: 10 m less ahead.
        let later = ahead_of(car(&track, s, false, 5.0), 2.0);
        assert!((later - (w.length() - 15.0)).abs() < 0.5, "{later}");
        // In a loop: no window.
        let l = track.length();
        let loop_s = (w.end_m + 20.0).rem_euclid(l);
        assert_eq!(ahead_of(car(&track, loop_s, false, 5.0), 0.0), 0.0);
    }
}
