//! RRT* planning (PlanPathToGoal).
//!
//! (Skeleton: the owner of this module replaces this file.)

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// Placeholder until the module lands.
    #[error("{0}")]
    Other(String),
}
