//! Plain gradient descent: the baseline Rprop is compared with (claim C4, [Paper] Sec. IV-C).

use serde::{Deserialize, Serialize};

use super::{
    check, check_tolerances, drive, LoopSettings, Minimizer, Objective, OptimError, Report,
    StepRule,
};

/// Settings of [`GradientDescent`]: `x <- x - learning_rate * g`, fixed rate.
///
/// A non-finite value (an infeasible point) returns to the last finite iterate, halves the rate
/// for the rest of the run and steps again from there. Same loop, budget and termination tests as
/// [`super::Rprop`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GradientDescentConfig {
    /// Iteration budget; one iteration is one value+gradient evaluation (default: 100).
    pub max_iters: usize,
    /// Step per unit gradient, in parameter units per gradient unit (default: 1e-3).
    pub learning_rate: f64,
    /// Stop when every gradient component is at most this in magnitude (default: 1e-8).
    pub tol_grad: f64,
    /// Stop when the best value improved by at most this over the last
    /// [`super::VALUE_WINDOW`] iterations; 0 disables the test (default: 0).
    pub tol_value: f64,
    /// Record every evaluated point and its value in [`Report::path`] (default: false).
    pub record_path: bool,
}

impl Default for GradientDescentConfig {
    fn default() -> Self {
        GradientDescentConfig {
            max_iters: 100,
            learning_rate: 1e-3,
            tol_grad: 1e-8,
            tol_value: 0.0,
            record_path: false,
        }
    }
}

impl GradientDescentConfig {
    /// Checks every setting; the error names the field to fix.
    pub fn validate(&self) -> Result<(), OptimError> {
        check(
            "learning_rate",
            self.learning_rate,
            self.learning_rate > 0.0,
            "must be > 0",
        )?;
        check_tolerances(self.tol_grad, self.tol_value)
    }
}

/// Plain fixed-rate gradient descent; see [`GradientDescentConfig`].
#[derive(Debug, Clone, Default)]
pub struct GradientDescent(pub GradientDescentConfig);

impl GradientDescent {
    /// A minimiser with checked settings.
    pub fn new(cfg: GradientDescentConfig) -> Result<Self, OptimError> {
        cfg.validate()?;
        Ok(GradientDescent(cfg))
    }
}

struct Plain {
    rate: f64,
}

impl StepRule for Plain {
    fn accept(&mut self, x: &mut [f64], _f: f64, g: &[f64]) {
        for (xi, gi) in x.iter_mut().zip(g) {
            *xi -= self.rate * gi;
        }
    }
    fn reject(&mut self, x: &mut [f64], x_last: &[f64], g_last: &[f64]) {
        self.rate *= 0.5;
        for j in 0..x.len() {
            x[j] = x_last[j] - self.rate * g_last[j];
        }
    }
}

impl Minimizer for GradientDescent {
    fn minimize(&self, f: &mut dyn Objective, x0: &[f64]) -> Report {
        let c = &self.0;
        let s = LoopSettings {
            max_iters: c.max_iters,
            tol_grad: c.tol_grad,
            tol_value: c.tol_value,
            record_path: c.record_path,
        };
        drive(
            f,
            x0,
            &s,
            &mut Plain {
                rate: c.learning_rate,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::super::testfns::*;
    use super::super::Termination;
    use super::*;

    #[test]
    fn validate_rejects_bad_rate() {
        assert!(GradientDescent::new(GradientDescentConfig {
            learning_rate: 0.0,
            ..Default::default()
        })
        .is_err());
        assert!(GradientDescent::new(GradientDescentConfig::default()).is_ok());
    }

    #[test]
    fn solves_a_sphere() {
        let mut f = WalledSphere {
            c: vec![1.0, -2.0],
            wall: 10.0,
        };
        let cfg = GradientDescentConfig {
            max_iters: 500,
            learning_rate: 0.1,
            tol_grad: 1e-9,
            ..Default::default()
        };
        let r = GradientDescent(cfg).minimize(&mut f, &[0.0, 0.0]);
        assert_eq!(r.termination, Termination::Converged);
        assert!((r.x[0] - 1.0).abs() < 1e-9 && (r.x[1] + 2.0).abs() < 1e-9);
    }

    #[test]
    fn retreats_from_infeasible_points() {
        let mut f = WalledSphere {
            c: vec![2.0],
            wall: 1.0,
        };
        let cfg = GradientDescentConfig {
            max_iters: 100,
            learning_rate: 0.4,
            ..Default::default()
        };
        let r = GradientDescent(cfg).minimize(&mut f, &[0.0]);
        assert!(
            r.value.is_finite() && r.x[0] <= 1.0 && r.x[0] > 0.9,
            "{:?}",
            r.x
        );
    }
}
