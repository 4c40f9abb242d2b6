//! Newtons ↔ the normalised thrust in [0, 1] a flight controller takes.
//!
//! Thrust curve (PX4's `THR_MDL_FAC` model): at normalised command u the rotors give the fraction
//! (1 − k)·u + k·u² of their full thrust. Full thrust falls with the battery: it scales with
//! (V / V_nominal)² (motor speed ∝ voltage, thrust ∝ speed²) when battery compensation is on.
//! What the airframe really gives differs from any data sheet, so a scale is learned in flight:
//! whenever the UAV flies steadily (small vertical acceleration and speed), the thrust that holds
//! it (m·(g + a_z)) against the thrust the model meant for the command sent corrects the scale
//! through a first-order filter (`learning_tau_s`): the hover throttle is learned continuously.

use serde::{Deserialize, Serialize};

/// The thrust model's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThrustModelConfig {
    /// All rotors at full command at the nominal voltage, N.
    pub max_thrust_n: f64,
    /// The curve's quadratic share k in [0, 1] (PX4 `THR_MDL_FAC`).
    pub curve_factor: f64,
    /// Battery voltage at which `max_thrust_n` holds, V.
    pub nominal_voltage_v: f64,
    /// Scale the full thrust with the battery's voltage.
    pub battery_compensation: bool,
    /// Time constant of the learned scale, s.
    pub learning_tau_s: f64,
    /// Learn only while |vertical acceleration| is below this, m/s² …
    pub learning_max_accel_mps2: f64,
    /// … and |vertical speed| below this, m/s.
    pub learning_max_speed_mps: f64,
}

impl Default for ThrustModelConfig {
    fn default() -> Self {
        ThrustModelConfig {
            max_thrust_n: 60.0,
            curve_factor: 0.3,
            nominal_voltage_v: 16.8,
            battery_compensation: true,
            learning_tau_s: 5.0,
            learning_max_accel_mps2: 0.5,
            learning_max_speed_mps: 0.5,
        }
    }
}

impl ThrustModelConfig {
    /// Every out-of-range value, each naming its key under `prefix`.
    pub fn problems(&self, prefix: &str) -> Vec<String> {
        let mut out = Vec::new();
        for (key, v) in [
            ("max_thrust_n", self.max_thrust_n),
            ("nominal_voltage_v", self.nominal_voltage_v),
            ("learning_tau_s", self.learning_tau_s),
            ("learning_max_accel_mps2", self.learning_max_accel_mps2),
            ("learning_max_speed_mps", self.learning_max_speed_mps),
        ] {
            if !(v.is_finite() && v > 0.0) {
                out.push(format!("{prefix}.{key} = {v}: must be finite and > 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.curve_factor) {
            out.push(format!(
                "{prefix}.curve_factor = {}: must be in [0, 1]",
                self.curve_factor
            ));
        }
        out
    }
}

/// The model with its learned scale.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrustModel {
    config: ThrustModelConfig,
    scale: f64,
}

impl ThrustModel {
    /// A model with the scale not yet learned (1).
    pub fn new(config: &ThrustModelConfig) -> Self {
        ThrustModel {
            config: config.clone(),
            scale: 1.0,
        }
    }

    /// The learned scale of the full thrust (1: as configured).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Full thrust now, N, at battery voltage `voltage_v` (`None`: unknown, nominal).
    pub fn full_thrust_n(&self, voltage_v: Option<f64>) -> f64 {
        let c = &self.config;
        let battery = match (c.battery_compensation, voltage_v) {
            (true, Some(v)) if v.is_finite() && v > 0.0 => (v / c.nominal_voltage_v).powi(2),
            _ => 1.0,
        };
        c.max_thrust_n * battery * self.scale
    }

    /// The fraction of full thrust at command `u` (the curve).
    pub fn fraction(&self, u: f64) -> f64 {
        let k = self.config.curve_factor;
        let u = u.clamp(0.0, 1.0);
        (1.0 - k) * u + k * u * u
    }

    /// The command that gives `thrust_n` (clamped to [0, 1]).
    pub fn command(&self, thrust_n: f64, voltage_v: Option<f64>) -> f32 {
        let full = self.full_thrust_n(voltage_v);
        let rho = (thrust_n / full).clamp(0.0, 1.0);
        let k = self.config.curve_factor;
        let u = if k < 1e-9 {
            rho
        } else {
            let b = 1.0 - k;
            (-b + (b * b + 4.0 * k * rho).sqrt()) / (2.0 * k)
        };
        if u.is_finite() {
            u.clamp(0.0, 1.0) as f32
        } else {
            0.0
        }
    }

    /// The thrust command `u` gives, N.
    pub fn thrust_n(&self, u: f64, voltage_v: Option<f64>) -> f64 {
        self.fraction(u) * self.full_thrust_n(voltage_v)
    }

    /// Learn from one period of steady flight: command `u` was flying, `mass_kg` at vertical
    /// acceleration `accel_z_mps2` and speed `speed_z_mps` (world, up), for `dt_s`.
    pub fn learn(
        &mut self,
        u: f64,
        voltage_v: Option<f64>,
        mass_kg: f64,
        accel_z_mps2: f64,
        speed_z_mps: f64,
        dt_s: f64,
    ) {
        let c = &self.config;
        let steady = accel_z_mps2.abs() < c.learning_max_accel_mps2
            && speed_z_mps.abs() < c.learning_max_speed_mps;
        let meant = self.thrust_n(u, voltage_v);
        if !(steady && meant > 1e-3 && dt_s > 0.0 && dt_s.is_finite()) {
            return;
        }
        let held = mass_kg * (alight_msgs::GRAVITY_MPS2 + accel_z_mps2);
        let ratio = (held / meant).clamp(0.5, 2.0);
        let a = dt_s / (c.learning_tau_s + dt_s);
        self.scale *= 1.0 + a * (ratio - 1.0);
        self.scale = self.scale.clamp(0.25, 4.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn command_inverts_the_curve() {
        let m = ThrustModel::new(&ThrustModelConfig::default());
        for u in [0.0, 0.1, 0.35, 0.5, 0.8, 1.0] {
            let t = m.thrust_n(u, None);
            assert_relative_eq!(f64::from(m.command(t, None)), u, epsilon = 1e-6);
        }
        assert_eq!(m.command(1e6, None), 1.0);
        assert_eq!(m.command(-5.0, None), 0.0);
        assert_eq!(m.command(f64::NAN, None), 0.0);
    }

    #[test]
    fn a_sagging_battery_needs_a_larger_command() {
        let m = ThrustModel::new(&ThrustModelConfig::default());
        let full = m.command(20.0, Some(16.8));
        let sagged = m.command(20.0, Some(14.8));
        assert!(sagged > full + 0.02, "{full} → {sagged}");
    }

    #[test]
    fn the_hover_throttle_is_learned_from_steady_flight() {
        // The airframe gives 20 % less than the configured full thrust.
        let config = ThrustModelConfig::default();
        let mut m = ThrustModel::new(&config);
        let (mass, g) = (2.0, alight_msgs::GRAVITY_MPS2);
        let true_full = 0.8 * config.max_thrust_n;
        for _ in 0..3000 {
            let u = f64::from(m.command(mass * g, None));
            let given = m.fraction(u) * true_full;
            let accel = (given / mass - g).clamp(-0.45, 0.45);
            m.learn(u, None, mass, accel, 0.0, 0.01);
        }
        assert_relative_eq!(m.scale(), 0.8, epsilon = 0.02);
        // Climbing fast is not steady: nothing is learned.
        let before = m.scale();
        m.learn(0.9, None, mass, 3.0, 2.0, 0.01);
        assert_eq!(m.scale(), before);
    }

    #[test]
    fn bad_values_name_their_key() {
        let bad = ThrustModelConfig {
            max_thrust_n: 0.0,
            curve_factor: 1.5,
            ..ThrustModelConfig::default()
        };
        let p = bad.problems("fly.thrust").join("\n");
        assert!(
            p.contains("fly.thrust.max_thrust_n") && p.contains("curve_factor"),
            "{p}"
        );
    }
}
