//! Straight lines in point sets: a small (θ, ρ) Hough transform with total-least-squares
//! refinement, and virtual pinhole views of the fisheye image ([`View`], where lines of the pad
//! plane are straight).

use crate::{FisheyeCamera, UndistortionTable};
use nalgebra::Vector3;

/// A line through `p` with unit direction `d`, and the points that support it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// A point on the line (the centroid of its inliers).
    pub p: [f64; 2],
    /// Unit direction.
    pub d: [f64; 2],
    /// Number of inliers.
    pub votes: usize,
    /// Extent of the inliers along `d`.
    pub extent: f64,
}

impl Line {
    /// Unit normal (d rotated by +90°).
    pub fn normal(&self) -> [f64; 2] {
        [-self.d[1], self.d[0]]
    }

    /// Signed distance of `q` from the line.
    pub fn signed_distance(&self, q: [f64; 2]) -> f64 {
        let n = self.normal();
        (q[0] - self.p[0]) * n[0] + (q[1] - self.p[1]) * n[1]
    }

    /// Acute angle between the two lines' directions, radians in [0, π/2].
    pub fn angle_to(&self, other: &Line) -> f64 {
        let c = (self.d[0] * other.d[0] + self.d[1] * other.d[1]).abs();
        c.min(1.0).acos()
    }

    /// Intersection with `other`; `None` when (nearly) parallel.
    pub fn intersect(&self, other: &Line) -> Option<[f64; 2]> {
        let den = self.d[0] * other.d[1] - self.d[1] * other.d[0];
        if den.abs() < 1e-6 {
            return None;
        }
        let dx = other.p[0] - self.p[0];
        let dy = other.p[1] - self.p[1];
        let t = (dx * other.d[1] - dy * other.d[0]) / den;
        Some([self.p[0] + t * self.d[0], self.p[1] + t * self.d[1]])
    }
}

/// Number of θ bins of the Hough transform (2° each).
const N_THETA: usize = 90;

/// The accumulator length for the largest region of a `w × h` frame at one-pixel resolution.
pub(crate) fn accumulator_len(w: usize, h: usize) -> usize {
    let r_max = (w as f64).hypot(h as f64);
    N_THETA * ((2.0 * r_max).ceil() as usize + 3).min(1 << 16)
}

/// Find up to `max_lines` lines in `points`, strongest first, each with at least `min_votes`
/// inliers within `band` of it. The inliers of each line found are removed from `points` before
/// the next search. `acc` is the reusable accumulator; `out` receives the lines.
pub fn hough_lines(
    points: &mut Vec<[f64; 2]>,
    acc: &mut Vec<u32>,
    band: f64,
    min_votes: usize,
    max_lines: usize,
    out: &mut Vec<Line>,
) {
    out.clear();
    if points.is_empty() || !(band.is_finite() && band > 0.0) {
        return;
    }
    let res = band;
    let mut cs = [[0.0f64; 2]; N_THETA];
    for (i, c) in cs.iter_mut().enumerate() {
        let t = i as f64 * std::f64::consts::PI / N_THETA as f64;
        *c = [t.cos(), t.sin()];
    }
    // One accumulator for all the lines: the inliers of each line found are taken out of it
    // (their votes subtracted) rather than the rest voting again. Origin at the centroid keeps
    // ρ small.
    let n = points.len() as f64;
    let o = points
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
    let o = [o[0] / n, o[1] / n];
    let r_max = points
        .iter()
        .map(|p| (p[0] - o[0]).hypot(p[1] - o[1]))
        .fold(0.0, f64::max);
    if !r_max.is_finite() {
        return;
    }
    let n_rho = ((2.0 * r_max / res).ceil() as usize + 3).min(1 << 16);
    acc.clear();
    acc.resize(N_THETA * n_rho, 0);
    // The bins of `p`, one per θ, the same expression for adding and for taking out.
    let vote = |acc: &mut [u32], p: &[f64; 2], add: bool| {
        let (x, y) = (p[0] - o[0], p[1] - o[1]);
        for (ti, c) in cs.iter().enumerate() {
            let rho = x * c[0] + y * c[1];
            let ri = ((rho + r_max) / res + 1.0) as usize;
            if ri < n_rho {
                let a = &mut acc[ti * n_rho + ri];
                *a = if add { *a + 1 } else { *a - 1 };
            }
        }
    };
    for p in points.iter() {
        vote(acc, p, true);
    }
    for _ in 0..max_lines {
        if points.len() < min_votes.max(2) {
            break;
        }
        // Peak with a 3-bin ρ smoothing (a line straddling two bins).
        let mut best = (0u32, 0usize, 0usize);
        for ti in 0..N_THETA {
            let row = &acc[ti * n_rho..(ti + 1) * n_rho];
            for ri in 1..n_rho.saturating_sub(1) {
                let v = row[ri - 1] / 2 + row[ri] + row[ri + 1] / 2;
                if v > best.0 {
                    best = (v, ti, ri);
                }
            }
        }
        if (best.0 as usize) < min_votes / 2 {
            break;
        }
        let c = cs[best.1];
        let rho = (best.2 as f64 - 1.0 + 0.5) * res - r_max;
        let mut line = Line {
            p: [o[0] + rho * c[0], o[1] + rho * c[1]],
            d: [-c[1], c[0]],
            votes: 0,
            extent: 0.0,
        };
        // Two rounds of total-least-squares refinement on the points within the band.
        for _ in 0..2 {
            if let Some(l) = refine(points, &line, 1.5 * band) {
                line = l;
            }
        }
        let (votes, extent) = support(points, &line, 1.5 * band);
        line.votes = votes;
        line.extent = extent;
        if votes < min_votes {
            break;
        }
        out.push(line);
        points.retain(|q| {
            let keep = line.signed_distance(*q).abs() > 1.5 * band;
            if !keep {
                vote(acc, q, false);
            }
            keep
        });
    }
}

fn support(points: &[[f64; 2]], line: &Line, band: f64) -> (usize, f64) {
    let (mut n, mut lo, mut hi) = (0usize, f64::INFINITY, f64::NEG_INFINITY);
    for q in points {
        if line.signed_distance(*q).abs() <= band {
            n += 1;
            let t = (q[0] - line.p[0]) * line.d[0] + (q[1] - line.p[1]) * line.d[1];
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    (n, if n > 0 { hi - lo } else { 0.0 })
}

fn refine(points: &[[f64; 2]], line: &Line, band: f64) -> Option<Line> {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for q in points {
        if line.signed_distance(*q).abs() <= band {
            n += 1.0;
            sx += q[0];
            sy += q[1];
        }
    }
    if n < 2.0 {
        return None;
    }
    let (mx, my) = (sx / n, sy / n);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    for q in points {
        if line.signed_distance(*q).abs() <= band {
            let (dx, dy) = (q[0] - mx, q[1] - my);
            cxx += dx * dx;
            cxy += dx * dy;
            cyy += dy * dy;
        }
    }
    // Principal direction of the 2 × 2 scatter.
    let t = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let d = [t.cos(), t.sin()];
    (d[0].is_finite() && d[1].is_finite()).then_some(Line {
        p: [mx, my],
        d,
        votes: 0,
        extent: 0.0,
    })
}

/// The camera with the unit ray of every pixel precomputed (§4: the library's undistortion is too
/// slow for every contour point).
#[derive(Debug, Clone, Copy)]
pub struct Lens<'a> {
    /// The camera model.
    pub camera: &'a FisheyeCamera,
    /// Its rays, step 1.
    pub rays: &'a UndistortionTable,
}

/// A virtual pinhole camera at the fisheye's centre: world lines are straight in it.
///
/// [`View::global`] looks along the optical axis with the camera's focal lengths (the classic
/// undistorted image). [`View::local`] looks along the ray of one pixel (a ring candidate's centre)
/// with the focal length the fisheye has there, so that near that pixel one view pixel is about
/// one image pixel: far off the axis the global view stretches a one-pixel skeleton line over
/// many Hough bins (by 1/cos²θ radially), the local view does not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Rows: the view's x, y, z axes in the camera frame.
    rows: [[f64; 3]; 3],
    focal: [f64; 2],
    principal: [f64; 2],
}

/// Rays closer than this to the view's image plane (z) are not mapped (~78° off its axis).
const MIN_VIEW_Z: f64 = 0.2;

impl View {
    /// The undistorted image of the camera.
    pub fn global(camera: &FisheyeCamera) -> Self {
        let k = camera.intrinsics();
        View {
            rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            focal: [k.fx, k.fy],
            principal: [k.cx, k.cy],
        }
    }

    /// A view along the ray of `centre_px`, origin at that pixel, with the local focal length
    /// (the geometric mean of the fisheye's radial and tangential scales there).
    pub fn local(camera: &FisheyeCamera, centre_px: [f64; 2]) -> Option<Self> {
        let z = camera.unproject(centre_px)?.into_inner();
        // x: the camera's x axis made perpendicular to z (its y axis if z is almost along x).
        let seed = if z.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let x = (seed - z * seed.dot(&z)).normalize();
        let y = z.cross(&x);
        let eps = 1e-3;
        let c = camera.project(&z)?;
        let px = camera.project(&(z + x * eps))?;
        let py = camera.project(&(z + y * eps))?;
        let sx = (px[0] - c[0]).hypot(px[1] - c[1]) / eps;
        let sy = (py[0] - c[0]).hypot(py[1] - c[1]) / eps;
        let f = (sx * sy).sqrt();
        f.is_finite().then_some(View {
            rows: [[x.x, x.y, x.z], [y.x, y.y, y.z], [z.x, z.y, z.z]],
            focal: [f, f],
            principal: [0.0, 0.0],
        })
    }

    /// Image pixel → view coordinates; `None` outside the valid circle or too far off the view's
    /// axis.
    pub fn to_view(&self, camera: &FisheyeCamera, px: [f64; 2]) -> Option<[f64; 2]> {
        self.ray_to_view(&camera.unproject(px)?.into_inner())
    }

    /// Integer pixel (x, y) → view coordinates through the lens's ray table (no unprojection).
    pub fn pixel_to_view(&self, lens: &Lens<'_>, x: u32, y: u32) -> Option<[f64; 2]> {
        self.ray_to_view(&lens.rays.ray_at(x, y)?.into_inner())
    }

    /// Camera-frame unit ray → view coordinates.
    fn ray_to_view(&self, r: &Vector3<f64>) -> Option<[f64; 2]> {
        let dot = |row: &[f64; 3]| row[0] * r.x + row[1] * r.y + row[2] * r.z;
        let (x, y, z) = (dot(&self.rows[0]), dot(&self.rows[1]), dot(&self.rows[2]));
        if z < MIN_VIEW_Z {
            return None;
        }
        Some([
            self.principal[0] + self.focal[0] * x / z,
            self.principal[1] + self.focal[1] * y / z,
        ])
    }

    /// View coordinates → image pixel (inverse of [`Self::to_view`]).
    pub fn to_image(&self, camera: &FisheyeCamera, q: [f64; 2]) -> Option<[f64; 2]> {
        let x = (q[0] - self.principal[0]) / self.focal[0];
        let y = (q[1] - self.principal[1]) / self.focal[1];
        let [rx, ry, rz] = self.rows;
        let d = Vector3::new(
            rx[0] * x + ry[0] * y + rz[0],
            rx[1] * x + ry[1] * y + rz[1],
            rx[2] * x + ry[2] * y + rz[2],
        );
        camera.project(&d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_two_crossing_lines() {
        let mut pts = Vec::new();
        for i in -40..=40 {
            let t = i as f64;
            pts.push([10.0 + t * 0.8, 20.0 + t * 0.6]);
            pts.push([10.0 - t * 0.6, 20.0 + t * 0.8]);
        }
        pts.push([100.0, -50.0]);
        let mut acc = Vec::new();
        let mut out = Vec::new();
        hough_lines(&mut pts, &mut acc, 1.0, 20, 3, &mut out);
        assert_eq!(out.len(), 2, "{out:?}");
        let x = out[0].intersect(&out[1]).unwrap();
        assert!(
            (x[0] - 10.0).abs() < 0.2 && (x[1] - 20.0).abs() < 0.2,
            "{x:?}"
        );
        assert!((out[0].angle_to(&out[1]) - std::f64::consts::FRAC_PI_2).abs() < 0.01);
    }

    #[test]
    fn views_round_trip() {
        let cam = FisheyeCamera::mbzirc();
        for px in [
            [376.0, 240.0],
            [200.0, 100.0],
            [550.0, 400.0],
            [700.0, 60.0],
        ] {
            for view in [
                View::global(&cam),
                View::local(&cam, [650.0, 90.0]).unwrap(),
            ] {
                let Some(q) = view.to_view(&cam, px) else {
                    continue;
                };
                let b = view.to_image(&cam, q).unwrap();
                assert!((b[0] - px[0]).abs() < 1e-6 && (b[1] - px[1]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn local_view_keeps_the_pixel_scale_and_straight_lines() {
        let cam = FisheyeCamera::mbzirc();
        // Far off the axis: the global view stretches, the local one stays near 1 px per px.
        let c = [620.0, 140.0];
        let local = View::local(&cam, c).unwrap();
        assert!(local
            .to_view(&cam, c)
            .unwrap()
            .iter()
            .all(|v| v.abs() < 1e-6));
        let step = |v: &View| {
            let (a, b) = (
                v.to_view(&cam, c).unwrap(),
                v.to_view(&cam, [c[0] + 1.0, c[1]]).unwrap(),
            );
            (a[0] - b[0]).hypot(a[1] - b[1])
        };
        let (g, l) = (step(&View::global(&cam)), step(&local));
        assert!((0.7..1.4).contains(&l), "local scale {l}");
        assert!(g > 1.5 * l, "global {g} local {l}");
        // Points of a straight world line (a ray fan in one plane) are collinear in the view.
        let (p0, d) = (Vector3::new(1.2, -0.8, 1.0), Vector3::new(0.3, 1.0, 0.1));
        let pts: Vec<[f64; 2]> = (0..5)
            .filter_map(|k| cam.project(&(p0 + d * (0.1 * k as f64))))
            .filter_map(|px| local.to_view(&cam, px))
            .collect();
        assert_eq!(pts.len(), 5);
        let (a, b) = (pts[0], pts[4]);
        let n = [b[1] - a[1], a[0] - b[0]];
        let len = n[0].hypot(n[1]);
        for p in &pts {
            let dist = ((p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1]).abs() / len;
            assert!(dist < 1e-6, "{dist}");
        }
    }
}
