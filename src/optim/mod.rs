//! Optimisers: Rprop and plain gradient descent under one loop.
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OptimError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
