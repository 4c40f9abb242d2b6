//! Roads made of straight lines and circular arcs, parameterised by arc length.
//!
//! The MBZIRC 2017 track (DESIGN.md §4): a figure 8 of two circles of radius 16 m centred at
//! (±23, 0), joined by two straights through the origin tangent to both circles. Each straight is
//! 2·√(23² − 16²) ≈ 33.0 m, each arc sweeps 360° − 2·acos(16/23) ≈ 268° (≈ 74.9 m); a lap is ≈ 216 m.

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A point on the road: position, heading and signed curvature (positive: turning left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Heading, rad, counter-clockwise from east.
    pub heading: f64,
    /// Curvature, 1/m.
    pub curvature: f64,
}

/// One piece of road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// A straight from (x0, y0) with constant heading.
    Line {
        /// Start, east, m.
        x0: f64,
        /// Start, north, m.
        y0: f64,
        /// Heading, rad.
        heading: f64,
        /// Length, m.
        length: f64,
    },
    /// A circular arc around (cx, cy) from angle `theta0`; `turn` is +1 counter-clockwise, −1
    /// clockwise.
    Arc {
        /// Centre, east, m.
        cx: f64,
        /// Centre, north, m.
        cy: f64,
        /// Radius, m.
        radius: f64,
        /// Angle of the start point seen from the centre, rad.
        theta0: f64,
        /// +1 counter-clockwise, −1 clockwise.
        turn: f64,
        /// Length, m.
        length: f64,
    },
}

impl Segment {
    fn length(&self) -> f64 {
        match *self {
            Segment::Line { length, .. } | Segment::Arc { length, .. } => length,
        }
    }

    fn point(&self, s: f64) -> TrackPoint {
        match *self {
            Segment::Line {
                x0, y0, heading, ..
            } => TrackPoint {
                x: x0 + s * heading.cos(),
                y: y0 + s * heading.sin(),
                heading,
                curvature: 0.0,
            },
            Segment::Arc {
                cx,
                cy,
                radius,
                theta0,
                turn,
                ..
            } => {
                let theta = theta0 + turn * s / radius;
                TrackPoint {
                    x: cx + radius * theta.cos(),
                    y: cy + radius * theta.sin(),
                    heading: wrap(theta + turn * PI / 2.0),
                    curvature: turn / radius,
                }
            }
        }
    }

    /// Arc length (clamped to the segment) of the point closest to (x, y).
    fn closest(&self, x: f64, y: f64) -> f64 {
        match *self {
            Segment::Line {
                x0,
                y0,
                heading,
                length,
            } => ((x - x0) * heading.cos() + (y - y0) * heading.sin()).clamp(0.0, length),
            Segment::Arc {
                cx,
                cy,
                radius,
                theta0,
                turn,
                length,
            } => {
                let theta = (y - cy).atan2(x - cx);
                let swept = (turn * (theta - theta0)).rem_euclid(TAU) * radius;
                if swept <= length {
                    swept
                } else if swept - length < TAU * radius - swept {
                    length
                } else {
                    0.0
                }
            }
        }
    }

    fn end(&self) -> TrackPoint {
        self.point(self.length())
    }

    fn reversed(&self) -> Segment {
        match *self {
            Segment::Line {
                heading, length, ..
            } => {
                let e = self.end();
                Segment::Line {
                    x0: e.x,
                    y0: e.y,
                    heading: wrap(heading + PI),
                    length,
                }
            }
            Segment::Arc {
                cx,
                cy,
                radius,
                theta0,
                turn,
                length,
            } => Segment::Arc {
                cx,
                cy,
                radius,
                theta0: theta0 + turn * length / radius,
                turn: -turn,
                length,
            },
        }
    }
}

/// Which road a scenario drives on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrackKind {
    /// The MBZIRC 2017 figure 8 (closed).
    Mbzirc2017,
    /// A long straight road along +x through the origin (open).
    Straight,
}

/// A road: segments joined end to end, closed or open.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    segments: Vec<Segment>,
    starts: Vec<f64>,
    length: f64,
    closed: bool,
}

impl Track {
    /// From segments (each must start where the previous ends).
    pub fn new(segments: Vec<Segment>, closed: bool) -> Self {
        let mut starts = Vec::with_capacity(segments.len());
        let mut s = 0.0;
        for seg in &segments {
            starts.push(s);
            s += seg.length();
        }
        Track {
            segments,
            starts,
            length: s,
            closed,
        }
    }

    /// The road of `kind`; `straight_length_m` is used by [`TrackKind::Straight`].
    pub fn of_kind(kind: TrackKind, straight_length_m: f64) -> Self {
        match kind {
            TrackKind::Mbzirc2017 => Track::mbzirc2017(),
            TrackKind::Straight => Track::new(
                vec![Segment::Line {
                    x0: -straight_length_m / 2.0,
                    y0: 0.0,
                    heading: 0.0,
                    length: straight_length_m,
                }],
                false,
            ),
        }
    }

    /// The MBZIRC 2017 figure 8, starting at the origin heading north-east.
    pub fn mbzirc2017() -> Self {
        let (r, c) = (16.0_f64, 23.0_f64);
        let alpha = (r / c).asin(); // heading of the straights, ≈ 44.1°
        let half = (c * c - r * r).sqrt(); // origin → tangent point, ≈ 16.5 m
        let beta = (r / c).acos(); // tangent point seen from a centre, off the origin direction
        let sweep = TAU - 2.0 * beta;
        let arc = sweep * r;
        Track::new(
            vec![
                Segment::Line {
                    x0: 0.0,
                    y0: 0.0,
                    heading: alpha,
                    length: half,
                },
                Segment::Arc {
                    cx: c,
                    cy: 0.0,
                    radius: r,
                    theta0: PI - beta,
                    turn: -1.0,
                    length: arc,
                },
                Segment::Line {
                    x0: half * alpha.cos(),
                    y0: -half * alpha.sin(),
                    heading: PI - alpha,
                    length: 2.0 * half,
                },
                Segment::Arc {
                    cx: -c,
                    cy: 0.0,
                    radius: r,
                    theta0: beta,
                    turn: 1.0,
                    length: arc,
                },
                Segment::Line {
                    x0: -half * alpha.cos(),
                    y0: -half * alpha.sin(),
                    heading: alpha,
                    length: half,
                },
            ],
            true,
        )
    }

    /// The same road driven the other way.
    pub fn reversed(&self) -> Self {
        Track::new(
            self.segments.iter().rev().map(Segment::reversed).collect(),
            self.closed,
        )
    }

    /// Total length, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Whether the road is a loop.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Normalise an arc length: wrapped on a loop, clamped on an open road.
    pub fn normalize(&self, s: f64) -> f64 {
        if self.closed {
            s.rem_euclid(self.length)
        } else {
            s.clamp(0.0, self.length)
        }
    }

    fn segment_index(&self, s: f64) -> usize {
        self.starts
            .partition_point(|&start| start <= s)
            .saturating_sub(1)
    }

    /// The point at arc length `s`.
    pub fn point(&self, s: f64) -> TrackPoint {
        let s = self.normalize(s);
        let i = self.segment_index(s);
        self.segments[i].point(s - self.starts[i])
    }

    /// Arc length of the closest point to (x, y) among the segment at `s_hint` and its
    /// neighbours (a local search: the hint must be near).
    pub fn project(&self, x: f64, y: f64, s_hint: f64) -> f64 {
        let n = self.segments.len();
        let i = self.segment_index(self.normalize(s_hint));
        let mut best = (f64::INFINITY, s_hint);
        for di in [n - 1, 0, 1] {
            if !self.closed && ((i == 0 && di == n - 1) || (i + 1 == n && di == 1)) {
                continue;
            }
            let j = (i + di) % n;
            let s_local = self.segments[j].closest(x, y);
            let p = self.segments[j].point(s_local);
            let d2 = (p.x - x).powi(2) + (p.y - y).powi(2);
            if d2 < best.0 {
                best = (d2, self.starts[j] + s_local);
            }
        }
        best.1
    }

    /// Arc length of the closest point to (x, y) over the whole road (a global search).
    pub fn project_global(&self, x: f64, y: f64) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        for (seg, start) in self.segments.iter().zip(&self.starts) {
            let s_local = seg.closest(x, y);
            let p = seg.point(s_local);
            let d2 = (p.x - x).powi(2) + (p.y - y).powi(2);
            if d2 < best.0 {
                best = (d2, start + s_local);
            }
        }
        best.1
    }

    /// Signed lateral offset of (x, y) from the road at `s` (positive: left of the heading).
    pub fn lateral_offset(&self, x: f64, y: f64, s: f64) -> f64 {
        let p = self.point(s);
        -(x - p.x) * p.heading.sin() + (y - p.y) * p.heading.cos()
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let y = (a + PI).rem_euclid(TAU) - PI;
    if y <= -PI {
        y + TAU
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn figure_eight_has_the_published_geometry() {
        let t = Track::mbzirc2017();
        assert!((t.length() - 215.8).abs() < 0.3, "lap {}", t.length());
        // Continuity of position and heading at every joint, and on the loop closure.
        for k in 0..t.segments.len() {
            let e = t.segments[k].end();
            let next = t.segments[(k + 1) % t.segments.len()].point(0.0);
            assert_relative_eq!(e.x, next.x, epsilon = 1e-9);
            assert_relative_eq!(e.y, next.y, epsilon = 1e-9);
            assert_relative_eq!(wrap(e.heading - next.heading), 0.0, epsilon = 1e-9);
        }
        // Bounding box ≈ 78 × 32 m; straights cross at ≈ 92°.
        let (mut xmax, mut ymax) = (0.0_f64, 0.0_f64);
        for i in 0..2000 {
            let p = t.point(i as f64 * t.length() / 2000.0);
            xmax = xmax.max(p.x.abs());
            ymax = ymax.max(p.y.abs());
        }
        assert!((2.0 * xmax - 78.0).abs() < 0.1 && (2.0 * ymax - 32.0).abs() < 0.1);
        let crossing = (PI - 2.0 * (16.0_f64 / 23.0).asin()).to_degrees();
        assert!((crossing - 91.9).abs() < 0.1, "{crossing}");
    }

    #[test]
    fn projection_recovers_arc_length_and_offset() {
        let t = Track::mbzirc2017();
        for i in 0..200 {
            let s = i as f64 * 1.07;
            let p = t.point(s);
            let (x, y) = (p.x - 0.3 * p.heading.sin(), p.y + 0.3 * p.heading.cos());
            let found = t.project(x, y, s + 0.5);
            assert!(
                (wrap((found - s) / t.length() * TAU)).abs() * t.length() / TAU < 1e-6,
                "s {s} found {found}"
            );
            assert_relative_eq!(t.lateral_offset(x, y, found), 0.3, epsilon = 1e-6);
        }
    }

    #[test]
    fn reversed_track_runs_backwards() {
        let t = Track::mbzirc2017();
        let r = t.reversed();
        assert_relative_eq!(r.length(), t.length(), epsilon = 1e-9);
        let a = t.point(10.0);
        let b = r.point(r.length() - 10.0);
        assert_relative_eq!(a.x, b.x, epsilon = 1e-9);
        assert_relative_eq!(wrap(a.heading + PI - b.heading), 0.0, epsilon = 1e-9);
        assert_relative_eq!(a.curvature, -b.curvature, epsilon = 1e-12);
    }
}
