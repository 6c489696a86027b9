//! Exact Gaussian process with the paper's squared-exponential ARD kernel.
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
