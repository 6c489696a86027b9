//! RRT* planning (PlanPathToGoal, [Paper] Sec. III-C, IV-F).
//!
//! - [`rrt_star`]: the planner ([`plan`]), its metric, radius rule and edge cost;
//! - [`config`]: its settings ([`RrtStarConfig`]), checked once per plan;
//! - [`sampler`]: the ellipsoid sampler, denser near the goal;
//! - [`constraints`]: pluggable state predicates ([`NoOvershoot`], [`NoOvershootFrom`], [`VelocityLimit`],
//!   [`JointRanges`]);
//! - [`tree`]: the tree's nodes and the returned [`Plan`].

pub mod config;
pub mod constraints;
pub mod rrt_star;
pub mod sampler;
pub mod tree;

pub use config::RrtStarConfig;
pub use constraints::{Constraint, JointRanges, NoOvershoot, NoOvershootFrom, VelocityLimit};
pub use rrt_star::{in_goal, plan, plan_checked, plan_checked_reporting, Metric};
pub use sampler::{EllipsoidSampler, SamplerParams};
pub use tree::{Plan, PlanStats, TreeNode};

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A vector's length disagrees with the model.
    #[error(
        "{what} has length {got}, the model expects {expected}: pass one entry per model dimension"
    )]
    DimensionMismatch {
        /// Which vector.
        what: String,
        /// The model's dimension.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A configuration value is out of range.
    #[error("invalid `plan.{key}`: {reason}")]
    InvalidConfig {
        /// The config key.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// The goal itself violates a constraint, so no admissible plan exists.
    #[error("the goal violates constraint `{name}`: choose a goal inside the constraints or relax `{name}`")]
    GoalViolatesConstraint {
        /// The constraint's name.
        name: String,
    },
    /// Steering (action selection) failed.
    #[error(transparent)]
    Control(#[from] crate::control::ControlError),
}
