//! The exact GP: Cholesky posterior, Eq. 5 input gradient, training, rank-one add/remove.

use serde::{Deserialize, Serialize};

use super::hyper::Hyperparams;
use super::kernel::SqExpArd;
use super::linalg::{
    cholesky_append_in_place, cholesky_in_place, cholesky_remove, dot, solve_lower_in_place,
    solve_upper_t_in_place,
};
use super::vexp::exp_in_place;
use super::GpError;

const LN_2PI: f64 = 1.837_877_066_409_345_5;
/// Jitter ladder: tried in order, relative to the mean diagonal of `K`, when `K` is not
/// numerically positive definite.
const JITTER_LADDER: [f64; 8] = [1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3];

/// An exact Gaussian process with a zero-mean prior and the [`SqExpArd`] kernel ([Paper] Sec.
/// III-A.1, [RW2006] Alg. 2.1), holding its training set and the Cholesky factor of
/// `K = Kf + (sn^2 + jitter) I`.
///
/// ```
/// use sensorimotor::gp::{ExactGp, GpFitConfig};
/// let x: Vec<Vec<f64>> = (0..20).map(|i| vec![i as f64 / 4.0]).collect();
/// let y: Vec<f64> = x.iter().map(|r| r[0].sin()).collect();
/// let (gp, _report) = ExactGp::fit(&x, &y, &GpFitConfig::default()).unwrap();
/// let (mean, var) = gp.predict(&[2.1]);
/// assert!((mean - 2.1f64.sin()).abs() < 0.05 && var >= 0.0);
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(into = "ExactGpData", try_from = "ExactGpData")]
pub struct ExactGp {
    kernel: SqExpArd,
    noise_std: f64,
    pub(super) d: usize,
    /// Training inputs, row-major `n x d`.
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    /// Lower Cholesky factor of `K`, row-major `n x n`.
    l: Vec<f64>,
    /// `alpha = K^-1 y`.
    alpha: Vec<f64>,
    jitter: f64,
    lml: f64,
}

/// What a serialised [`ExactGp`] holds: hyperparameters and training set. The factor is
/// recomputed on loading.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExactGpData {
    hyperparams: Hyperparams,
    inputs: Vec<Vec<f64>>,
    targets: Vec<f64>,
}

impl From<ExactGp> for ExactGpData {
    fn from(g: ExactGp) -> Self {
        let inputs = (0..g.n_samples())
            .map(|i| g.train_input(i).to_vec())
            .collect();
        ExactGpData {
            hyperparams: g.hyperparams(),
            inputs,
            targets: g.y,
        }
    }
}

impl TryFrom<ExactGpData> for ExactGp {
    type Error = GpError;
    fn try_from(d: ExactGpData) -> Result<Self, GpError> {
        ExactGp::new(&d.inputs, &d.targets, d.hyperparams)
    }
}

/// Flattens rows into a row-major matrix, checking their lengths and finiteness.
pub(crate) fn flatten(rows: &[Vec<f64>], what: &'static str) -> Result<(Vec<f64>, usize), GpError> {
    let d = rows.first().map_or(0, |r| r.len());
    let mut x = Vec::with_capacity(rows.len() * d);
    for r in rows {
        if r.len() != d {
            return Err(GpError::DimensionMismatch {
                what,
                expected: d,
                got: r.len(),
            });
        }
        x.extend_from_slice(r);
    }
    check_finite(&x, d.max(1), what)?;
    Ok((x, d))
}

pub(super) fn check_finite(v: &[f64], d: usize, what: &'static str) -> Result<(), GpError> {
    match v.iter().position(|t| !t.is_finite()) {
        Some(p) => Err(GpError::NonFinite {
            what,
            row: p / d,
            col: p % d,
            value: v[p],
        }),
        None => Ok(()),
    }
}

/// The number of training samples `n = y.len()`, after checking that there is one and that the
/// row-major input matrix `x` holds `n x d` values.
pub(super) fn check_training_shape(x: &[f64], d: usize, y: &[f64]) -> Result<usize, GpError> {
    let n = y.len();
    if n == 0 {
        return Err(GpError::Empty);
    }
    if x.len() != n * d {
        return Err(GpError::DimensionMismatch {
            what: "training inputs (rows x inputs)",
            expected: n * d,
            got: x.len(),
        });
    }
    Ok(n)
}

impl ExactGp {
    /// A GP with fixed hyperparameters on the rows of `x` and targets `y` (factorises `K`).
    pub fn new(x: &[Vec<f64>], y: &[f64], hyp: Hyperparams) -> Result<Self, GpError> {
        let (xf, d) = flatten(x, "training input")?;
        let d = if x.is_empty() {
            hyp.inv_sq_lengthscales.len()
        } else {
            d
        };
        Self::from_flat(xf, d, y.to_vec(), hyp)
    }

    /// As [`ExactGp::new`] with a row-major `n x d` input matrix.
    pub fn from_flat(
        x: Vec<f64>,
        d: usize,
        y: Vec<f64>,
        hyp: Hyperparams,
    ) -> Result<Self, GpError> {
        check_training_shape(&x, d, &y)?;
        if hyp.inv_sq_lengthscales.len() != d {
            return Err(GpError::DimensionMismatch {
                what: "inv_sq_lengthscales",
                expected: d,
                got: hyp.inv_sq_lengthscales.len(),
            });
        }
        if let Some(bad) = hyp.first_invalid() {
            return Err(GpError::InvalidHyperparams {
                reason: format!("every hyperparameter must be finite and > 0, got {bad}"),
            });
        }
        check_finite(&x, d.max(1), "training input")?;
        check_finite(&y, 1, "training target")?;
        let mut gp = ExactGp {
            kernel: SqExpArd {
                signal_var: hyp.signal_var,
                inv_sq_lengthscales: hyp.inv_sq_lengthscales,
            },
            noise_std: hyp.noise_std,
            d,
            x,
            y,
            l: Vec::new(),
            alpha: Vec::new(),
            jitter: 0.0,
            lml: f64::NAN,
        };
        gp.factorize()?;
        Ok(gp)
    }

    /// Replaces the hyperparameters (refactorises).
    pub fn set_hyperparams(&mut self, hyp: Hyperparams) -> Result<(), GpError> {
        let gp = Self::from_flat(
            std::mem::take(&mut self.x),
            self.d,
            std::mem::take(&mut self.y),
            hyp,
        )?;
        *self = gp;
        Ok(())
    }

    /// Builds `K`, factorises it with escalating jitter, and computes `alpha` and the LML.
    fn factorize(&mut self) -> Result<(), GpError> {
        let n = self.y.len();
        let kf = self.kernel.matrix(&self.x, n);
        let sn2 = self.noise_std * self.noise_std;
        let diag_mean = self.kernel.signal_var + sn2;
        let mut jitter = 0.0;
        let mut ladder = JITTER_LADDER.iter();
        loop {
            let mut l = kf.clone();
            for i in 0..n {
                l[i * n + i] += sn2 + jitter;
            }
            if cholesky_in_place(&mut l, n) {
                self.l = l;
                self.jitter = jitter;
                break;
            }
            match ladder.next() {
                Some(rel) => jitter = rel * diag_mean,
                None => return Err(GpError::NotPositiveDefinite { jitter }),
            }
        }
        self.update_alpha();
        Ok(())
    }

    /// `alpha = K^-1 y` and the LML from the current factor. O(n^2).
    fn update_alpha(&mut self) {
        let n = self.y.len();
        let mut a = self.y.clone();
        solve_lower_in_place(&self.l, n, &mut a);
        solve_upper_t_in_place(&self.l, n, &mut a);
        let logdet_half: f64 = (0..n).map(|i| self.l[i * n + i].ln()).sum();
        self.lml = -0.5 * dot(&self.y, &a) - logdet_half - 0.5 * n as f64 * LN_2PI;
        self.alpha = a;
    }

    /// Number of training samples `N`.
    pub fn n_samples(&self) -> usize {
        self.y.len()
    }
    /// Number of inputs `D`.
    pub fn dim(&self) -> usize {
        self.d
    }
    /// The kernel.
    pub fn kernel(&self) -> &SqExpArd {
        &self.kernel
    }
    /// All hyperparameters.
    pub fn hyperparams(&self) -> Hyperparams {
        Hyperparams {
            signal_var: self.kernel.signal_var,
            noise_std: self.noise_std,
            inv_sq_lengthscales: self.kernel.inv_sq_lengthscales.clone(),
        }
    }
    /// `sf`, the prior variance of the latent function (not squared; [Paper] Eq. 4).
    pub fn signal_var(&self) -> f64 {
        self.kernel.signal_var
    }
    /// `sn`, the noise standard deviation.
    pub fn noise_std(&self) -> f64 {
        self.noise_std
    }
    /// `lambda_j`, the inverse squared length scales.
    pub fn inv_sq_lengthscales(&self) -> &[f64] {
        &self.kernel.inv_sq_lengthscales
    }
    /// Log marginal likelihood of the training targets in their own units (nats).
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }
    /// Jitter added to the diagonal of `K` beyond `sn^2` to make it factorise (0 if none was needed).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }
    /// Training input `i`.
    pub fn train_input(&self, i: usize) -> &[f64] {
        &self.x[i * self.d..(i + 1) * self.d]
    }
    /// Training targets.
    pub fn train_targets(&self) -> &[f64] {
        &self.y
    }
    /// `alpha = K^-1 y`.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// Checks a query's length and finiteness (the predict methods do not, for speed: a NaN in
    /// gives a NaN out).
    pub fn check_query(&self, x: &[f64]) -> Result<(), GpError> {
        if x.len() != self.d {
            return Err(GpError::DimensionMismatch {
                what: "query input",
                expected: self.d,
                got: x.len(),
            });
        }
        check_finite(x, self.d.max(1), "query input")
    }

    /// Posterior mean at `x` ([Paper] Eq. 2): `k(x, X) alpha`. O(N D); allocates nothing after
    /// the first call on a thread. Bit-identical to the mean of [`ExactGp::predict_with`].
    pub fn predict_mean(&self, x: &[f64]) -> f64 {
        super::with_scratch(|k| {
            self.prior_cov(x, k);
            dot(k, &self.alpha)
        })
    }

    /// The prior covariances `k(x, X_i)` (noise-free) of `x` with every training input, into
    /// `out` (resized to N), with one vectorised `exp` over all samples.
    pub fn prior_cov(&self, x: &[f64], out: &mut Vec<f64>) {
        let d = self.d;
        out.resize(self.y.len(), 0.0);
        for (i, k) in out.iter_mut().enumerate() {
            *k = -0.5 * self.kernel.sq_dist(x, &self.x[i * d..(i + 1) * d]);
        }
        exp_in_place(out);
        let sf = self.kernel.signal_var;
        out.iter_mut().for_each(|k| *k *= sf);
    }

    /// Posterior mean and its gradient with respect to the query ([Paper] Eq. 5):
    /// `dmu/dx_j = lambda_j (X_j - x_j 1)^T (k(x, X) .* alpha)`. Writes `grad` (length D),
    /// returns the mean. O(N D), no allocation.
    pub fn mean_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let d = self.d;
        grad[..d].fill(0.0);
        let mut m = 0.0;
        for i in 0..self.y.len() {
            let xi = &self.x[i * d..(i + 1) * d];
            let w = self.kernel.k(x, xi) * self.alpha[i];
            m += w;
            for j in 0..d {
                grad[j] += (xi[j] - x[j]) * w;
            }
        }
        for j in 0..d {
            grad[j] *= self.kernel.inv_sq_lengthscales[j];
        }
        m
    }

    /// Posterior mean and latent variance at `x` ([Paper] Eqs. 2-3): `var = sf - v^T v`,
    /// `v = L^-1 k(X, x)`, clamped at 0. The variance is that of the latent function; add
    /// `noise_std^2` for the variance of a new observation. `scratch` is resized to N.
    pub fn predict_with(&self, x: &[f64], scratch: &mut Vec<f64>) -> (f64, f64) {
        let n = self.y.len();
        self.prior_cov(x, scratch);
        let m = dot(scratch, &self.alpha);
        solve_lower_in_place(&self.l, n, scratch);
        let var = self.kernel.signal_var - dot(scratch, scratch);
        (m, var.max(0.0))
    }

    /// Posterior mean and latent variance at `x` with their gradients with respect to the query
    /// (each of length D): `dmu/dx_j` as [`ExactGp::mean_grad`], and with `u = K^-1 k(X, x)`,
    /// `dvar/dx_j = -2 sum_i u_i dk_i/dx_j = -2 lambda_j sum_i u_i k_i (X_ij - x_j)`. Where the
    /// variance is clamped at 0 its gradient is 0. `scratch` is resized to 2N; O(N^2 + N D).
    pub fn mean_var_grad_with(
        &self,
        x: &[f64],
        mean_grad: &mut [f64],
        var_grad: &mut [f64],
        scratch: &mut Vec<f64>,
    ) -> (f64, f64) {
        let (n, d) = (self.y.len(), self.d);
        let mut buf = std::mem::take(scratch);
        self.prior_cov(x, &mut buf);
        buf.resize(2 * n, 0.0);
        let (k, u) = buf.split_at_mut(n);
        u.copy_from_slice(k);
        solve_lower_in_place(&self.l, n, u);
        let var = self.kernel.signal_var - dot(u, u);
        solve_upper_t_in_place(&self.l, n, u);
        mean_grad[..d].fill(0.0);
        var_grad[..d].fill(0.0);
        let mut m = 0.0;
        for i in 0..n {
            let xi = &self.x[i * d..(i + 1) * d];
            let (wm, wv) = (k[i] * self.alpha[i], k[i] * u[i]);
            m += wm;
            for j in 0..d {
                let e = xi[j] - x[j];
                mean_grad[j] += e * wm;
                var_grad[j] += e * wv;
            }
        }
        let lam = &self.kernel.inv_sq_lengthscales;
        for j in 0..d {
            mean_grad[j] *= lam[j];
            var_grad[j] *= -2.0 * lam[j];
        }
        let var = if var > 0.0 {
            var
        } else {
            var_grad[..d].fill(0.0);
            0.0
        };
        *scratch = buf;
        (m, var)
    }

    /// Posterior mean and latent variance at `x` (allocates an N-vector; see [`ExactGp::predict_with`]).
    pub fn predict(&self, x: &[f64]) -> (f64, f64) {
        let mut s = Vec::new();
        self.predict_with(x, &mut s)
    }

    /// Means and latent variances at each row of `xs`.
    pub fn predict_batch(&self, xs: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
        let mut s = Vec::with_capacity(self.y.len());
        xs.iter().map(|x| self.predict_with(x, &mut s)).unzip()
    }

    /// Adds one sample with fixed hyperparameters: the factor is bordered by one row (O(N^2),
    /// [`super::linalg::cholesky_append`]), not refactorised. Falls back to a full factorisation
    /// with escalating jitter if the bordered factor is not positive definite (a duplicate input
    /// with tiny noise).
    pub fn add_sample(&mut self, x: &[f64], y: f64) -> Result<(), GpError> {
        self.check_query(x).map_err(|e| match e {
            GpError::NonFinite { value, col, .. } => GpError::NonFinite {
                what: "added input",
                row: self.y.len(),
                col,
                value,
            },
            e => e,
        })?;
        if !y.is_finite() {
            return Err(GpError::NonFinite {
                what: "added target",
                row: self.y.len(),
                col: 0,
                value: y,
            });
        }
        let n = self.y.len();
        let d = self.d;
        let k_new: Vec<f64> = (0..n)
            .map(|i| self.kernel.k(&self.x[i * d..(i + 1) * d], x))
            .collect();
        let k_nn = self.kernel.signal_var + self.noise_std * self.noise_std + self.jitter;
        let appended = cholesky_append_in_place(&mut self.l, n, &k_new, k_nn);
        self.x.extend_from_slice(x);
        self.y.push(y);
        if appended {
            self.update_alpha();
            Ok(())
        } else {
            self.factorize()
        }
    }

    /// Reserves room for `additional` more samples, so that as many [`ExactGp::add_sample`]s
    /// grow the factor (`N^2` values) in place instead of reallocating it: what a forward model
    /// with a sample budget does once.
    pub fn reserve(&mut self, additional: usize) {
        let n = self.y.len() + additional;
        self.l.reserve((n * n).saturating_sub(self.l.len()));
        self.x.reserve(additional * self.d);
        self.y.reserve(additional);
    }

    /// Removes training sample `i` with fixed hyperparameters: a rank-one update of the trailing
    /// block of the factor (O(N^2), [`super::linalg::cholesky_remove`]), not a refactorisation.
    pub fn remove_sample(&mut self, i: usize) -> Result<(), GpError> {
        let n = self.y.len();
        if i >= n {
            return Err(GpError::IndexOutOfRange { index: i, len: n });
        }
        if n == 1 {
            return Err(GpError::Empty);
        }
        self.l = cholesky_remove(&self.l, n, i);
        self.x.drain(i * self.d..(i + 1) * self.d);
        self.y.remove(i);
        self.update_alpha();
        Ok(())
    }

    /// Refactorises from scratch with the current hyperparameters (what an add or remove avoids).
    pub fn refactorize(&mut self) -> Result<(), GpError> {
        self.factorize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::test_data::data;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn hyp(d: usize) -> Hyperparams {
        Hyperparams {
            signal_var: 1.3,
            noise_std: 0.1,
            inv_sq_lengthscales: (0..d).map(|j| 0.4 + 0.2 * j as f64).collect(),
        }
    }

    #[test]
    fn rejects_bad_input() {
        let (mut x, y) = data(5, 2, 1);
        x[3][1] = f64::NAN;
        let e = ExactGp::new(&x, &y, hyp(2)).unwrap_err();
        assert!(
            matches!(e, GpError::NonFinite { row: 3, col: 1, .. }),
            "{e}"
        );
        let (x, y) = data(5, 2, 1);
        assert!(matches!(
            ExactGp::new(&x, &y[..4], hyp(2)),
            Err(GpError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            ExactGp::new(&x, &y, hyp(3)),
            Err(GpError::DimensionMismatch { .. })
        ));
        let mut bad = hyp(2);
        bad.noise_std = -1.0;
        assert!(matches!(
            ExactGp::new(&x, &y, bad),
            Err(GpError::InvalidHyperparams { .. })
        ));
        let mut gp = ExactGp::new(&x, &y, hyp(2)).unwrap();
        assert!(gp.add_sample(&[0.0, f64::INFINITY], 1.0).is_err());
        assert!(gp.add_sample(&[0.0, 0.0], f64::NAN).is_err());
        assert!(gp.remove_sample(9).is_err());
    }

    #[test]
    fn duplicate_inputs_with_no_noise_get_recorded_jitter() {
        let x = vec![vec![0.0], vec![0.0], vec![1.0]];
        let y = vec![1.0, 1.0, 0.0];
        let h = Hyperparams {
            signal_var: 1.0,
            noise_std: 1e-300,
            inv_sq_lengthscales: vec![1.0],
        };
        let gp = ExactGp::new(&x, &y, h).unwrap();
        assert!(gp.jitter() > 0.0);
        assert!(gp.log_marginal_likelihood().is_finite());
    }

    #[test]
    fn mean_grad_matches_central_diff() {
        let (x, y) = data(15, 3, 2);
        let gp = ExactGp::new(&x, &y, hyp(3)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..10 {
            let q: Vec<f64> = (0..3).map(|_| rng.gen_range(-2.0..2.0)).collect();
            let mut g = [0.0; 3];
            let m = gp.mean_grad(&q, &mut g);
            assert!((m - gp.predict_mean(&q)).abs() < 1e-12);
            for j in 0..3 {
                let h = 1e-6;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[j] += h;
                qm[j] -= h;
                let fd = (gp.predict_mean(&qp) - gp.predict_mean(&qm)) / (2.0 * h);
                approx::assert_relative_eq!(g[j], fd, epsilon = 1e-7, max_relative = 1e-6);
            }
        }
    }

    #[test]
    fn mean_var_grad_matches_predict_and_central_diff() {
        let (x, y) = data(15, 3, 2);
        let gp = ExactGp::new(&x, &y, hyp(3)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let mut scratch = Vec::new();
        // Queries inside the data, and far outside it (variance near the prior's).
        for r in [2.0, 6.0] {
            for _ in 0..10 {
                let q: Vec<f64> = (0..3).map(|_| rng.gen_range(-r..r)).collect();
                let (mut gm, mut gv) = ([0.0; 3], [0.0; 3]);
                let (m, v) = gp.mean_var_grad_with(&q, &mut gm, &mut gv, &mut scratch);
                let (pm, pv) = gp.predict(&q);
                assert!(
                    (m - pm).abs() < 1e-12 && (v - pv).abs() < 1e-12,
                    "{m} {v} vs {pm} {pv}"
                );
                let mut g = [0.0; 3];
                gp.mean_grad(&q, &mut g);
                for j in 0..3 {
                    approx::assert_relative_eq!(gm[j], g[j], epsilon = 1e-12, max_relative = 1e-10);
                    let h = 1e-6;
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    qp[j] += h;
                    qm[j] -= h;
                    let fd = (gp.predict(&qp).1 - gp.predict(&qm).1) / (2.0 * h);
                    approx::assert_relative_eq!(gv[j], fd, epsilon = 1e-7, max_relative = 1e-5);
                }
            }
        }
    }

    #[test]
    fn add_then_remove_restores_predictions() {
        let (x, y) = data(12, 2, 3);
        let mut gp = ExactGp::new(&x, &y, hyp(2)).unwrap();
        let before = gp.predict(&[0.3, -0.7]);
        gp.add_sample(&[0.2, 0.1], 3.0).unwrap();
        assert_eq!(gp.n_samples(), 13);
        gp.remove_sample(12).unwrap();
        let after = gp.predict(&[0.3, -0.7]);
        assert!((before.0 - after.0).abs() < 1e-10 && (before.1 - after.1).abs() < 1e-10);
    }

    #[test]
    fn serde_round_trip_refactorises() {
        let (x, y) = data(8, 2, 4);
        let gp = ExactGp::new(&x, &y, hyp(2)).unwrap();
        let s = serde_json::to_string(&gp).unwrap();
        let back: ExactGp = serde_json::from_str(&s).unwrap();
        assert_eq!(back.predict(&[0.1, 0.2]), gp.predict(&[0.1, 0.2]));
        assert_eq!(back.log_marginal_likelihood(), gp.log_marginal_likelihood());
    }
}
