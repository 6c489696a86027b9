//! The action cost of [Paper] Eq. (6) and its exact gradient (Eq. 8, corrected).
//!
//! With the state `S = [q, qdot]`, the model `dS = F(S, A)` and a target `S*`:
//!
//! ```text
//! S_hat = S + F(S, A)                                  (the predicted next state)
//! C(A)  = (S_hat - S*)^T W (S_hat - S*),  W = diag(w)   ([Paper] Eq. 6)
//! dC/da_j = sum_i 2 w_i (S_hat_i - S*_i) dF_i/da_j
//! ```
//!
//! The paper's Eq. (6) writes `S_t`; it means the predicted next state ([Paper] Sec. III-B).
//! **Deviation from [Paper]:** Eq. (8) drops the factor 2 and writes `(S* - S)`, i.e. the negated
//! half-gradient; we use the exact gradient of the cost we minimise, checked against central
//! differences by `cost_grad_matches_central_diff` (here) and
//! `control::select_gradient_matches_central_diff` (tests/control.rs, through the squash).

/// The diagonal of `W` over `S = [q, qdot]`: `position_weight` for the first `state_dim / 2`
/// entries, `velocity_weight` for the rest ([Paper] Sec. IV-A: 1 and 0.1).
pub fn state_weights(state_dim: usize, position_weight: f64, velocity_weight: f64) -> Vec<f64> {
    let nq = state_dim / 2;
    (0..state_dim)
        .map(|i| {
            if i < nq {
                position_weight
            } else {
                velocity_weight
            }
        })
        .collect()
}

/// `C = sum_i w_i (s_i + ds_i - target_i)^2` ([Paper] Eq. 6) for a predicted change `ds`.
#[inline]
pub fn cost(s: &[f64], ds: &[f64], target: &[f64], w: &[f64]) -> f64 {
    debug_assert!(s.len() == ds.len() && s.len() == target.len() && s.len() == w.len());
    let mut c = 0.0;
    for i in 0..s.len() {
        let e = s[i] + ds[i] - target[i];
        c += w[i] * e * e;
    }
    c
}

/// The cost and its gradient with respect to the action: `grad_a[j] = dC/da_j =
/// sum_i 2 w_i (S_hat_i - S*_i) jac[i * na + j]`, where `jac` is the row-major Jacobian
/// `dF/dA` (`state_dim x na`) from [`crate::dynamics::Dynamics::predict_mean_action_jacobian`].
/// Returns `C`.
#[inline]
pub fn cost_grad_action(
    s: &[f64],
    ds: &[f64],
    jac: &[f64],
    target: &[f64],
    w: &[f64],
    grad_a: &mut [f64],
) -> f64 {
    let na = grad_a.len();
    debug_assert_eq!(jac.len(), s.len() * na);
    grad_a.iter_mut().for_each(|g| *g = 0.0);
    let mut c = 0.0;
    for i in 0..s.len() {
        let e = s[i] + ds[i] - target[i];
        c += w[i] * e * e;
        let r = 2.0 * w[i] * e;
        if r != 0.0 {
            let row = &jac[i * na..(i + 1) * na];
            for j in 0..na {
                grad_a[j] += r * row[j];
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A nonlinear map ds = F(a) with an analytic Jacobian, standing in for a model.
    fn f(a: &[f64], ds: &mut [f64], jac: &mut [f64]) {
        // 4 outputs, 2 actions.
        ds[0] = (a[0]).sin() + 0.3 * a[1];
        ds[1] = a[0] * a[1];
        ds[2] = (0.5 * a[1]).tanh();
        ds[3] = a[0] * a[0] - a[1];
        jac.copy_from_slice(&[
            a[0].cos(),
            0.3, //
            a[1],
            a[0], //
            0.0,
            0.5 * (1.0 - (0.5 * a[1]).tanh().powi(2)), //
            2.0 * a[0],
            -1.0,
        ]);
    }

    #[test]
    fn cost_grad_matches_central_diff() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let w = state_weights(4, 1.0, 0.1);
        for _ in 0..50 {
            let s: Vec<f64> = (0..4).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let t: Vec<f64> = (0..4).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let a: Vec<f64> = (0..2).map(|_| rng.gen_range(-2.0..2.0)).collect();
            let (mut ds, mut jac, mut g) = (vec![0.0; 4], vec![0.0; 8], vec![0.0; 2]);
            f(&a, &mut ds, &mut jac);
            let c = cost_grad_action(&s, &ds, &jac, &t, &w, &mut g);
            assert!((c - cost(&s, &ds, &t, &w)).abs() < 1e-14);
            for j in 0..2 {
                let h = 1e-6;
                let (mut ap, mut am) = (a.clone(), a.clone());
                ap[j] += h;
                am[j] -= h;
                let (mut dp, mut dm, mut jj) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 8]);
                f(&ap, &mut dp, &mut jj);
                f(&am, &mut dm, &mut jj);
                let fd = (cost(&s, &dp, &t, &w) - cost(&s, &dm, &t, &w)) / (2.0 * h);
                assert!(
                    (fd - g[j]).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "j={j}: fd {fd} vs {}",
                    g[j]
                );
            }
        }
    }

    #[test]
    fn weights_split_positions_and_velocities() {
        assert_eq!(state_weights(4, 1.0, 0.1), vec![1.0, 1.0, 0.1, 0.1]);
    }
}
