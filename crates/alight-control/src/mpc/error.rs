//! Errors of the MPC tracker.

/// Why an MPC configuration was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MpcError {
    /// A configuration field is out of its admissible range.
    #[error("{field} must be {requirement}, got {value}")]
    InvalidField {
        /// Full name of the field, e.g. `mpc.horizontal_max_speed_mps`.
        field: &'static str,
        /// What the field must satisfy, e.g. `> 0`.
        requirement: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The condensed Hessian H = ΓᵀQ̄Γ + P̄ (Eq. 10, 12) is not positive definite.
    #[error(
        "the MPC Hessian is not positive definite with mpc.position_weight={position_weight}, \
         mpc.velocity_weight={velocity_weight}, mpc.acceleration_weight={acceleration_weight}, \
         mpc.velocity_acceleration_weight={velocity_acceleration_weight}, \
         mpc.jerk_weight={jerk_weight}: reduce |mpc.velocity_acceleration_weight| or raise \
         mpc.jerk_weight / mpc.acceleration_weight"
    )]
    HessianNotPositiveDefinite {
        /// `mpc.position_weight`.
        position_weight: f64,
        /// `mpc.velocity_weight`.
        velocity_weight: f64,
        /// `mpc.acceleration_weight`.
        acceleration_weight: f64,
        /// `mpc.velocity_acceleration_weight`.
        velocity_acceleration_weight: f64,
        /// `mpc.jerk_weight`.
        jerk_weight: f64,
    },
}
