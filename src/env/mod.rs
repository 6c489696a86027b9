//! The simulated arm: controlled joints, control period, counterbalance, payload, babbling.
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
