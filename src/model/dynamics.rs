//! [`ForwardModel`] as [`Dynamics`]: mean, action Jacobian and variance over each output's kept
//! inputs, and the response at a fixed state ([`Dynamics::at_state`]) for action selection.

use super::output::OutputModel;
use super::ForwardModel;
use crate::dynamics::{ActionResponse, AtState, Dynamics};
use crate::gp::MeanSlice;

/// Up to this many kept inputs are gathered on the stack in the [`Dynamics`] hot path.
const STACK_INPUTS: usize = 32;

#[inline]
fn input_at(s: &[f64], a: &[f64], c: usize) -> f64 {
    if c < s.len() {
        s[c]
    } else {
        a[c - s.len()]
    }
}

impl ForwardModel {
    /// Runs `f` on output `om`'s kept inputs gathered from `(s, a)`, without allocating for up to
    /// `STACK_INPUTS` kept inputs.
    #[inline]
    fn with_kept<R>(om: &OutputModel, s: &[f64], a: &[f64], f: impl FnOnce(&[f64]) -> R) -> R {
        let k = om.kept.len();
        if k <= STACK_INPUTS {
            let mut buf = [0.0f64; STACK_INPUTS];
            for (b, &c) in buf.iter_mut().zip(&om.kept) {
                *b = input_at(s, a, c);
            }
            f(&buf[..k])
        } else {
            let v: Vec<f64> = om.kept.iter().map(|&c| input_at(s, a, c)).collect();
            f(&v)
        }
    }
}

/// Inputs are `[S, A]`: `state_dim = n_outputs`, `action_dim = n_inputs - n_outputs`. Each output
/// computes only its kept inputs; mean and Jacobian allocate nothing (for up to 32 kept inputs).
impl Dynamics for ForwardModel {
    fn state_dim(&self) -> usize {
        self.n_outputs()
    }
    fn action_dim(&self) -> usize {
        self.n_inputs().saturating_sub(self.n_outputs())
    }
    fn predict_mean(&self, s: &[f64], a: &[f64], mean: &mut [f64]) {
        for (om, m) in self.outputs.iter().zip(mean.iter_mut()) {
            *m = Self::with_kept(om, s, a, |x| om.gp.predict_mean(x));
        }
    }
    fn predict_mean_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        jac: &mut [f64],
    ) {
        let (sd, ad) = (s.len(), self.action_dim());
        jac[..self.n_outputs() * ad].fill(0.0);
        for (i, om) in self.outputs.iter().enumerate() {
            let mut g = [0.0f64; STACK_INPUTS];
            let k = om.kept.len();
            if k <= STACK_INPUTS {
                mean[i] = Self::with_kept(om, s, a, |x| om.gp.mean_grad(x, &mut g[..k]));
                for (kk, &c) in om.kept.iter().enumerate() {
                    if c >= sd {
                        jac[i * ad + (c - sd)] = g[kk];
                    }
                }
            } else {
                let mut gv = vec![0.0; k];
                mean[i] = Self::with_kept(om, s, a, |x| om.gp.mean_grad(x, &mut gv));
                for (kk, &c) in om.kept.iter().enumerate() {
                    if c >= sd {
                        jac[i * ad + (c - sd)] = gv[kk];
                    }
                }
            }
        }
    }
    fn at_state<'a>(&'a self, s: &'a [f64]) -> Box<dyn ActionResponse + 'a> {
        let sd = s.len();
        let a0 = vec![0.0; self.action_dim()];
        let outputs = self
            .outputs
            .iter()
            .map(|om| {
                let free: Vec<usize> = (0..om.kept.len()).filter(|&k| om.kept[k] >= sd).collect();
                if free.is_empty() {
                    let m = Self::with_kept(om, s, &a0, |x| om.gp.predict_mean(x));
                    Some(OutputAtState::Constant(m))
                } else if om.kept.len() > STACK_INPUTS {
                    // Beyond the stack buffers: the generic path below (any size, allocates).
                    None
                } else {
                    let slice = Self::with_kept(om, s, &a0, |x| om.gp.slice(&free, x));
                    let actions = free.iter().map(|&k| om.kept[k] - sd).collect();
                    Some(OutputAtState::Slice { slice, actions })
                }
            })
            .collect::<Option<Vec<_>>>();
        match outputs {
            Some(outputs) => Box::new(ForwardAtState {
                model: self,
                s,
                action_dim: self.action_dim(),
                outputs,
            }),
            None => Box::new(AtState { model: self, s }),
        }
    }
    fn predict_mean_var_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        jac: &mut [f64],
        var_jac: &mut [f64],
    ) {
        let (sd, ad) = (s.len(), self.action_dim());
        jac[..self.n_outputs() * ad].fill(0.0);
        var_jac[..self.n_outputs() * ad].fill(0.0);
        crate::gp::with_scratch(|scratch| {
            let (mut gm_stack, mut gv_stack) = ([0.0f64; STACK_INPUTS], [0.0f64; STACK_INPUTS]);
            let (mut gm_heap, mut gv_heap) = (Vec::new(), Vec::new());
            for (i, om) in self.outputs.iter().enumerate() {
                let k = om.kept.len();
                let (gm, gv) = if k <= STACK_INPUTS {
                    (&mut gm_stack[..k], &mut gv_stack[..k])
                } else {
                    gm_heap.resize(k, 0.0);
                    gv_heap.resize(k, 0.0);
                    (&mut gm_heap[..], &mut gv_heap[..])
                };
                let (m, v) =
                    Self::with_kept(om, s, a, |x| om.gp.mean_var_grad_with(x, gm, gv, scratch));
                mean[i] = m;
                var[i] = v;
                for (kk, &c) in om.kept.iter().enumerate() {
                    if c >= sd {
                        jac[i * ad + (c - sd)] = gm[kk];
                        var_jac[i * ad + (c - sd)] = gv[kk];
                    }
                }
            }
        });
    }
    fn predict_mean_var(&self, s: &[f64], a: &[f64], mean: &mut [f64], var: &mut [f64]) {
        crate::gp::with_scratch(|scratch| {
            for (i, om) in self.outputs.iter().enumerate() {
                let (m, v) = Self::with_kept(om, s, a, |x| om.gp.predict_with(x, scratch));
                mean[i] = m;
                var[i] = v;
            }
        });
    }
}

/// One output at a fixed state: a constant if none of its kept inputs is an action, else its
/// GP's mean over the kept action inputs.
enum OutputAtState {
    Constant(f64),
    Slice {
        slice: MeanSlice,
        /// Action index of each free input of `slice`.
        actions: Vec<usize>,
    },
}

/// [`ForwardModel`] at a fixed state ([`Dynamics::at_state`]): the kernels' state factors are
/// computed once, so each evaluation costs a distance over the kept action inputs and one `exp`
/// per sample and output.
struct ForwardAtState<'a> {
    /// The model and the state, for the variance (which does not factor like the mean).
    model: &'a ForwardModel,
    s: &'a [f64],
    action_dim: usize,
    outputs: Vec<OutputAtState>,
}

impl ActionResponse for ForwardAtState<'_> {
    fn mean_var_jacobian(
        &self,
        a: &[f64],
        mean: &mut [f64],
        var: &mut [f64],
        jac: &mut [f64],
        var_jac: &mut [f64],
    ) {
        self.model
            .predict_mean_var_action_jacobian(self.s, a, mean, var, jac, var_jac)
    }
    fn mean_jacobian(&self, a: &[f64], mean: &mut [f64], jac: &mut [f64]) {
        let ad = self.action_dim;
        jac[..self.outputs.len() * ad].fill(0.0);
        let (mut u, mut g) = ([0.0f64; STACK_INPUTS], [0.0f64; STACK_INPUTS]);
        for (i, o) in self.outputs.iter().enumerate() {
            match o {
                OutputAtState::Constant(m) => mean[i] = *m,
                OutputAtState::Slice { slice, actions } => {
                    let k = actions.len();
                    for (uk, &c) in u.iter_mut().zip(actions) {
                        *uk = a[c];
                    }
                    mean[i] = slice.mean_grad(&u[..k], &mut g[..k]);
                    for (&gk, &c) in g.iter().zip(actions) {
                        jac[i * ad + c] = gk;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_data::{names, sample};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn dynamics_matches_predict_and_jacobian_matches_central_diff() {
        // 2 states, 2 actions
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let x: Vec<Vec<f64>> = (0..40).map(|_| sample(&mut rng, 4)).collect();
        let y: Vec<Vec<f64>> = x
            .iter()
            .map(|r| vec![0.1 * r[0] + 0.05 * r[2], r[1] + 0.3 * (r[3] * 2.0).sin()])
            .collect();
        let m =
            ForwardModel::fit(&x, &y, names("x", 4), names("y", 2), Default::default()).unwrap();
        assert_eq!((m.state_dim(), m.action_dim()), (2, 2));
        let (s, a) = ([0.2, -0.1], [0.3, 0.4]);
        let (mut mean, mut jac, mut var, mut mean2) = ([0.0; 2], [0.0; 4], [0.0; 2], [0.0; 2]);
        m.predict_mean_action_jacobian(&s, &a, &mut mean, &mut jac);
        m.predict_mean_var(&s, &a, &mut mean2, &mut var);
        let (pm, pv) = m.predict(&[0.2, -0.1, 0.3, 0.4]);
        // Means computed along different paths agree up to rounding. Each sums N terms
        // `alpha_i k_i`; with the linear output's large `sf` the terms are large and cancel, so
        // the rounding scale is `sf sum |alpha_i|`, not the mean.
        let scale: Vec<f64> = (0..2)
            .map(|i| {
                let gp = m.gp(i);
                gp.signal_var() * gp.alpha().iter().map(|a| a.abs()).sum::<f64>()
            })
            .collect();
        for i in 0..2 {
            let tol = 1e-13 * (1.0 + scale[i]);
            assert!(
                (mean[i] - pm[i]).abs() <= tol,
                "out {i}: {} vs {}",
                mean[i],
                pm[i]
            );
            assert!(
                mean2[i] == pm[i] && var[i] == pv[i],
                "out {i}: same path, same bits"
            );
        }
        for j in 0..2 {
            // a linear effect is fitted with a large sf and tiny lambda: the mean carries
            // rounding noise ~1e-9, so the difference step must not be tiny
            let h = 1e-3;
            let (mut ap, mut am) = (a, a);
            ap[j] += h;
            am[j] -= h;
            let (mut mp, mut mm) = ([0.0; 2], [0.0; 2]);
            m.predict_mean(&s, &ap, &mut mp);
            m.predict_mean(&s, &am, &mut mm);
            for i in 0..2 {
                let fd = (mp[i] - mm[i]) / (2.0 * h);
                assert!(
                    (fd - jac[i * 2 + j]).abs() < 1e-4 * (1.0 + fd.abs()),
                    "out {i} act {j}: {fd} vs {}",
                    jac[i * 2 + j]
                );
            }
        }
        // the mean of output 0 depends on action 0, and output 1 on action 1
        assert!(jac[0].abs() > 0.01 && jac[3].abs() > 0.1);
        // The model at a fixed state (action selection's path) agrees with the direct one up to
        // rounding (same scale as above).
        let at = m.at_state(&s);
        for a in [a, [-0.7, 0.9], [1.5, -1.2]] {
            let (mut m1, mut j1, mut m2, mut j2) = ([0.0; 2], [0.0; 4], [0.0; 2], [0.0; 4]);
            m.predict_mean_action_jacobian(&s, &a, &mut m1, &mut j1);
            at.mean_jacobian(&a, &mut m2, &mut j2);
            for i in 0..2 {
                let tol = 1e-13 * (1.0 + scale[i]);
                assert!(
                    (m1[i] - m2[i]).abs() <= tol,
                    "out {i}: {m1:?} vs {m2:?}, tol {tol}"
                );
                for j in 0..2 {
                    let tol = tol * (1.0 + m.gp(i).inv_sq_lengthscales().iter().sum::<f64>());
                    let (u, v) = (j1[i * 2 + j], j2[i * 2 + j]);
                    assert!(
                        (u - v).abs() <= tol,
                        "out {i} act {j}: {u} vs {v}, tol {tol}"
                    );
                }
            }
        }
    }
}
