//! Rprop, variant iRprop+ ([IH2000]; the step rules of [RB1993]).

use serde::{Deserialize, Serialize};

use super::{
    check, check_tolerances, drive, LoopSettings, Minimizer, Objective, OptimError, Report,
    StepRule,
};

/// Settings of [`Rprop`] (variant **iRprop+**, [IH2000] Fig. 3 adapted to minimisation).
///
/// Every parameter has its own step size `delta_j`. Each iteration, per parameter `j`:
/// - same gradient sign as last time: `delta_j = min(delta_j * eta_plus, step_max)`, step
///   `x_j -= sign(g_j) delta_j`;
/// - sign change: `delta_j = max(delta_j * eta_minus, step_min)`; if the value got worse than at the
///   previous iterate, undo the last step of `x_j` (the "+" backtracking); forget `g_j` (set 0);
/// - previous gradient zero: step `x_j -= sign(g_j) delta_j`.
///
/// A non-finite value (an infeasible point) returns to the last finite iterate, multiplies every
/// step by `eta_minus` and steps again from there.
///
/// Defaults are [RB1993]'s recommended values (`eta_plus` 1.2, `eta_minus` 0.5, `step_max` 50,
/// `step_min` 1e-6, `step_init` 0.1), with a budget of 100 iterations.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RpropConfig {
    /// Iteration budget; one iteration is one value+gradient evaluation (default: 100).
    pub max_iters: usize,
    /// Initial step size per parameter, in the parameter's units (default: 0.1, [RB1993]).
    pub step_init: f64,
    /// Smallest step size (default: 1e-6, [RB1993]).
    pub step_min: f64,
    /// Largest step size (default: 50, [RB1993]).
    pub step_max: f64,
    /// Step growth factor on agreeing gradient signs, > 1 (default: 1.2, [RB1993]).
    pub eta_plus: f64,
    /// Step shrink factor on a sign change, in (0, 1) (default: 0.5, [RB1993]).
    pub eta_minus: f64,
    /// Stop when every gradient component is at most this in magnitude (default: 1e-8).
    pub tol_grad: f64,
    /// Stop when the best value improved by at most this over the last
    /// [`super::VALUE_WINDOW`] iterations; 0 disables the test (default: 0).
    pub tol_value: f64,
    /// Record every evaluated point and its value in [`Report::path`] (default: false).
    pub record_path: bool,
}

impl Default for RpropConfig {
    fn default() -> Self {
        RpropConfig {
            max_iters: 100,
            step_init: 0.1,
            step_min: 1e-6,
            step_max: 50.0,
            eta_plus: 1.2,
            eta_minus: 0.5,
            tol_grad: 1e-8,
            tol_value: 0.0,
            record_path: false,
        }
    }
}

impl RpropConfig {
    /// Checks every setting; the error names the field to fix.
    pub fn validate(&self) -> Result<(), OptimError> {
        check(
            "step_min",
            self.step_min,
            self.step_min > 0.0,
            "must be > 0",
        )?;
        check(
            "step_max",
            self.step_max,
            self.step_max >= self.step_min,
            "must be >= step_min",
        )?;
        check(
            "step_init",
            self.step_init,
            self.step_init >= self.step_min && self.step_init <= self.step_max,
            "must lie in [step_min, step_max]",
        )?;
        check(
            "eta_plus",
            self.eta_plus,
            self.eta_plus > 1.0,
            "must be > 1",
        )?;
        check(
            "eta_minus",
            self.eta_minus,
            self.eta_minus > 0.0 && self.eta_minus < 1.0,
            "must lie in (0, 1)",
        )?;
        check_tolerances(self.tol_grad, self.tol_value)
    }
}

/// The iRprop+ minimiser ([IH2000]); see [`RpropConfig`].
#[derive(Debug, Clone, Default)]
pub struct Rprop(pub RpropConfig);

impl Rprop {
    /// A minimiser with checked settings.
    pub fn new(cfg: RpropConfig) -> Result<Self, OptimError> {
        cfg.validate()?;
        Ok(Rprop(cfg))
    }
}

struct IRpropPlus<'a> {
    cfg: &'a RpropConfig,
    step: Vec<f64>,
    g_prev: Vec<f64>,
    dx_prev: Vec<f64>,
    f_prev: f64,
}

fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl StepRule for IRpropPlus<'_> {
    fn accept(&mut self, x: &mut [f64], f: f64, g: &[f64]) {
        let c = self.cfg;
        let worse = self.f_prev.is_finite() && f > self.f_prev;
        for j in 0..x.len() {
            let s = g[j] * self.g_prev[j];
            if s > 0.0 {
                self.step[j] = (self.step[j] * c.eta_plus).min(c.step_max);
                let dx = -sign(g[j]) * self.step[j];
                x[j] += dx;
                self.dx_prev[j] = dx;
                self.g_prev[j] = g[j];
            } else if s < 0.0 {
                self.step[j] = (self.step[j] * c.eta_minus).max(c.step_min);
                if worse {
                    x[j] -= self.dx_prev[j];
                }
                self.dx_prev[j] = 0.0;
                self.g_prev[j] = 0.0;
            } else {
                let dx = -sign(g[j]) * self.step[j];
                x[j] += dx;
                self.dx_prev[j] = dx;
                self.g_prev[j] = g[j];
            }
        }
        self.f_prev = f;
    }

    fn reject(&mut self, x: &mut [f64], x_last: &[f64], g_last: &[f64]) {
        let c = self.cfg;
        for j in 0..x.len() {
            self.step[j] = (self.step[j] * c.eta_minus).max(c.step_min);
            let dx = -sign(g_last[j]) * self.step[j];
            x[j] = x_last[j] + dx;
            self.dx_prev[j] = dx;
            self.g_prev[j] = 0.0;
        }
    }
}

impl Minimizer for Rprop {
    fn minimize(&self, f: &mut dyn Objective, x0: &[f64]) -> Report {
        let c = &self.0;
        let n = x0.len();
        let mut rule = IRpropPlus {
            cfg: c,
            step: vec![c.step_init; n],
            g_prev: vec![0.0; n],
            dx_prev: vec![0.0; n],
            f_prev: f64::NAN,
        };
        let s = LoopSettings {
            max_iters: c.max_iters,
            tol_grad: c.tol_grad,
            tol_value: c.tol_value,
            record_path: c.record_path,
        };
        drive(f, x0, &s, &mut rule)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testfns::*;
    use super::super::Termination;
    use super::*;

    #[test]
    fn validate_rejects_bad_values() {
        assert!(RpropConfig::default().validate().is_ok());
        for bad in [
            RpropConfig {
                eta_plus: 1.0,
                ..Default::default()
            },
            RpropConfig {
                eta_minus: 1.0,
                ..Default::default()
            },
            RpropConfig {
                step_min: 0.0,
                ..Default::default()
            },
            RpropConfig {
                step_init: 100.0,
                ..Default::default()
            },
            RpropConfig {
                tol_grad: f64::NAN,
                ..Default::default()
            },
        ] {
            let e = Rprop::new(bad).unwrap_err().to_string();
            assert!(e.contains("invalid optimiser setting"), "{e}");
        }
    }

    #[test]
    fn solves_rosenbrock() {
        let r = Rprop(RpropConfig {
            max_iters: 2000,
            ..Default::default()
        })
        .minimize(&mut Rosenbrock, &[-1.2, 1.0]);
        assert!(r.value < 1e-3, "value {}", r.value);
        assert!(
            (r.x[0] - 1.0).abs() < 0.05 && (r.x[1] - 1.0).abs() < 0.1,
            "{:?}",
            r.x
        );
    }

    #[test]
    fn never_ends_above_start() {
        for x0 in [[-1.2, 1.0], [2.0, -1.0], [0.0, 3.0], [1.0, 1.0]] {
            let f0 = Rosenbrock.value_grad(&x0, &mut [0.0; 2]);
            let r = Rprop(RpropConfig {
                max_iters: 10,
                ..Default::default()
            })
            .minimize(&mut Rosenbrock, &x0);
            assert!(r.value <= f0);
        }
    }

    #[test]
    fn retreats_from_infeasible_points() {
        // Minimum at x0 = 2 lies behind a wall at x0 = 1: the optimiser must end near the wall,
        // feasible, never returning an infeasible point.
        let mut f = WalledSphere {
            c: vec![2.0, -1.0],
            wall: 1.0,
        };
        let cfg = RpropConfig {
            max_iters: 200,
            step_init: 0.5,
            ..Default::default()
        };
        let r = Rprop(cfg).minimize(&mut f, &[0.0, 0.0]);
        assert!(r.value.is_finite());
        assert!(r.x[0] <= 1.0 && r.x[0] > 0.99, "{:?}", r.x);
        assert!((r.x[1] + 1.0).abs() < 1e-4);
    }

    #[test]
    fn converges_on_gradient_tolerance() {
        let mut f = WalledSphere {
            c: vec![0.5],
            wall: 10.0,
        };
        let cfg = RpropConfig {
            max_iters: 1000,
            tol_grad: 1e-6,
            ..Default::default()
        };
        let r = Rprop(cfg).minimize(&mut f, &[0.0]);
        assert_eq!(r.termination, Termination::Converged);
        assert!(r.iters < 1000);
        assert!((r.x[0] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn converges_on_value_tolerance() {
        let cfg = RpropConfig {
            max_iters: 1000,
            tol_grad: 0.0,
            tol_value: 1e-3,
            ..Default::default()
        };
        let r = Rprop(cfg).minimize(&mut Rosenbrock, &[-1.2, 1.0]);
        assert_eq!(r.termination, Termination::Converged);
    }

    #[test]
    fn beats_gradient_descent_at_equal_budget_on_a_shallow_valley() {
        use super::super::{GradientDescent, GradientDescentConfig};
        // f = 0.01 (x - 3)^2 + 100 y^2: the steep direction caps the stable GD rate below 0.01,
        // so GD crawls along the shallow one; Rprop's steps ignore the gradient's magnitude.
        struct Valley;
        impl Objective for Valley {
            fn dim(&self) -> usize {
                2
            }
            fn value_grad(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
                g[0] = 0.02 * (x[0] - 3.0);
                g[1] = 200.0 * x[1];
                0.01 * (x[0] - 3.0).powi(2) + 100.0 * x[1] * x[1]
            }
        }
        let budget = 20;
        let r = Rprop(RpropConfig {
            max_iters: budget,
            ..Default::default()
        })
        .minimize(&mut Valley, &[0.0, 1.0]);
        let g = GradientDescent(GradientDescentConfig {
            max_iters: budget,
            learning_rate: 0.009,
            ..Default::default()
        })
        .minimize(&mut Valley, &[0.0, 1.0]);
        assert_eq!(r.evals, g.evals);
        assert!(r.value < g.value, "rprop {} gd {}", r.value, g.value);
    }
}
