//! Multi-output forward model: relevance determination and Algorithm 2.
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
