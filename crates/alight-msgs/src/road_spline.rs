//! A road through given points: a C² cubic spline (natural on an open road, periodic on a loop)
//! through the points, parameterised by chord length, resampled by arc length into a [`Track`].
//!
//! Points from data — a survey in local metres, a map's LineString — are a polyline; a car drives
//! a curve whose curvature is continuous, which is what the spline gives (a Catmull–Rom or a
//! polyline's corners would not). Heading and curvature come from the spline's derivatives,
//! κ = (x′y″ − y′x″) / (x′² + y′²)^{3/2}.

use crate::road::{Track, TrackPoint, SAMPLE_SPACING_M};

/// Most points a road may have.
pub const MAX_ROAD_POINTS: usize = 100_000;
/// Longest road, m (400 000 samples at the 0.25 m spacing).
pub const MAX_ROAD_LENGTH_M: f64 = 100_000.0;
/// Points closer than this to the previous one are the same point, m.
pub const DUPLICATE_POINT_M: f64 = 1e-3;

/// Why points make no road.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadError(pub String);

impl std::fmt::Display for RoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RoadError {}

/// One coordinate's spline: values at the knots and second derivatives there.
struct Spline1 {
    y: Vec<f64>,
    m: Vec<f64>,
}

/// The knots' parameters (chord length) and the two coordinates' splines.
struct Spline2 {
    t: Vec<f64>,
    x: Spline1,
    y: Spline1,
    closed: bool,
}

impl Spline2 {
    /// Position, first and second derivative at parameter `t` of segment `i`.
    fn eval(&self, i: usize, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let n = self.x.y.len();
        let j = if self.closed { (i + 1) % n } else { i + 1 };
        let h = self.t[i + 1] - self.t[i];
        let a = (self.t[i + 1] - t) / h;
        let b = (t - self.t[i]) / h;
        let one = |s: &Spline1| {
            let (y0, y1, m0, m1) = (s.y[i], s.y[j], s.m[i], s.m[j]);
            let v = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
            let d = (y1 - y0) / h + ((3.0 * b * b - 1.0) * m1 - (3.0 * a * a - 1.0) * m0) * h / 6.0;
            let dd = a * m0 + b * m1;
            (v, d, dd)
        };
        let (x, y) = (one(&self.x), one(&self.y));
        ([x.0, y.0], [x.1, y.1], [x.2, y.2])
    }

    fn segments(&self) -> usize {
        self.t.len() - 1
    }
}

/// Second derivatives of the natural (open) or periodic (closed) cubic spline through `y` at
/// knot spacings `h` (`h[i]` from knot i to the next; on a loop the last closes it).
fn second_derivatives(y: &[f64], h: &[f64], closed: bool) -> Vec<f64> {
    let n = y.len();
    if closed {
        // Cyclic tridiagonal: h[i−1] M[i−1] + 2(h[i−1] + h[i]) M[i] + h[i] M[i+1] = r[i].
        let prev = |i: usize| (i + n - 1) % n;
        let a: Vec<f64> = (0..n).map(|i| h[prev(i)]).collect();
        let b: Vec<f64> = (0..n).map(|i| 2.0 * (h[prev(i)] + h[i])).collect();
        let c: Vec<f64> = (0..n).map(|i| h[i]).collect();
        let r: Vec<f64> = (0..n)
            .map(|i| {
                let next = (i + 1) % n;
                6.0 * ((y[next] - y[i]) / h[i] - (y[i] - y[prev(i)]) / h[prev(i)])
            })
            .collect();
        solve_cyclic(&a, &b, &c, &r)
    } else {
        let mut m = vec![0.0; n];
        if n < 3 {
            return m;
        }
        let k = n - 2;
        let a: Vec<f64> = (1..=k).map(|i| h[i - 1]).collect();
        let b: Vec<f64> = (1..=k).map(|i| 2.0 * (h[i - 1] + h[i])).collect();
        let c: Vec<f64> = (1..=k).map(|i| h[i]).collect();
        let r: Vec<f64> = (1..=k)
            .map(|i| 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]))
            .collect();
        let inner = solve_tridiagonal(&a, &b, &c, &r);
        m[1..=k].copy_from_slice(&inner);
        m
    }
}

/// Thomas algorithm: a[i] x[i−1] + b[i] x[i] + c[i] x[i+1] = r[i] (a[0], c[n−1] unused); the
/// spline's systems are strictly diagonally dominant, so no pivoting is needed.
fn solve_tridiagonal(a: &[f64], b: &[f64], c: &[f64], r: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut cp = vec![0.0; n];
    let mut x = vec![0.0; n];
    let mut beta = b[0];
    x[0] = r[0] / beta;
    for i in 1..n {
        cp[i - 1] = c[i - 1] / beta;
        beta = b[i] - a[i] * cp[i - 1];
        x[i] = (r[i] - a[i] * x[i - 1]) / beta;
    }
    for i in (0..n - 1).rev() {
        x[i] -= cp[i] * x[i + 1];
    }
    x
}

/// The cyclic system (a[0] couples to x[n−1], c[n−1] to x[0]) by Sherman–Morrison on the Thomas
/// algorithm.
fn solve_cyclic(a: &[f64], b: &[f64], c: &[f64], r: &[f64]) -> Vec<f64> {
    let n = b.len();
    let gamma = -b[0];
    let mut bb = b.to_vec();
    bb[0] -= gamma;
    bb[n - 1] -= a[0] * c[n - 1] / gamma;
    let x = solve_tridiagonal(a, &bb, c, r);
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = c[n - 1];
    let z = solve_tridiagonal(a, &bb, c, &u);
    let fact = (x[0] + a[0] * x[n - 1] / gamma) / (1.0 + z[0] + a[0] * z[n - 1] / gamma);
    x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect()
}

impl Track {
    /// The road through `points` (east, north, m): a loop when `closed` (a last point repeating
    /// the first is dropped), else open from the first point to the last. Consecutive points
    /// within [`DUPLICATE_POINT_M`] are merged.
    pub fn through_points(points: &[[f64; 2]], closed: bool) -> Result<Track, RoadError> {
        if points.len() > MAX_ROAD_POINTS {
            return Err(RoadError(format!(
                "{} points: at most {MAX_ROAD_POINTS}",
                points.len()
            )));
        }
        if let Some((i, p)) = points
            .iter()
            .enumerate()
            .find(|(_, p)| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(RoadError(format!("point {i} is not finite: {p:?}")));
        }
        if let Some((i, p)) = points
            .iter()
            .enumerate()
            .find(|(_, p)| p[0].abs() > MAX_ROAD_LENGTH_M || p[1].abs() > MAX_ROAD_LENGTH_M)
        {
            return Err(RoadError(format!(
                "point {i} {p:?} is more than {MAX_ROAD_LENGTH_M} m from the origin"
            )));
        }
        let mut pts: Vec<[f64; 2]> = Vec::with_capacity(points.len());
        for p in points {
            if pts
                .last()
                .is_none_or(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > DUPLICATE_POINT_M)
            {
                pts.push(*p);
            }
        }
        if closed && pts.len() > 1 {
            let (f, l) = (pts[0], pts[pts.len() - 1]);
            if (f[0] - l[0]).hypot(f[1] - l[1]) <= DUPLICATE_POINT_M {
                pts.pop();
            }
        }
        let need = if closed { 3 } else { 2 };
        if pts.len() < need {
            return Err(RoadError(format!(
                "{} distinct points: a{} road needs at least {need}",
                pts.len(),
                if closed { " closed" } else { "n open" }
            )));
        }
        let n = pts.len();
        let segments = if closed { n } else { n - 1 };
        let h: Vec<f64> = (0..segments)
            .map(|i| {
                let (p, q) = (pts[i], pts[(i + 1) % n]);
                (q[0] - p[0]).hypot(q[1] - p[1])
            })
            .collect();
        let mut t = Vec::with_capacity(segments + 1);
        t.push(0.0);
        for hi in &h {
            t.push(t[t.len() - 1] + hi);
        }
        let xs: Vec<f64> = pts.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = pts.iter().map(|p| p[1]).collect();
        let spline = Spline2 {
            x: Spline1 {
                m: second_derivatives(&xs, &h, closed),
                y: xs,
            },
            y: Spline1 {
                m: second_derivatives(&ys, &h, closed),
                y: ys,
            },
            t,
            closed,
        };
        Ok(resample(&spline))
    }
}

/// Arc length by a fine walk along the spline, then samples every ≈ 0.25 m of it, each evaluated
/// on the spline at the parameter that arc length falls on.
fn resample(spline: &Spline2) -> Track {
    const FINE_STEP_M: f64 = 0.02;
    // (segment, parameter, arc length) along the curve.
    let mut table: Vec<(usize, f64, f64)> = Vec::new();
    let mut total = 0.0;
    for i in 0..spline.segments() {
        let (t0, t1) = (spline.t[i], spline.t[i + 1]);
        let steps = (((t1 - t0) / FINE_STEP_M).ceil() as usize).clamp(4, 1 << 20);
        let mut prev = spline.eval(i, t0).0;
        if i == 0 {
            table.push((0, t0, 0.0));
        }
        for k in 1..=steps {
            let t = t0 + (t1 - t0) * k as f64 / steps as f64;
            let p = spline.eval(i, t).0;
            total += (p[0] - prev[0]).hypot(p[1] - prev[1]);
            table.push((i, t, total));
            prev = p;
        }
    }
    let n = (total / SAMPLE_SPACING_M).round().max(2.0) as usize;
    let spacing = total / n as f64;
    let count = if spline.closed { n } else { n + 1 };
    let mut samples = Vec::with_capacity(count);
    let mut j = 0;
    for k in 0..count {
        let s = (k as f64 * spacing).min(total);
        while j + 2 < table.len() && table[j + 1].2 < s {
            j += 1;
        }
        let (a, b) = (table[j], table[j + 1]);
        let u = if b.2 > a.2 {
            ((s - a.2) / (b.2 - a.2)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        // Within one segment, or at the start of the next.
        let (seg, t) = if a.0 == b.0 {
            (b.0, a.1 + u * (b.1 - a.1))
        } else {
            (b.0, b.1 - (1.0 - u) * (b.1 - spline.t[b.0]))
        };
        let (p, d, dd) = spline.eval(seg, t);
        let speed2 = d[0] * d[0] + d[1] * d[1];
        samples.push(TrackPoint {
            x: p[0],
            y: p[1],
            heading: d[1].atan2(d[0]),
            curvature: (d[0] * dd[1] - d[1] * dd[0]) / (speed2 * speed2.sqrt()).max(1e-300),
        });
    }
    Track::from_spaced_samples(samples, spacing, total, spline.closed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn tridiagonal_solvers_solve() {
        let (a, b, c) = (
            [0.0, 1.0, 2.0, 1.0],
            [4.0, 5.0, 6.0, 5.0],
            [1.0, 2.0, 1.0, 0.0],
        );
        let x = [1.0, -2.0, 0.5, 3.0];
        let r: Vec<f64> = (0..4)
            .map(|i| {
                b[i] * x[i]
                    + if i > 0 { a[i] * x[i - 1] } else { 0.0 }
                    + if i < 3 { c[i] * x[i + 1] } else { 0.0 }
            })
            .collect();
        let got = solve_tridiagonal(&a, &b, &c, &r);
        assert!(
            got.iter().zip(x).all(|(g, e)| (g - e).abs() < 1e-12),
            "{got:?}"
        );
        // Cyclic: a[0] couples x[3], c[3] couples x[0].
        let (a, c) = ([1.5, 1.0, 2.0, 1.0], [1.0, 2.0, 1.0, 0.5]);
        let r: Vec<f64> = (0..4)
            .map(|i| a[i] * x[(i + 3) % 4] + b[i] * x[i] + c[i] * x[(i + 1) % 4])
            .collect();
        let got = solve_cyclic(&a, &b, &c, &r);
        assert!(
            got.iter().zip(x).all(|(g, e)| (g - e).abs() < 1e-12),
            "{got:?}"
        );
    }

    #[test]
    fn points_on_a_circle_make_a_circle() {
        let r = 20.0;
        let pts: Vec<[f64; 2]> = (0..24)
            .map(|i| {
                let a = TAU * i as f64 / 24.0;
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let track = Track::through_points(&pts, true).unwrap();
        assert!(track.is_closed());
        assert!(
            (track.length() - TAU * r).abs() < 0.01,
            "{}",
            track.length()
        );
        for k in 0..200 {
            let p = track.point(track.length() * k as f64 / 200.0);
            assert!((p.x.hypot(p.y) - r).abs() < 5e-3, "off the circle: {p:?}");
            assert!((p.curvature - 1.0 / r).abs() < 1e-3, "curvature {p:?}");
            let radial = p.y.atan2(p.x);
            assert!(
                crate::road::wrap_angle(p.heading - radial - TAU / 4.0).abs() < 1e-3,
                "{p:?}"
            );
        }
    }

    #[test]
    fn the_spline_passes_through_every_point_and_is_smooth() {
        let pts = [
            [0.0, 0.0],
            [30.0, 2.0],
            [55.0, 15.0],
            [70.0, 40.0],
            [60.0, 70.0],
            [30.0, 80.0],
        ];
        let track = Track::through_points(&pts, false).unwrap();
        assert!(!track.is_closed());
        let mut hint = 0.0;
        for p in pts {
            hint = track.project_global(p[0], p[1]).max(hint);
            let q = track.point(hint);
            assert!((q.x - p[0]).hypot(q.y - p[1]) < 0.01, "{p:?} vs {q:?}");
        }
        // Natural ends: no curvature at the first and last points; continuous in between.
        assert!(track.point(0.0).curvature.abs() < 1e-3);
        assert!(track.point(track.length()).curvature.abs() < 2e-3);
        let step = 0.25;
        let mut prev = track.point(0.0);
        let mut s = step;
        while s < track.length() {
            let p = track.point(s);
            assert!(
                (p.curvature - prev.curvature).abs() < 2e-3,
                "jump at {s}: {prev:?} → {p:?}"
            );
            prev = p;
            s += step;
        }
    }

    #[test]
    fn a_straight_line_has_no_curvature() {
        let track =
            Track::through_points(&[[0.0, 0.0], [10.0, 10.0], [50.0, 50.0]], false).unwrap();
        assert!((track.length() - 50.0 * 2f64.sqrt()).abs() < 1e-6);
        for k in 0..=20 {
            let p = track.point(track.length() * k as f64 / 20.0);
            assert!(
                p.curvature.abs() < 1e-9 && (p.x - p.y).abs() < 1e-9,
                "{p:?}"
            );
        }
    }

    #[test]
    fn bad_points_are_refused_by_name() {
        let e = |pts: &[[f64; 2]], closed| Track::through_points(pts, closed).unwrap_err().0;
        assert!(e(&[[0.0, 0.0]], false).contains("at least 2"));
        assert!(e(&[[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]], true).contains("at least 3"));
        assert!(e(&[[0.0, 0.0], [f64::NAN, 0.0]], false).contains("point 1 is not finite"));
        assert!(e(&[[0.0, 0.0], [1e9, 0.0]], false).contains("from the origin"));
        let many = vec![[0.0, 0.0]; MAX_ROAD_POINTS + 1];
        assert!(e(&many, false).contains("at most"));
        // Repeated points merge; a closing repeat of the first point is dropped.
        let sq = [
            [0.0, 0.0],
            [0.0, 0.0],
            [40.0, 0.0],
            [40.0, 40.0],
            [0.0, 40.0],
            [0.0, 0.0],
        ];
        let t = Track::through_points(&sq, true).unwrap();
        assert!(t.length() > 150.0 && t.length() < 190.0, "{}", t.length());
    }
}
