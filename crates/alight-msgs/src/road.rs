//! Roads: known geometry of the car's track, parameterised by arc length.
//!
//! A road is stored as a dense table of samples (every [`SAMPLE_SPACING_M`] along the arc length)
//! of position, heading and signed curvature, built from lines and arcs or from any smooth
//! parametric curve. Between samples the position follows a cubic Hermite curve on the headings
//! (chord error far below a millimetre at radii ≥ 10 m), heading and curvature are interpolated
//! linearly. The same table serves the simulator (ground truth for the car's driver) and the
//! estimator's track prior (§6.3–6.4), which is why it lives with the plain data.
//!
//! The MBZIRC 2017 track (the rules): a figure 8 of two circles of radius 16 m centred at
//! (±23, 0), joined by two straights through the origin tangent to both circles. Each straight is
//! 2·√(23² − 16²) ≈ 33.0 m, each arc sweeps 360° − 2·acos(16/23) ≈ 268° (≈ 74.9 m); a lap ≈ 216 m.

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Spacing of the stored samples, m.
pub const SAMPLE_SPACING_M: f64 = 0.25;

/// Radius of the MBZIRC 2017 track's circles, m.
pub const MBZIRC_RADIUS_M: f64 = 16.0;
/// Distance of the MBZIRC 2017 circle centres from the origin, m.
pub const MBZIRC_CENTRE_X_M: f64 = 23.0;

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

/// One analytic piece of road, used to build a [`Track`].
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
                    heading: wrap_angle(theta + turn * PI / 2.0),
                    curvature: turn / radius,
                }
            }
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
    /// A closed smooth road whose curvature varies everywhere (radius 15–86 m, ≈ 188 m a lap),
    /// unknown to the track prior.
    SplineRoad,
    /// A figure 8 of any size: loop radius and crossing angle or straight length
    /// ([`crate::road_spec::Figure8Config`]).
    Figure8,
    /// A road through given points (a polyline from CSV or GeoJSON, smoothed by a C² cubic
    /// spline), open or closed ([`crate::road_spec::PathConfig`]).
    Path,
}

/// The two numbers that fix a figure 8 of two loops joined by two straights crossing at the
/// origin, tangent to both loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figure8Geometry {
    /// Loop radius, m.
    pub radius_m: f64,
    /// Distance of each loop's centre from the crossing, along ±x, m.
    pub centre_distance_m: f64,
}

impl Figure8Geometry {
    /// The MBZIRC 2017 rules' figure 8.
    pub const MBZIRC2017: Figure8Geometry = Figure8Geometry {
        radius_m: MBZIRC_RADIUS_M,
        centre_distance_m: MBZIRC_CENTRE_X_M,
    };

    /// The angle between the two straights at the crossing, rad: 2 asin(R / c).
    pub fn crossing_angle(&self) -> f64 {
        2.0 * (self.radius_m / self.centre_distance_m).asin()
    }

    /// Each straight's length, tangent point to tangent point, m: 2 √(c² − R²).
    pub fn straight_length_m(&self) -> f64 {
        2.0 * (self.centre_distance_m.powi(2) - self.radius_m.powi(2)).sqrt()
    }
}

/// A road: closed (a loop) or open.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    samples: Vec<TrackPoint>,
    /// (cos, sin) of each sample's heading, so interpolation and projection need no trigonometry.
    tangents: Vec<(f64, f64)>,
    spacing: f64,
    length: f64,
    closed: bool,
    /// The figure 8's parameters, when the road is one (the track prior's curvature regions).
    figure8: Option<Figure8Geometry>,
}

impl Track {
    /// A straight road of `length` m along +x, centred on the origin.
    pub fn straight(length: f64) -> Self {
        Track::from_segments(
            &[Segment::Line {
                x0: -length / 2.0,
                y0: 0.0,
                heading: 0.0,
                length,
            }],
            false,
        )
    }

    /// From analytic segments, each starting where the previous ends.
    pub fn from_segments(segments: &[Segment], closed: bool) -> Self {
        let length: f64 = segments.iter().map(Segment::length).sum();
        let n = (length / SAMPLE_SPACING_M).round().max(1.0) as usize;
        let spacing = length / n as f64;
        let count = if closed { n } else { n + 1 };
        let mut samples = Vec::with_capacity(count);
        let (mut seg, mut seg_start) = (0, 0.0);
        for i in 0..count {
            let s = i as f64 * spacing;
            while seg + 1 < segments.len() && s >= seg_start + segments[seg].length() {
                seg_start += segments[seg].length();
                seg += 1;
            }
            samples.push(segments[seg].point((s - seg_start).min(segments[seg].length())));
        }
        Track::from_samples(samples, spacing, length, closed)
    }

    /// A closed road from a smooth periodic curve `f(t)`, t ∈ [0, 2π), resampled by arc length;
    /// heading and curvature are computed from the curve numerically.
    pub fn from_closed_curve(f: impl Fn(f64) -> (f64, f64)) -> Self {
        const FINE: usize = 40_000;
        let fine: Vec<(f64, f64)> = (0..=FINE)
            .map(|i| f(TAU * i as f64 / FINE as f64))
            .collect();
        let mut arc = Vec::with_capacity(FINE + 1);
        let mut total = 0.0;
        arc.push(0.0);
        for w in fine.windows(2) {
            total += ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
            arc.push(total);
        }
        let n = (total / SAMPLE_SPACING_M).round().max(3.0) as usize;
        let spacing = total / n as f64;
        let mut pos = Vec::with_capacity(n);
        let mut j = 0;
        for i in 0..n {
            let s = i as f64 * spacing;
            while arc[j + 1] < s {
                j += 1;
            }
            let u = (s - arc[j]) / (arc[j + 1] - arc[j]);
            pos.push((
                fine[j].0 + u * (fine[j + 1].0 - fine[j].0),
                fine[j].1 + u * (fine[j + 1].1 - fine[j].1),
            ));
        }
        let samples = (0..n)
            .map(|i| {
                let (prev, here, next) = (pos[(i + n - 1) % n], pos[i], pos[(i + 1) % n]);
                let heading = (next.1 - prev.1).atan2(next.0 - prev.0);
                let h0 = (here.1 - prev.1).atan2(here.0 - prev.0);
                let h1 = (next.1 - here.1).atan2(next.0 - here.0);
                TrackPoint {
                    x: here.0,
                    y: here.1,
                    heading,
                    curvature: wrap_angle(h1 - h0) / spacing,
                }
            })
            .collect();
        Track::from_samples(samples, spacing, total, true)
    }

    fn from_samples(samples: Vec<TrackPoint>, spacing: f64, length: f64, closed: bool) -> Self {
        let tangents = samples
            .iter()
            .map(|p| (p.heading.cos(), p.heading.sin()))
            .collect();
        Track {
            samples,
            tangents,
            spacing,
            length,
            closed,
            figure8: None,
        }
    }

    /// Built from samples already spaced `spacing` apart along the arc length (the last to the
    /// first too, on a loop): for the road builders of this crate.
    pub(crate) fn from_spaced_samples(
        samples: Vec<TrackPoint>,
        spacing: f64,
        length: f64,
        closed: bool,
    ) -> Self {
        Track::from_samples(samples, spacing, length, closed)
    }

    /// The MBZIRC 2017 figure 8, starting at the origin heading north-east.
    pub fn mbzirc2017() -> Self {
        Track::figure8(Figure8Geometry::MBZIRC2017)
    }

    /// The figure 8 of `geometry` (the caller checks R < c), starting at the origin heading
    /// along the straight that leaves toward the loop at +x.
    pub fn figure8(geometry: Figure8Geometry) -> Self {
        let (r, c) = (geometry.radius_m, geometry.centre_distance_m);
        let alpha = (r / c).asin(); // heading of the straights, ≈ 44.1° for MBZIRC
        let half = (c * c - r * r).sqrt(); // origin → tangent point, ≈ 16.5 m
        let beta = (r / c).acos(); // tangent point seen from a centre, off the origin direction
        let arc = (TAU - 2.0 * beta) * r;
        let mut track = Track::from_segments(
            &[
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
        );
        track.figure8 = Some(geometry);
        track
    }

    /// The figure 8's parameters, when the road is one.
    pub fn figure8_geometry(&self) -> Option<Figure8Geometry> {
        self.figure8
    }

    /// The `spline-road` track: x = 36 cos t + 4 cos 2t − 4, y = 22 sin t + 3 sin 2t + sin 3t.
    pub fn spline_road() -> Self {
        Track::from_closed_curve(|t| {
            (
                36.0 * t.cos() + 4.0 * (2.0 * t).cos() - 4.0,
                22.0 * t.sin() + 3.0 * (2.0 * t).sin() + (3.0 * t).sin(),
            )
        })
    }

    /// The same road driven the other way.
    pub fn reversed(&self) -> Self {
        let mut samples: Vec<TrackPoint> = self
            .samples
            .iter()
            .rev()
            .map(|p| TrackPoint {
                heading: wrap_angle(p.heading + PI),
                curvature: -p.curvature,
                ..*p
            })
            .collect();
        if self.closed {
            // Keep sample 0 at the same place: the loop starts where it started before.
            samples.rotate_right(1);
        }
        let mut track = Track::from_samples(samples, self.spacing, self.length, self.closed);
        track.figure8 = self.figure8;
        track
    }

    /// Total length, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Arc length and curvature of the sample that turns hardest (None on an empty road).
    pub fn sharpest_turn(&self) -> Option<(f64, f64)> {
        self.samples
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.curvature.abs().total_cmp(&b.1.curvature.abs()))
            .map(|(i, p)| (i as f64 * self.spacing, p.curvature))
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

    fn sample(&self, i: usize) -> &TrackPoint {
        &self.samples[i % self.samples.len()]
    }

    /// Index of the interval containing `s` and the fraction into it.
    fn locate(&self, s: f64) -> (usize, f64) {
        let s = self.normalize(s);
        let last = if self.closed {
            self.samples.len()
        } else {
            self.samples.len() - 1
        };
        let i = ((s / self.spacing).floor() as usize).min(last.saturating_sub(1));
        (i, (s / self.spacing - i as f64).clamp(0.0, 1.0))
    }

    /// The point at arc length `s`.
    pub fn point(&self, s: f64) -> TrackPoint {
        let (i, u) = self.locate(s);
        let (a, b) = (self.sample(i), self.sample(i + 1));
        if self.samples.len() == 1 {
            return *a;
        }
        let n = self.samples.len();
        let ((ca, sa), (cb, sb)) = (self.tangents[i % n], self.tangents[(i + 1) % n]);
        let h = self.spacing;
        let (u2, u3) = (u * u, u * u * u);
        let (h00, h10, h01, h11) = (
            2.0 * u3 - 3.0 * u2 + 1.0,
            u3 - 2.0 * u2 + u,
            -2.0 * u3 + 3.0 * u2,
            u3 - u2,
        );
        TrackPoint {
            x: h00 * a.x + h10 * h * ca + h01 * b.x + h11 * h * cb,
            y: h00 * a.y + h10 * h * sa + h01 * b.y + h11 * h * sb,
            heading: wrap_angle(a.heading + u * wrap_angle(b.heading - a.heading)),
            curvature: a.curvature + u * (b.curvature - a.curvature),
        }
    }

    fn distance2_to_sample(&self, i: usize, x: f64, y: f64) -> f64 {
        let p = self.sample(i);
        (p.x - x).powi(2) + (p.y - y).powi(2)
    }

    /// Refine the closest arc length within the intervals around sample `i`.
    fn refine(&self, i: usize, x: f64, y: f64) -> f64 {
        let n = self.samples.len();
        let mut best = (f64::INFINITY, i as f64 * self.spacing);
        for (a, b) in [(i + n - 1, i), (i, i + 1)] {
            if !self.closed && (a % n >= n - 1 || (i == 0 && a == n - 1)) {
                continue;
            }
            let (pa, pb) = (self.sample(a), self.sample(b));
            let (dx, dy) = (pb.x - pa.x, pb.y - pa.y);
            let u = (((x - pa.x) * dx + (y - pa.y) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            let mut s = (a % n) as f64 * self.spacing + u * self.spacing;
            // Two Newton steps on the curve: ds = (q − p)·t / (1 − K·d_lateral).
            for _ in 0..2 {
                let p = self.point(s);
                let (c, sn) = (p.heading.cos(), p.heading.sin());
                let along = (x - p.x) * c + (y - p.y) * sn;
                let lateral = -(x - p.x) * sn + (y - p.y) * c;
                s += along / (1.0 - p.curvature * lateral).max(0.1);
            }
            let p = self.point(s);
            let d2 = (p.x - x).powi(2) + (p.y - y).powi(2);
            if d2 < best.0 {
                best = (d2, self.normalize(s));
            }
        }
        best.1
    }

    /// Arc length of the closest point to (x, y), searched by walking from `s_hint` downhill (a
    /// local search: the hint must be near, e.g. the previous projection of a moving point).
    pub fn project(&self, x: f64, y: f64, s_hint: f64) -> f64 {
        let n = self.samples.len();
        let (mut i, _) = self.locate(s_hint);
        let mut d = self.distance2_to_sample(i, x, y);
        for _ in 0..n {
            let fwd = if self.closed || i + 1 < n {
                Some((i + 1) % n)
            } else {
                None
            };
            let back = if self.closed || i > 0 {
                Some((i + n - 1) % n)
            } else {
                None
            };
            let step = [fwd, back]
                .into_iter()
                .flatten()
                .map(|j| (self.distance2_to_sample(j, x, y), j))
                .filter(|(dj, _)| *dj < d)
                .min_by(|a, b| a.0.total_cmp(&b.0));
            match step {
                Some((dj, j)) => {
                    d = dj;
                    i = j;
                }
                None => break,
            }
        }
        self.refine(i, x, y)
    }

    /// Arc length of the closest point to (x, y) over the whole road (a global search).
    pub fn project_global(&self, x: f64, y: f64) -> f64 {
        let best = (0..self.samples.len())
            .min_by(|&a, &b| {
                self.distance2_to_sample(a, x, y)
                    .total_cmp(&self.distance2_to_sample(b, x, y))
            })
            .unwrap_or(0);
        self.refine(best, x, y)
    }

    /// Like [`Track::project_global`], but only among the parts of the road aligned with `heading`
    /// either way (|cos Δφ| ≥ 0.5): at a crossing of two straights this picks the right one.
    pub fn project_global_aligned(&self, x: f64, y: f64, heading: f64) -> f64 {
        let (c, sn) = (heading.cos(), heading.sin());
        let best = (0..self.samples.len())
            .filter(|&i| (c * self.tangents[i].0 + sn * self.tangents[i].1).abs() >= 0.5)
            .min_by(|&a, &b| {
                self.distance2_to_sample(a, x, y)
                    .total_cmp(&self.distance2_to_sample(b, x, y))
            });
        match best {
            Some(i) => self.refine(i, x, y),
            None => self.project_global(x, y),
        }
    }

    /// Signed lateral offset of (x, y) from the road at `s` (positive: left of the heading).
    pub fn lateral_offset(&self, x: f64, y: f64, s: f64) -> f64 {
        let p = self.point(s);
        -(x - p.x) * p.heading.sin() + (y - p.y) * p.heading.cos()
    }
}

/// Wrap an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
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
        // Closed smoothly: the end meets the start.
        let (a, b) = (t.point(0.0), t.point(t.length() - 1e-9));
        assert!((a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6);
        // Interpolated points lie on the analytic circles and straights.
        for i in 0..4000 {
            let p = t.point(i as f64 * t.length() / 4000.0 + 0.01);
            let on_circle = |cx: f64| ((p.x - cx).hypot(p.y) - 16.0).abs();
            let alpha = (16.0_f64 / 23.0).asin();
            let on_line = |h: f64| (-p.x * h.sin() + p.y * h.cos()).abs();
            let d = on_circle(23.0)
                .min(on_circle(-23.0))
                .min(on_line(alpha))
                .min(on_line(-alpha));
            assert!(d < 1e-3, "{p:?} is {d} m off the track");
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
        for t in [
            Track::mbzirc2017(),
            Track::spline_road(),
            Track::straight(100.0),
        ] {
            for i in 0..300 {
                let s = (i as f64 * 0.61).min(t.length() - 1.0);
                let p = t.point(s);
                let (x, y) = (p.x - 0.3 * p.heading.sin(), p.y + 0.3 * p.heading.cos());
                let found = t.project(x, y, s + 0.9);
                let ds = if t.is_closed() {
                    wrap_angle((found - s) / t.length() * TAU) * t.length() / TAU
                } else {
                    found - s
                };
                assert!(ds.abs() < 1e-3, "s {s} found {found}");
                assert!((t.lateral_offset(x, y, found) - 0.3).abs() < 1e-3);
                assert!((t.project_global(x, y) - found).abs() < 1e-6 || ds.abs() < 1e-3);
            }
        }
    }

    #[test]
    fn reversed_track_runs_backwards() {
        let t = Track::mbzirc2017();
        let r = t.reversed();
        assert_relative_eq!(r.length(), t.length(), epsilon = 1e-9);
        let a = t.point(10.0);
        let b = r.point(r.length() - 10.0);
        assert!(
            (a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6,
            "{a:?} {b:?}"
        );
        assert_relative_eq!(wrap_angle(a.heading + PI - b.heading), 0.0, epsilon = 1e-9);
        assert_relative_eq!(a.curvature, -b.curvature, epsilon = 1e-12);
    }

    #[test]
    fn spline_road_is_smooth_with_varying_curvature() {
        let t = Track::spline_road();
        assert!((t.length() - 187.8).abs() < 0.5, "{}", t.length());
        let (mut kmin, mut kmax) = (f64::INFINITY, 0.0_f64);
        for i in 0..2000 {
            let k = t.point(i as f64 * t.length() / 2000.0).curvature;
            kmin = kmin.min(k);
            kmax = kmax.max(k);
        }
        assert!(
            kmin > 0.005 && kmax < 0.07 && kmax > 3.0 * kmin,
            "{kmin} {kmax}"
        );
    }
}
