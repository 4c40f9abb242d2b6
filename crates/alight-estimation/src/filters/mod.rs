//! Generic Kalman filters: linear ([`Lkf`], §6.1 and §7) and unscented ([`Ukf`], §6.2).
//!
//! Fixed-size nalgebra types only: no allocation, no clock (time enters as `dt` in seconds).
//! Covariances are exactly symmetric after every step. Every factorisation (S⁻¹ for both
//! filters, √P for the UKF's sigma points) goes through [`SpdFactor`], which falls back from
//! Cholesky to diagonal jitter to a clamped eigendecomposition and reports the path taken
//! ([`FactorPath`], counted in [`FactorStats`]). Non-finite input is an error
//! ([`FilterError`]), never a panic, and leaves the filter unchanged.
//!
//! See `docs/filters.md` for the choice of unscented-transform parameters, the Joseph form and
//! the angle handling.

mod angle;
mod eigen;
mod error;
mod factor;
mod innovation;
mod linalg;
mod lkf;
mod sigma;
mod ukf;

pub use angle::{angle_diff, wrap_angle};
pub use error::FilterError;
pub use factor::{
    mahalanobis_sq, FactorPath, FactorStats, SpdFactor, EIGEN_FLOOR, JITTER_LEVELS, PIVOT_RTOL,
};
pub use innovation::Innovation;
pub use linalg::{all_finite, symmetric_part, symmetrize};
pub use lkf::{joseph_update, Lkf};
pub use sigma::{SigmaPoints, UkfParams, UtWeights};
pub use ukf::{propagate_state, unscented_predict, Moments, Ukf, UkfModel};
