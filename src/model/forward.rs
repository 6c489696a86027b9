//! [`ForwardModel`]: one GP per output, relevance determination, Algorithm 2, budget.

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::relevance::sensitivity_weights;
use super::ModelError;
use crate::dynamics::{ActionResponse, AtState, Dynamics};
use crate::gp::{DataScales, ExactGp, GpFitConfig, HyperBounds, Hyperparams, MeanSlice};
use crate::optim::RpropConfig;

/// Which training sample Algorithm 2 replaces when a poorly predicted sample lands close to the
/// training set (some `k(x, X_i) / sf > tau_k`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplaceRule {
    /// The most correlated sample, `arg max_i k(x, X_i)` ([Paper] Algorithm 2; default).
    #[default]
    Nearest,
    /// Of the samples closer than `tau_k`, the one whose target differs most from the new
    /// observation (ours, not the paper's). While the arm holds still after a change, the
    /// nearest sample is the previous iteration's, already recorded under the change; this rule
    /// removes a stale one instead.
    MostConflicting,
}

impl ReplaceRule {
    /// The sample to remove for a new observation `y`, given each training sample's correlation
    /// `corr[i] = k(x, X_i) / sf` with the new input and its target `targets[i]`; `None` if no
    /// correlation exceeds `tau_k` (the new sample is then only added). Ties: the first.
    pub fn choose(self, corr: &[f64], targets: &[f64], y: f64, tau_k: f64) -> Option<usize> {
        let score = |i: usize| match self {
            ReplaceRule::Nearest => corr[i],
            ReplaceRule::MostConflicting => (targets[i] - y).abs(),
        };
        (0..corr.len())
            .filter(|&i| corr[i] > tau_k)
            .fold(None, |best, i| match best {
                Some(b) if score(b) >= score(i) => Some(b),
                _ => Some(i),
            })
    }
}

/// Settings of the forward model. Defaults: the paper's where it gives one, else ours (said so).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForwardModelConfig {
    /// Relevance determination on (default: true, [Paper] Sec. III-A.2). Off: every GP keeps
    /// every input.
    pub relevance: bool,
    /// Drop an input whose normalised sensitivity weight (see [`super::relevance`]) is below this,
    /// unitless in [0, 1) (default: 0.01, ours; the paper says "a small threshold").
    pub relevance_threshold: f64,
    /// Every this many refits of an output, the refit considers its dropped inputs again (they
    /// restart at `lambda_j spread_j^2 = 0.01`), so a dropped input can come back when the data
    /// say so; 0 = never, which is the paper's procedure (each refit considers only the inputs
    /// kept at the previous one, [Paper] Sec. IV-D). Default: 10, ours. Measured on the default
    /// specs (5 seeds): with 0, claim C5a passes (own-joint fraction 0.7–0.9 against 0–0.2) but
    /// adaptation gets worse (C6b: 4 of 5 seeds do not re-acquire within 15 iterations, against
    /// 3 of 5 over 10), and the payload test of the loop fails on its seed.
    pub retest_every: usize,
    /// Algorithm 2's prediction-error threshold `tau_q`, **relative to each output's RMS** over
    /// the initial training set (outputs have different units: `dq` vs `dqdot`): a sample is
    /// learned when `|y - y_hat| > tau_q * rms(y)` (default: 0.05, ours; the paper gives no value).
    pub tau_q: f64,
    /// Algorithm 2's closeness threshold `tau_k`, **relative to the signal variance** (a
    /// correlation in (0, 1)): the nearest training sample is replaced when
    /// `max_i k(x, X_i) / sf > tau_k` (default: 0.9, ours).
    pub tau_k: f64,
    /// Which sample Algorithm 2 removes when the new one lands close to the training set
    /// (default: [`ReplaceRule::Nearest`], the paper's).
    pub replace: ReplaceRule,
    /// Training-set budget per output (default: 300, ours; the paper has none). When full, adding
    /// a sample that replaces nothing first evicts that output's **oldest** sample (FIFO): the
    /// world may have changed since it was recorded, and it keeps the newest experience.
    pub max_samples: usize,
    /// Rprop iterations of the initial fit (default: 100).
    pub fit_iters: usize,
    /// Rprop iterations of each warm-started refit after an update (default: 20).
    pub refit_iters: usize,
    /// The hyperparameter optimiser (its `max_iters` is replaced by `fit_iters`/`refit_iters`;
    /// default: iRprop+ with `step_init` 0.5 log-units, `tol_grad` 1e-4, `tol_value` 0.01 nats
    /// over 5 iterations).
    pub rprop: RpropConfig,
    /// Hyperparameter bounds relative to the data's scales (default: [`HyperBounds::default`]).
    pub bounds: HyperBounds,
    /// Start noise variance as a fraction of `mean(y^2)` for a cold fit (default: 0.01).
    pub start_noise_frac: f64,
    /// Initial fits of up to this many samples also try a second start (see
    /// [`GpFitConfig::polish_max_samples`]; default: 50; refits never do).
    pub polish_max_samples: usize,
    /// Refit an output even when its training set did not change in an update (default: false:
    /// the objective is then identical and the warm start already sits at its optimum).
    pub refit_unchanged: bool,
}

impl Default for ForwardModelConfig {
    fn default() -> Self {
        let gp = GpFitConfig::default();
        ForwardModelConfig {
            relevance: true,
            relevance_threshold: 0.01,
            retest_every: 10,
            tau_q: 0.05,
            tau_k: 0.9,
            replace: ReplaceRule::Nearest,
            max_samples: 300,
            fit_iters: 100,
            refit_iters: 20,
            rprop: gp.rprop,
            bounds: gp.bounds,
            start_noise_frac: gp.start_noise_frac,
            polish_max_samples: gp.polish_max_samples,
            refit_unchanged: false,
        }
    }
}

impl ForwardModelConfig {
    /// Checks every setting; the error names the field to fix.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |key: &'static str, reason: &str| {
            Err(ModelError::InvalidConfig {
                key,
                reason: reason.to_string(),
            })
        };
        if !(0.0..1.0).contains(&self.relevance_threshold) {
            return bad("relevance_threshold", "must lie in [0, 1)");
        }
        if !(self.tau_q >= 0.0 && self.tau_q.is_finite()) {
            return bad("tau_q", "must be finite and >= 0");
        }
        if !(self.tau_k > 0.0 && self.tau_k <= 1.0) {
            return bad("tau_k", "must lie in (0, 1] (a correlation)");
        }
        if self.max_samples < 2 {
            return bad("max_samples", "must be >= 2");
        }
        if !(self.start_noise_frac > 0.0 && self.start_noise_frac.is_finite()) {
            return bad("start_noise_frac", "must be finite and > 0");
        }
        self.rprop
            .validate()
            .map_err(|e| ModelError::InvalidConfig {
                key: "rprop",
                reason: e.to_string(),
            })?;
        self.bounds
            .validate()
            .map_err(|e| ModelError::InvalidConfig {
                key: "bounds",
                reason: e.to_string(),
            })?;
        Ok(())
    }

    fn gp_cfg(&self, iters: usize, polish: bool) -> GpFitConfig {
        GpFitConfig {
            bounds: self.bounds.clone(),
            start_noise_frac: self.start_noise_frac,
            polish_max_samples: if polish { self.polish_max_samples } else { 0 },
            rprop: RpropConfig {
                max_iters: iters,
                ..self.rprop.clone()
            },
        }
    }
}

/// What one [`ForwardModel::update`] did.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct UpdateReport {
    /// Samples added, summed over outputs (every learned sample is added, replacing or not).
    pub added: usize,
    /// Of those, samples that replaced a nearby training sample (adaptation), summed over outputs.
    pub replaced: usize,
    /// Oldest samples evicted because an output's budget was full.
    pub evicted: usize,
    /// `|y_i - y_hat_i|` per output, before the update.
    pub abs_errors: Vec<f64>,
    /// Wall time of Algorithm 2's predictions and rank-one changes (s).
    pub update_s: f64,
    /// Wall time of the refits (s).
    pub refit_s: f64,
}

/// One output's GP, its own training set (full inputs) and its relevance state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputModel {
    /// Training inputs over **all** model inputs, row-major `n x n_inputs`.
    x: Vec<f64>,
    /// Insertion stamp of each sample (for the FIFO budget).
    stamp: Vec<u64>,
    /// Kept input indices, increasing.
    kept: Vec<usize>,
    /// Last fitted `lambda_j` of every input (dropped inputs keep the value they were dropped with).
    lambda_full: Vec<f64>,
    /// Last relevance weight of every input (0 for dropped).
    weights: Vec<f64>,
    /// RMS of the targets at the initial fit (scale of `tau_q`).
    y_rms: f64,
    /// Refits since dropped inputs were last reconsidered.
    refits_since_retest: usize,
    /// The GP over the kept inputs (holds the targets).
    gp: ExactGp,
}

fn gather_rows(x: &[f64], n_in: usize, cols: &[usize]) -> Vec<f64> {
    let n = x.len() / n_in.max(1);
    let mut out = Vec::with_capacity(n * cols.len());
    for i in 0..n {
        for &c in cols {
            out.push(x[i * n_in + c]);
        }
    }
    out
}

impl OutputModel {
    /// Trains over the inputs `consider` (warm from `start` if given), then applies relevance.
    fn train(
        x: Vec<f64>,
        stamp: Vec<u64>,
        y: Vec<f64>,
        n_in: usize,
        consider: Vec<usize>,
        start: Option<(&Hyperparams, &[f64])>,
        iters: usize,
        cfg: &ForwardModelConfig,
    ) -> Result<(Self, f64), crate::gp::GpError> {
        let xs = gather_rows(&x, n_in, &consider);
        let warm = start.map(|(h, lam_full)| Hyperparams {
            signal_var: h.signal_var,
            noise_std: h.noise_std,
            inv_sq_lengthscales: consider.iter().map(|&c| lam_full[c]).collect(),
        });
        let (gp, _rep) = ExactGp::fit_flat(
            xs.clone(),
            consider.len(),
            y,
            warm.as_ref(),
            &cfg.gp_cfg(iters, start.is_none()),
        )?;
        let n = gp.n_samples();
        let w = sensitivity_weights(&gp, &xs, n);
        let mut lambda_full = match start {
            Some((_, l)) => l.to_vec(),
            None => vec![0.0; n_in],
        };
        let mut weights = vec![0.0; n_in];
        for (k, &c) in consider.iter().enumerate() {
            lambda_full[c] = gp.inv_sq_lengthscales()[k];
            weights[c] = w[k];
        }
        let keep_local: Vec<usize> = if cfg.relevance {
            let imax = (0..w.len()).fold(0, |b, k| if w[k] > w[b] { k } else { b });
            (0..w.len())
                .filter(|&k| k == imax || w[k] >= cfg.relevance_threshold)
                .collect()
        } else {
            (0..w.len()).collect()
        };
        let kept: Vec<usize> = keep_local.iter().map(|&k| consider[k]).collect();
        for c in 0..n_in {
            if !kept.contains(&c) {
                weights[c] = 0.0;
            }
        }
        let gp = if kept.len() == consider.len() {
            gp
        } else {
            // Drop the irrelevant dimensions, hyperparameters fixed (the next refit trains on the
            // kept ones only, as [Paper] Sec. IV-D does).
            let h = gp.hyperparams();
            let hk = Hyperparams {
                signal_var: h.signal_var,
                noise_std: h.noise_std,
                inv_sq_lengthscales: keep_local
                    .iter()
                    .map(|&k| h.inv_sq_lengthscales[k])
                    .collect(),
            };
            ExactGp::from_flat(
                gather_rows(&x, n_in, &kept),
                kept.len(),
                gp.train_targets().to_vec(),
                hk,
            )?
        };
        let y_rms = DataScales::of(&[], 0, gp.train_targets()).y_m2.sqrt();
        let om = OutputModel {
            x,
            stamp,
            kept,
            lambda_full,
            weights,
            y_rms,
            refits_since_retest: 0,
            gp,
        };
        Ok((om, y_rms))
    }

    fn n(&self) -> usize {
        self.gp.n_samples()
    }

    /// Removes sample `i` from the training set (rank-one on the GP).
    fn remove(&mut self, i: usize, n_in: usize) -> Result<(), crate::gp::GpError> {
        self.gp.remove_sample(i)?;
        self.x.drain(i * n_in..(i + 1) * n_in);
        self.stamp.remove(i);
        Ok(())
    }

    fn refit(&mut self, n_in: usize, cfg: &ForwardModelConfig) -> Result<(), crate::gp::GpError> {
        let retest = cfg.relevance
            && cfg.retest_every > 0
            && self.kept.len() < n_in
            && self.refits_since_retest + 1 >= cfg.retest_every;
        let mut lam = self.lambda_full.clone();
        let consider: Vec<usize> = if retest {
            let scales = DataScales::of(&self.x, n_in, self.gp.train_targets());
            for c in 0..n_in {
                if !self.kept.contains(&c) {
                    lam[c] = 0.01 / scales.x_spread[c].powi(2);
                }
            }
            (0..n_in).collect()
        } else {
            self.kept.clone()
        };
        let h = self.gp.hyperparams();
        let (mut om, _) = OutputModel::train(
            std::mem::take(&mut self.x),
            std::mem::take(&mut self.stamp),
            self.gp.train_targets().to_vec(),
            n_in,
            consider,
            Some((&h, &lam)),
            cfg.refit_iters,
            cfg,
        )?;
        om.y_rms = self.y_rms;
        om.refits_since_retest = if retest {
            0
        } else {
            self.refits_since_retest + 1
        };
        *self = om;
        Ok(())
    }
}

/// The learned forward model `dS = F(S, A)`: one GP per output over inputs `X = [S, A]`, each
/// with its own training set and its own kept inputs.
///
/// ```
/// use sensorimotor::model::{ForwardModel, ForwardModelConfig};
/// let x: Vec<Vec<f64>> = (0..30).map(|i| vec![(i as f64 * 0.37).sin(), (i as f64 * 0.91).cos()]).collect();
/// let y: Vec<Vec<f64>> = x.iter().map(|r| vec![0.1 * r[0]]).collect();
/// let m = ForwardModel::fit(&x, &y, vec!["q".into(), "tau".into()], vec!["dq".into()], ForwardModelConfig::default()).unwrap();
/// assert_eq!(m.kept_inputs(0), &[0]);
/// let (mean, var) = m.predict(&[0.5, 0.0]);
/// assert!((mean[0] - 0.05).abs() < 1e-3 && var[0] >= 0.0);
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForwardModel {
    input_names: Vec<String>,
    output_names: Vec<String>,
    cfg: ForwardModelConfig,
    outputs: Vec<OutputModel>,
    total_added: usize,
    total_replaced: usize,
    total_evicted: usize,
    next_stamp: u64,
}

fn check_rows(
    rows: &[Vec<f64>],
    width: usize,
    what: &'static str,
    names: &[String],
) -> Result<(), ModelError> {
    for (i, r) in rows.iter().enumerate() {
        if r.len() != width {
            return Err(ModelError::DimensionMismatch {
                what: format!("{what} row {i}"),
                expected: width,
                got: r.len(),
            });
        }
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite {
                what,
                row: i,
                column: names[j].clone(),
                value: r[j],
            });
        }
    }
    Ok(())
}

impl ForwardModel {
    /// Fits one GP per output (in parallel) to samples `x` (rows `[S, A]`) and `y` (rows `dS`),
    /// from the data's own scales, with relevance determination if `cfg.relevance`.
    pub fn fit(
        x: &[Vec<f64>],
        y: &[Vec<f64>],
        input_names: Vec<String>,
        output_names: Vec<String>,
        cfg: ForwardModelConfig,
    ) -> Result<Self, ModelError> {
        cfg.validate()?;
        if x.is_empty() {
            return Err(ModelError::Empty);
        }
        if y.len() != x.len() {
            return Err(ModelError::DimensionMismatch {
                what: "output rows".into(),
                expected: x.len(),
                got: y.len(),
            });
        }
        let (n_in, n_out) = (input_names.len(), output_names.len());
        if n_in == 0 || n_out == 0 {
            return Err(ModelError::InvalidConfig {
                key: "inputs/outputs",
                reason: "need at least one input and one output".into(),
            });
        }
        check_rows(x, n_in, "input", &input_names)?;
        check_rows(y, n_out, "output", &output_names)?;
        if x.len() > cfg.max_samples {
            return Err(ModelError::InvalidConfig {
                key: "max_samples",
                reason: format!(
                    "{} samples exceed the budget of {}; raise max_samples or subsample",
                    x.len(),
                    cfg.max_samples
                ),
            });
        }
        let xf: Vec<f64> = x.concat();
        let n = x.len();
        let outputs: Vec<OutputModel> = (0..n_out)
            .into_par_iter()
            .map(|i| {
                let yi: Vec<f64> = y.iter().map(|r| r[i]).collect();
                OutputModel::train(
                    xf.clone(),
                    (0..n as u64).collect(),
                    yi,
                    n_in,
                    (0..n_in).collect(),
                    None,
                    cfg.fit_iters,
                    &cfg,
                )
                .map(|(om, _)| om)
                .map_err(|source| ModelError::Gp {
                    output: output_names[i].clone(),
                    source,
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(ForwardModel {
            input_names,
            output_names,
            cfg,
            outputs,
            total_added: 0,
            total_replaced: 0,
            total_evicted: 0,
            next_stamp: n as u64,
        })
    }

    /// Algorithm 2 ([Paper]) for one new sample `(x, y)` on every output `i`: predict `y_hat_i`
    /// on the kept inputs; if `|y_i - y_hat_i| > tau_q * rms_i`, remove the most correlated
    /// training sample when `max k / sf > tau_k` (adaptation), evict the oldest if the budget
    /// is full, and add the sample (rank-one, O(N^2)). Then refit (warm, `refit_iters`) every
    /// output whose training set changed, in parallel; each refit considers only the inputs
    /// kept last time, except every `retest_every`-th, which reconsiders the dropped ones.
    pub fn update(&mut self, x: &[f64], y: &[f64]) -> Result<UpdateReport, ModelError> {
        let (n_in, n_out) = (self.n_inputs(), self.n_outputs());
        check_rows(
            std::slice::from_ref(&x.to_vec()),
            n_in,
            "input",
            &self.input_names,
        )?;
        check_rows(
            std::slice::from_ref(&y.to_vec()),
            n_out,
            "output",
            &self.output_names,
        )?;
        let t0 = Instant::now();
        let mut rep = UpdateReport {
            abs_errors: vec![0.0; n_out],
            ..Default::default()
        };
        let mut changed = vec![false; n_out];
        let mut xr = Vec::with_capacity(n_in);
        let mut kbuf = Vec::new();
        for i in 0..n_out {
            let cfg = &self.cfg;
            let om = &mut self.outputs[i];
            xr.clear();
            xr.extend(om.kept.iter().map(|&c| x[c]));
            let y_hat = om.gp.predict_mean(&xr);
            let err = (y[i] - y_hat).abs();
            rep.abs_errors[i] = err;
            if !(err > cfg.tau_q * om.y_rms) {
                continue;
            }
            let wrap = |source| ModelError::Gp {
                output: self.output_names[i].clone(),
                source,
            };
            om.gp.prior_cov(&xr, &mut kbuf);
            let sf = om.gp.signal_var();
            kbuf.iter_mut().for_each(|k| *k /= sf);
            let close = cfg
                .replace
                .choose(&kbuf, om.gp.train_targets(), y[i], cfg.tau_k);
            if let Some(id) = close {
                om.remove(id, n_in).map_err(wrap)?;
                rep.replaced += 1;
            } else if om.n() >= cfg.max_samples {
                let oldest = (0..om.n()).min_by_key(|&k| om.stamp[k]).unwrap_or(0);
                om.remove(oldest, n_in).map_err(wrap)?;
                rep.evicted += 1;
            }
            om.gp.add_sample(&xr, y[i]).map_err(wrap)?;
            om.x.extend_from_slice(x);
            om.stamp.push(self.next_stamp);
            rep.added += 1;
            changed[i] = true;
        }
        self.next_stamp += 1;
        rep.update_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let cfg = &self.cfg;
        let names = &self.output_names;
        self.outputs
            .par_iter_mut()
            .enumerate()
            .filter(|(i, _)| changed[*i] || cfg.refit_unchanged)
            .map(|(i, om)| {
                om.refit(n_in, cfg).map_err(|source| ModelError::Gp {
                    output: names[i].clone(),
                    source,
                })
            })
            .collect::<Result<Vec<()>, _>>()?;
        rep.refit_s = t1.elapsed().as_secs_f64();
        self.total_added += rep.added;
        self.total_replaced += rep.replaced;
        self.total_evicted += rep.evicted;
        Ok(rep)
    }

    /// Number of inputs (`state_dim + action_dim`).
    pub fn n_inputs(&self) -> usize {
        self.input_names.len()
    }
    /// Number of outputs (`state_dim`).
    pub fn n_outputs(&self) -> usize {
        self.output_names.len()
    }
    /// Input names.
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }
    /// Output names.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }
    /// The settings.
    pub fn config(&self) -> &ForwardModelConfig {
        &self.cfg
    }
    /// Training-set size of output `output`.
    pub fn n_samples(&self, output: usize) -> usize {
        self.outputs[output].n()
    }
    /// Samples added by [`ForwardModel::update`] so far, summed over outputs.
    pub fn total_added(&self) -> usize {
        self.total_added
    }
    /// Of those, samples that replaced a nearby one (adaptation), summed over outputs.
    pub fn total_replaced(&self) -> usize {
        self.total_replaced
    }
    /// Samples evicted by the budget, summed over outputs.
    pub fn total_evicted(&self) -> usize {
        self.total_evicted
    }
    /// The inputs output `output` keeps (indices into the inputs, increasing).
    pub fn kept_inputs(&self, output: usize) -> &[usize] {
        &self.outputs[output].kept
    }
    /// Normalised (max 1) scale-free relevance weights of all inputs for output `output` (0 for
    /// dropped inputs), as of its last fit ([Paper] Fig. 5; see [`super::relevance`]).
    pub fn relevance_weights(&self, output: usize) -> Vec<f64> {
        self.outputs[output].weights.clone()
    }
    /// Last fitted `lambda_j` of every input for output `output` (a dropped input keeps the
    /// value it was dropped with).
    pub fn inv_sq_lengthscales_full(&self, output: usize) -> &[f64] {
        &self.outputs[output].lambda_full
    }
    /// The GP of output `output` (over its kept inputs).
    pub fn gp(&self, output: usize) -> &ExactGp {
        &self.outputs[output].gp
    }

    /// Predictive mean and latent variance of every output at `x` (all inputs).
    pub fn predict(&self, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut scratch = Vec::new();
        let mut xr = Vec::new();
        self.outputs
            .iter()
            .map(|om| {
                xr.clear();
                xr.extend(om.kept.iter().map(|&c| x[c]));
                om.gp.predict_with(&xr, &mut scratch)
            })
            .unzip()
    }

    /// Predictive means at every row of `xs`, and latent variances, per row then output.
    pub fn predict_batch(&self, xs: &[Vec<f64>]) -> Vec<(Vec<f64>, Vec<f64>)> {
        xs.par_iter().map(|x| self.predict(x)).collect()
    }
}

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
                action_dim: self.action_dim(),
                outputs,
            }),
            None => Box::new(AtState { model: self, s }),
        }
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
struct ForwardAtState {
    action_dim: usize,
    outputs: Vec<OutputAtState>,
}

impl ActionResponse for ForwardAtState {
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
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn names(p: &str, n: usize) -> Vec<String> {
        (0..n).map(|i| format!("{p}{i}")).collect()
    }

    fn sample(rng: &mut ChaCha8Rng, d: usize) -> Vec<f64> {
        (0..d).map(|_| rng.gen_range(-1.0..1.0)).collect()
    }

    #[test]
    fn config_validation_names_the_field() {
        let e = ForwardModelConfig {
            tau_k: 1.5,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("tau_k"), "{e}");
        assert!(ForwardModelConfig::default().validate().is_ok());
    }

    #[test]
    fn rejects_nan_and_ragged_rows() {
        let x = vec![vec![0.0, 1.0], vec![f64::NAN, 1.0]];
        let y = vec![vec![0.0], vec![1.0]];
        let e = ForwardModel::fit(&x, &y, names("x", 2), names("y", 1), Default::default())
            .unwrap_err();
        assert!(matches!(e, ModelError::NonFinite { row: 1, .. }), "{e}");
        let x = vec![vec![0.0, 1.0], vec![1.0]];
        assert!(matches!(
            ForwardModel::fit(&x, &y, names("x", 2), names("y", 1), Default::default()),
            Err(ModelError::DimensionMismatch { .. })
        ));
    }

    #[test]
    fn fit_is_deterministic_and_thread_count_independent() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let x: Vec<Vec<f64>> = (0..25).map(|_| sample(&mut rng, 4)).collect();
        let y: Vec<Vec<f64>> = x
            .iter()
            .map(|r| vec![r[0] + r[1], (2.0 * r[2]).sin(), 0.1 * r[3]])
            .collect();
        let fit =
            || ForwardModel::fit(&x, &y, names("x", 4), names("y", 3), Default::default()).unwrap();
        let a = serde_json::to_string(&fit()).unwrap();
        let b = serde_json::to_string(&fit()).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let c = serde_json::to_string(&pool.install(fit)).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
    }

    #[test]
    fn serde_round_trip_predicts_the_same() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let x: Vec<Vec<f64>> = (0..20).map(|_| sample(&mut rng, 3)).collect();
        let y: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0] * r[1], r[2]]).collect();
        let m =
            ForwardModel::fit(&x, &y, names("x", 3), names("y", 2), Default::default()).unwrap();
        let back: ForwardModel = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
        assert_eq!(m.predict(&[0.1, 0.2, 0.3]), back.predict(&[0.1, 0.2, 0.3]));
    }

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

    #[test]
    fn replace_rules_pick_the_nearest_or_the_most_conflicting_close_sample() {
        // correlations with the new input, and the samples' targets; the new target is 3.0
        let corr = [0.95, 0.99, 0.2, 0.91, 0.99];
        let targets = [0.1, 2.9, -5.0, 0.0, 3.0];
        // nearest: the highest correlation (first of the tied 0.99s), whatever its target
        assert_eq!(
            ReplaceRule::Nearest.choose(&corr, &targets, 3.0, 0.9),
            Some(1)
        );
        // most conflicting: of those above tau_k, the target furthest from 3.0 (sample 2 is
        // further but not close)
        assert_eq!(
            ReplaceRule::MostConflicting.choose(&corr, &targets, 3.0, 0.9),
            Some(3)
        );
        for rule in [ReplaceRule::Nearest, ReplaceRule::MostConflicting] {
            assert_eq!(rule.choose(&corr, &targets, 3.0, 0.995), None);
            assert_eq!(rule.choose(&[], &[], 3.0, 0.9), None);
        }
    }

    #[test]
    fn update_replaces_one_close_sample_under_either_rule() {
        // The world changes at x = (0, 0): the target jumps by 3 (old targets are below 1.4).
        // A poorly predicted sample close to the training set replaces one sample under either
        // rule (which one is `choose`'s business, tested above).
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let x: Vec<Vec<f64>> = (0..30).map(|_| sample(&mut rng, 2)).collect();
        let y: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0].sin() + 0.5 * r[1]]).collect();
        for rule in [ReplaceRule::Nearest, ReplaceRule::MostConflicting] {
            let cfg = ForwardModelConfig {
                replace: rule,
                relevance: false,
                ..Default::default()
            };
            let mut m = ForwardModel::fit(&x, &y, names("x", 2), names("y", 1), cfg).unwrap();
            let rep = m.update(&[0.0, 0.0], &[3.0]).unwrap();
            assert_eq!((rep.added, rep.replaced), (1, 1), "{rule:?}");
            assert_eq!(m.n_samples(0), 30);
            let changed = m.gp(0).train_targets().iter().filter(|&&t| t > 2.0).count();
            assert_eq!(changed, 1, "{rule:?}");
        }
    }

    #[test]
    fn budget_evicts_oldest_first() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let x: Vec<Vec<f64>> = (0..10).map(|_| sample(&mut rng, 2)).collect();
        let y: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0]]).collect();
        let cfg = ForwardModelConfig {
            max_samples: 10,
            tau_q: 0.0,
            tau_k: 1.0,
            relevance: false,
            ..Default::default()
        };
        let mut m = ForwardModel::fit(&x, &y, names("x", 2), names("y", 1), cfg).unwrap();
        let first = m.outputs[0].x[..2].to_vec();
        let r = m.update(&[5.0, 5.0], &[100.0]).unwrap();
        assert_eq!((r.added, r.replaced, r.evicted), (1, 0, 1));
        assert_eq!(m.n_samples(0), 10);
        assert_ne!(
            m.outputs[0].x[..2].to_vec(),
            first,
            "the oldest sample went first"
        );
        assert_eq!(m.total_evicted(), 1);
    }
}
