//! The curvature prior of §6.3 (Fig. 10): the MBZIRC 2017 arena split into five regions and a
//! small state machine on the transitions between them that gives the sign of the curvature.
//!
//! Regions (world ENU, track circles of radius r centred at (±c, 0)): the centre C, |x| < x_b, where
//! the track is straight (K = 0); the corners R1 (x ≥ x_b, y ≥ 0), R2 (x ≥ x_b, y < 0), L1
//! (x ≤ −x_b, y ≥ 0), L2 (x ≤ −x_b, y < 0), where |K| = 1/r. x_b = (c² − r²)/c is the x of the
//! tangent points, where the straights meet the circles (≈ 11.87 m).
//!
//! Transitions: a car entering a corner from C enters at that corner's tangent point, so the
//! corner tells the direction: C→R1 (heading north-east) and C→L2 (south-west) turn clockwise
//! (K = −1/r), C→R2 and C→L1 counter-clockwise (K = +1/r); R1↔R2 and L1↔L2 keep the sign; any
//! corner → C gives K = 0. When the machine starts inside a corner, or after a jump between regions
//! that cannot follow each other, the sign comes from the heading relative to the circle's centre.

use alight_msgs::road::{MBZIRC_CENTRE_X_M, MBZIRC_RADIUS_M};

/// One of the five regions of Fig. 10a.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// Centre: straights, K = 0.
    C,
    /// Left circle, north half.
    L1,
    /// Left circle, south half.
    L2,
    /// Right circle, north half.
    R1,
    /// Right circle, south half.
    R2,
}

/// The state machine of Fig. 10b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvatureStateMachine {
    region: Region,
    /// +1 counter-clockwise, −1 clockwise, 0 in the centre.
    sign: f64,
    radius: f64,
    centre_x: f64,
    boundary_x: f64,
}

impl CurvatureStateMachine {
    /// For the MBZIRC 2017 track, starting at (x, y) with heading φ.
    pub fn mbzirc2017(x: f64, y: f64, heading: f64) -> Self {
        Self::new(MBZIRC_RADIUS_M, MBZIRC_CENTRE_X_M, x, y, heading)
    }

    /// For a figure 8 of circles of `radius` centred at (±`centre_x`, 0).
    pub fn new(radius: f64, centre_x: f64, x: f64, y: f64, heading: f64) -> Self {
        let mut m = CurvatureStateMachine {
            region: Region::C,
            sign: 0.0,
            radius,
            centre_x,
            boundary_x: (centre_x * centre_x - radius * radius) / centre_x,
        };
        m.region = m.region_of(x, y);
        m.sign = m.sign_from_heading(x, y, heading);
        m
    }

    /// The region containing (x, y).
    pub fn region_of(&self, x: f64, y: f64) -> Region {
        match (x >= self.boundary_x, x <= -self.boundary_x, y >= 0.0) {
            (true, _, true) => Region::R1,
            (true, _, false) => Region::R2,
            (_, true, true) => Region::L1,
            (_, true, false) => Region::L2,
            _ => Region::C,
        }
    }

    /// Current region.
    pub fn region(&self) -> Region {
        self.region
    }

    /// The curvature the prior gives in the current state, 1/m.
    pub fn curvature(&self) -> f64 {
        self.sign / self.radius
    }

    /// Move to (x, y) with heading φ; returns the prior curvature there (Fig. 10b).
    pub fn update(&mut self, x: f64, y: f64, heading: f64) -> f64 {
        use Region::*;
        let next = self.region_of(x, y);
        if next != self.region {
            self.sign = match (self.region, next) {
                (_, C) => 0.0,
                (C, R1) | (C, L2) => -1.0,
                (C, R2) | (C, L1) => 1.0,
                (R1, R2) | (R2, R1) | (L1, L2) | (L2, L1) => self.sign,
                // Not a transition the track allows (e.g. after a gap in the data).
                _ => self.sign_from_heading(x, y, heading),
            };
            self.region = next;
        }
        self.curvature()
    }

    /// Sign of the turn around the circle of the current corner from the heading (0 in C).
    fn sign_from_heading(&self, x: f64, y: f64, heading: f64) -> f64 {
        let cx = match self.region_of(x, y) {
            Region::C => return 0.0,
            Region::R1 | Region::R2 => self.centre_x,
            Region::L1 | Region::L2 => -self.centre_x,
        };
        // Counter-clockwise when the heading turns left around the centre: (p − c) × t > 0.
        let cross = (x - cx) * heading.sin() - y * heading.cos();
        if cross >= 0.0 {
            1.0
        } else {
            -1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alight_msgs::road::Track;

    #[test]
    fn the_machine_reproduces_the_track_curvature_both_ways_round() {
        for track in [Track::mbzirc2017(), Track::mbzirc2017().reversed()] {
            // Start anywhere (here: at 30 m), go round twice, compare with the track's own K.
            let s0 = 30.0;
            let p0 = track.point(s0);
            let mut m = CurvatureStateMachine::mbzirc2017(p0.x, p0.y, p0.heading);
            let mut mismatches = 0;
            let n = 4000;
            for i in 0..n {
                let p = track.point(s0 + i as f64 * 2.0 * track.length() / n as f64);
                let k = m.update(p.x, p.y, p.heading);
                // Within 0.3 m of a tangent point the boundary is a matter of rounding.
                if (k - p.curvature).abs() > 1e-9 && (p.x.abs() - 11.87).abs() > 0.3 {
                    mismatches += 1;
                }
            }
            assert_eq!(mismatches, 0);
        }
    }

    #[test]
    fn regions_follow_fig_10a() {
        let m = CurvatureStateMachine::mbzirc2017(0.0, 0.0, 0.0);
        assert_eq!(m.region_of(0.0, 5.0), Region::C);
        assert_eq!(m.region_of(30.0, 5.0), Region::R1);
        assert_eq!(m.region_of(30.0, -5.0), Region::R2);
        assert_eq!(m.region_of(-30.0, 5.0), Region::L1);
        assert_eq!(m.region_of(-30.0, -5.0), Region::L2);
        assert_eq!(m.curvature(), 0.0);
    }
}
