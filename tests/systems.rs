//! Closed-form test systems `dS = F(S, A)` with analytic action Jacobians, shared by the
//! integration tests (`tests/control.rs`) and the benchmarks (`benches/control.rs`, through
//! `#[path]`), so both measure the same systems.
#![allow(dead_code)] // each user takes what it needs

use sensorimotor::dynamics::Dynamics;

/// Per joint a damped double integrator with a coupled inverse mass matrix, integrated with
/// semi-implicit Euler over `dt`: `qdd = Minv tau - b qd`, `v' = v + dt qdd`, `q' = q + dt v'`.
/// `Minv = diag(1 / m_j) + coupling` off the diagonal.
pub struct Coupled {
    pub n: usize,
    pub dt: f64,
    pub minv: Vec<f64>,
    pub damping: f64,
}

impl Coupled {
    pub fn new(n: usize) -> Self {
        let mut minv = vec![0.0; n * n];
        for j in 0..n {
            for k in 0..n {
                minv[j * n + k] = if j == k {
                    1.0 / (1.0 + 0.2 * j as f64)
                } else {
                    0.05
                };
            }
        }
        Self {
            n,
            dt: 0.1,
            minv,
            damping: 0.5,
        }
    }

    fn qdd(&self, s: &[f64], a: &[f64], j: usize) -> f64 {
        let n = self.n;
        (0..n).map(|k| self.minv[j * n + k] * a[k]).sum::<f64>() - self.damping * s[n + j]
    }
}

impl Dynamics for Coupled {
    fn state_dim(&self) -> usize {
        2 * self.n
    }
    fn action_dim(&self) -> usize {
        self.n
    }
    fn predict_mean(&self, s: &[f64], a: &[f64], mean: &mut [f64]) {
        let (n, dt) = (self.n, self.dt);
        for j in 0..n {
            let qdd = self.qdd(s, a, j);
            let v1 = s[n + j] + dt * qdd;
            mean[j] = dt * v1;
            mean[n + j] = dt * qdd;
        }
    }
    fn predict_mean_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        jac: &mut [f64],
    ) {
        self.predict_mean(s, a, mean);
        let (n, dt) = (self.n, self.dt);
        for j in 0..n {
            for k in 0..n {
                jac[j * n + k] = dt * dt * self.minv[j * n + k];
                jac[(n + j) * n + k] = dt * self.minv[j * n + k];
            }
        }
    }
    fn predict_mean_var(&self, s: &[f64], a: &[f64], mean: &mut [f64], var: &mut [f64]) {
        self.predict_mean(s, a, mean);
        let q2: f64 = s[..self.n].iter().map(|q| q * q).sum();
        var.iter_mut().for_each(|v| *v = 1e-4 * (1.0 + q2));
    }
}

/// A nonlinear 2-joint-style system: saturating actuators, cross-coupling through `sin`,
/// gravity `-g sin(q)` and viscous damping; semi-implicit Euler over `dt`.
/// `qdd_j = sat_j(a_j) + 0.8 sin(a_k) (k the next joint) - g sin(q_j) - b qd_j`,
/// `sat_j(a) = 4 tanh(a / 4)`.
pub struct Nonlinear {
    pub n: usize,
    pub dt: f64,
}

impl Nonlinear {
    fn qdd_and_grad(&self, s: &[f64], a: &[f64], j: usize, grad: &mut [f64]) -> f64 {
        let n = self.n;
        let k = (j + 1) % n;
        grad.iter_mut().for_each(|g| *g = 0.0);
        let t = (a[j] / 4.0).tanh();
        grad[j] += 1.0 - t * t;
        let mut qdd = 4.0 * t - 3.0 * s[j].sin() - 0.4 * s[n + j];
        if k != j {
            qdd += 0.8 * a[k].sin();
            grad[k] += 0.8 * a[k].cos();
        }
        qdd
    }
}

impl Dynamics for Nonlinear {
    fn state_dim(&self) -> usize {
        2 * self.n
    }
    fn action_dim(&self) -> usize {
        self.n
    }
    fn predict_mean(&self, s: &[f64], a: &[f64], mean: &mut [f64]) {
        let mut g = vec![0.0; self.n];
        for j in 0..self.n {
            let qdd = self.qdd_and_grad(s, a, j, &mut g);
            let v1 = s[self.n + j] + self.dt * qdd;
            mean[j] = self.dt * v1;
            mean[self.n + j] = self.dt * qdd;
        }
    }
    fn predict_mean_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        jac: &mut [f64],
    ) {
        let (n, dt) = (self.n, self.dt);
        let mut g = vec![0.0; n];
        for j in 0..n {
            let qdd = self.qdd_and_grad(s, a, j, &mut g);
            let v1 = s[n + j] + dt * qdd;
            mean[j] = dt * v1;
            mean[n + j] = dt * qdd;
            for k in 0..n {
                jac[j * n + k] = dt * dt * g[k];
                jac[(n + j) * n + k] = dt * g[k];
            }
        }
    }
    fn predict_mean_var(&self, s: &[f64], a: &[f64], mean: &mut [f64], var: &mut [f64]) {
        self.predict_mean(s, a, mean);
        var.iter_mut().for_each(|v| *v = 1e-4);
    }
}
