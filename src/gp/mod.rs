//! Exact Gaussian process with the paper's squared-exponential ARD kernel ([Paper] Sec. III-A.1).
//!
//! - [`SqExpArd`]: `k(x, x') = sf exp(-sum_j lambda_j (x_j - x'_j)^2 / 2)` ([Paper] Eq. 4; `sf`
//!   not squared, `lambda_j` inverse squared length scales; `sn^2` added on the diagonal).
//! - [`ExactGp`]: Cholesky posterior mean and variance (Eqs. 2-3), the mean's gradient with
//!   respect to the query (Eq. 5), batched prediction, training by Rprop on the log marginal
//!   likelihood in log-hyperparameters from the data's own scales, and O(N^2) add/remove of one
//!   sample with fixed hyperparameters.
//! - [`LmlWorkspace`]: the log marginal likelihood and its analytic gradient ([RW2006] Eq. 5.9).
//! - [`GpFitConfig`] (`fit.rs`): training from several starts (data-scaled, polish, optional
//!   seeded random starts) under an optional weak prior on the noise ([`NoisePrior`]).
//! - [`relevance`]: the scale-free sensitivity weights of relevance determination (Sec. III-A.2).
//!
//! Numerics: a `K` that does not factorise gets jitter from a ladder (`1e-10 .. 1e-3` of its mean
//! diagonal); the amount used is [`ExactGp::jitter`]. Non-finite inputs and targets are rejected
//! with [`GpError::NonFinite`] naming the row and column. Hyperparameters stay inside
//! [`HyperBounds`] (relative to the data's scales) during training.

mod exact;
mod fit;
mod hyper;
mod kernel;
mod likelihood;
pub mod linalg;
pub mod relevance;
mod slice;
mod vexp;

pub use exact::ExactGp;
pub use fit::{random_start, GpFitConfig, NoisePrior};
pub use hyper::{DataScales, HyperBounds, Hyperparams};
pub use kernel::SqExpArd;
pub use likelihood::LmlWorkspace;
pub use slice::MeanSlice;
pub use vexp::exp_in_place;

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpError {
    /// No training samples.
    #[error("the GP has no training samples: give it at least one (x, y) pair")]
    Empty,
    /// A length does not match.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// What was checked.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A NaN or infinite value in the data.
    #[error("{what} row {row}, column {col} is {value}: remove or repair non-finite samples before fitting")]
    NonFinite {
        /// Which data.
        what: &'static str,
        /// Row (0-based sample index).
        row: usize,
        /// Column (0-based input index).
        col: usize,
        /// The value.
        value: f64,
    },
    /// `K` did not factorise even with the largest jitter.
    #[error("the covariance matrix is not positive definite even with jitter {jitter:e}: raise the noise floor (`bounds.noise_var_rel_min`) or remove duplicate inputs")]
    NotPositiveDefinite {
        /// The largest jitter tried.
        jitter: f64,
    },
    /// Hyperparameters out of range.
    #[error("invalid hyperparameters: {reason}")]
    InvalidHyperparams {
        /// What is wrong.
        reason: String,
    },
    /// A configuration value out of range.
    #[error("invalid GP setting `{key}`: {reason}")]
    InvalidConfig {
        /// The config field.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A sample index out of range.
    #[error("sample index {index} out of range (the GP has {len} samples)")]
    IndexOutOfRange {
        /// The index.
        index: usize,
        /// Number of samples.
        len: usize,
    },
}

/// Test data shared by this module's unit tests.
#[cfg(test)]
mod test_data {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `n` rows of `d` inputs uniform in [-2, 2) and targets `sin(x_0) + x_{d-1} / 2` plus
    /// uniform noise of half-width 0.01.
    pub fn data(n: usize, d: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let x: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..d).map(|_| rng.gen_range(-2.0..2.0)).collect())
            .collect();
        let y = x
            .iter()
            .map(|r| r[0].sin() + 0.5 * r[d - 1] + 0.01 * rng.gen_range(-1.0..1.0))
            .collect();
        (x, y)
    }
}

thread_local! {
    static SCRATCH: std::cell::Cell<Vec<f64>> = const { std::cell::Cell::new(Vec::new()) };
}

/// Runs `f` on this thread's scratch vector (its length and contents are unspecified), so the
/// prediction hot paths allocate nothing after their first call on a thread. The vector is taken
/// out for the call, so a nested call gets a fresh one instead of a borrow conflict.
pub(crate) fn with_scratch<R>(f: impl FnOnce(&mut Vec<f64>) -> R) -> R {
    let mut v = SCRATCH.with(|c| c.take());
    let r = f(&mut v);
    SCRATCH.with(|c| c.set(v));
    r
}
