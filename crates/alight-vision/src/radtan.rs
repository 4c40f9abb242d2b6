//! The pinhole camera's radial-tangential distortion (OpenCV's `calib3d` model; ROS `plumb_bob`
//! with k1, k2, p1, p2, k3 and `rational_polynomial` with k1..k6 as well), written from its
//! equations.
//!
//! For a point on the normalised image plane (x', y') = (x / z, y / z), r² = x'² + y'²:
//! radial = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶),
//! x'' = x' radial + 2 p1 x' y' + p2 (r² + 2 x'²),
//! y'' = y' radial + p1 (r² + 2 y'²) + 2 p2 x' y',
//! and the pixel is (fx x'' + cx, fy y'' + cy).
//!
//! The map has no closed-form inverse; [`RadialTangential::undistort`] solves it by Newton's method
//! on the 2 × 2 Jacobian, to [`UNDISTORT_TOLERANCE`] on the normalised plane.

/// Tolerance of [`RadialTangential::undistort`]: the distorted point of the answer lies within this
/// distance of the given one on the normalised image plane (1e-12 · f pixels: 1e-9 px at f = 1000).
pub const UNDISTORT_TOLERANCE: f64 = 1e-12;

/// Iteration cap of [`RadialTangential::undistort`]; it converges in 3–6 steps inside the valid
/// region.
const MAX_NEWTON_STEPS: usize = 60;

/// Coefficients of the radial-tangential model in OpenCV's naming: radial k1..k6 (k4..k6 in the
/// denominator of the rational model; 0 for `plumb_bob`) and tangential p1, p2.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RadialTangential {
    /// k1..k6.
    pub k: [f64; 6],
    /// p1, p2.
    pub p: [f64; 2],
}

impl RadialTangential {
    /// No distortion: the ideal pinhole.
    pub const NONE: RadialTangential = RadialTangential {
        k: [0.0; 6],
        p: [0.0; 2],
    };

    /// From OpenCV's coefficient vector (k1, k2, p1, p2[, k3[, k4, k5, k6]]): 4, 5 or 8 numbers.
    /// `None` for another length (12 and 14 are OpenCV's thin-prism and tilted models, not
    /// supported).
    pub fn from_opencv(d: &[f64]) -> Option<Self> {
        let at = |i: usize| d.get(i).copied().unwrap_or(0.0);
        matches!(d.len(), 4 | 5 | 8).then(|| RadialTangential {
            k: [at(0), at(1), at(4), at(5), at(6), at(7)],
            p: [at(2), at(3)],
        })
    }

    /// OpenCV's coefficient vector: 5 numbers (`plumb_bob`) when k4..k6 are 0, else 8.
    pub fn to_opencv(&self) -> Vec<f64> {
        let [k1, k2, k3, k4, k5, k6] = self.k;
        let [p1, p2] = self.p;
        if [k4, k5, k6] == [0.0; 3] {
            vec![k1, k2, p1, p2, k3]
        } else {
            vec![k1, k2, p1, p2, k3, k4, k5, k6]
        }
    }

    /// Whether k4..k6 are all 0 (the `plumb_bob` subset).
    pub fn is_plumb_bob(&self) -> bool {
        self.k[3..] == [0.0; 3]
    }

    /// The denominator 1 + k4 r² + k5 r⁴ + k6 r⁶ at r².
    fn denominator(&self, r2: f64) -> f64 {
        let k = &self.k;
        1.0 + r2 * (k[3] + r2 * (k[4] + r2 * k[5]))
    }

    /// The radial factor at r² and its derivative with respect to r².
    fn radial_and_derivative(&self, r2: f64) -> (f64, f64) {
        let k = &self.k;
        let num = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[2]));
        let dnum = k[0] + r2 * (2.0 * k[1] + r2 * 3.0 * k[2]);
        let den = self.denominator(r2);
        let dden = k[3] + r2 * (2.0 * k[4] + r2 * 3.0 * k[5]);
        (num / den, (dnum * den - num * dden) / (den * den))
    }

    /// The distorted radius r_d(r) = r · radial(r²) of a purely radial displacement.
    pub fn radius(&self, r: f64) -> f64 {
        r * self.radial_and_derivative(r * r).0
    }

    /// Its derivative dr_d/dr = radial + 2 r² radial'(r²).
    pub fn dradius(&self, r: f64) -> f64 {
        let r2 = r * r;
        let (radial, d) = self.radial_and_derivative(r2);
        radial + 2.0 * r2 * d
    }

    /// The distorted normalised point of (x', y').
    pub fn distort(&self, x: f64, y: f64) -> [f64; 2] {
        self.distort_with_jacobian(x, y).0
    }

    /// The distorted point and the Jacobian ∂(x'', y'')/∂(x', y') as [[a, b], [c, d]].
    pub fn distort_with_jacobian(&self, x: f64, y: f64) -> ([f64; 2], [[f64; 2]; 2]) {
        let [p1, p2] = self.p;
        let r2 = x * x + y * y;
        let (radial, dr) = self.radial_and_derivative(r2);
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        // ∂radial/∂x = radial'(r²) · 2x, likewise for y.
        let a = radial + x * dr * 2.0 * x + 2.0 * p1 * y + 6.0 * p2 * x;
        let b = x * dr * 2.0 * y + 2.0 * p1 * x + 2.0 * p2 * y;
        let c = y * dr * 2.0 * x + 2.0 * p1 * x + 2.0 * p2 * y;
        let d = radial + y * dr * 2.0 * y + 6.0 * p1 * y + 2.0 * p2 * x;
        ([xd, yd], [[a, b], [c, d]])
    }

    /// The undistorted normalised point whose distortion is `target`, searched within radius
    /// `r_max` of the axis: Newton's method, each step halved until the residual falls. `None`
    /// when it does not reach [`UNDISTORT_TOLERANCE`] or leaves the region.
    pub fn undistort(&self, target: [f64; 2], r_max: f64) -> Option<[f64; 2]> {
        if !(target[0].is_finite() && target[1].is_finite()) {
            return None;
        }
        let residual_of = |p: [f64; 2]| {
            let d = self.distort(p[0], p[1]);
            (d[0] - target[0]).hypot(d[1] - target[1])
        };
        let mut p = target;
        let mut residual = residual_of(p);
        for _ in 0..MAX_NEWTON_STEPS {
            if residual <= UNDISTORT_TOLERANCE {
                break;
            }
            let (d, [[a, b], [c, e]]) = self.distort_with_jacobian(p[0], p[1]);
            let det = a * e - b * c;
            if !(det.is_finite() && det > 0.0) {
                return None;
            }
            let (fx, fy) = (d[0] - target[0], d[1] - target[1]);
            let step = [(e * fx - b * fy) / det, (a * fy - c * fx) / det];
            let mut scale = 1.0;
            loop {
                let q = [p[0] - scale * step[0], p[1] - scale * step[1]];
                let rq = residual_of(q);
                if rq < residual {
                    p = q;
                    residual = rq;
                    break;
                }
                scale *= 0.5;
                if scale < 1e-6 {
                    return None;
                }
            }
            if p[0].hypot(p[1]) > 2.0 * r_max + 1.0 {
                return None;
            }
        }
        (residual <= UNDISTORT_TOLERANCE && p[0].hypot(p[1]) <= r_max * (1.0 + 1e-12)).then_some(p)
    }

    /// The largest angle from the optical axis θ ≤ `theta_cap` (< 90°) up to which the model is
    /// invertible, sampled on 2048 angles: the denominator stays positive, r_d(r) increases with
    /// r = tan θ, and the Jacobian's determinant stays positive on 32 directions. Returns
    /// `theta_cap` when every sample passes, else the last one that did.
    pub fn invertible_up_to_angle(&self, theta_cap: f64) -> f64 {
        const ANGLES: usize = 2048;
        const DIRECTIONS: usize = 32;
        let mut last_good = 0.0;
        for i in 1..=ANGLES {
            let theta = theta_cap * i as f64 / ANGLES as f64;
            let r = theta.tan();
            let ok = self.denominator(r * r) > 0.0
                && self.dradius(r) > 0.0
                && (0..DIRECTIONS).all(|j| {
                    let phi = std::f64::consts::TAU * j as f64 / DIRECTIONS as f64;
                    let (_, [[a, b], [c, d]]) =
                        self.distort_with_jacobian(r * phi.cos(), r * phi.sin());
                    a * d - b * c > 0.0
                });
            if !ok {
                return last_good;
            }
            last_good = theta;
        }
        theta_cap
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_jacobian_matches_finite_differences() {
        let m = RadialTangential {
            k: [-0.28, 0.07, -0.004, 0.01, -0.002, 0.0005],
            p: [0.0012, -0.0007],
        };
        let h = 1e-6;
        for &(x, y) in &[(0.1, -0.2), (0.5, 0.3), (-0.7, 0.05)] {
            let (_, j) = m.distort_with_jacobian(x, y);
            let dx = m.distort(x + h, y);
            let mx = m.distort(x - h, y);
            let dy = m.distort(x, y + h);
            let my = m.distort(x, y - h);
            let num = [
                [(dx[0] - mx[0]) / (2.0 * h), (dy[0] - my[0]) / (2.0 * h)],
                [(dx[1] - mx[1]) / (2.0 * h), (dy[1] - my[1]) / (2.0 * h)],
            ];
            for r in 0..2 {
                for c in 0..2 {
                    assert!((j[r][c] - num[r][c]).abs() < 1e-7, "{j:?} vs {num:?}");
                }
            }
            let dr = (m.radius(0.4 + h) - m.radius(0.4 - h)) / (2.0 * h);
            assert!((m.dradius(0.4) - dr).abs() < 1e-7);
        }
    }

    #[test]
    fn opencv_vectors_round_trip_and_other_lengths_are_refused() {
        let five = [-0.3, 0.1, 0.001, -0.002, 0.02];
        let m = RadialTangential::from_opencv(&five).unwrap();
        assert!(m.is_plumb_bob());
        assert_eq!(m.to_opencv(), five.to_vec());
        let eight = [-0.3, 0.1, 0.001, -0.002, 0.02, 0.1, 0.01, 0.001];
        assert_eq!(
            RadialTangential::from_opencv(&eight).unwrap().to_opencv(),
            eight.to_vec()
        );
        for n in [0, 1, 3, 6, 12, 14] {
            assert!(
                RadialTangential::from_opencv(&vec![0.0; n]).is_none(),
                "{n}"
            );
        }
    }

    #[test]
    fn a_barrel_lens_turns_back_where_r_d_stops_increasing() {
        // r_d = r (1 − 0.3 r²) peaks at r = 1/√0.9 ≈ 1.054.
        let m = RadialTangential {
            k: [-0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
            p: [0.0; 2],
        };
        let cap = 80f64.to_radians();
        let theta = m.invertible_up_to_angle(cap);
        let peak = 0.9f64.recip().sqrt().atan();
        assert!(
            theta <= peak && peak - theta < cap / 2048.0,
            "{theta} vs {peak}"
        );
        assert_eq!(RadialTangential::NONE.invertible_up_to_angle(cap), cap);
    }
}
