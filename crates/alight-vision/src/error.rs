//! Errors of the camera models and calibration loaders.

/// Why a camera model or calibration could not be built. Every variant names the offending key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// A required key is absent.
    #[error("missing key `{0}`")]
    Missing(String),
    /// A key is present but its value is unusable.
    #[error("{key}: {reason}")]
    Invalid {
        /// The key (dotted path for nested values, e.g. `camera_matrix.data`).
        key: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl CameraError {
    /// Shorthand for [`CameraError::Invalid`].
    pub(crate) fn invalid(key: &str, reason: impl Into<String>) -> Self {
        CameraError::Invalid {
            key: key.to_string(),
            reason: reason.into(),
        }
    }
}
