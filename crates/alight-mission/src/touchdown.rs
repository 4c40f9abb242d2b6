//! Touchdown detection: when, in Land, the legs are on the roof and the motors go off.
//!
//! A rangefinder cannot say it alone: with the legs on the roof it sits closer to it than its
//! minimum range (a TeraRanger One reads nothing below 0.2 m), and a blocked one may read any
//! short distance. So the detector asks two questions of the estimated state:
//!
//! - **Is the UAV at the roof?** Its estimated height above the ground, less the height of its
//!   centre with the legs on the pad (`touchdown_height_m`: pad height + leg length), is within
//!   `touchdown_height_tolerance_m`.
//! - **Has something stopped it?** In Land the set point lies below the roof, so the UAV
//!   descends until the roof stops it: a vertical speed (up or down) slower than
//!   `touchdown_stopped_speed_mps` held for `touchdown_confirm_s` is the roof's push (the flight controller's velocity reaches
//!   the estimate within its delay). A rangefinder reading of at most `touchdown_range_m` (a
//!   mount where the roof reads above the minimum range) answers it at once.
//!
//! Both must hold. Further from the roof (up to three tolerances, an estimate that drifted) the
//! stop must hold five times as long. No single sensor switches the motors off.
//!
//! After an aborted landing (ascend and repeat, failsafe) the legs may still reach the roof before the
//! climb begins, and the magnets hold them: there the detector is `strict`, at the roof and
//! stopped for five times as long, so the turn from descent to climb is never taken for it.

use crate::config::MissionConfig;
use alight_msgs::{Time, UavState};

/// The detector's memory: since when the UAV has been stopped at the roof.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TouchdownDetector {
    stopped_since: Option<Time>,
}

impl TouchdownDetector {
    /// Forget (outside Land).
    pub fn reset(&mut self) {
        self.stopped_since = None;
    }

    /// Whether the legs are on the roof at `t` (module docs): `uav` is the estimated state,
    /// `touchdown_height_m` the height of its centre with the legs on the pad, `range_m` the
    /// rangefinder's reading.
    pub fn update(
        &mut self,
        config: &MissionConfig,
        t: Time,
        uav: &UavState,
        touchdown_height_m: f64,
        range_m: Option<f64>,
        strict: bool,
    ) -> bool {
        let above_roof = uav.p_w.z - touchdown_height_m;
        let tolerance = config.touchdown_height_tolerance_m;
        let stopped = uav.v_w.z.abs() < config.touchdown_stopped_speed_mps;
        if !stopped || above_roof > 3.0 * tolerance {
            self.stopped_since = None;
        } else if self.stopped_since.is_none() {
            self.stopped_since = Some(t);
        }
        let stopped_for = self
            .stopped_since
            .map_or(0.0, |since| (t - since).as_secs_f64());
        let confirm = config.touchdown_confirm_s;
        let at_roof = above_roof <= tolerance;
        if strict {
            return at_roof && stopped_for >= 5.0 * confirm;
        }
        let range_contact = range_m.is_some_and(|r| r <= config.touchdown_range_m);
        (at_roof && (range_contact || stopped_for >= confirm)) || stopped_for >= 5.0 * confirm
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::Vec3;

    const TOUCHDOWN_Z: f64 = 1.7;

    fn state(z: f64, vz: f64) -> UavState {
        UavState {
            v_w: Vec3::new(4.0, 0.0, vz),
            ..UavState::at_rest(Vec3::new(0.0, 0.0, z))
        }
    }

    fn run(
        detector: &mut TouchdownDetector,
        from_ms: i64,
        ticks: i64,
        s: &UavState,
        range: Option<f64>,
    ) -> Option<i64> {
        let c = MissionConfig::default();
        (0..ticks).find_map(|k| {
            let t = Time::from_millis(from_ms + 10 * k);
            detector
                .update(&c, t, s, TOUCHDOWN_Z, range, false)
                .then_some(10 * k)
        })
    }

    #[test]
    fn descending_is_not_a_touchdown_even_at_the_roof() {
        let mut d = TouchdownDetector::default();
        assert_eq!(run(&mut d, 0, 100, &state(1.75, -1.2), None), None);
        // … nor a rangefinder blocked at a short reading while descending high up.
        assert_eq!(run(&mut d, 0, 100, &state(3.5, -1.2), Some(0.1)), None);
    }

    #[test]
    fn stopped_at_the_roof_is_a_touchdown_without_a_rangefinder() {
        let mut d = TouchdownDetector::default();
        let after = run(&mut d, 0, 100, &state(1.72, -0.05), None).expect("detected");
        let confirm = MissionConfig::default().touchdown_confirm_s;
        assert!((after as f64 / 1e3 - confirm).abs() < 0.011, "{after} ms");
    }

    #[test]
    fn a_short_reading_at_the_roof_is_a_touchdown_at_once() {
        let mut d = TouchdownDetector::default();
        assert_eq!(run(&mut d, 0, 10, &state(1.75, -0.8), Some(0.12)), Some(0));
    }

    #[test]
    fn after_an_abort_only_a_long_stop_at_the_roof_counts() {
        let c = MissionConfig::default();
        let mut d = TouchdownDetector::default();
        let at_roof = state(TOUCHDOWN_Z + 0.05, 0.1);
        let strict = |d: &mut TouchdownDetector, k: i64| {
            d.update(
                &c,
                Time::from_millis(10 * k),
                &at_roof,
                TOUCHDOWN_Z,
                Some(0.1),
                true,
            )
        };
        let first = (0..200).find(|&k| strict(&mut d, k)).expect("detected");
        assert!((first as f64 * 0.01 - 5.0 * c.touchdown_confirm_s).abs() < 0.011);
        // Climbing away is not stopped.
        let mut d = TouchdownDetector::default();
        let climbing = state(TOUCHDOWN_Z + 0.1, 0.8);
        assert!((0..200).all(|k| !d.update(
            &c,
            Time::from_millis(10 * k),
            &climbing,
            TOUCHDOWN_Z,
            None,
            true
        )));
    }

    #[test]
    fn hovering_high_is_never_a_touchdown_and_a_drifted_estimate_takes_longer() {
        let c = MissionConfig::default();
        let mut d = TouchdownDetector::default();
        let high = TOUCHDOWN_Z + 3.5 * c.touchdown_height_tolerance_m;
        assert_eq!(run(&mut d, 0, 300, &state(high, 0.0), None), None);
        let drifted = TOUCHDOWN_Z + 2.0 * c.touchdown_height_tolerance_m;
        let after = run(&mut d, 3000, 300, &state(drifted, 0.0), None).expect("detected");
        assert!((after as f64 / 1e3 - 5.0 * c.touchdown_confirm_s).abs() < 0.011);
    }
}
