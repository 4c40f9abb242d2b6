//! Hexacopter control allocation (Eq. 15) and its right pseudo-inverse.
//!
//! Rotors sit at angles 30° + 60°·(j−1) from the body x axis (j = 1…6), at arm length `d`,
//! spinning alternately clockwise and counter-clockwise. This reproduces the sign pattern of
//! Eq. (15); rows 2 and 3 there carry the arm length `d`, row 4 the rotor drag-torque coefficient.

use nalgebra::{SMatrix, SVector, Vector3, Vector4};

/// Number of rotors.
pub const ROTORS: usize = 6;

/// Per-rotor thrusts, N.
pub type RotorThrusts = SVector<f64, ROTORS>;

/// Allocation between per-rotor thrusts and (collective thrust, body moments).
#[derive(Debug, Clone)]
pub struct HexaMixer {
    allocation: SMatrix<f64, 4, ROTORS>,
    pseudo_inverse: SMatrix<f64, ROTORS, 4>,
    max_rotor_thrust_n: f64,
}

impl HexaMixer {
    /// `arm_length_m`: d in Eq. (15); `torque_coefficient_m`: rotor drag torque per newton of
    /// thrust; `max_rotor_thrust_n`: saturation of one rotor.
    pub fn new(arm_length_m: f64, torque_coefficient_m: f64, max_rotor_thrust_n: f64) -> Self {
        let mut allocation = SMatrix::<f64, 4, ROTORS>::zeros();
        for j in 0..ROTORS {
            let (x, y) = rotor_position(j, arm_length_m);
            allocation[(0, j)] = 1.0;
            allocation[(1, j)] = y; // M1 = Σ y_j f_j
            allocation[(2, j)] = -x; // M2 = −Σ x_j f_j
            allocation[(3, j)] = spin_sign(j) * torque_coefficient_m;
        }
        // Right pseudo-inverse Aᵀ(AAᵀ)⁻¹ (Eq. 15 note); AAᵀ is diagonal and positive here.
        let aat = allocation * allocation.transpose();
        let inv = aat
            .try_inverse()
            .unwrap_or_else(SMatrix::<f64, 4, 4>::zeros);
        HexaMixer {
            allocation,
            pseudo_inverse: allocation.transpose() * inv,
            max_rotor_thrust_n,
        }
    }

    /// Collective thrust and body moments produced by `thrusts`: (f, M1, M2, M3).
    pub fn wrench(&self, thrusts: &RotorThrusts) -> Vector4<f64> {
        self.allocation * thrusts
    }

    /// Rotor thrusts for (f, M). Roll and pitch come first: on saturation the collective is
    /// shifted, then the roll–pitch moments are scaled down, so the thrust keeps its direction
    /// (as PX4's mixer does). Yaw comes last, with what headroom is left: with the rotors' weak
    /// drag torque a yaw moment needs large thrust differences, and taking them from the
    /// collective near full thrust would let the UAV sink.
    pub fn mix(&self, thrust_n: f64, moments_nm: &Vector3<f64>) -> RotorThrusts {
        let fmax = self.max_rotor_thrust_n;
        let pinv = &self.pseudo_inverse;
        let rp_part = pinv.column(1) * moments_nm.x + pinv.column(2) * moments_nm.y;
        let yaw_part = pinv.column(3) * moments_nm.z;
        let (lo, hi) = (rp_part.min(), rp_part.max());
        let span = hi - lo;
        let scale = if span > fmax { fmax / span } else { 1.0 };
        let rp_part = rp_part * scale;
        let (lo, hi) = (lo * scale, hi * scale);
        let per_rotor = thrust_n / ROTORS as f64;
        // Shift the collective so that every rotor fits in [0, fmax].
        let collective = per_rotor.max(-lo).min(fmax - hi);
        let base = rp_part.add_scalar(collective);
        // The largest share s ∈ [0, 1] of the yaw moment every rotor still has room for.
        let mut s: f64 = 1.0;
        for (b, y) in base.iter().zip(yaw_part.iter()) {
            if *y > 1e-12 {
                s = s.min(((fmax - b) / y).max(0.0));
            } else if *y < -1e-12 {
                s = s.min((b / -y).max(0.0));
            }
        }
        (base + yaw_part * s).map(|f| f.clamp(0.0, fmax))
    }

    /// Saturation of one rotor, N.
    pub fn max_rotor_thrust_n(&self) -> f64 {
        self.max_rotor_thrust_n
    }
}

/// Body-frame (x, y) of rotor `j` (0-based).
pub fn rotor_position(j: usize, arm_length_m: f64) -> (f64, f64) {
    let angle = (30.0 + 60.0 * j as f64).to_radians();
    (arm_length_m * angle.cos(), arm_length_m * angle.sin())
}

/// Sign of rotor `j`'s drag torque about +b3 (Eq. 15, last row: −1, 1, −1, 1, −1, 1).
pub fn spin_sign(j: usize) -> f64 {
    if j.is_multiple_of(2) {
        -1.0
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    #[test]
    fn sign_pattern_matches_eq_15() {
        let m = HexaMixer::new(1.0, 1.0, 100.0);
        let (s, c) = (0.5, 3f64.sqrt() / 2.0);
        let row1 = [s, 1.0, s, -s, -1.0, -s];
        let row2 = [-c, 0.0, c, c, 0.0, -c];
        let row3 = [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0];
        for j in 0..ROTORS {
            assert_relative_eq!(m.allocation[(1, j)], row1[j], epsilon = 1e-12);
            assert_relative_eq!(m.allocation[(2, j)], row2[j], epsilon = 1e-12);
            assert_relative_eq!(m.allocation[(3, j)], row3[j], epsilon = 1e-12);
        }
    }

    #[test]
    fn mix_inverts_the_allocation_when_not_saturated() {
        let m = HexaMixer::new(0.275, 0.016, 8.5);
        let moments = Vector3::new(0.3, -0.2, 0.05);
        let thrusts = m.mix(30.0, &moments);
        let w = m.wrench(&thrusts);
        assert_relative_eq!(w[0], 30.0, epsilon = 1e-9);
        assert_relative_eq!(w.fixed_rows::<3>(1).into_owned(), moments, epsilon = 1e-9);
    }

    #[test]
    fn saturation_keeps_rotors_in_range() {
        let m = HexaMixer::new(0.275, 0.016, 8.5);
        for (f, mx) in [(60.0, 5.0), (0.0, 1.0), (45.0, -40.0)] {
            let t = m.mix(f, &Vector3::new(mx, 0.0, 0.0));
            assert!(t.iter().all(|&x| (0.0..=8.5).contains(&x)), "{t:?}");
        }
        // Near full thrust a roll moment still acts with the right sign.
        let t = m.mix(50.0, &Vector3::new(1.0, 0.0, 0.0));
        assert!(m.wrench(&t)[1] > 0.5);
    }

    #[test]
    fn yaw_takes_only_the_headroom_roll_pitch_and_thrust_leave() {
        let m = HexaMixer::new(0.275, 0.016, 8.5);
        // Full thrust and a large yaw demand: the thrust stays, the yaw gets what fits (none).
        let t = m.mix(51.0, &Vector3::new(0.0, 0.0, 0.5));
        let w = m.wrench(&t);
        assert_relative_eq!(w[0], 51.0, epsilon = 1e-9);
        // Mid thrust, roll and yaw: roll exact, yaw reduced but of the right sign.
        let t = m.mix(30.0, &Vector3::new(1.0, 0.0, 0.5));
        let w = m.wrench(&t);
        assert_relative_eq!(w[0], 30.0, epsilon = 1e-9);
        assert_relative_eq!(w[1], 1.0, epsilon = 1e-9);
        assert!(w[3] > 0.0 && w[3] < 0.5, "{w:?}");
        assert!(t.iter().all(|&x| (0.0..=8.5).contains(&x)), "{t:?}");
    }
}
