//! Vehicle parameters (DJI F550-class hexacopter by default) and the motor model.

use alight_control::mixer::{HexaMixer, RotorThrusts, ROTORS};
use alight_msgs::{check, GRAVITY_MPS2};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Physical parameters of the multirotor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleConfig {
    /// Take-off mass, kg.
    pub mass_kg: f64,
    /// Principal moments of inertia (Jxx, Jyy, Jzz), kg·m².
    pub inertia_kgm2: [f64; 3],
    /// Distance from the centre of mass to each rotor (d in Eq. 15), m.
    pub arm_length_m: f64,
    /// Total maximum thrust over weight.
    pub thrust_to_weight: f64,
    /// Time constant of the first-order rotor thrust response, s.
    pub motor_time_constant_s: f64,
    /// Rotor drag torque per newton of thrust, m.
    pub torque_coefficient_m: f64,
    /// Drag area C_d·A of the airframe for quadratic drag ½ρC_dA‖v‖v, m².
    pub drag_area_m2: f64,
    /// Linear rotor ("induced") drag in the rotor plane, N per m/s of air-relative speed.
    pub rotor_drag_coefficient_nspm: f64,
    /// Rotational damping, N·m per rad/s.
    pub angular_damping_nmsprad: f64,
    /// Air density, kg/m³.
    pub air_density_kgpm3: f64,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        // F550 with E310 propulsion, ~3 kg with payload (the paper team's airframe).
        VehicleConfig {
            mass_kg: 3.0,
            inertia_kgm2: [0.06, 0.06, 0.11],
            arm_length_m: 0.275,
            thrust_to_weight: 1.7,
            motor_time_constant_s: 0.03,
            torque_coefficient_m: 0.016,
            drag_area_m2: 0.08,
            rotor_drag_coefficient_nspm: 0.25,
            angular_damping_nmsprad: 0.01,
            air_density_kgpm3: 1.225,
        }
    }
}

impl VehicleConfig {
    /// Total maximum thrust, N.
    pub fn max_thrust_n(&self) -> f64 {
        self.thrust_to_weight * self.mass_kg * GRAVITY_MPS2
    }

    /// Maximum thrust of one rotor, N.
    pub fn max_rotor_thrust_n(&self) -> f64 {
        self.max_thrust_n() / ROTORS as f64
    }

    /// Inertia matrix J (diagonal), kg·m².
    pub fn inertia(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::from(self.inertia_kgm2))
    }

    /// The mixer of this airframe.
    pub fn mixer(&self) -> HexaMixer {
        HexaMixer::new(
            self.arm_length_m,
            self.torque_coefficient_m,
            self.max_rotor_thrust_n(),
        )
    }

    /// Problems with the values, each naming its key.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        check::positive(
            "vehicle",
            &[
                ("mass_kg", self.mass_kg),
                ("arm_length_m", self.arm_length_m),
                ("motor_time_constant_s", self.motor_time_constant_s),
                ("torque_coefficient_m", self.torque_coefficient_m),
                ("air_density_kgpm3", self.air_density_kgpm3),
            ],
            &mut out,
        );
        for (i, v) in self.inertia_kgm2.iter().enumerate() {
            if !(*v > 0.0 && v.is_finite()) {
                out.push(format!("vehicle.inertia_kgm2[{i}] must be > 0, got {v}"));
            }
        }
        if !(self.thrust_to_weight > 1.05 && self.thrust_to_weight <= 10.0) {
            out.push(format!(
                "vehicle.thrust_to_weight must be in (1.05, 10], got {}",
                self.thrust_to_weight
            ));
        }
        check::non_negative(
            "vehicle",
            &[
                ("drag_area_m2", self.drag_area_m2),
                (
                    "rotor_drag_coefficient_nspm",
                    self.rotor_drag_coefficient_nspm,
                ),
                ("angular_damping_nmsprad", self.angular_damping_nmsprad),
            ],
            &mut out,
        );
        out
    }
}

/// Six first-order rotors: thrust follows its command with time constant τ, within [0, f_max].
#[derive(Debug, Clone)]
pub struct Motors {
    thrust_n: RotorThrusts,
    max_rotor_thrust_n: f64,
    time_constant_s: f64,
}

impl Motors {
    /// All rotors at `initial_n` each.
    pub fn new(config: &VehicleConfig, initial_n: f64) -> Self {
        Motors {
            thrust_n: RotorThrusts::repeat(initial_n),
            max_rotor_thrust_n: config.max_rotor_thrust_n(),
            time_constant_s: config.motor_time_constant_s,
        }
    }

    /// Current per-rotor thrusts, N.
    pub fn thrusts(&self) -> &RotorThrusts {
        &self.thrust_n
    }

    /// Advance by `dt` toward `command` (exact solution of the first-order lag for a command held
    /// over the step) and return each rotor's thrust averaged over the step, which is what the
    /// rigid body should be pushed with over it: with f(t) = c + (f₀ − c)·e^(−t/τ),
    /// f̄ = c + (f₀ − c)·(τ/dt)·(1 − e^(−dt/τ)). (Holding the thrust reached at the step's end
    /// instead leads the true thrust by half a step: a first-order error.)
    pub fn step(&mut self, command: &RotorThrusts, dt: f64) -> RotorThrusts {
        let alpha = 1.0 - (-dt / self.time_constant_s).exp();
        let mean_factor = if dt > 0.0 {
            alpha * self.time_constant_s / dt
        } else {
            1.0
        };
        let fmax = self.max_rotor_thrust_n;
        let mut mean = RotorThrusts::zeros();
        for ((f, c), m) in self
            .thrust_n
            .iter_mut()
            .zip(command.iter())
            .zip(mean.iter_mut())
        {
            let c = c.clamp(0.0, fmax);
            *m = c + (*f - c) * mean_factor;
            *f += alpha * (c - *f);
        }
        mean
    }
}
