//! Direct least-squares ellipse fit (Fitzgibbon, Pilu & Fisher 1999), in the numerically stable
//! block form of Halíř & Flusser (1998), written from the papers' equations.
//!
//! The conic `a x² + b xy + c y² + d x + e y + f = 0` minimising Σ (algebraic distance)² subject to
//! `4ac − b² = 1` is the eigenvector of the reduced 3 × 3 problem with `4ac − b² > 0`. Points are
//! centred and scaled first (conditioning); the fit is returned in pixel coordinates.

use nalgebra::{Matrix3, Vector3};

/// An ellipse in the image, pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Centre (u, v), pixels.
    pub centre: [f64; 2],
    /// Semi-axes (major, minor), pixels; `semi_axes[0] >= semi_axes[1]`.
    pub semi_axes: [f64; 2],
    /// Angle of the major axis from the u axis towards the v axis, radians, in (−π/2, π/2].
    pub angle: f64,
}

impl Ellipse {
    /// Minor-axis length (full, 2 × semi-minor), pixels: what the regime is chosen by.
    pub fn minor_axis_px(&self) -> f64 {
        2.0 * self.semi_axes[1]
    }

    /// Major-axis length (full), pixels.
    pub fn major_axis_px(&self) -> f64 {
        2.0 * self.semi_axes[0]
    }

    /// Normalised radius of `p`: 1 on the ellipse, < 1 inside.
    pub fn normalized_radius(&self, p: [f64; 2]) -> f64 {
        self.normaliser().normalized_radius(p)
    }

    /// The ellipse's frame precomputed, for many points.
    pub fn normaliser(&self) -> Normaliser {
        let (s, c) = self.angle.sin_cos();
        Normaliser {
            centre: self.centre,
            cos: c,
            sin: s,
            inv_a: 1.0 / self.semi_axes[0],
            inv_b: 1.0 / self.semi_axes[1],
            minor: self.semi_axes[1],
        }
    }

    /// Distance (pixels) from `p` to the ellipse along the ray from the centre through `p`:
    /// positive outside, negative inside (close to the geometric distance for the moderate
    /// eccentricities of a ring seen in the image).
    pub fn radial_distance(&self, p: [f64; 2]) -> f64 {
        self.normaliser().radial_distance(p)
    }

    /// Parameter angle (radians, in (−π, π]) of the point `p` seen from the centre, in the
    /// ellipse's own normalised frame.
    pub fn parameter_of(&self, p: [f64; 2]) -> f64 {
        let (s, c) = self.angle.sin_cos();
        let dx = p[0] - self.centre[0];
        let dy = p[1] - self.centre[1];
        let x = (c * dx + s * dy) / self.semi_axes[0];
        let y = (-s * dx + c * dy) / self.semi_axes[1];
        y.atan2(x)
    }

    /// The point at parameter `t` (radians) on the ellipse.
    pub fn point_at(&self, t: f64) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        let (x, y) = (self.semi_axes[0] * t.cos(), self.semi_axes[1] * t.sin());
        [
            self.centre[0] + c * x - s * y,
            self.centre[1] + s * x + c * y,
        ]
    }

    /// The same ellipse with both semi-axes multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Ellipse {
        Ellipse {
            semi_axes: [self.semi_axes[0] * k, self.semi_axes[1] * k],
            ..*self
        }
    }

    /// Whether the bounding box reaches beyond a `width` × `height` image (pixel centres
    /// 0 … width − 1): the ellipse is clipped by the image border.
    pub fn leaves_image(&self, width: usize, height: usize) -> bool {
        let b = self.bounding_box();
        b[0] < 0.0 || b[1] < 0.0 || b[2] > width as f64 - 1.0 || b[3] > height as f64 - 1.0
    }

    /// Axis-aligned bounding box `[u_min, v_min, u_max, v_max]`.
    pub fn bounding_box(&self) -> [f64; 4] {
        let (s, c) = self.angle.sin_cos();
        let (a, b) = (self.semi_axes[0], self.semi_axes[1]);
        let hu = (a * a * c * c + b * b * s * s).sqrt();
        let hv = (a * a * s * s + b * b * c * c).sqrt();
        [
            self.centre[0] - hu,
            self.centre[1] - hv,
            self.centre[0] + hu,
            self.centre[1] + hv,
        ]
    }
}

/// An ellipse's frame (centre, rotation, inverse semi-axes) for evaluating many points without
/// trigonometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normaliser {
    centre: [f64; 2],
    cos: f64,
    sin: f64,
    inv_a: f64,
    inv_b: f64,
    minor: f64,
}

impl Normaliser {
    /// Squared normalised radius and squared distance from the centre of `p`.
    #[inline]
    fn squares(&self, p: [f64; 2]) -> (f64, f64) {
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let x = (self.cos * dx + self.sin * dy) * self.inv_a;
        let y = (-self.sin * dx + self.cos * dy) * self.inv_b;
        (x * x + y * y, dx * dx + dy * dy)
    }

    /// [`Ellipse::normalized_radius`].
    #[inline]
    pub fn normalized_radius(&self, p: [f64; 2]) -> f64 {
        self.squares(p).0.sqrt()
    }

    /// [`Ellipse::radial_distance`].
    #[inline]
    pub fn radial_distance(&self, p: [f64; 2]) -> f64 {
        let (r2, d2) = self.squares(p);
        if r2 > 1e-24 {
            d2.sqrt() * (1.0 - 1.0 / r2.sqrt())
        } else {
            -self.minor
        }
    }
}

/// A fitted ellipse with its fit quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipseFit {
    /// The ellipse.
    pub ellipse: Ellipse,
    /// RMS of the first-order geometric (Sampson) distance of the points, pixels.
    pub rms_px: f64,
}

/// Fit an ellipse to `points` (at least 6, not all collinear). `None` if the points do not
/// determine an ellipse (degenerate, hyperbola/parabola, non-finite).
pub fn fit_ellipse<I>(points: I) -> Option<EllipseFit>
where
    I: Iterator<Item = [f64; 2]> + Clone,
{
    // Conditioning: centre on the mean, scale to unit RMS radius.
    let (mut n, mut mx, mut my) = (0usize, 0.0, 0.0);
    for p in points.clone() {
        n += 1;
        mx += p[0];
        my += p[1];
    }
    if n < 6 {
        return None;
    }
    mx /= n as f64;
    my /= n as f64;
    let mut r2 = 0.0;
    for p in points.clone() {
        r2 += (p[0] - mx).powi(2) + (p[1] - my).powi(2);
    }
    let scale = (r2 / n as f64).sqrt();
    if !(scale.is_finite() && scale > 1e-9) {
        return None;
    }
    // Scatter blocks: D1 = [x², xy, y²], D2 = [x, y, 1]; S1 = D1ᵀD1, S2 = D1ᵀD2, S3 = D2ᵀD2.
    let mut s1 = Matrix3::<f64>::zeros();
    let mut s2 = Matrix3::<f64>::zeros();
    let mut s3 = Matrix3::<f64>::zeros();
    for p in points.clone() {
        let x = (p[0] - mx) / scale;
        let y = (p[1] - my) / scale;
        let d1 = Vector3::new(x * x, x * y, y * y);
        let d2 = Vector3::new(x, y, 1.0);
        s1 += d1 * d1.transpose();
        s2 += d1 * d2.transpose();
        s3 += d2 * d2.transpose();
    }
    // T = −S3⁻¹ S2ᵀ; M = S1 + S2 T (reduced scatter); premultiply by C1⁻¹ for the constraint
    // matrix C1 = [[0, 0, 2], [0, −1, 0], [2, 0, 0]].
    let s3_inv = s3.try_inverse()?;
    let t = -s3_inv * s2.transpose();
    let m = s1 + s2 * t;
    let m = Matrix3::new(
        m[(2, 0)] / 2.0,
        m[(2, 1)] / 2.0,
        m[(2, 2)] / 2.0,
        -m[(1, 0)],
        -m[(1, 1)],
        -m[(1, 2)],
        m[(0, 0)] / 2.0,
        m[(0, 1)] / 2.0,
        m[(0, 2)] / 2.0,
    );
    // The eigenvector with 4ac − b² > 0 (exactly one, for an ellipse-like point set).
    let eig = m.complex_eigenvalues();
    let mut best: Option<Vector3<f64>> = None;
    let mut best_cond = 0.0;
    for lambda in eig.iter() {
        if lambda.im.abs() > 1e-9 * (1.0 + lambda.re.abs()) || !lambda.re.is_finite() {
            continue;
        }
        if let Some(v) = null_vector(&(m - Matrix3::identity() * lambda.re)) {
            let cond = 4.0 * v[0] * v[2] - v[1] * v[1];
            if cond > best_cond {
                best_cond = cond;
                best = Some(v);
            }
        }
    }
    let a1 = best?;
    let a2 = t * a1;
    // Conic in the conditioned frame → pixel frame (x = (u − mx)/s, y = (v − my)/s).
    let (a, b, c) = (a1[0], a1[1], a1[2]);
    let (d, e, f) = (a2[0], a2[1], a2[2]);
    let conic_n = [a, b, c, d, e, f];
    let ellipse_n = conic_to_ellipse(&conic_n)?;
    let ellipse = Ellipse {
        centre: [
            ellipse_n.centre[0] * scale + mx,
            ellipse_n.centre[1] * scale + my,
        ],
        semi_axes: [
            ellipse_n.semi_axes[0] * scale,
            ellipse_n.semi_axes[1] * scale,
        ],
        angle: ellipse_n.angle,
    };
    // Sampson distance |Q| / |∇Q| in the conditioned frame, times the scale.
    let mut ss = 0.0;
    for p in points {
        let x = (p[0] - mx) / scale;
        let y = (p[1] - my) / scale;
        let q = a * x * x + b * x * y + c * y * y + d * x + e * y + f;
        let gx = 2.0 * a * x + b * y + d;
        let gy = b * x + 2.0 * c * y + e;
        let g2 = gx * gx + gy * gy;
        if g2 > 1e-300 {
            ss += q * q / g2;
        }
    }
    let rms_px = (ss / n as f64).sqrt() * scale;
    (rms_px.is_finite()).then_some(EllipseFit { ellipse, rms_px })
}

/// A unit vector spanning the null space of a (near-)singular 3 × 3 matrix: the largest cross
/// product of two of its rows.
fn null_vector(a: &Matrix3<f64>) -> Option<Vector3<f64>> {
    let r0 = a.row(0).transpose();
    let r1 = a.row(1).transpose();
    let r2 = a.row(2).transpose();
    let cands = [r0.cross(&r1), r0.cross(&r2), r1.cross(&r2)];
    let best = cands
        .iter()
        .max_by(|x, y| x.norm_squared().total_cmp(&y.norm_squared()))?;
    let n = best.norm();
    (n > 1e-300 && n.is_finite()).then(|| best / n)
}

/// Geometric parameters of the conic `[a, b, c, d, e, f]`; `None` unless it is a real ellipse.
pub fn conic_to_ellipse(k: &[f64; 6]) -> Option<Ellipse> {
    let [a, b, c, d, e, f] = *k;
    let det = 4.0 * a * c - b * b;
    if !(det.is_finite() && det > 0.0) {
        return None;
    }
    // Centre: ∇Q = 0.
    let x0 = (b * e - 2.0 * c * d) / det;
    let y0 = (b * d - 2.0 * a * e) / det;
    let f0 = f + 0.5 * (d * x0 + e * y0);
    // Eigen-decomposition of [[a, b/2], [b/2, c]].
    let tr = a + c;
    let disc = ((a - c) * (a - c) + b * b).sqrt();
    let l1 = 0.5 * (tr - disc); // smaller |λ| when a, c > 0 → major axis
    let l2 = 0.5 * (tr + disc);
    // Normalise the sign so that the quadratic form is positive definite.
    let (l1, l2, f0) = if tr < 0.0 {
        (-l2, -l1, -f0)
    } else {
        (l1, l2, f0)
    };
    if !(l1 > 0.0 && l2 > 0.0 && f0 < 0.0) {
        return None;
    }
    let major = (-f0 / l1).sqrt();
    let minor = (-f0 / l2).sqrt();
    // Direction of the eigenvector of the smaller eigenvalue (major axis).
    let a_s = if tr < 0.0 { -a } else { a };
    let b_s = if tr < 0.0 { -b } else { b };
    let c_s = if tr < 0.0 { -c } else { c };
    let angle = if b_s.abs() < 1e-15 * (a_s.abs() + c_s.abs()) {
        if a_s <= c_s {
            0.0
        } else {
            std::f64::consts::FRAC_PI_2
        }
    } else {
        // (A − λ1) vx + (B/2) vy = 0 → v = (B/2, λ1 − A).
        (l1 - a_s).atan2(0.5 * b_s)
    };
    let angle = wrap_half_pi(angle);
    let out = Ellipse {
        centre: [x0, y0],
        semi_axes: [major, minor],
        angle,
    };
    (out.centre
        .iter()
        .chain(out.semi_axes.iter())
        .all(|v| v.is_finite()))
    .then_some(out)
}

/// Wrap an axis angle to (−π/2, π/2].
fn wrap_half_pi(mut a: f64) -> f64 {
    use std::f64::consts::PI;
    while a > PI / 2.0 {
        a -= PI;
    }
    while a <= -PI / 2.0 {
        a += PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(e: &Ellipse, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| e.point_at(i as f64 / n as f64 * std::f64::consts::TAU))
            .collect()
    }

    #[test]
    fn recovers_exact_ellipses() {
        for &(cx, cy, a, b, th) in &[
            (100.0, 50.0, 40.0, 20.0, 0.3),
            (-5.0, 7.0, 10.0, 9.0, -1.2),
            (376.0, 240.0, 200.0, 60.0, 1.5),
            (10.0, 10.0, 5.0, 5.0, 0.0),
        ] {
            let e = Ellipse {
                centre: [cx, cy],
                semi_axes: [a, b],
                angle: th,
            };
            let fit = fit_ellipse(sample(&e, 50).into_iter()).unwrap();
            let f = fit.ellipse;
            assert!((f.centre[0] - cx).abs() < 1e-6 && (f.centre[1] - cy).abs() < 1e-6);
            assert!((f.semi_axes[0] - a).abs() < 1e-6 && (f.semi_axes[1] - b).abs() < 1e-6);
            if a > b + 1e-6 {
                let d = wrap_half_pi(f.angle - th);
                assert!(d.abs() < 1e-6, "{f:?}");
            }
            assert!(fit.rms_px < 1e-6);
        }
    }

    #[test]
    fn degenerate_input_is_none() {
        assert!(fit_ellipse([[0.0, 0.0]; 3].into_iter()).is_none());
        let line: Vec<[f64; 2]> = (0..20).map(|i| [i as f64, 2.0 * i as f64]).collect();
        assert!(fit_ellipse(line.into_iter()).is_none());
        assert!(fit_ellipse([[1.0, 1.0]; 10].into_iter()).is_none());
        let nan = vec![[f64::NAN, 0.0]; 10];
        assert!(fit_ellipse(nan.into_iter()).is_none());
    }

    #[test]
    fn square_has_large_residual() {
        let mut pts = Vec::new();
        for i in 0..40 {
            let t = i as f64 / 40.0 * 20.0 - 10.0;
            pts.extend([[t, -10.0], [t, 10.0], [-10.0, t], [10.0, t]]);
        }
        let fit = fit_ellipse(pts.into_iter()).unwrap();
        assert!(fit.rms_px > 0.3, "{fit:?}");
    }
}
