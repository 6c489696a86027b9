//! MuJoCo 2.2.2 through bindgen, and the safe wrapper.
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
