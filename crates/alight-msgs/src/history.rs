//! A short history of time-stamped UAV states, to look up the state at a past instant (the
//! exposure time of a camera frame, the time of a late measurement).
//!
//! States are kept in a fixed ring allocated once ([`StateHistory::new`]); [`StateHistory::push`]
//! and [`StateHistory::at`] allocate nothing. Between two stored states the lookup interpolates:
//! position, velocity and angular rate linearly, attitude by slerp. Before the oldest stored state
//! it reports [`Lookup::TooOld`]; after the newest, it extrapolates over at most
//! `max_extrapolation` (position with the velocity, attitude with the angular rate) and reports
//! [`Lookup::TooNew`] beyond.

use crate::{Quat, Time, UavState};

/// What a lookup found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lookup {
    /// The state at the asked time.
    Found(UavState),
    /// Older than the oldest state kept.
    TooOld,
    /// Newer than the newest state plus the allowed extrapolation (ask again later).
    TooNew,
    /// Nothing stored yet.
    Empty,
}

/// A ring of the most recent states, oldest first.
#[derive(Debug, Clone)]
pub struct StateHistory {
    times: Vec<Time>,
    states: Vec<UavState>,
    head: usize,
    len: usize,
    max_extrapolation: Time,
}

impl StateHistory {
    /// Room for `capacity` states (at least 2); lookups may run `max_extrapolation` past the
    /// newest one.
    pub fn new(capacity: usize, max_extrapolation: Time) -> Self {
        let capacity = capacity.max(2);
        StateHistory {
            times: vec![Time::ZERO; capacity],
            states: vec![UavState::at_rest(crate::Vec3::zeros()); capacity],
            head: 0,
            len: 0,
            max_extrapolation,
        }
    }

    /// Room for `span` of states pushed every `period` (plus one, so that the full span is
    /// covered).
    pub fn covering(span: Time, period: Time, max_extrapolation: Time) -> Self {
        let period = period.as_nanos().max(1);
        let n = span.as_nanos().max(0) / period + 2;
        Self::new(usize::try_from(n).unwrap_or(2), max_extrapolation)
    }

    /// How many states it holds at most.
    pub fn capacity(&self) -> usize {
        self.times.len()
    }

    /// How many states it holds now.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The span from the oldest to the newest state kept.
    pub fn span(&self) -> Time {
        match (self.oldest_time(), self.newest_time()) {
            (Some(a), Some(b)) => b - a,
            _ => Time::ZERO,
        }
    }

    /// The time of the oldest state kept.
    pub fn oldest_time(&self) -> Option<Time> {
        (self.len > 0).then(|| self.times[self.head])
    }

    /// The time of the newest state kept.
    pub fn newest_time(&self) -> Option<Time> {
        (self.len > 0).then(|| self.times[self.index(self.len - 1)])
    }

    /// Forget everything.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    fn index(&self, i: usize) -> usize {
        (self.head + i) % self.times.len()
    }

    /// Store the state at `t`. A `t` not after the newest replaces the states from `t` on (time
    /// went back: a reset); when full, the oldest state is dropped.
    pub fn push(&mut self, t: Time, state: &UavState) {
        while self.len > 0 && self.times[self.index(self.len - 1)] >= t {
            self.len -= 1;
        }
        if self.len == self.times.len() {
            self.head = (self.head + 1) % self.times.len();
            self.len -= 1;
        }
        let i = self.index(self.len);
        self.times[i] = t;
        self.states[i] = *state;
        self.len += 1;
    }

    /// The state at `t` (module docs).
    pub fn at(&self, t: Time) -> Lookup {
        if self.len == 0 {
            return Lookup::Empty;
        }
        let newest = self.index(self.len - 1);
        if t >= self.times[newest] {
            let dt = t - self.times[newest];
            if dt > self.max_extrapolation {
                return Lookup::TooNew;
            }
            return Lookup::Found(extrapolate(&self.states[newest], dt.as_secs_f64()));
        }
        if t < self.times[self.head] {
            return Lookup::TooOld;
        }
        // Binary search for the last state at or before t (the ring is in time order).
        let (mut lo, mut hi) = (0usize, self.len - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.times[self.index(mid)] <= t {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (a, b) = (self.index(lo), self.index(hi));
        let (ta, tb) = (self.times[a], self.times[b]);
        if ta == t {
            return Lookup::Found(self.states[a]);
        }
        let span = (tb - ta).as_nanos();
        let s = if span > 0 {
            (t - ta).as_nanos() as f64 / span as f64
        } else {
            0.0
        };
        Lookup::Found(interpolate(&self.states[a], &self.states[b], s))
    }
}

/// The state between `a` (s = 0) and `b` (s = 1).
pub fn interpolate(a: &UavState, b: &UavState, s: f64) -> UavState {
    let q_wb = a
        .q_wb
        .try_slerp(&b.q_wb, s, 1e-9)
        .unwrap_or(if s < 0.5 { a.q_wb } else { b.q_wb });
    UavState {
        p_w: a.p_w.lerp(&b.p_w, s),
        v_w: a.v_w.lerp(&b.v_w, s),
        q_wb,
        omega_b: a.omega_b.lerp(&b.omega_b, s),
    }
}

/// `state` carried `dt` seconds on at constant velocity and angular rate.
pub fn extrapolate(state: &UavState, dt: f64) -> UavState {
    UavState {
        p_w: state.p_w + state.v_w * dt,
        q_wb: state.q_wb * Quat::from_scaled_axis(state.omega_b * dt),
        ..*state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;
    use approx::assert_relative_eq;

    fn state(x: f64, yaw: f64) -> UavState {
        UavState {
            p_w: Vec3::new(x, 2.0 * x, 5.0),
            v_w: Vec3::new(1.0, 2.0, 0.0),
            q_wb: Quat::from_euler_angles(0.0, 0.0, yaw),
            omega_b: Vec3::new(0.0, 0.0, 0.5),
        }
    }

    #[test]
    fn interpolates_between_and_refuses_outside() {
        let mut h = StateHistory::new(8, Time::from_millis(20));
        assert_eq!(h.at(Time::ZERO), Lookup::Empty);
        for k in 0..20 {
            h.push(
                Time::from_millis(10 * k),
                &state(0.01 * k as f64, 0.005 * k as f64),
            );
        }
        assert_eq!(h.len(), 8);
        assert_eq!(h.oldest_time(), Some(Time::from_millis(120)));
        assert_eq!(h.span(), Time::from_millis(70));
        assert_eq!(h.at(Time::from_millis(119)), Lookup::TooOld);
        let Lookup::Found(s) = h.at(Time::from_millis(153)) else {
            panic!("inside the span")
        };
        assert_relative_eq!(s.p_w.x, 0.153, epsilon = 1e-12);
        assert_relative_eq!(s.q_wb.euler_angles().2, 0.0765, epsilon = 1e-12);
        // Exactly on a stored state: that state.
        assert_eq!(
            h.at(Time::from_millis(150)),
            Lookup::Found(state(0.01 * 15.0, 0.005 * 15.0))
        );
        // Past the newest (190 ms): extrapolated up to 20 ms, then too new.
        let Lookup::Found(s) = h.at(Time::from_millis(200)) else {
            panic!("within the extrapolation")
        };
        assert_relative_eq!(s.p_w.x, 0.19 + 0.01, epsilon = 1e-12);
        assert_relative_eq!(s.q_wb.euler_angles().2, 0.095 + 0.005, epsilon = 1e-12);
        assert_eq!(h.at(Time::from_millis(211)), Lookup::TooNew);
    }

    #[test]
    fn time_going_back_replaces_the_newer_states() {
        let mut h = StateHistory::new(4, Time::ZERO);
        for k in 0..3 {
            h.push(Time::from_millis(10 * k), &state(k as f64, 0.0));
        }
        h.push(Time::from_millis(15), &state(9.0, 0.0));
        assert_eq!(h.len(), 3);
        assert_eq!(h.newest_time(), Some(Time::from_millis(15)));
        let Lookup::Found(s) = h.at(Time::from_millis(15)) else {
            panic!()
        };
        assert_eq!(s.p_w.x, 9.0);
    }

    #[test]
    fn covering_holds_the_span() {
        let h = StateHistory::covering(Time::from_millis(500), Time::from_millis(10), Time::ZERO);
        assert!(h.capacity() >= 51);
    }
}
