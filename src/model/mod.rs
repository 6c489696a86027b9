//! Multi-output forward model `dS = F(S, A)` ([Paper] Eq. 1): one [`crate::gp::ExactGp`] per
//! output, relevance determination (Sec. III-A.2) and incremental learning and adaptation
//! (Algorithm 2).
//!
//! - [`ForwardModel::fit`] trains every output's GP in parallel (rayon; each output is
//!   independent, so the result does not depend on the thread count) from the data's own scales,
//!   then keeps, per output, the inputs that matter ([`relevance`]).
//! - [`ForwardModel::update`] runs Algorithm 2 for one new sample on every output, then refits
//!   (warm-started) the outputs whose training set changed.
//! - [`ForwardModel`] implements [`crate::dynamics::Dynamics`] for action selection and planning.
//!
//! Files: `config.rs` (settings, [`ReplaceRule`]), `output.rs` (one output's GP, training set,
//! relevance state, refit), `forward.rs` (the model: fit, Algorithm 2's update, accessors),
//! `dynamics.rs` (the [`crate::dynamics::Dynamics`] impl and the response at a fixed state),
//! `relevance.rs` (the relevance measure).

mod config;
mod dynamics;
mod forward;
mod output;
pub mod relevance;

pub use config::{ForwardModelConfig, ReplaceRule, MOVED_INTO_FIT, MOVED_TO_AGENT};
pub use forward::{ForwardModel, UpdateReport};

/// Test helpers shared by this module's unit tests.
#[cfg(test)]
mod test_data {
    use rand::Rng;
    use rand_chacha::ChaCha8Rng;

    /// `n` names `p0, p1, ..`.
    pub fn names(p: &str, n: usize) -> Vec<String> {
        (0..n).map(|i| format!("{p}{i}")).collect()
    }

    /// One row of `d` values uniform in [-1, 1).
    pub fn sample(rng: &mut ChaCha8Rng, d: usize) -> Vec<f64> {
        (0..d).map(|_| rng.gen_range(-1.0..1.0)).collect()
    }
}

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A GP computation failed for one output.
    #[error("output `{output}`: {source}")]
    Gp {
        /// The output's name.
        output: String,
        /// What failed.
        #[source]
        source: crate::gp::GpError,
    },
    /// No samples to fit.
    #[error("no training samples: the forward model needs at least one (x, y) row")]
    Empty,
    /// A length does not match.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// What was checked.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A NaN or infinite value.
    #[error("{what} row {row}, column `{column}` is {value}: remove or repair non-finite samples")]
    NonFinite {
        /// Which data.
        what: &'static str,
        /// Row (0-based sample index).
        row: usize,
        /// Column name.
        column: String,
        /// The value.
        value: f64,
    },
    /// A model read back from a file is inconsistent (edited, truncated, or not written by `fit`).
    #[error("{what}: the model is inconsistent (edited or truncated?); refit it with `sensorimotor fit`")]
    Corrupt {
        /// What is wrong.
        what: String,
    },
    /// A configuration value out of range.
    #[error("invalid forward-model setting `{key}`: {reason}")]
    InvalidConfig {
        /// The config field.
        key: &'static str,
        /// What is allowed.
        reason: String,
    },
    /// A setting of the GPs' fit (the `fit` section) out of range.
    #[error("invalid forward-model setting `fit.{key}`: {reason}")]
    FitConfig {
        /// The field of the `fit` section (empty: the section as a whole).
        key: &'static str,
        /// What is allowed.
        reason: String,
    },
}
