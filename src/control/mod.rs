//! Action selection (SteerToState, [Paper] Sec. III-B, Eqs. 6–8).
//!
//! - [`cost`]: the cost of Eq. (6) and its exact action gradient;
//! - [`squash`]: the bounded-action reparametrisation of Eq. (7) (generalised to any box);
//! - [`select`]: the multi-start search ([`select_action`], [`action_cost`]).
//!
//! The model is any [`crate::dynamics::Dynamics`]; with the learned
//! [`crate::model::ForwardModel`] only the inputs that relevance kept are computed (the model's
//! Jacobian does that), so nothing here depends on the number of inputs.

pub mod cost;
pub mod select;
pub mod squash;

pub use select::{
    action_cost, select_action, select_action_checked, select_action_from, ActionBounds,
    ActionObjective, CostKind, ExtraStart, Gradient, OptimizerKind, SelectConfig, Selection,
    StartReport,
};
pub use squash::Squash;

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A vector's length disagrees with the model.
    #[error("{what} has length {got}, the model expects {expected}: pass one entry per model {what} dimension")]
    DimensionMismatch {
        /// Which vector.
        what: String,
        /// The model's dimension.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An action bound is not a finite interval.
    #[error("action bound {dim} is [{lo}, {hi}]: bounds must be finite with lo <= hi")]
    InvalidBounds {
        /// Action dimension.
        dim: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// The optimiser's settings are invalid.
    #[error(transparent)]
    Optim(#[from] crate::optim::OptimError),
    /// A setting of the chosen optimiser's section (`rprop`, `gd`) is invalid.
    #[error("invalid `{section}` setting")]
    Optimiser {
        /// The section of [`SelectConfig`].
        section: &'static str,
        /// The optimiser's error.
        #[source]
        source: crate::optim::OptimError,
    },
    /// A configuration value is out of range.
    #[error("invalid `{key}`: {reason}")]
    InvalidConfig {
        /// The config key.
        key: String,
        /// What is wrong.
        reason: String,
    },
}
