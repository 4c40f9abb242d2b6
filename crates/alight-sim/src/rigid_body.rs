//! Rigid body on SO(3) (Eq. 14), integrated with classical RK4.
//!
//! ẋ = v, m v̇ = f R e3 − m g e3 + F_drag, Ṙ = R Ω̂, J Ω̇ + Ω × J Ω = M.
//! The attitude is carried as a unit quaternion (q̇ = ½ q ⊗ Ω), renormalised after each step.
//! Rotor thrusts and moments are held constant over a step (they come from the 1 kHz motor model);
//! drag depends on the air-relative velocity with the wind held over the step.

use crate::vehicle::VehicleConfig;
use alight_msgs::{UavState, Vec3, GRAVITY_MPS2};
use nalgebra::{Quaternion, UnitQuaternion};

/// Inputs held over one integration step.
#[derive(Debug, Clone, Copy)]
pub struct BodyInputs {
    /// Collective thrust along +b3, N.
    pub thrust_n: f64,
    /// Body moments from the rotors, N·m.
    pub moments_nm: Vec3,
    /// Wind velocity, world frame, m/s.
    pub wind_w: Vec3,
}

/// The rigid body's parameters, taken from [`VehicleConfig`] once.
#[derive(Debug, Clone)]
pub struct RigidBody {
    mass_kg: f64,
    inertia: Vec3,
    inv_inertia: Vec3,
    half_rho_cda: f64,
    rotor_drag: f64,
    angular_damping: f64,
}

#[derive(Clone, Copy)]
struct Derivative {
    p: Vec3,
    v: Vec3,
    q: Quaternion<f64>,
    omega: Vec3,
}

impl RigidBody {
    /// From the vehicle parameters.
    pub fn new(config: &VehicleConfig) -> Self {
        let inertia = Vec3::from(config.inertia_kgm2);
        RigidBody {
            mass_kg: config.mass_kg,
            inertia,
            inv_inertia: inertia.map(|j| 1.0 / j),
            half_rho_cda: 0.5 * config.air_density_kgpm3 * config.drag_area_m2,
            rotor_drag: config.rotor_drag_coefficient_nspm,
            angular_damping: config.angular_damping_nmsprad,
        }
    }

    /// Aerodynamic force on the airframe, world frame, N: quadratic body drag plus linear rotor
    /// drag in the rotor plane.
    pub fn drag_force(&self, q: &Quaternion<f64>, v_w: &Vec3, wind_w: &Vec3) -> Vec3 {
        let v_air = v_w - wind_w;
        let quadratic = -self.half_rho_cda * v_air.norm() * v_air;
        let b3 = rotate(q, &Vec3::z()) / q.norm_squared();
        let in_plane = v_air - b3 * b3.dot(&v_air);
        quadratic - self.rotor_drag * in_plane
    }

    fn derivative(
        &self,
        p_v: (&Vec3, &Vec3),
        q: &Quaternion<f64>,
        omega: &Vec3,
        u: &BodyInputs,
    ) -> Derivative {
        let (_, v) = p_v;
        // Use the normalised attitude for the thrust direction.
        let b3 = rotate(q, &Vec3::z()) / q.norm_squared();
        let accel = b3 * (u.thrust_n / self.mass_kg) - Vec3::new(0.0, 0.0, GRAVITY_MPS2)
            + self.drag_force(q, v, &u.wind_w) / self.mass_kg;
        let q_dot = q * Quaternion::from_parts(0.0, *omega) * 0.5;
        let j_omega = self.inertia.component_mul(omega);
        let torque = u.moments_nm - omega.cross(&j_omega) - omega * self.angular_damping;
        Derivative {
            p: *v,
            v: accel,
            q: q_dot,
            omega: self.inv_inertia.component_mul(&torque),
        }
    }

    /// Advance `state` by `dt` with classical RK4.
    pub fn step(&self, state: &mut UavState, inputs: &BodyInputs, dt: f64) {
        let (p0, v0, q0, w0) = (
            state.p_w,
            state.v_w,
            *state.q_wb.quaternion(),
            state.omega_b,
        );
        let k1 = self.derivative((&p0, &v0), &q0, &w0, inputs);
        let at =
            |k: &Derivative, h: f64| (p0 + k.p * h, v0 + k.v * h, q0 + k.q * h, w0 + k.omega * h);
        let (p, v, q, w) = at(&k1, 0.5 * dt);
        let k2 = self.derivative((&p, &v), &q, &w, inputs);
        let (p, v, q, w) = at(&k2, 0.5 * dt);
        let k3 = self.derivative((&p, &v), &q, &w, inputs);
        let (p, v, q, w) = at(&k3, dt);
        let k4 = self.derivative((&p, &v), &q, &w, inputs);
        let s = dt / 6.0;
        state.p_w = p0 + (k1.p + (k2.p + k3.p) * 2.0 + k4.p) * s;
        state.v_w = v0 + (k1.v + (k2.v + k3.v) * 2.0 + k4.v) * s;
        state.omega_b = w0 + (k1.omega + (k2.omega + k3.omega) * 2.0 + k4.omega) * s;
        let q = q0 + (k1.q + (k2.q + k3.q) * 2.0 + k4.q) * s;
        state.q_wb = UnitQuaternion::from_quaternion(q);
    }
}

/// Rotate `v` by the (not necessarily unit) quaternion `q`: returns ‖q‖² · (q v q*).
fn rotate(q: &Quaternion<f64>, v: &Vec3) -> Vec3 {
    (q * Quaternion::from_parts(0.0, *v) * q.conjugate()).imag()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn body() -> RigidBody {
        RigidBody::new(&VehicleConfig {
            drag_area_m2: 0.0,
            rotor_drag_coefficient_nspm: 0.0,
            angular_damping_nmsprad: 0.0,
            ..VehicleConfig::default()
        })
    }

    #[test]
    fn free_fall_matches_the_closed_form() {
        let b = body();
        let mut s = UavState::at_rest(Vec3::new(0.0, 0.0, 100.0));
        s.v_w = Vec3::new(1.0, 0.0, 0.0);
        let u = BodyInputs {
            thrust_n: 0.0,
            moments_nm: Vec3::zeros(),
            wind_w: Vec3::zeros(),
        };
        for _ in 0..1000 {
            b.step(&mut s, &u, 0.001);
        }
        assert_relative_eq!(
            s.p_w,
            Vec3::new(1.0, 0.0, 100.0 - 0.5 * GRAVITY_MPS2),
            epsilon = 1e-9
        );
    }

    #[test]
    fn hover_thrust_holds_and_torque_free_spin_keeps_energy() {
        let b = body();
        let mut s = UavState::at_rest(Vec3::new(0.0, 0.0, 10.0));
        let u = BodyInputs {
            thrust_n: 3.0 * GRAVITY_MPS2,
            moments_nm: Vec3::zeros(),
            wind_w: Vec3::zeros(),
        };
        for _ in 0..1000 {
            b.step(&mut s, &u, 0.001);
        }
        assert_relative_eq!(s.p_w.z, 10.0, epsilon = 1e-9);
        // Torque-free rotation about a non-principal axis: kinetic energy and ‖JΩ‖ are conserved.
        s.omega_b = Vec3::new(1.0, 0.5, 2.0);
        let j = Vec3::from(VehicleConfig::default().inertia_kgm2);
        let energy = |w: &Vec3| w.component_mul(&j).dot(w);
        let (e0, h0) = (energy(&s.omega_b), s.omega_b.component_mul(&j).norm());
        for _ in 0..5000 {
            b.step(&mut s, &u, 0.001);
        }
        assert_relative_eq!(energy(&s.omega_b), e0, epsilon = 1e-8);
        assert_relative_eq!(s.omega_b.component_mul(&j).norm(), h0, epsilon = 1e-8);
        assert_relative_eq!(s.q_wb.quaternion().norm(), 1.0, epsilon = 1e-12);
    }

    #[test]
    fn drag_opposes_the_air_relative_velocity() {
        let b = RigidBody::new(&VehicleConfig::default());
        let q = Quaternion::identity();
        let f = b.drag_force(&q, &Vec3::zeros(), &Vec3::new(10.0, 0.0, 0.0));
        assert!(
            f.x > 0.0 && f.y.abs() < 1e-12,
            "wind pushes downwind: {f:?}"
        );
    }
}
