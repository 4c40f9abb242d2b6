//! The car models of §6: the non-holonomic car-like model (Eq. 3) for the UKF and the linear
//! constant-acceleration model (Eq. 1–2) for the LKF baseline.
//!
//! Car-like state q = (x, y, φ, K, v, a): position (m, world ENU), heading φ (rad), curvature K
//! (1/m, positive turning left), speed v (m/s), longitudinal acceleration a (m/s²).
//! Linear state (x, ẋ, ẍ, y, ẏ, ÿ).

use alight_msgs::road::wrap_angle;
use alight_msgs::{CarState, Vec3};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Car-like state vector (x, y, φ, K, v, a).
pub type CarLikeState = SVector<f64, 6>;
/// Linear state vector (x, ẋ, ẍ, y, ẏ, ÿ).
pub type LinearState = SVector<f64, 6>;

/// Index of x in [`CarLikeState`].
pub const X: usize = 0;
/// Index of y.
pub const Y: usize = 1;
/// Index of the heading φ.
pub const PHI: usize = 2;
/// Index of the curvature K.
pub const K: usize = 3;
/// Index of the speed v.
pub const V: usize = 4;
/// Index of the acceleration a.
pub const A: usize = 5;

/// Process noise of the car models, as white-noise spectral densities of the driven derivatives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CarProcessNoise {
    /// Curvature rate K̇ (the steering), (1/m)²/s.
    pub curvature_rate_psd: f64,
    /// Jerk of the speed ȧ, (m/s³)²·s.
    pub jerk_psd: f64,
    /// Heading rate beyond K·v (slip, driver noise), rad²/s.
    pub heading_rate_psd: f64,
    /// Lateral position noise (the pad is not exactly on the model's path), m²/s.
    pub position_psd: f64,
    /// Jerk of the linear model, per axis, (m/s³)²·s.
    pub linear_jerk_psd: f64,
}

impl Default for CarProcessNoise {
    fn default() -> Self {
        CarProcessNoise {
            curvature_rate_psd: 2.0e-3,
            jerk_psd: 0.05,
            heading_rate_psd: 1.0e-4,
            position_psd: 1.0e-4,
            linear_jerk_psd: 1.0,
        }
    }
}

/// Eq. (3): one step of the car-like model. The position advances along the arc with the heading
/// at the step's midpoint (exact for constant K·v, second-order otherwise); φ += K·v·Δt,
/// v += a·Δt; K and a are random walks (their rates are the process noise).
pub fn car_like_step(q: &CarLikeState, dt: f64) -> CarLikeState {
    let (phi, k, v, a) = (q[PHI], q[K], q[V], q[A]);
    let v_mid = v + 0.5 * a * dt;
    let phi_mid = phi + 0.5 * k * v_mid * dt;
    let mut out = *q;
    out[X] += v_mid * dt * phi_mid.cos();
    out[Y] += v_mid * dt * phi_mid.sin();
    out[PHI] = wrap_angle(phi + k * v_mid * dt);
    out[V] = v + a * dt;
    out
}

/// Discrete process noise of the car-like model over `dt` (diagonal, from the spectral densities;
/// K and a integrate their white rates, φ and v pick up their second-order terms).
pub fn car_like_process_noise(
    noise: &CarProcessNoise,
    q: &CarLikeState,
    dt: f64,
) -> SMatrix<f64, 6, 6> {
    let v = q[V].abs().max(0.5);
    let (dt2, dt3) = (dt * dt, dt * dt * dt);
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m[(X, X)] = noise.position_psd * dt;
    m[(Y, Y)] = noise.position_psd * dt;
    m[(K, K)] = noise.curvature_rate_psd * dt;
    m[(PHI, PHI)] = noise.heading_rate_psd * dt + noise.curvature_rate_psd * v * v * dt3 / 3.0;
    m[(PHI, K)] = noise.curvature_rate_psd * v * dt2 / 2.0;
    m[(K, PHI)] = m[(PHI, K)];
    m[(A, A)] = noise.jerk_psd * dt;
    m[(V, V)] = noise.jerk_psd * dt3 / 3.0;
    m[(V, A)] = noise.jerk_psd * dt2 / 2.0;
    m[(A, V)] = m[(V, A)];
    m
}

/// Eq. (2): the constant-acceleration transition matrix of the linear model over `dt`.
pub fn linear_transition(dt: f64) -> SMatrix<f64, 6, 6> {
    let mut f = SMatrix::<f64, 6, 6>::identity();
    for o in [0, 3] {
        f[(o, o + 1)] = dt;
        f[(o, o + 2)] = 0.5 * dt * dt;
        f[(o + 1, o + 2)] = dt;
    }
    f
}

/// Discrete white-jerk process noise of the linear model over `dt`.
pub fn linear_process_noise(noise: &CarProcessNoise, dt: f64) -> SMatrix<f64, 6, 6> {
    let q = noise.linear_jerk_psd;
    let (d2, d3, d4, d5) = (dt * dt, dt.powi(3), dt.powi(4), dt.powi(5));
    let block = SMatrix::<f64, 3, 3>::new(
        d5 / 20.0,
        d4 / 8.0,
        d3 / 6.0,
        d4 / 8.0,
        d3 / 3.0,
        d2 / 2.0,
        d3 / 6.0,
        d2 / 2.0,
        dt,
    ) * q;
    let mut m = SMatrix::<f64, 6, 6>::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&block);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&block);
    for i in [0, 3] {
        m[(i, i)] += noise.position_psd * dt;
    }
    m
}

/// Measurement matrix of the linear model: (x, y).
pub fn linear_measurement() -> SMatrix<f64, 2, 6> {
    let mut h = SMatrix::<f64, 2, 6>::zeros();
    h[(0, 0)] = 1.0;
    h[(1, 3)] = 1.0;
    h
}

/// The car-like state as a [`CarState`] with the pad at height `pad_height_m`.
pub fn car_like_to_state(q: &CarLikeState, pad_height_m: f64) -> CarState {
    CarState {
        p_w: Vec3::new(q[X], q[Y], pad_height_m),
        heading: q[PHI],
        curvature: q[K],
        speed: q[V],
        accel: q[A],
    }
}

/// The linear state as a [`CarState`]: heading from the velocity, curvature (ẋÿ − ẏẍ)/v³, speed
/// |v|, tangential acceleration (v·a)/|v|.
pub fn linear_to_state(x: &LinearState, pad_height_m: f64) -> CarState {
    let (vx, ax, vy, ay) = (x[1], x[2], x[4], x[5]);
    let speed = vx.hypot(vy);
    let (curvature, accel) = if speed > 0.2 {
        (
            (vx * ay - vy * ax) / speed.powi(3),
            (vx * ax + vy * ay) / speed,
        )
    } else {
        (0.0, 0.0)
    };
    CarState {
        p_w: Vec3::new(x[0], x[3], pad_height_m),
        heading: vy.atan2(vx),
        curvature,
        speed,
        accel,
    }
}

/// A car-like state from a [`CarState`].
pub fn car_like_from_state(c: &CarState) -> CarLikeState {
    CarLikeState::new(c.p_w.x, c.p_w.y, c.heading, c.curvature, c.speed, c.accel)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn car_like_model_drives_a_circle() {
        // K = 1/16, v = 15 km/h: after one full turn the car is back where it started.
        let v = 15.0 / 3.6;
        let mut q = CarLikeState::new(0.0, -16.0, 0.0, 1.0 / 16.0, v, 0.0);
        let period = std::f64::consts::TAU * 16.0 / v;
        let n = 2413;
        for _ in 0..n {
            q = car_like_step(&q, period / n as f64);
        }
        assert!(q[X].abs() < 1e-3 && (q[Y] + 16.0).abs() < 1e-3, "{q:?}");
        assert!(wrap_angle(q[PHI]).abs() < 1e-9);
    }

    #[test]
    fn linear_model_is_exact_for_constant_acceleration() {
        let x0 = LinearState::new(1.0, 2.0, 0.5, -1.0, 0.0, -0.3);
        let x = linear_transition(2.0) * x0;
        assert_relative_eq!(x[0], 1.0 + 4.0 + 0.5 * 0.5 * 4.0, epsilon = 1e-12);
        assert_relative_eq!(x[4], -0.6, epsilon = 1e-12);
        let s = linear_to_state(&LinearState::new(0.0, 0.0, -1.0, 0.0, 4.0, 0.0), 1.5);
        // Moving north at 4 m/s, accelerating west at 1 m/s²: turning left with K = 1/16.
        assert_relative_eq!(s.curvature, 1.0 / 16.0, epsilon = 1e-12);
        assert_relative_eq!(s.heading, std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
    }

    #[test]
    fn process_noise_is_symmetric_positive_semidefinite() {
        let q = CarLikeState::new(0.0, 0.0, 0.3, 0.05, 4.0, 0.0);
        for m in [
            car_like_process_noise(&CarProcessNoise::default(), &q, 0.033),
            linear_process_noise(&CarProcessNoise::default(), 0.033),
        ] {
            assert_relative_eq!(m, m.transpose(), epsilon = 1e-18);
            assert!(m.symmetric_eigenvalues().iter().all(|&e| e >= -1e-18));
        }
    }
}
