//! Errors of the filters.

/// Why a filter operation was refused. On error the filter's state and covariance are unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FilterError {
    /// An input (or a model output) contains NaN or ±∞.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which quantity was not finite.
        what: &'static str,
    },
    /// A matrix could not be factorised even after the fallback of [`super::SpdFactor`].
    #[error("{what} could not be factorised as positive definite, even after regularisation")]
    NotPositiveDefinite {
        /// Which matrix failed.
        what: &'static str,
    },
    /// A filter parameter is out of its valid range.
    #[error("invalid filter parameter: {what}")]
    InvalidParameter {
        /// Which parameter, and the rule it broke.
        what: &'static str,
    },
}
