//! Training the hyperparameters: maximum (penalised) marginal likelihood by Rprop in
//! log-hyperparameters, from several starts.
//!
//! A cold fit ([`ExactGp::fit`], or [`ExactGp::fit_flat`] without a warm start) runs Rprop from
//! 1. the data-scaled start ([`Hyperparams::data_scaled`]), and the linear-regime start: the same
//!    with `sf` multiplied and every `lambda_j` divided by `linear_start` (see there);
//! 2. `restarts` random starts drawn around it from a seeded generator ([`random_start`]),
//!    screened: each runs `screen_iters` iterations on a strided subsample of `screen_samples`
//!    rows (as does the data-scaled optimum), and the best is refined on the full data only if it
//!    beat the data-scaled optimum there (so the restarts cost one full run at most);
//! 3. the polish starts from the best optimum so far: with every input of sensitivity weight below
//!    a threshold ([`crate::gp::relevance`]) switched off (its `lambda` at the lower bound), one
//!    per threshold in `polish_thresholds`; and with its noise std scaled, one per factor in
//!    `polish_noise_factors`.
//!
//! and keeps the best optimum. Small training sets have many local optima in which a spurious input
//! explains the data (a short length scale on an input the output does not depend on); a polish
//! start leaves such an optimum, a random start reaches optima that the data-scaled start's basin
//! does not. A warm fit (a refit after an update) runs from the warm start only.
//!
//! The objective is `-log p(y | X, theta) - log p(theta)`, where `p(theta)` is the optional weak
//! prior on the noise ([`NoisePrior`]); [`ExactGp::log_marginal_likelihood`] is always the plain
//! marginal likelihood.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::exact::{check_finite, flatten};
use super::hyper::{DataScales, HyperBounds, Hyperparams};
use super::likelihood::{LmlWorkspace, NegLml};
use super::{ExactGp, GpError};
use crate::optim::{Minimizer, Report, Rprop, RpropConfig};

/// A weak log-normal prior on the relative noise variance:
/// `ln(sn^2 / mean(y^2)) ~ Normal(ln median_rel, log_std^2)`.
///
/// **Deviation from [Paper]** (which maximises the plain likelihood): at small N the likelihood of
/// an ARD GP can grow without limit by letting `sn` fall towards 0 and explaining every noisy
/// target with short length scales (interpolation); the prior makes that cost nats in proportion to
/// how far `sn` falls, so it takes data, not a handful of samples, to drive the noise far below
/// the prior's scale. Its weight does not grow with N, so at large N the likelihood decides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoisePrior {
    /// On (default: true). Off: the plain likelihood, as [Paper].
    pub enabled: bool,
    /// The prior's median of `sn^2 / mean(y^2)`, unitless, > 0 (default: 1e-2, the cold start's).
    pub median_rel: f64,
    /// The prior's standard deviation of `ln(sn^2 / mean(y^2))`, in natural-log units, > 0
    /// (default: 2, i.e. a factor of 7.4 in `sn^2` per standard deviation).
    pub log_std: f64,
    /// Also in warm refits (default: false: the prior shapes the cold fit only). Rprop follows
    /// only the gradient's signs, so where the likelihood is flat in `sn` (a tiny noise on
    /// noise-free data) even a weak prior sets the direction; a warm refit after Algorithm 2
    /// replaced a sample then explains the changed sample as noise instead of learning it (test
    /// `algorithm2_replaces_a_sample_when_the_function_changes_under_a_nearby_query`).
    pub in_refits: bool,
}

impl Default for NoisePrior {
    fn default() -> Self {
        NoisePrior {
            enabled: true,
            median_rel: 1e-2,
            log_std: 2.0,
            in_refits: false,
        }
    }
}

impl NoisePrior {
    /// Off: the plain marginal likelihood ([Paper]).
    pub fn off() -> Self {
        NoisePrior {
            enabled: false,
            ..Default::default()
        }
    }

    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), GpError> {
        let bad = |key, v: f64| {
            Err(GpError::InvalidConfig {
                key,
                reason: format!("must be finite and > 0, got {v}"),
            })
        };
        if !(self.median_rel > 0.0 && self.median_rel.is_finite()) {
            return bad("noise_prior.median_rel", self.median_rel);
        }
        if !(self.log_std > 0.0 && self.log_std.is_finite()) {
            return bad("noise_prior.log_std", self.log_std);
        }
        Ok(())
    }

    /// `(mean, 1 / var)` of the prior on `theta[1] = ln sn` for targets of second moment `y_m2`,
    /// or `None` if off: `ln sn = (ln sn^2) / 2`, so mean `(ln y_m2 + ln median_rel) / 2` and
    /// standard deviation `log_std / 2`.
    pub(crate) fn on_log_sn(&self, y_m2: f64) -> Option<(f64, f64)> {
        self.enabled.then(|| {
            let mean = 0.5 * (y_m2.ln() + self.median_rel.ln());
            let sd = 0.5 * self.log_std;
            (mean, 1.0 / (sd * sd))
        })
    }
}

/// How [`ExactGp::fit`] trains the hyperparameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GpFitConfig {
    /// Bounds on the hyperparameters, relative to the data's scales (default: [`HyperBounds::default`]).
    pub bounds: HyperBounds,
    /// Start noise variance as a fraction of `mean(y^2)` (default: 0.01, i.e. `sn` = 10% of the
    /// targets' RMS). Used only for a cold start.
    pub start_noise_frac: f64,
    /// A cold fit also starts from the data-scaled start with `sf` times this and every `lambda_j`
    /// divided by it (length scales `sqrt(linear_start)` spreads), keeping `sf lambda_j
    /// spread_j^2`, the prior variance of a linear effect, at the data-scaled start's `mean(y^2)`:
    /// the squared-exponential kernel's nearly linear regime, where a forward model of
    /// velocities and torques often has its optimum and which Rprop does not reach from the
    /// data-scaled start (it would have to move `sf` and every `lambda_j` far along the ridge of
    /// equal `sf lambda_j`). 0 disables it; else finite and > 1 (default:
    /// 1000, three decades: far enough along the ridge to be in the linear regime, where the
    /// kernel's curvature over the data's spread is negligible). `benches/sklearn_compare.py`
    /// measures what it closes.
    pub linear_start: f64,
    /// The optimiser of the objective in log-hyperparameters, per start (default: iRprop+ with 200
    /// iterations, `step_init` 0.5 log-units, `tol_grad` 1e-4 nats per log-unit, `tol_value`
    /// 0.01 nats over 5 iterations; the other step parameters as [`RpropConfig::default`]).
    pub rprop: RpropConfig,
    /// Up to this many samples, a cold fit also runs the polish starts (default: 100 000, i.e.
    /// at every N; 0 disables them).
    pub polish_max_samples: usize,
    /// The polish starts' thresholds on the sensitivity weight, each in (0, 1) (default:
    /// `[0.01, 0.05]`).
    pub polish_thresholds: Vec<f64>,
    /// Polish starts from the best optimum with its noise std `sn` multiplied by each factor,
    /// each > 0 and != 1 (default: `[0.1, 10]`; empty: none): a decade either way, so an
    /// optimum that left curvature to the noise (or noise to the curvature) is tried from the
    /// other side of that trade.
    pub polish_noise_factors: Vec<f64>,
    /// Random starts of a cold fit beyond the data-scaled one (default: 0; see [`random_start`]),
    /// screened on a subsample (`screen_samples`, `screen_iters`): the best of them is refined on
    /// the full data only if it beat the data-scaled optimum there. They multiply the fit time,
    /// so large fits do without them; small fits have their own count (`small_restarts`).
    pub restarts: usize,
    /// Random starts of a cold fit of at most `small_max_samples` samples (default: 8; such fits
    /// run `max(restarts, small_restarts)`). At N = 20 (the paper's babbling) a fit of one output
    /// takes about a millisecond, so the restarts cost nothing that matters, and few samples
    /// leave the likelihood the most local optima; 0 turns them off.
    pub small_restarts: usize,
    /// The largest N at which `small_restarts` apply (default: 50).
    pub small_max_samples: usize,
    /// Seed of the random starts (default: 0). The same data, settings and seed give the same fit.
    pub seed: u64,
    /// Value tolerance of each start of a cold fit, nats over the optimiser's value window; if
    /// larger than `rprop.tol_value`, the starts stop there (they only have to find their basins)
    /// and the best is refined with `rprop`'s own tolerance, from its point with a tenth of the
    /// initial step (default: 0.01 = `rprop.tol_value`: every start runs to `rprop`'s tolerance,
    /// nothing is refined). A looser start tolerance saves evaluations but can leave a start
    /// short of its basin's optimum, which the refinement does not recover.
    pub start_tol_value: f64,
    /// Rows of the subsample on which the random starts are screened (default: 40; strided, so
    /// the screening costs little at any N).
    pub screen_samples: usize,
    /// Rprop iterations of each screened start on the subsample (default: 30).
    pub screen_iters: usize,
    /// The weak prior on the noise (default: [`NoisePrior::default`]; [`NoisePrior::off`] is the
    /// plain likelihood of [Paper]).
    pub noise_prior: NoisePrior,
}

impl Default for GpFitConfig {
    fn default() -> Self {
        GpFitConfig {
            bounds: HyperBounds::default(),
            start_noise_frac: 0.01,
            linear_start: 1000.0,
            polish_max_samples: 100_000,
            polish_thresholds: vec![0.01, 0.05],
            restarts: 0,
            small_restarts: 8,
            small_max_samples: 50,
            polish_noise_factors: vec![0.1, 10.0],
            seed: 0,
            start_tol_value: 0.01,
            screen_samples: 40,
            screen_iters: 30,
            noise_prior: NoisePrior::default(),
            rprop: RpropConfig {
                max_iters: 200,
                step_init: 0.5,
                tol_grad: 1e-4,
                tol_value: 1e-2,
                ..Default::default()
            },
        }
    }
}

impl GpFitConfig {
    /// The random starts of a cold fit of `n` samples: `restarts`, at least `small_restarts`
    /// up to `small_max_samples` samples.
    pub fn restarts_at(&self, n: usize) -> usize {
        if n <= self.small_max_samples {
            self.restarts.max(self.small_restarts)
        } else {
            self.restarts
        }
    }

    /// Checks every setting; the error names the field.
    pub fn validate(&self) -> Result<(), GpError> {
        self.bounds.validate()?;
        self.noise_prior.validate()?;
        if let Some(f) = self
            .polish_noise_factors
            .iter()
            .find(|f| !(**f > 0.0 && f.is_finite() && **f != 1.0))
        {
            return Err(GpError::InvalidConfig {
                key: "polish_noise_factors",
                reason: format!("each factor must be finite, > 0 and not 1, got {f}"),
            });
        }
        if let Some(t) = self
            .polish_thresholds
            .iter()
            .find(|t| !(**t > 0.0 && **t < 1.0))
        {
            return Err(GpError::InvalidConfig {
                key: "polish_thresholds",
                reason: format!("each threshold must lie in (0, 1), got {t}"),
            });
        }
        if !(self.start_tol_value >= 0.0 && self.start_tol_value.is_finite()) {
            return Err(GpError::InvalidConfig {
                key: "start_tol_value",
                reason: format!("must be finite and >= 0, got {}", self.start_tol_value),
            });
        }
        if self.small_restarts > crate::util::limits::MAX_FIT_RESTARTS {
            return Err(GpError::InvalidConfig {
                key: "small_restarts",
                reason: format!(
                    "{} is above MAX_FIT_RESTARTS = {}",
                    self.small_restarts,
                    crate::util::limits::MAX_FIT_RESTARTS
                ),
            });
        }
        if !(self.linear_start == 0.0 || (self.linear_start > 1.0 && self.linear_start.is_finite()))
        {
            return Err(GpError::InvalidConfig {
                key: "linear_start",
                reason: format!(
                    "must be 0 (off) or finite and > 1, got {}",
                    self.linear_start
                ),
            });
        }
        if !(self.start_noise_frac > 0.0 && self.start_noise_frac.is_finite()) {
            return Err(GpError::InvalidConfig {
                key: "start_noise_frac",
                reason: format!("must be finite and > 0, got {}", self.start_noise_frac),
            });
        }
        self.rprop.validate().map_err(|e| GpError::InvalidConfig {
            key: "rprop",
            reason: e.to_string(),
        })
    }
}

/// A random start around the data-scaled one, in log-hyperparameters: `sf = m2 * 10^u`,
/// `u ~ U(-1, 1)`; `sn^2 = m2 * 10^u`, `u ~ U(-4, -1)`; `l_j = spread_j * 10^u`, `u ~ U(-0.5, 1.5)`
/// per input (from a third of the spread to 30 spreads: most inputs start smooth, as an
/// irrelevant one should end), clamped into the bounds by the caller.
pub fn random_start(scales: &DataScales, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let ln10 = std::f64::consts::LN_10;
    let m2 = scales.y_m2.ln();
    let mut t = vec![
        m2 + ln10 * rng.gen_range(-1.0..1.0),
        0.5 * (m2 + ln10 * rng.gen_range(-4.0..-1.0)),
    ];
    t.extend(
        scales
            .x_spread
            .iter()
            .map(|s| -2.0 * (s.ln() + ln10 * rng.gen_range(-0.5..1.5))),
    );
    t
}

/// Screens the random starts on a strided subsample of `screen_samples` rows: each start, and the
/// incumbent optimum `incumbent` of the full data, runs `screen_iters` Rprop iterations on the
/// subsample (same bounds and prior as the full objective). Returns the screened point of the best
/// random start if it beat the incumbent's (else `None`), and the iterations spent.
fn screen(
    x: &[f64],
    d: usize,
    y: &[f64],
    scales: &DataScales,
    full: &NegLml,
    incumbent: &[f64],
    cfg: &GpFitConfig,
) -> (Option<Vec<f64>>, usize) {
    let n = y.len();
    let m = cfg.screen_samples.clamp(2, n.max(2)).min(n);
    let rows: Vec<usize> = (0..m).map(|k| k * n / m).collect();
    let xs: Vec<f64> = rows
        .iter()
        .flat_map(|&i| x[i * d..(i + 1) * d].iter().copied())
        .collect();
    let ys: Vec<f64> = rows.iter().map(|&i| y[i]).collect();
    let mut sub = NegLml::new(
        LmlWorkspace::new(&xs, m, d),
        &ys,
        full.lo.clone(),
        full.hi.clone(),
        full.noise_prior,
    );
    let opt = Rprop(RpropConfig {
        max_iters: cfg.screen_iters,
        ..cfg.rprop.clone()
    });
    let base = opt.minimize(&mut sub, incumbent);
    let mut work = base.iters;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut best: Option<Report> = None;
    for _ in 0..cfg.restarts_at(n) {
        let t0 = sub.clamp(&random_start(scales, &mut rng));
        let r = opt.minimize(&mut sub, &t0);
        work += r.iters;
        if r.value.is_finite() && best.as_ref().is_none_or(|b| r.value < b.value) {
            best = Some(r);
        }
    }
    let cand = best
        .filter(|b| b.value < base.value || !base.value.is_finite())
        .map(|b| sub.clamp(&b.x));
    (cand, work)
}

/// Keeps the better of `rep` and `best`, adding up the work done.
fn keep_better(best: &mut Option<Report>, rep: Report) {
    match best {
        None => *best = Some(rep),
        Some(b) => {
            let (iters, evals) = (b.iters + rep.iters, b.evals + rep.evals);
            if rep.value < b.value {
                *b = rep;
            }
            b.iters = iters;
            b.evals = evals;
        }
    }
}

impl ExactGp {
    /// Trains the hyperparameters (see the module doc: several starts, the best optimum wins) and
    /// returns the GP and the optimiser's report (the best start's point and value, the work
    /// summed over all starts).
    pub fn fit(x: &[Vec<f64>], y: &[f64], cfg: &GpFitConfig) -> Result<(Self, Report), GpError> {
        let (xf, d) = flatten(x, "training input")?;
        Self::fit_flat(xf, d, y.to_vec(), None, cfg)
    }

    /// As [`ExactGp::fit`] with a row-major input matrix and an optional warm start (a warm fit
    /// runs from the warm start only; from the data-scaled start if the warm one is infeasible).
    pub fn fit_flat(
        x: Vec<f64>,
        d: usize,
        y: Vec<f64>,
        start: Option<&Hyperparams>,
        cfg: &GpFitConfig,
    ) -> Result<(Self, Report), GpError> {
        cfg.validate()?;
        let n = super::exact::check_training_shape(&x, d, &y)?;
        check_finite(&x, d.max(1), "training input")?;
        check_finite(&y, 1, "training target")?;
        if let Some(h) = start {
            if h.inv_sq_lengthscales.len() != d {
                return Err(GpError::DimensionMismatch {
                    what: "warm-start inv_sq_lengthscales",
                    expected: d,
                    got: h.inv_sq_lengthscales.len(),
                });
            }
        }
        let scales = DataScales::of(&x, d, &y);
        let (lo, hi) = cfg.bounds.log_bounds(&scales);
        let cold = Hyperparams::data_scaled(&scales, cfg.start_noise_frac).to_log();
        let ws = LmlWorkspace::new(&x, n, d);
        let warm = start.filter(|h| h.is_valid()).map(|h| h.to_log());
        let prior = if warm.is_none() || cfg.noise_prior.in_refits {
            cfg.noise_prior.on_log_sn(scales.y_m2)
        } else {
            None
        };
        let mut obj = NegLml::new(ws, &y, lo, hi, prior);
        let warm = warm.map(|w| obj.clamp(&w));
        let fine = Rprop(cfg.rprop.clone());
        // a cold fit's starts stop at the coarser start tolerance; the best is then refined
        let coarse = warm.is_none() && cfg.start_tol_value > cfg.rprop.tol_value;
        let opt = if coarse {
            Rprop(RpropConfig {
                tol_value: cfg.start_tol_value,
                ..cfg.rprop.clone()
            })
        } else {
            fine.clone()
        };
        let mut best: Option<Report> = None;
        if let Some(w) = &warm {
            keep_better(&mut best, fine.minimize(&mut obj, w));
        }
        let cold_fit = warm.is_none();
        if best.as_ref().is_none_or(|b| !b.value.is_finite()) {
            // no warm start, or it is infeasible on the new data: start cold
            let c = obj.clamp(&cold);
            keep_better(&mut best, opt.minimize(&mut obj, &c));
            if cold_fit && cfg.linear_start > 0.0 {
                let k = cfg.linear_start.ln();
                let mut lin = cold.clone();
                lin[0] += k;
                for t in &mut lin[2..] {
                    *t -= k;
                }
                let lin = obj.clamp(&lin);
                keep_better(&mut best, opt.minimize(&mut obj, &lin));
            }
        }
        if cold_fit && cfg.restarts_at(n) > 0 {
            if let Some(b) = best.as_ref().filter(|b| b.value.is_finite()) {
                let incumbent = obj.clamp(&b.x);
                let (cand, work) = screen(&x, d, &y, &scales, &obj, &incumbent, cfg);
                if let Some(c) = cand {
                    keep_better(&mut best, opt.minimize(&mut obj, &c));
                }
                if let Some(b) = best.as_mut() {
                    b.iters += work;
                    b.evals += work;
                }
            }
        }
        if cold_fit && n <= cfg.polish_max_samples && d > 1 {
            if let Some(b) = best.as_ref().filter(|b| b.value.is_finite()) {
                let theta1 = obj.clamp(&b.x);
                let gp1 = Self::from_flat(x.clone(), d, y.clone(), Hyperparams::from_log(&theta1))?;
                let w = super::relevance::sensitivity_weights(&gp1, &x, n);
                let mut tried: Vec<Vec<bool>> = Vec::new();
                for &t in &cfg.polish_thresholds {
                    let off: Vec<bool> = w.iter().map(|&wj| wj < t).collect();
                    if !off.contains(&true) || tried.contains(&off) {
                        continue;
                    }
                    let mut t2 = theta1.clone();
                    for j in (0..d).filter(|&j| off[j]) {
                        t2[2 + j] = obj.lo[2 + j];
                    }
                    keep_better(&mut best, opt.minimize(&mut obj, &t2));
                    tried.push(off);
                }
                for &f in &cfg.polish_noise_factors {
                    // the same optimum with the noise std scaled by f: the structure it must
                    // then explain (or may leave to the noise) leads to a neighbouring basin
                    let mut t3 = theta1.clone();
                    t3[1] = (t3[1] + f.ln()).clamp(obj.lo[1], obj.hi[1]);
                    keep_better(&mut best, opt.minimize(&mut obj, &t3));
                }
            }
        }
        if coarse {
            if let Some(b) = best.as_ref().filter(|b| b.value.is_finite()) {
                // refine from the best start's point with short first steps (it is near an
                // optimum already)
                let refine = Rprop(RpropConfig {
                    step_init: (0.1 * cfg.rprop.step_init).max(cfg.rprop.step_min),
                    ..cfg.rprop.clone()
                });
                let x0 = b.x.clone();
                keep_better(&mut best, refine.minimize(&mut obj, &x0));
            }
        }
        let best = best.expect("at least one start ran");
        let theta = if best.value.is_finite() {
            obj.clamp(&best.x)
        } else {
            obj.clamp(&cold)
        };
        let gp = Self::from_flat(x, d, y, Hyperparams::from_log(&theta))?;
        Ok((gp, best))
    }

    /// Re-optimises the hyperparameters on the current training set, warm-started from the
    /// current ones.
    pub fn refit(&mut self, cfg: &GpFitConfig) -> Result<Report, GpError> {
        let start = self.hyperparams();
        let (gp, rep) = Self::fit_flat(
            std::mem::take(&mut self.x),
            self.d,
            std::mem::take(&mut self.y),
            Some(&start),
            cfg,
        )?;
        *self = gp;
        Ok(rep)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::test_data::data;
    use crate::optim::Objective;
    use approx::assert_relative_eq;

    #[test]
    fn fit_improves_on_start_and_stays_in_bounds() {
        let (x, y) = data(30, 2, 6);
        let cfg = GpFitConfig {
            noise_prior: NoisePrior::off(),
            ..Default::default()
        };
        let (xf, d) = flatten(&x, "x").unwrap();
        let scales = DataScales::of(&xf, d, &y);
        let start = ExactGp::new(&x, &y, Hyperparams::data_scaled(&scales, 0.01)).unwrap();
        let (gp, rep) = ExactGp::fit(&x, &y, &cfg).unwrap();
        assert!(gp.log_marginal_likelihood() > start.log_marginal_likelihood());
        assert!((rep.value + gp.log_marginal_likelihood()).abs() < 1e-8);
        let (lo, hi) = cfg.bounds.log_bounds(&scales);
        for (t, (l, h)) in gp.hyperparams().to_log().iter().zip(lo.iter().zip(&hi)) {
            assert!(*l - 1e-12 <= *t && *t <= *h + 1e-12);
        }
    }

    #[test]
    fn objective_with_noise_prior_matches_central_diff() {
        let (x, y) = data(15, 3, 7);
        let (xf, d) = flatten(&x, "x").unwrap();
        let scales = DataScales::of(&xf, d, &y);
        let (lo, hi) = HyperBounds::default().log_bounds(&scales);
        let prior = NoisePrior::default().on_log_sn(scales.y_m2);
        let mut obj = NegLml::new(LmlWorkspace::new(&xf, 15, d), &y, lo, hi, prior);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for _ in 0..5 {
            let t = obj.clamp(&random_start(&scales, &mut rng));
            let mut g = vec![0.0; d + 2];
            let v = obj.value_grad(&t, &mut g);
            // the value is -LML plus the prior's penalty
            let lml = LmlWorkspace::new(&xf, 15, d).lml(&y, &t, None);
            assert_relative_eq!(v, obj.prior_penalty(t[1]).0 - lml, epsilon = 1e-10);
            for k in 0..d + 2 {
                let h = 1e-5;
                let (mut tp, mut tm) = (t.clone(), t.clone());
                tp[k] += h;
                tm[k] -= h;
                let mut sink = vec![0.0; d + 2];
                let fd =
                    (obj.value_grad(&tp, &mut sink) - obj.value_grad(&tm, &mut sink)) / (2.0 * h);
                assert_relative_eq!(g[k], fd, epsilon = 1e-5, max_relative = 1e-5);
            }
        }
    }

    #[test]
    fn restarts_are_seeded_and_never_end_above_the_single_start() {
        let (x, y) = data(25, 4, 9);
        let single = GpFitConfig {
            polish_max_samples: 0,
            restarts: 0,
            small_restarts: 0,
            ..Default::default()
        };
        let multi = GpFitConfig {
            restarts: 4,
            seed: 3,
            ..Default::default()
        };
        let (_, r0) = ExactGp::fit(&x, &y, &single).unwrap();
        let (a, ra) = ExactGp::fit(&x, &y, &multi).unwrap();
        let (b, _) = ExactGp::fit(&x, &y, &multi).unwrap();
        assert_eq!(a.hyperparams(), b.hyperparams(), "same seed, same fit");
        assert!(ra.value <= r0.value, "{} > {}", ra.value, r0.value);
        assert!(ra.iters > r0.iters, "the restarts ran");
    }

    #[test]
    fn small_fits_restart_and_large_ones_do_not_unless_asked() {
        let c = GpFitConfig::default();
        assert_eq!(c.restarts_at(20), 8);
        assert_eq!(c.restarts_at(50), 8);
        assert_eq!(c.restarts_at(51), 0);
        let c = GpFitConfig { restarts: 12, ..c };
        assert_eq!((c.restarts_at(20), c.restarts_at(400)), (12, 12));
        let c = GpFitConfig {
            small_restarts: 0,
            restarts: 0,
            ..c
        };
        assert_eq!(c.restarts_at(20), 0);
    }

    #[test]
    fn bad_settings_name_the_field() {
        let bad = [
            GpFitConfig {
                polish_thresholds: vec![0.01, 1.0],
                ..Default::default()
            },
            GpFitConfig {
                noise_prior: NoisePrior {
                    log_std: 0.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            GpFitConfig {
                start_noise_frac: -1.0,
                ..Default::default()
            },
        ];
        for (cfg, key) in bad
            .iter()
            .zip(["polish_thresholds", "log_std", "start_noise_frac"])
        {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
        }
        assert!(GpFitConfig::default().validate().is_ok());
    }
}
