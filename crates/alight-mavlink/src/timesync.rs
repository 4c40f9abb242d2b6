//! The autopilot's clock against the stack's, from MAVLink TIMESYNC round trips.
//!
//! The bridge sends `TIMESYNC { tc1: 0, ts1: t_sent }` (its own clock, ns); the autopilot answers
//! `{ tc1: its clock, ts1: t_sent }`. Arriving at `t_back`, the round trip is t_back − t_sent and
//! the offset (autopilot − stack) ≈ tc1 − (t_sent + t_back) / 2, exact when the two legs take
//! equally long. The estimate keeps, of the recent samples, the one with the shortest round
//! trip (the least queueing), ageing it so that a drifting clock is followed; it also estimates
//! the autopilot clock's rate against ours over the whole session, so that a simulator run at
//! another speed is noticed. Requests from the autopilot (`tc1 = 0`) are answered with
//! [`ClockSync::answer`].

use mavlink::dialects::common::{MavMessage, TIMESYNC_DATA};

/// The clock estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClockSync {
    best: Option<Sample>,
    first: Option<Sample>,
    latest: Option<Sample>,
    samples: u64,
    /// How fast the best sample ages: ns of round trip added per ns of age.
    ageing: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    at_ns: i64,
    remote_ns: i64,
    rtt_ns: i64,
    offset_ns: i64,
}

impl Default for ClockSync {
    fn default() -> Self {
        ClockSync {
            best: None,
            first: None,
            latest: None,
            samples: 0,
            ageing: 1e-3,
        }
    }
}

impl ClockSync {
    /// No samples yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The request to send at local time `now_ns`: (tc1, ts1).
    pub fn request(now_ns: i64) -> (i64, i64) {
        (0, now_ns)
    }

    /// The answer to the autopilot's request `ts1` at local time `now_ns`: (tc1, ts1).
    pub fn answer(ts1: i64, now_ns: i64) -> (i64, i64) {
        (now_ns, ts1)
    }

    /// The TIMESYNC message carrying (tc1, ts1) — a [`ClockSync::request`] or an
    /// [`ClockSync::answer`].
    pub fn message((tc1, ts1): (i64, i64)) -> MavMessage {
        MavMessage::TIMESYNC(TIMESYNC_DATA {
            tc1,
            ts1,
            ..Default::default()
        })
    }

    /// Take the autopilot's answer (tc1, ts1) arriving at `now_ns`; false if it is not an
    /// answer to one of ours (tc1 = 0, or a round trip that is negative or over a second).
    pub fn observe(&mut self, tc1: i64, ts1: i64, now_ns: i64) -> bool {
        let rtt = now_ns - ts1;
        if tc1 == 0 || !(0..=1_000_000_000).contains(&rtt) {
            return false;
        }
        let s = Sample {
            at_ns: now_ns,
            remote_ns: tc1,
            rtt_ns: rtt,
            offset_ns: tc1 - ts1 - rtt / 2,
        };
        let aged = |b: &Sample| b.rtt_ns as f64 + self.ageing * (now_ns - b.at_ns) as f64;
        if self.best.is_none_or(|b| (s.rtt_ns as f64) <= aged(&b)) {
            self.best = Some(s);
        }
        self.first.get_or_insert(s);
        self.latest = Some(s);
        self.samples += 1;
        true
    }

    /// Round trips taken.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The offset autopilot − stack, ns (`None` before the first answer).
    pub fn offset_ns(&self) -> Option<i64> {
        self.best.map(|b| b.offset_ns)
    }

    /// The shortest recent round trip, ns.
    pub fn round_trip_ns(&self) -> Option<i64> {
        self.best.map(|b| b.rtt_ns)
    }

    /// An autopilot time in the stack's clock, ns.
    pub fn to_local(&self, remote_ns: i64) -> Option<i64> {
        self.offset_ns().map(|o| remote_ns - o)
    }

    /// The autopilot clock's rate against ours over the samples so far (1: the same), once they
    /// span at least `min_span_ns` of our time.
    pub fn rate(&self, min_span_ns: i64) -> Option<f64> {
        let (a, b) = (self.first?, self.latest?);
        let span = b.at_ns - a.at_ns;
        (span >= min_span_ns.max(1)).then(|| (b.remote_ns - a.remote_ns) as f64 / span as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An autopilot whose clock runs `rate` times ours from `offset`, with the legs taking
    /// `up` and `down` ns.
    fn round_trip(c: &mut ClockSync, t: i64, offset: i64, rate: f64, up: i64, down: i64) {
        let (_, ts1) = ClockSync::request(t);
        let remote = offset + ((t + up) as f64 * rate) as i64;
        assert!(c.observe(remote, ts1, t + up + down));
    }

    #[test]
    fn the_offset_is_found_through_jittery_round_trips() {
        let mut c = ClockSync::new();
        let offset = 5_000_000_000;
        for k in 0..50i64 {
            let jitter = (k * 7919 % 13) * 1_000_000; // 0–12 ms of queueing, one leg
            round_trip(
                &mut c,
                k * 100_000_000,
                offset,
                1.0,
                500_000 + jitter,
                500_000,
            );
        }
        let o = c.offset_ns().unwrap();
        assert!((o - offset).abs() < 100_000, "{o}");
        assert_eq!(c.to_local(offset + 42), Some(offset + 42 - o));
        assert!(c.round_trip_ns().unwrap() <= 1_000_000);
        assert!((c.rate(1_000_000_000).unwrap() - 1.0).abs() < 1e-3);
    }

    #[test]
    fn a_clock_at_another_speed_is_noticed() {
        let mut c = ClockSync::new();
        for k in 0..30i64 {
            round_trip(&mut c, k * 100_000_000, 0, 2.0, 200_000, 200_000);
        }
        assert!((c.rate(1_000_000_000).unwrap() - 2.0).abs() < 0.01);
        assert!(c.rate(10_000_000_000).is_none());
    }

    #[test]
    fn requests_and_nonsense_are_not_answers() {
        let mut c = ClockSync::new();
        assert!(!c.observe(0, 10, 20)); // the autopilot's own request
        assert!(!c.observe(5, 100, 50)); // back before it was sent
        assert!(!c.observe(5, 0, 5_000_000_000)); // over a second
        assert_eq!(c.offset_ns(), None);
        assert_eq!(ClockSync::answer(77, 1000), (1000, 77));
    }
}
