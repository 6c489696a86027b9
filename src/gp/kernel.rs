//! The paper's squared-exponential ARD kernel ([Paper] Eq. 4).

use serde::{Deserialize, Serialize};

/// Squared-exponential kernel with one inverse squared length scale per input ([Paper] Eq. 4):
///
/// `k(x, x') = sf * exp(-sum_j lambda_j (x_j - x'_j)^2 / 2)`  (+ `sn^2` on the diagonal of the
/// training covariance, added by [`super::ExactGp`]).
///
/// `sf` (`signal_var`) is **not squared** (it is the prior variance of the latent function), and
/// `lambda_j` (`inv_sq_lengthscales`) is `1 / l_j^2` for a length scale `l_j`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SqExpArd {
    /// `sf`, the prior variance of the latent function (units of the output squared).
    pub signal_var: f64,
    /// `lambda_j = 1 / l_j^2`, per input (units: 1 / input unit squared).
    pub inv_sq_lengthscales: Vec<f64>,
}

impl SqExpArd {
    /// Number of inputs.
    pub fn dim(&self) -> usize {
        self.inv_sq_lengthscales.len()
    }

    /// `sum_j lambda_j (a_j - b_j)^2`.
    #[inline]
    pub fn sq_dist(&self, a: &[f64], b: &[f64]) -> f64 {
        let mut r = 0.0;
        for ((ai, bi), li) in a.iter().zip(b).zip(&self.inv_sq_lengthscales) {
            let d = ai - bi;
            r += li * d * d;
        }
        r
    }

    /// `k(a, b)` without the noise term.
    #[inline]
    pub fn k(&self, a: &[f64], b: &[f64]) -> f64 {
        self.signal_var * (-0.5 * self.sq_dist(a, b)).exp()
    }

    /// `dk(a, b) / da_j = -lambda_j (a_j - b_j) k(a, b)`, written into `grad`; returns `k(a, b)`.
    pub fn k_grad_a(&self, a: &[f64], b: &[f64], grad: &mut [f64]) -> f64 {
        let k = self.k(a, b);
        for j in 0..a.len() {
            grad[j] = -self.inv_sq_lengthscales[j] * (a[j] - b[j]) * k;
        }
        k
    }

    /// The covariance matrix of the rows of `x` (row-major `n x d`), without noise.
    pub fn matrix(&self, x: &[f64], n: usize) -> Vec<f64> {
        let d = self.dim();
        let mut k = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let v = self.k(&x[i * d..(i + 1) * d], &x[j * d..(j + 1) * d]);
                k[i * n + j] = v;
                k[j * n + i] = v;
            }
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn kern(d: usize, l: f64) -> SqExpArd {
        SqExpArd {
            signal_var: 1.7,
            inv_sq_lengthscales: (0..d).map(|j| l * (1.0 + j as f64)).collect(),
        }
    }

    #[test]
    fn value_at_zero_distance_is_signal_var() {
        let k = kern(3, 0.5);
        assert_eq!(k.k(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 1.7);
        // sf is not squared, lambda is an inverse squared length scale
        let k1 = SqExpArd {
            signal_var: 2.0,
            inv_sq_lengthscales: vec![4.0],
        };
        assert!((k1.k(&[0.0], &[0.5]) - 2.0 * (-0.5f64 * 4.0 * 0.25).exp()).abs() < 1e-15);
    }

    #[test]
    fn input_gradient_matches_central_difference() {
        let k = kern(3, 0.7);
        let (a, b) = ([0.3, -0.2, 0.9], [0.1, 0.4, 0.5]);
        let mut g = [0.0; 3];
        k.k_grad_a(&a, &b, &mut g);
        for j in 0..3 {
            let h = 1e-6;
            let (mut ap, mut am) = (a, a);
            ap[j] += h;
            am[j] -= h;
            let fd = (k.k(&ap, &b) - k.k(&am, &b)) / (2.0 * h);
            assert!((fd - g[j]).abs() < 1e-8);
        }
    }

    proptest! {
        #[test]
        fn kernel_matrix_is_symmetric_and_psd(
            pts in proptest::collection::vec(proptest::collection::vec(-3.0f64..3.0, 3), 2..8),
            l in 0.05f64..5.0,
            w in proptest::collection::vec(-1.0f64..1.0, 8),
        ) {
            let k = kern(3, l);
            let n = pts.len();
            let x: Vec<f64> = pts.concat();
            let m = k.matrix(&x, n);
            for i in 0..n { for j in 0..n { prop_assert_eq!(m[i * n + j], m[j * n + i]); } }
            // w^T K w >= 0 (up to rounding)
            let mut q = 0.0;
            for i in 0..n { for j in 0..n { q += w[i] * m[i * n + j] * w[j]; } }
            prop_assert!(q >= -1e-10 * n as f64, "w^T K w = {}", q);
        }
    }
}
