//! TEMPORARY stand-in for `crate::optim` (being written on branch wt-gp) with the announced API,
//! so that action selection can be built and tested before the merge. Removed at the merge.
#![allow(missing_docs)]
use serde::{Deserialize, Serialize};

pub trait Objective {
    fn dim(&self) -> usize;
    fn value_grad(&mut self, x: &[f64], grad: &mut [f64]) -> f64;
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RpropConfig {
    pub max_iters: usize,
    pub step_init: f64,
    pub step_min: f64,
    pub step_max: f64,
    pub eta_plus: f64,
    pub eta_minus: f64,
    pub tol_grad: f64,
    pub tol_value: f64,
    pub record_path: bool,
}
impl Default for RpropConfig {
    fn default() -> Self {
        Self {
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

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GradientDescentConfig {
    pub max_iters: usize,
    pub learning_rate: f64,
    pub tol_grad: f64,
    pub tol_value: f64,
    pub record_path: bool,
}
impl Default for GradientDescentConfig {
    fn default() -> Self {
        Self {
            max_iters: 100,
            learning_rate: 0.01,
            tol_grad: 1e-8,
            tol_value: 0.0,
            record_path: false,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    MaxIters,
    GradTol,
    ValueTol,
}

#[derive(Debug, Clone)]
pub struct Report {
    pub x: Vec<f64>,
    pub value: f64,
    pub iters: usize,
    pub evals: usize,
    pub termination: Termination,
    pub path: Vec<(Vec<f64>, f64)>,
}

pub trait Minimizer {
    fn minimize(&self, f: &mut dyn Objective, x0: &[f64]) -> Report;
}

pub struct Rprop(pub RpropConfig);
pub struct GradientDescent(pub GradientDescentConfig);

fn norm(g: &[f64]) -> f64 {
    g.iter().map(|v| v * v).sum::<f64>().sqrt()
}

impl Minimizer for Rprop {
    fn minimize(&self, f: &mut dyn Objective, x0: &[f64]) -> Report {
        let c = &self.0;
        let n = f.dim();
        let mut x = x0.to_vec();
        let mut g = vec![0.0; n];
        let mut gprev = vec![0.0; n];
        let mut step = vec![c.step_init; n];
        let mut v = f.value_grad(&x, &mut g);
        let mut evals = 1;
        let (mut bx, mut bv) = (x.clone(), v);
        let mut path = if c.record_path {
            vec![(x.clone(), v)]
        } else {
            vec![]
        };
        let mut iters = 0;
        let mut term = Termination::MaxIters;
        while iters < c.max_iters {
            if norm(&g) <= c.tol_grad {
                term = Termination::GradTol;
                break;
            }
            for j in 0..n {
                let p = g[j] * gprev[j];
                if p > 0.0 {
                    step[j] = (step[j] * c.eta_plus).min(c.step_max);
                } else if p < 0.0 {
                    step[j] = (step[j] * c.eta_minus).max(c.step_min);
                    g[j] = 0.0;
                }
                x[j] -= g[j].signum() * step[j] * (g[j] != 0.0) as u8 as f64;
            }
            gprev.copy_from_slice(&g);
            let vn = f.value_grad(&x, &mut g);
            evals += 1;
            iters += 1;
            if c.record_path {
                path.push((x.clone(), vn));
            }
            let dv = (v - vn).abs();
            v = vn;
            if v < bv {
                bv = v;
                bx.copy_from_slice(&x);
            }
            if dv < c.tol_value {
                term = Termination::ValueTol;
                break;
            }
        }
        Report {
            x: bx,
            value: bv,
            iters,
            evals,
            termination: term,
            path,
        }
    }
}

impl Minimizer for GradientDescent {
    fn minimize(&self, f: &mut dyn Objective, x0: &[f64]) -> Report {
        let c = &self.0;
        let n = f.dim();
        let mut x = x0.to_vec();
        let mut g = vec![0.0; n];
        let mut v = f.value_grad(&x, &mut g);
        let mut evals = 1;
        let (mut bx, mut bv) = (x.clone(), v);
        let mut path = if c.record_path {
            vec![(x.clone(), v)]
        } else {
            vec![]
        };
        let mut iters = 0;
        let mut term = Termination::MaxIters;
        while iters < c.max_iters {
            if norm(&g) <= c.tol_grad {
                term = Termination::GradTol;
                break;
            }
            for j in 0..n {
                x[j] -= c.learning_rate * g[j];
            }
            let vn = f.value_grad(&x, &mut g);
            evals += 1;
            iters += 1;
            if c.record_path {
                path.push((x.clone(), vn));
            }
            let dv = (v - vn).abs();
            v = vn;
            if v < bv {
                bv = v;
                bx.copy_from_slice(&x);
            }
            if dv < c.tol_value {
                term = Termination::ValueTol;
                break;
            }
        }
        Report {
            x: bx,
            value: bv,
            iters,
            evals,
            termination: term,
            path,
        }
    }
}
