//! One corrected axis of §7: the estimate follows the flight controller's increments (Eq. 8–9)
//! plus an offset the LKF of Eq. 6 corrects from the measurements, applied through a slew limit
//! so the estimate stays smooth (§7: SO(3) feedback is sensitive to noise).
//!
//! Eq. 6's filter with A = 1, B = Δt and u = Δxᵖ/Δt keeps x^e − xᵖ constant between
//! corrections, so it is written here on that difference, the offset b: x^e = xᵖ + b. A
//! measurement z of x^e at its own time t_m corrects b with z − xᵖ(t_m) (the late measurement
//! applied at its time: with this model re-propagating to now changes nothing but the
//! covariance's growth, which the process noise since t_m accounts for).

use crate::filters::Lkf;
use nalgebra::{SMatrix, SVector};

/// What happened to one measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Applied.
    Accepted,
    /// Outside the gate.
    Gated,
    /// The source is switched off (anomaly hold).
    Suspended,
}

/// A source's anomaly state (innovation gating and jump detection: a run of gated
/// measurements switches it off for a while).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceHealth {
    /// Gated measurements in a row.
    pub rejections_in_a_row: u32,
    /// Switched off until this time, s (the estimator's clock).
    pub suspended_until_s: f64,
    /// Times the source was switched off.
    pub suspensions: u32,
    /// Measurements applied.
    pub accepted: u64,
    /// Measurements gated.
    pub gated: u64,
}

impl Default for SourceHealth {
    fn default() -> Self {
        SourceHealth {
            rejections_in_a_row: 0,
            suspended_until_s: f64::NEG_INFINITY,
            suspensions: 0,
            accepted: 0,
            gated: 0,
        }
    }
}

impl SourceHealth {
    /// Whether the source is on at `t_s`.
    pub fn active(&self, t_s: f64) -> bool {
        t_s >= self.suspended_until_s
    }
}

/// How measurements are gated and when a source is switched off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// Innovation gate, standard deviations.
    pub sigma: f64,
    /// Gated measurements in a row that switch the source off.
    pub rejections: u32,
    /// How long it stays off, s.
    pub hold_s: f64,
    /// Largest innovation taken whatever the uncertainty, m (jump detection: a source that
    /// steps by more is an outlier even when the estimate is uncertain).
    pub max_innovation_m: f64,
}

/// One axis: the offset filter and its slew-limited output.
#[derive(Debug, Clone)]
pub struct OffsetChannel {
    filter: Lkf<1, 1>,
    applied: f64,
    initialised: bool,
    random_walk: f64,
}

impl OffsetChannel {
    /// A channel whose offset wanders as a random walk of `random_walk` m/√s.
    pub fn new(random_walk: f64) -> Self {
        let filter = Lkf::new(SVector::<f64, 1>::zeros(), SMatrix::<f64, 1, 1>::new(1e6))
            .expect("a one-state filter from finite constants");
        OffsetChannel {
            filter,
            applied: 0.0,
            initialised: false,
            random_walk,
        }
    }

    /// The filter's offset (before the slew limit).
    pub fn offset(&self) -> f64 {
        self.filter.state()[0]
    }

    /// Its variance, m².
    pub fn variance(&self) -> f64 {
        self.filter.covariance()[(0, 0)]
    }

    /// The offset applied to the output.
    pub fn applied(&self) -> f64 {
        self.applied
    }

    /// Whether a measurement has set the offset yet.
    pub fn initialised(&self) -> bool {
        self.initialised
    }

    /// Start from `offset` with no correction to slew through (the first measurement, or a
    /// known starting point).
    pub fn start_at(&mut self, offset: f64, variance: f64) {
        let _ = self.filter.set_state(
            SVector::<f64, 1>::new(offset),
            SMatrix::<f64, 1, 1>::new(variance.max(1e-8)),
        );
        self.applied = offset;
        self.initialised = true;
    }

    /// Let `dt` seconds pass: the offset's uncertainty grows.
    pub fn predict(&mut self, dt: f64) {
        let q = self.random_walk * self.random_walk * dt.max(0.0);
        let _ = self.filter.predict(
            &SMatrix::<f64, 1, 1>::identity(),
            &SMatrix::<f64, 1, 1>::new(q),
        );
    }

    /// Make the offset uncertain again (a source coming back after an outage or a hold), so the
    /// next measurement is taken and the correction slews to it.
    pub fn reopen(&mut self, variance: f64) {
        let x = *self.filter.state();
        let _ = self
            .filter
            .set_state(x, SMatrix::<f64, 1, 1>::new(variance.max(self.variance())));
    }

    /// Correct with `measured_offset` (the measurement minus the flight controller's value at
    /// the measurement's time) of standard deviation `sigma`, through `gate`, at `t_s`.
    pub fn correct(
        &mut self,
        measured_offset: f64,
        sigma: f64,
        gate: &Gate,
        health: &mut SourceHealth,
        t_s: f64,
    ) -> Verdict {
        let (gate_sigma, rejections, hold_s) = (gate.sigma, gate.rejections, gate.hold_s);
        if !health.active(t_s) {
            return Verdict::Suspended;
        }
        if !(measured_offset.is_finite() && sigma.is_finite() && sigma > 0.0) {
            health.gated += 1;
            return Verdict::Gated;
        }
        if !self.initialised {
            self.start_at(measured_offset, sigma * sigma);
            health.accepted += 1;
            return Verdict::Accepted;
        }
        let h = SMatrix::<f64, 1, 1>::identity();
        let z = SVector::<f64, 1>::new(measured_offset);
        let r = SMatrix::<f64, 1, 1>::new(sigma * sigma);
        let Ok(innovation) = self.filter.innovation(&h, &z, &r) else {
            health.gated += 1;
            return Verdict::Gated;
        };
        let jump = innovation.residual[0].abs() > gate.max_innovation_m;
        if jump || !innovation.within_gate(gate_sigma * gate_sigma) {
            health.gated += 1;
            health.rejections_in_a_row += 1;
            if health.rejections_in_a_row >= rejections {
                // A run of outliers: the source (or the estimate) jumped. Switch the source off
                // for a while; when it comes back the offset is reopened so it can re-converge.
                health.rejections_in_a_row = 0;
                health.suspended_until_s = t_s + hold_s;
                health.suspensions += 1;
            }
            return Verdict::Gated;
        }
        health.rejections_in_a_row = 0;
        let _ = self.filter.correct(&h, &z, &r);
        health.accepted += 1;
        Verdict::Accepted
    }

    /// Move the applied offset toward the filter's by at most `rate`·`dt` and `step`.
    pub fn slew(&mut self, dt: f64, rate: f64, step: f64) {
        let limit = (rate * dt.max(0.0)).min(step);
        let d = (self.offset() - self.applied).clamp(-limit, limit);
        self.applied += d;
    }

    /// Shift the offset and its output together by `d` (the flight controller's reset jumped
    /// by −d: the estimate does not move).
    pub fn shift(&mut self, d: f64) {
        let x = SVector::<f64, 1>::new(self.offset() + d);
        let p = *self.filter.covariance();
        let _ = self.filter.set_state(x, p);
        self.applied += d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn correct(c: &mut OffsetChannel, h: &mut SourceHealth, z: f64, t: f64) -> Verdict {
        let gate = Gate {
            sigma: 5.0,
            rejections: 5,
            hold_s: 2.0,
            max_innovation_m: f64::INFINITY,
        };
        c.correct(z, 0.02, &gate, h, t)
    }

    #[test]
    fn the_offset_converges_and_the_output_slews() {
        let mut c = OffsetChannel::new(0.1);
        let mut h = SourceHealth::default();
        c.start_at(0.0, 1e-4);
        // The flight controller drifted by 1 m during an outage: the filter takes it (reopened),
        // the output follows at ≤ 0.2 m/s.
        c.reopen(4.0);
        let mut t = 0.0;
        let mut max_step: f64 = 0.0;
        for _ in 0..1000 {
            c.predict(0.01);
            if (t * 100.0_f64).round() as i64 % 10 == 0 {
                correct(&mut c, &mut h, 1.0, t);
            }
            let before = c.applied();
            c.slew(0.01, 0.2, 0.01);
            max_step = max_step.max((c.applied() - before).abs());
            t += 0.01;
        }
        assert!((c.offset() - 1.0).abs() < 0.02, "{}", c.offset());
        assert!((c.applied() - 1.0).abs() < 0.02, "{}", c.applied());
        assert!(max_step <= 0.002 + 1e-12, "{max_step}");
    }

    #[test]
    fn a_run_of_outliers_switches_the_source_off_and_it_comes_back() {
        let mut c = OffsetChannel::new(0.05);
        let mut h = SourceHealth::default();
        c.start_at(0.0, 1e-4);
        assert_eq!(correct(&mut c, &mut h, 0.01, 0.0), Verdict::Accepted);
        for k in 0..5 {
            assert_eq!(correct(&mut c, &mut h, 1.5, 0.1 * k as f64), Verdict::Gated);
        }
        assert!(!h.active(0.5) && h.suspensions == 1);
        assert_eq!(correct(&mut c, &mut h, 0.0, 1.0), Verdict::Suspended);
        assert!(h.active(2.5));
        assert!(
            (c.offset() - 0.0).abs() < 0.02,
            "the outliers moved it: {}",
            c.offset()
        );
    }
}
