//! Action selection (SteerToState) and the closed loop of Algorithm 1.
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
