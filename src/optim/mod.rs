//! Optimisers: Rprop ([IH2000] iRprop+) and plain gradient descent under one loop.
//!
//! The problem side is one small trait, [`Objective`]: a dimension and a function that returns the
//! value and writes the gradient. A point where the objective cannot be evaluated (a failed
//! Cholesky, a parameter outside its bounds) is reported by returning a non-finite value; the
//! optimisers treat it as a bad step (they go back to the last finite point and shorten their
//! steps), never as an error.
//!
//! Both optimisers run in the same driver (`drive`), so their budgets mean the same thing
//! (claim C4 compares them at equal budget):
//! - **one iteration = one call of [`Objective::value_grad`]** (one value and one gradient);
//!   `max_iters` bounds the number of calls, and `Report::evals == Report::iters`;
//! - the **best** finite point seen is returned (not the last iterate);
//! - the run stops early with [`Termination::Converged`] when the largest gradient component is at
//!   most `tol_grad` (at an evaluated point), or when the best value improved by at most
//!   `tol_value` over the last [`VALUE_WINDOW`] iterations (`tol_value = 0` disables that test).
//!   A window, not the change between two iterates: sign-based steps make the value
//!   non-monotone, and a single small change is often a step back and forth, not convergence.
//!
//! ```
//! use sensorimotor::optim::{Minimizer, Objective, Rprop, RpropConfig};
//! struct Sphere;
//! impl Objective for Sphere {
//!     fn dim(&self) -> usize { 2 }
//!     fn value_grad(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
//!         g[0] = 2.0 * (x[0] - 1.0);
//!         g[1] = 2.0 * (x[1] + 2.0);
//!         (x[0] - 1.0).powi(2) + (x[1] + 2.0).powi(2)
//!     }
//! }
//! let r = Rprop(RpropConfig { max_iters: 200, ..Default::default() }).minimize(&mut Sphere, &[0.0, 0.0]);
//! assert!((r.x[0] - 1.0).abs() < 1e-4 && (r.x[1] + 2.0).abs() < 1e-4);
//! ```

mod gd;
mod rprop;

pub use gd::{GradientDescent, GradientDescentConfig};
pub use rprop::{Rprop, RpropConfig};

/// Errors of this module (invalid optimiser settings).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OptimError {
    /// A setting is outside its valid range.
    #[error("invalid optimiser setting `{key}` = {value}: {reason}")]
    InvalidParameter {
        /// The config field.
        key: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        reason: &'static str,
    },
}

/// A differentiable objective to minimise.
pub trait Objective {
    /// Number of parameters.
    fn dim(&self) -> usize;
    /// Value and gradient at `x` (`grad.len() == x.len() == dim()`). Return a non-finite value
    /// (e.g. `f64::INFINITY`) for an infeasible point; the gradient is then ignored.
    fn value_grad(&mut self, x: &[f64], grad: &mut [f64]) -> f64;
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum Termination {
    /// The iteration budget `max_iters` was used up.
    MaxIters,
    /// The gradient or the value change fell below its tolerance.
    Converged,
    /// The objective was non-finite at the start point; nothing was done.
    InfeasibleStart,
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct Report {
    /// The best point found (lowest finite value; `x0` if none).
    pub x: Vec<f64>,
    /// The value at `x` (non-finite only with [`Termination::InfeasibleStart`]).
    pub value: f64,
    /// Iterations done (= gradient evaluations).
    pub iters: usize,
    /// Objective evaluations (equal to `iters`: one iteration is one evaluation).
    pub evals: usize,
    /// Why the run stopped.
    pub termination: Termination,
    /// Every evaluated point and its value, in order, if `record_path` (else empty).
    pub path: Vec<(Vec<f64>, f64)>,
}

/// A gradient-based minimiser.
pub trait Minimizer {
    /// Minimises `f` from `x0` (`x0.len() == f.dim()`).
    fn minimize(&self, f: &mut dyn Objective, x0: &[f64]) -> Report;
}

/// One optimiser's update rule inside the shared driver.
pub(crate) trait StepRule {
    /// A finite evaluation `(f, g)` at `x`: move `x` to the next point to evaluate.
    fn accept(&mut self, x: &mut [f64], f: f64, g: &[f64]);
    /// A non-finite evaluation at `x`: move `x` back towards the last finite point `x_last`
    /// (gradient `g_last`) with a shorter step.
    fn reject(&mut self, x: &mut [f64], x_last: &[f64], g_last: &[f64]);
}

/// Iterations over which the best value must improve by more than `tol_value` to go on.
pub const VALUE_WINDOW: usize = 5;

/// Loop settings common to every optimiser.
pub(crate) struct LoopSettings {
    pub max_iters: usize,
    pub tol_grad: f64,
    pub tol_value: f64,
    pub record_path: bool,
}

/// The loop shared by every optimiser: budget, termination, best point, path.
pub(crate) fn drive(
    f: &mut dyn Objective,
    x0: &[f64],
    s: &LoopSettings,
    rule: &mut dyn StepRule,
) -> Report {
    let n = x0.len();
    debug_assert_eq!(n, f.dim());
    let mut x = x0.to_vec();
    let mut g = vec![0.0; n];
    let mut best_x = x0.to_vec();
    let mut best_f = f64::NAN;
    let mut x_last = x0.to_vec();
    let mut g_last = vec![0.0; n];
    let mut best_hist: Vec<f64> = Vec::new(); // best value after each iteration
    let mut path = Vec::new();
    let mut iters = 0;
    let mut termination = Termination::MaxIters;
    while iters < s.max_iters {
        let v = f.value_grad(&x, &mut g);
        iters += 1;
        if s.record_path {
            path.push((x.clone(), v));
        }
        let finite = v.is_finite() && g.iter().all(|gi| gi.is_finite());
        if !finite {
            if iters == 1 {
                best_f = v;
                termination = Termination::InfeasibleStart;
                break;
            }
            best_hist.push(best_f);
            rule.reject(&mut x, &x_last, &g_last);
            continue;
        }
        if !(v >= best_f) {
            // also true when best_f is NaN (first finite value)
            best_f = v;
            best_x.copy_from_slice(&x);
        }
        best_hist.push(best_f);
        let gmax = g.iter().fold(0.0f64, |m, gi| m.max(gi.abs()));
        let t = best_hist.len();
        let value_stalled = s.tol_value > 0.0
            && t > VALUE_WINDOW
            && best_hist[t - 1 - VALUE_WINDOW].is_finite()
            && best_hist[t - 1 - VALUE_WINDOW] - best_f <= s.tol_value;
        if gmax <= s.tol_grad || value_stalled {
            termination = Termination::Converged;
            break;
        }
        x_last.copy_from_slice(&x);
        g_last.copy_from_slice(&g);
        rule.accept(&mut x, v, &g);
    }
    Report {
        x: best_x,
        value: best_f,
        iters,
        evals: iters,
        termination,
        path,
    }
}

/// The stopping tolerances every optimiser has: both must be `>= 0`.
pub(crate) fn check_tolerances(tol_grad: f64, tol_value: f64) -> Result<(), OptimError> {
    check("tol_grad", tol_grad, tol_grad >= 0.0, "must be >= 0")?;
    check("tol_value", tol_value, tol_value >= 0.0, "must be >= 0")
}

pub(crate) fn check(
    key: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), OptimError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(OptimError::InvalidParameter { key, value, reason })
    }
}

#[cfg(test)]
pub(crate) mod testfns {
    use super::Objective;

    /// Rosenbrock in 2-D, minimum 0 at (1, 1).
    pub struct Rosenbrock;
    impl Objective for Rosenbrock {
        fn dim(&self) -> usize {
            2
        }
        fn value_grad(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
            let (a, b) = (x[0], x[1]);
            g[0] = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
            g[1] = 200.0 * (b - a * a);
            (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2)
        }
    }

    /// Sphere around `c`, infeasible (infinite) where `x[0] > wall`.
    pub struct WalledSphere {
        pub c: Vec<f64>,
        pub wall: f64,
    }
    impl Objective for WalledSphere {
        fn dim(&self) -> usize {
            self.c.len()
        }
        fn value_grad(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
            if x[0] > self.wall {
                return f64::INFINITY;
            }
            let mut v = 0.0;
            for i in 0..x.len() {
                g[i] = 2.0 * (x[i] - self.c[i]);
                v += (x[i] - self.c[i]).powi(2);
            }
            v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testfns::*;
    use super::*;

    #[test]
    fn both_share_budget_semantics() {
        let r = Rprop(RpropConfig {
            max_iters: 7,
            tol_grad: 0.0,
            ..Default::default()
        })
        .minimize(&mut Rosenbrock, &[-1.0, 1.0]);
        assert_eq!(
            (r.iters, r.evals, r.termination),
            (7, 7, Termination::MaxIters)
        );
        let g = GradientDescent(GradientDescentConfig {
            max_iters: 7,
            tol_grad: 0.0,
            ..Default::default()
        })
        .minimize(&mut Rosenbrock, &[-1.0, 1.0]);
        assert_eq!(
            (g.iters, g.evals, g.termination),
            (7, 7, Termination::MaxIters)
        );
    }

    #[test]
    fn infeasible_start_is_reported() {
        let mut f = WalledSphere {
            c: vec![0.0],
            wall: 0.0,
        };
        let r = Rprop(RpropConfig::default()).minimize(&mut f, &[1.0]);
        assert_eq!(r.termination, Termination::InfeasibleStart);
        assert_eq!(r.iters, 1);
        assert!(!r.value.is_finite());
        assert_eq!(r.x, vec![1.0]);
    }

    #[test]
    fn path_records_every_evaluation() {
        let cfg = RpropConfig {
            max_iters: 5,
            tol_grad: 0.0,
            record_path: true,
            ..Default::default()
        };
        let r = Rprop(cfg).minimize(&mut Rosenbrock, &[0.0, 0.0]);
        assert_eq!(r.path.len(), 5);
        let best = r.path.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_eq!(best, r.value);
    }
}
