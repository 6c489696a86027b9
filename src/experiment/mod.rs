//! Named experiments, specs, claims, metrics, sweeps, checks and plots.
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}

pub mod study;
