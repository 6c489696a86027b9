//! Log marginal likelihood and its analytic gradient in log-hyperparameters ([RW2006] Eq. 5.8-5.9).
//!
//! `log p(y | X, Theta) = -y^T alpha / 2 - sum_i ln L_ii - n ln(2 pi) / 2`, `alpha = K^-1 y`
//! ([RW2006] Alg. 2.1), and `d log p / d theta = tr((alpha alpha^T - K^-1) dK/dtheta) / 2`
//! ([RW2006] Eq. 5.9). For `theta = (ln sf, ln sn, ln lambda_j)`:
//! - `dK/d ln sf = Kf` (the noise-free part),
//! - `dK/d ln sn = 2 sn^2 I`,
//! - `dK_ab/d ln lambda_j = -lambda_j (x_aj - x_bj)^2 Kf_ab / 2`.
//!
//! The data are used in their own units (zero-mean prior, no standardisation), so the value is
//! directly comparable with any other GP library on the same data.

use super::linalg::{
    cholesky_in_place, dot, inverse_from_cholesky, solve_lower_in_place, solve_upper_t_in_place,
};
use super::vexp::{exp_body, madd};
use crate::optim::Objective;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Reusable buffers for repeated evaluations on one training set. The inputs are stored by
/// dimension (`x_j` contiguous), and the kernel and gradient loops run row by row over the pairs
/// `(a, b < a)` of the lower triangle, recomputing `(x_aj - x_bj)^2` where they need it: storing
/// every pair's squared differences (`N^2 D / 2` values, 9.6 MB at N = 400, D = 15) makes both
/// loops stream that array from memory, which costs more than the subtraction.
#[derive(Debug, Clone)]
pub struct LmlWorkspace {
    n: usize,
    d: usize,
    /// The inputs by dimension: `xt[j * n + a] = x_aj`.
    xt: Vec<f64>,
    /// `lambda_j` of the current evaluation.
    lam: Vec<f64>,
    /// Per pair `p = a (a - 1) / 2 + b` (`a > b`): `w = (alpha_a alpha_b - Kinv_ab) Kf_ab`.
    buf: Vec<f64>,
    /// Per pair: `Kf_ab`.
    kf: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    kinv: Vec<f64>,
    alpha: Vec<f64>,
}

impl LmlWorkspace {
    /// Workspace for the rows of `x` (row-major `n x d`).
    pub fn new(x: &[f64], n: usize, d: usize) -> Self {
        let pairs = n * n.saturating_sub(1) / 2;
        let mut xt = vec![0.0; n * d];
        for a in 0..n {
            for j in 0..d {
                xt[j * n + a] = x[a * d + j];
            }
        }
        LmlWorkspace {
            n,
            d,
            xt,
            lam: vec![0.0; d],
            buf: vec![0.0; pairs],
            kf: vec![0.0; pairs],
            l: vec![0.0; n * n],
            u: vec![0.0; n * n],
            kinv: vec![0.0; n * n],
            alpha: vec![0.0; n],
        }
    }

    /// The log marginal likelihood at log-hyperparameters `theta = [ln sf, ln sn, ln lambda..]`,
    /// and, if `grad` is given, its gradient with respect to `theta`. Returns `-inf` if `K` is not
    /// numerically positive definite.
    pub fn lml(&mut self, y: &[f64], theta: &[f64], grad: Option<&mut [f64]>) -> f64 {
        debug_assert_eq!(theta.len(), self.d + 2);
        #[cfg(target_arch = "x86_64")]
        {
            if super::linalg::simd_available() {
                // SAFETY: the CPU supports AVX2 and FMA (checked above).
                return unsafe { self.lml_avx2(y, theta, grad) };
            }
        }
        self.lml_body::<false>(y, theta, grad)
    }

    /// [`LmlWorkspace::lml`] compiled for AVX2 and FMA (the row loops vectorise).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn lml_avx2(&mut self, y: &[f64], theta: &[f64], grad: Option<&mut [f64]>) -> f64 {
        self.lml_body::<true>(y, theta, grad)
    }

    #[inline(always)]
    fn lml_body<const FMA: bool>(
        &mut self,
        y: &[f64],
        theta: &[f64],
        grad: Option<&mut [f64]>,
    ) -> f64 {
        let (n, d) = (self.n, self.d);
        let sf = theta[0].exp();
        let sn2 = (2.0 * theta[1]).exp();
        for (l, t) in self.lam.iter_mut().zip(&theta[2..]) {
            *l = t.exp();
        }
        // K = Kf + sn^2 I, lower triangle, row-major; Kf_ab = sf exp(-r_ab / 2),
        // r_ab = sum_j lambda_j (x_aj - x_bj)^2
        for a in 0..n {
            let p0 = a * a.saturating_sub(1) / 2;
            let row = &mut self.l[a * n..a * n + a];
            row.fill(0.0);
            for (j, &lam) in self.lam.iter().enumerate() {
                let xj = &self.xt[j * n..j * n + a];
                let xa = self.xt[j * n + a];
                for (r, &xb) in row.iter_mut().zip(xj) {
                    let t = xb - xa;
                    *r = madd::<FMA>(lam, t * t, *r);
                }
            }
            for r in row.iter_mut() {
                *r *= -0.5;
            }
            exp_body::<FMA>(row);
            for r in row.iter_mut() {
                *r *= sf;
            }
            self.kf[p0..p0 + a].copy_from_slice(row);
            self.l[a * n + a] = sf + sn2;
        }
        // [RW2006] Alg. 2.1 line 2: L = chol(K)
        if !cholesky_in_place(&mut self.l, n) {
            return f64::NEG_INFINITY;
        }
        // line 3: alpha = L^T \ (L \ y)
        self.alpha.copy_from_slice(y);
        solve_lower_in_place(&self.l, n, &mut self.alpha);
        solve_upper_t_in_place(&self.l, n, &mut self.alpha);
        let mut logdet_half = 0.0;
        for i in 0..n {
            logdet_half += self.l[i * n + i].ln();
        }
        // line 7
        let lml = -0.5 * dot(y, &self.alpha) - logdet_half - 0.5 * n as f64 * LN_2PI;
        if !lml.is_finite() {
            return f64::NEG_INFINITY;
        }
        if let Some(g) = grad {
            // [RW2006] Eq. 5.9 with W = alpha alpha^T - K^-1
            inverse_from_cholesky(&self.l, n, &mut self.u, &mut self.kinv);
            let al = &self.alpha;
            let mut tr_w = 0.0;
            for i in 0..n {
                tr_w += al[i] * al[i] - self.kinv[i * n + i];
            }
            g[2..].fill(0.0);
            let mut g_sf_off = 0.0;
            for a in 0..n {
                let p0 = a * a.saturating_sub(1) / 2;
                let (w, kf) = (&mut self.buf[p0..p0 + a], &self.kf[p0..p0 + a]);
                let kinv_row = &self.kinv[a * n..a * n + a];
                for b in 0..a {
                    w[b] = (al[a] * al[b] - kinv_row[b]) * kf[b];
                }
                g_sf_off += sum4(w);
                for j in 0..d {
                    let xj = &self.xt[j * n..j * n + a];
                    g[2 + j] += weighted_sq_diff_sum::<FMA>(w, xj, self.xt[j * n + a]);
                }
            }
            g[0] = 0.5 * tr_w * sf + g_sf_off;
            g[1] = sn2 * tr_w;
            for j in 0..d {
                g[2 + j] *= -0.5 * self.lam[j];
            }
        }
        lml
    }
}

/// `sum_b w_b`, in four interleaved partial sums (so it vectorises).
#[inline(always)]
fn sum4(w: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let c = w.chunks_exact(4);
    let rest = c.remainder();
    for q in c {
        for k in 0..4 {
            acc[k] += q[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + rest.iter().sum::<f64>()
}

/// `sum_b w_b (x_b - xa)^2`. With `FMA` (the caller is compiled for AVX2 and FMA) in two 4-lane
/// accumulators, else in four interleaved partial sums.
#[inline(always)]
fn weighted_sq_diff_sum<const FMA: bool>(w: &[f64], x: &[f64], xa: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if FMA {
            // SAFETY: `FMA` is only set in code compiled for AVX2 and FMA.
            return unsafe { weighted_sq_diff_sum_avx2(w, x, xa) };
        }
    }
    let mut acc = [0.0f64; 4];
    let (cw, cx) = (w.chunks_exact(4), x.chunks_exact(4));
    let (rw, rx) = (cw.remainder(), cx.remainder());
    for (qw, qx) in cw.zip(cx) {
        for k in 0..4 {
            let t = qx[k] - xa;
            acc[k] += qw[k] * (t * t);
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (wb, xb) in rw.iter().zip(rx) {
        let t = xb - xa;
        s += wb * (t * t);
    }
    s
}

/// [`weighted_sq_diff_sum`] with AVX2 and FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn weighted_sq_diff_sum_avx2(w: &[f64], x: &[f64], xa: f64) -> f64 {
    use std::arch::x86_64::*;
    let n = w.len().min(x.len());
    let (pw, px) = (w.as_ptr(), x.as_ptr());
    let va = _mm256_set1_pd(xa);
    let (mut acc0, mut acc1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    let mut k = 0;
    // SAFETY (all loads): k + 8 <= n, resp. k + 4 <= n, so every lane is inside both slices.
    unsafe {
        while k + 8 <= n {
            let t0 = _mm256_sub_pd(_mm256_loadu_pd(px.add(k)), va);
            let t1 = _mm256_sub_pd(_mm256_loadu_pd(px.add(k + 4)), va);
            let w0 = _mm256_mul_pd(_mm256_loadu_pd(pw.add(k)), t0);
            let w1 = _mm256_mul_pd(_mm256_loadu_pd(pw.add(k + 4)), t1);
            acc0 = _mm256_fmadd_pd(w0, t0, acc0);
            acc1 = _mm256_fmadd_pd(w1, t1, acc1);
            k += 8;
        }
        if k + 4 <= n {
            let t0 = _mm256_sub_pd(_mm256_loadu_pd(px.add(k)), va);
            let w0 = _mm256_mul_pd(_mm256_loadu_pd(pw.add(k)), t0);
            acc0 = _mm256_fmadd_pd(w0, t0, acc0);
            k += 4;
        }
    }
    let acc = _mm256_add_pd(acc0, acc1);
    let s2 = _mm_add_pd(_mm256_castpd256_pd128(acc), _mm256_extractf128_pd(acc, 1));
    let mut s = _mm_cvtsd_f64(_mm_add_sd(s2, _mm_unpackhi_pd(s2, s2)));
    while k < n {
        let t = x[k] - xa;
        s = (w[k] * t).mul_add(t, s);
        k += 1;
    }
    s
}

/// The training objective: `-log p(y | X, theta)`, plus `(ln sn - mean)^2 inv_var / 2` if a
/// noise prior `(mean, inv_var)` on `theta[1] = ln sn` is given (the negative log of a normal
/// prior, up to its constant), on log-hyperparameters clamped into bounds.
pub(crate) struct NegLml<'a> {
    pub ws: LmlWorkspace,
    pub y: &'a [f64],
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub noise_prior: Option<(f64, f64)>,
    buf: Vec<f64>,
}

impl<'a> NegLml<'a> {
    pub fn new(
        ws: LmlWorkspace,
        y: &'a [f64],
        lo: Vec<f64>,
        hi: Vec<f64>,
        noise_prior: Option<(f64, f64)>,
    ) -> Self {
        let buf = vec![0.0; lo.len()];
        NegLml {
            ws,
            y,
            lo,
            hi,
            noise_prior,
            buf,
        }
    }

    /// The prior's penalty and its derivative in `ln sn` at `ln_sn` (0 without a prior).
    pub fn prior_penalty(&self, ln_sn: f64) -> (f64, f64) {
        match self.noise_prior {
            Some((mean, inv_var)) => {
                let r = ln_sn - mean;
                (0.5 * r * r * inv_var, r * inv_var)
            }
            None => (0.0, 0.0),
        }
    }

    /// `theta` clamped into the bounds.
    pub fn clamp(&self, theta: &[f64]) -> Vec<f64> {
        theta
            .iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(t, (l, h))| t.clamp(*l, *h))
            .collect()
    }
}

impl Objective for NegLml<'_> {
    fn dim(&self) -> usize {
        self.lo.len()
    }
    fn value_grad(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        for i in 0..x.len() {
            self.buf[i] = x[i].clamp(self.lo[i], self.hi[i]);
        }
        let theta = std::mem::take(&mut self.buf);
        let v = self.ws.lml(self.y, &theta, Some(grad));
        self.buf = theta;
        if !v.is_finite() {
            return f64::INFINITY;
        }
        let (pen, dpen) = self.prior_penalty(self.buf[1]);
        grad[1] -= dpen;
        for i in 0..x.len() {
            grad[i] = -grad[i];
            // at a bound with the descent direction pointing out: stop moving
            if (x[i] <= self.lo[i] && grad[i] > 0.0) || (x[i] >= self.hi[i] && grad[i] < 0.0) {
                grad[i] = 0.0;
            }
        }
        pen - v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn lml_grad_matches_central_diff() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (n, d) = (12, 3);
        let x: Vec<f64> = (0..n * d).map(|_| rng.gen_range(-2.0..2.0)).collect();
        let y: Vec<f64> = (0..n)
            .map(|i| (x[i * d]).sin() + 0.3 * x[i * d + 1])
            .collect();
        let mut ws = LmlWorkspace::new(&x, n, d);
        for _ in 0..5 {
            let theta: Vec<f64> = (0..d + 2).map(|_| rng.gen_range(-1.5..1.0)).collect();
            let mut g = vec![0.0; d + 2];
            ws.lml(&y, &theta, Some(&mut g));
            for k in 0..d + 2 {
                let h = 1e-5;
                let (mut tp, mut tm) = (theta.clone(), theta.clone());
                tp[k] += h;
                tm[k] -= h;
                let fd = (ws.lml(&y, &tp, None) - ws.lml(&y, &tm, None)) / (2.0 * h);
                approx::assert_relative_eq!(g[k], fd, epsilon = 1e-5, max_relative = 1e-5);
            }
        }
    }

    #[test]
    fn lml_equals_dense_formula() {
        // -y^T K^-1 y / 2 - ln|K| / 2 - n ln(2 pi) / 2 on a 2-point set computed by hand
        let x = [0.0, 1.0];
        let y = [1.0, -0.5];
        let (sf, sn2, lam) = (1.3f64, 0.2f64, 0.8f64);
        let k12 = sf * (-0.5 * lam).exp();
        let (a, b, c) = (sf + sn2, k12, sf + sn2);
        let det = a * c - b * b;
        let quad = (c * y[0] * y[0] - 2.0 * b * y[0] * y[1] + a * y[1] * y[1]) / det;
        let want = -0.5 * quad - 0.5 * det.ln() - LN_2PI;
        let mut ws = LmlWorkspace::new(&x, 2, 1);
        let got = ws.lml(&y, &[sf.ln(), 0.5 * sn2.ln(), lam.ln()], None);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
}
