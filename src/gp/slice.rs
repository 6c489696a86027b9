//! The GP's posterior mean as a function of some of its inputs, the others held fixed.
//!
//! Action selection evaluates the mean and its gradient some fifty times at one state and
//! different actions. With the squared-exponential ARD kernel the fixed inputs' part of every
//! kernel value factors out, `k(x, X_i) = sf e^{-c_i/2} e^{-r_i(u)/2}` with `c_i` over the fixed
//! inputs and `r_i` over the free ones `u`, so it is computed once. What is left per evaluation
//! is a distance over the free inputs (a few), one `exp` per sample and two dot products, all
//! over contiguous columns.

use super::vexp::{exp_body, exp_in_place, madd};
use super::ExactGp;

/// `mu(u) = sum_i w_i e^{-r_i(u)/2}` with `w_i = alpha_i sf e^{-c_i/2}`: the posterior mean of an
/// [`ExactGp`] over its free inputs, the others fixed ([`ExactGp::slice`]).
#[derive(Debug, Clone)]
pub struct MeanSlice {
    n: usize,
    /// `lambda_j` of each free input.
    lambda: Vec<f64>,
    /// Training inputs of the free dimensions, column-major: column `j` is `cols[j*n..(j+1)*n]`.
    cols: Vec<f64>,
    /// `alpha_i sf e^{-c_i/2}`.
    w: Vec<f64>,
}

impl ExactGp {
    /// The posterior mean with every input except `free` fixed at its value in `x` (the values
    /// of `x` at `free` are ignored). `free` are distinct input indices, each `< dim()`.
    ///
    /// # Panics
    /// If `x.len() != dim()`, or an index in `free` is out of range or repeated.
    pub fn slice(&self, free: &[usize], x: &[f64]) -> MeanSlice {
        let d = self.dim();
        assert_eq!(x.len(), d, "ExactGp::slice: query length");
        assert!(
            free.iter().all(|&j| j < d),
            "ExactGp::slice: free index out of range"
        );
        assert!(
            free.iter().enumerate().all(|(k, j)| !free[..k].contains(j)),
            "ExactGp::slice: repeated free index"
        );
        let n = self.n_samples();
        let lam = self.inv_sq_lengthscales();
        let fixed: Vec<usize> = (0..d).filter(|j| !free.contains(j)).collect();
        let mut w = vec![0.0; n];
        for (i, wi) in w.iter_mut().enumerate() {
            let xi = self.train_input(i);
            let c: f64 = fixed
                .iter()
                .map(|&j| {
                    let e = x[j] - xi[j];
                    lam[j] * e * e
                })
                .sum();
            *wi = -0.5 * c;
        }
        exp_in_place(&mut w);
        let sf = self.signal_var();
        for (wi, a) in w.iter_mut().zip(self.alpha()) {
            *wi *= sf * a;
        }
        let mut cols = Vec::with_capacity(free.len() * n);
        for &j in free {
            cols.extend((0..n).map(|i| self.train_input(i)[j]));
        }
        MeanSlice {
            n,
            lambda: free.iter().map(|&j| lam[j]).collect(),
            cols,
            w,
        }
    }
}

impl MeanSlice {
    /// Number of free inputs.
    pub fn dim(&self) -> usize {
        self.lambda.len()
    }

    /// The mean at free inputs `u` and its gradient with respect to them (written into
    /// `grad[..dim()]`): `dmu/du_j = lambda_j sum_i (X_ij - u_j) w_i e^{-r_i/2}`. Allocates
    /// nothing after the first call on a thread.
    pub fn mean_grad(&self, u: &[f64], grad: &mut [f64]) -> f64 {
        assert_eq!(u.len(), self.dim(), "MeanSlice::mean_grad: input length");
        super::with_scratch(|e| {
            e.resize(self.n, 0.0);
            #[cfg(target_arch = "x86_64")]
            {
                if super::linalg::simd_available() {
                    // SAFETY: the CPU supports AVX2 and FMA (checked above).
                    return unsafe { self.mean_grad_avx2(u, grad, e) };
                }
            }
            self.mean_grad_body::<false>(u, grad, e)
        })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn mean_grad_avx2(&self, u: &[f64], grad: &mut [f64], e: &mut [f64]) -> f64 {
        self.mean_grad_body::<true>(u, grad, e)
    }

    #[inline(always)]
    fn mean_grad_body<const FMA: bool>(&self, u: &[f64], grad: &mut [f64], e: &mut [f64]) -> f64 {
        let n = self.n;
        if self.lambda.is_empty() {
            return sum(&self.w);
        }
        // e_i = -r_i / 2, the first free input initialising it
        for (j, (&lam, &uj)) in self.lambda.iter().zip(u).enumerate() {
            let col = &self.cols[j * n..(j + 1) * n];
            let h = -0.5 * lam;
            if j == 0 {
                for (ei, &xij) in e.iter_mut().zip(col) {
                    let d = xij - uj;
                    *ei = h * (d * d);
                }
            } else {
                for (ei, &xij) in e.iter_mut().zip(col) {
                    let d = xij - uj;
                    *ei = madd::<FMA>(h, d * d, *ei);
                }
            }
        }
        exp_body::<FMA>(e);
        let m = scale_and_sum(e, &self.w);
        for (j, (&lam, &uj)) in self.lambda.iter().zip(u).enumerate() {
            let col = &self.cols[j * n..(j + 1) * n];
            // sum_i (X_ij - u_j) e_i directly: `dot(col, e) - u_j m` cancels when the inputs sit
            // far from 0
            grad[j] = lam * centred_dot(col, uj, e);
        }
        m
    }
}

/// Sum with four accumulators (so it vectorises; the order is fixed, so results are too).
#[inline(always)]
fn sum(v: &[f64]) -> f64 {
    let c = v.chunks_exact(4);
    let rest: f64 = c.remainder().iter().sum();
    let mut acc = [0.0f64; 4];
    for x in c {
        for k in 0..4 {
            acc[k] += x[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

/// `sum_i (x_i - c) e_i`, four accumulators, fixed order.
#[inline(always)]
fn centred_dot(x: &[f64], c: f64, e: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (cx, ce) = (x.chunks_exact(4), e.chunks_exact(4));
    let rest: f64 = cx
        .remainder()
        .iter()
        .zip(ce.remainder())
        .map(|(xi, ei)| (xi - c) * ei)
        .sum();
    for (xs, es) in cx.zip(ce) {
        for k in 0..4 {
            acc[k] += (xs[k] - c) * es[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

/// `e_i *= w_i`, returning `sum_i e_i` (four accumulators, fixed order).
#[inline(always)]
fn scale_and_sum(e: &mut [f64], w: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut ce = e.chunks_exact_mut(4);
    let mut cw = w.chunks_exact(4);
    for (x, y) in (&mut ce).zip(&mut cw) {
        for k in 0..4 {
            x[k] *= y[k];
            acc[k] += x[k];
        }
    }
    let mut rest = 0.0;
    for (x, y) in ce.into_remainder().iter_mut().zip(cw.remainder()) {
        *x *= y;
        rest += *x;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest
}

#[cfg(test)]
mod tests {
    use crate::gp::{ExactGp, Hyperparams};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn slice_matches_the_full_mean_and_gradient() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (n, d) = (137, 7);
        let x: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..d).map(|_| rng.gen_range(-1.0..1.0)).collect())
            .collect();
        let y: Vec<f64> = x.iter().map(|r| (r[0] * 2.0).sin() + r[5] * r[6]).collect();
        let hyp = Hyperparams {
            signal_var: 1.3,
            noise_std: 0.05,
            inv_sq_lengthscales: (0..d).map(|j| 0.5 + j as f64).collect(),
        };
        let gp = ExactGp::new(&x, &y, hyp).unwrap();
        for free in [
            vec![5usize, 6],
            vec![0],
            vec![6, 1, 3],
            vec![],
            (0..d).collect(),
        ] {
            let q: Vec<f64> = (0..d).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let s = gp.slice(&free, &q);
            for _ in 0..5 {
                let u: Vec<f64> = free.iter().map(|_| rng.gen_range(-1.5..1.5)).collect();
                let mut full = q.clone();
                for (k, &j) in free.iter().enumerate() {
                    full[j] = u[k];
                }
                let mut g_full = vec![0.0; d];
                let m_full = gp.mean_grad(&full, &mut g_full);
                let mut g = vec![0.0; free.len()];
                let m = s.mean_grad(&u, &mut g);
                assert!(
                    (m - m_full).abs() <= 1e-12 * (1.0 + m_full.abs()),
                    "{m} vs {m_full}"
                );
                for (k, &j) in free.iter().enumerate() {
                    assert!(
                        (g[k] - g_full[j]).abs() <= 1e-11 * (1.0 + g_full[j].abs()),
                        "free {free:?}: d/dx{j} {} vs {}",
                        g[k],
                        g_full[j]
                    );
                }
            }
        }
    }

    #[test]
    fn gradient_keeps_its_precision_far_from_the_origin() {
        // Inputs and queries with a large common offset: the gradient must not lose digits to
        // cancellation (it sums (X_ij - u_j) e_i, not X_ij e_i - u_j sum e_i).
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let (n, d, off) = (60, 3, 1000.0);
        let x: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..d).map(|_| off + rng.gen_range(-1.0..1.0)).collect())
            .collect();
        let y: Vec<f64> = x
            .iter()
            .map(|r| (r[0] - off).sin() + (r[2] - off))
            .collect();
        let hyp = Hyperparams {
            signal_var: 1.0,
            noise_std: 0.05,
            inv_sq_lengthscales: vec![2.0; d],
        };
        let gp = ExactGp::new(&x, &y, hyp).unwrap();
        let q: Vec<f64> = (0..d).map(|_| off + rng.gen_range(-1.0..1.0)).collect();
        let s = gp.slice(&[0, 2], &q);
        let u = [off + 0.3, off - 0.4];
        let full = [u[0], q[1], u[1]];
        let mut g_full = vec![0.0; d];
        gp.mean_grad(&full, &mut g_full);
        let mut g = [0.0; 2];
        s.mean_grad(&u, &mut g);
        for (k, j) in [(0, 0), (1, 2)] {
            let rel = (g[k] - g_full[j]).abs() / g_full[j].abs().max(1e-300);
            assert!(
                rel <= 1e-12,
                "d/dx{j}: {} vs {} (rel {rel:e})",
                g[k],
                g_full[j]
            );
        }
    }

    #[test]
    #[should_panic(expected = "repeated free index")]
    fn repeated_free_index_is_rejected() {
        let x = vec![vec![0.0, 1.0], vec![1.0, 0.0]];
        let gp = ExactGp::new(
            &x,
            &[0.0, 1.0],
            Hyperparams {
                signal_var: 1.0,
                noise_std: 0.1,
                inv_sq_lengthscales: vec![1.0, 1.0],
            },
        )
        .unwrap();
        let _ = gp.slice(&[1, 1], &[0.0, 0.0]);
    }
}
