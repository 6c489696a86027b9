//! [`ForwardModel`]: one GP per output, relevance determination, Algorithm 2, budget.

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::output::OutputModel;
use super::{ForwardModelConfig, ModelError};
use crate::gp::ExactGp;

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
    pub(super) input_names: Vec<String>,
    pub(super) output_names: Vec<String>,
    cfg: ForwardModelConfig,
    pub(super) outputs: Vec<OutputModel>,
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
        Self::fit_with_progress(x, y, input_names, output_names, cfg, &|_| {})
    }

    /// [`ForwardModel::fit`], calling `done(i)` as output `i`'s fit finishes (from the worker
    /// thread that fitted it; the order varies, the model does not).
    pub fn fit_with_progress(
        x: &[Vec<f64>],
        y: &[Vec<f64>],
        input_names: Vec<String>,
        output_names: Vec<String>,
        cfg: ForwardModelConfig,
        done: &(dyn Fn(usize) + Sync),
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
        if !cfg.tau_q_abs.is_empty() && cfg.tau_q_abs.len() != n_out {
            return Err(ModelError::InvalidConfig {
                key: "tau_q_abs",
                reason: format!(
                    "has {} thresholds for {n_out} outputs; give one per output or none",
                    cfg.tau_q_abs.len()
                ),
            });
        }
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
                    cfg.fit.rprop.max_iters,
                    cfg.fit.seed.wrapping_add(i as u64),
                    &cfg.for_output(i),
                )
                .map(|(om, _)| {
                    done(i);
                    om
                })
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
    /// output whose training set changed since its last refit and whose refit is due in this
    /// update ([`ForwardModelConfig::refit_every`]; by default every update), in parallel; each refit considers only the inputs
    /// kept last time ([Paper] Sec. IV-D), except within `retest_on_change` updates of a
    /// replacement in that output (a detected change) and, if set, every `retest_every`-th refit,
    /// which reconsider the dropped ones.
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
            let threshold = cfg
                .tau_q_abs
                .get(i)
                .copied()
                .unwrap_or(cfg.tau_q * om.y_rms);
            if !(err > threshold) {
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
                om.last_change = Some(self.next_stamp);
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
        let now = self.next_stamp;
        self.next_stamp += 1;
        rep.update_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let cfg = &self.cfg;
        let names = &self.output_names;
        for (om, &c) in self.outputs.iter_mut().zip(&changed) {
            om.refit_pending |= c || cfg.refit_unchanged;
        }
        let every = cfg.refit_every.max(1) as u64;
        self.outputs
            .par_iter_mut()
            .enumerate()
            .filter(|(i, om)| om.refit_pending && (now + *i as u64) % every == 0)
            .map(|(i, om)| {
                om.refit_pending = false;
                om.refit(n_in, now, &cfg.for_output(i))
                    .map_err(|source| ModelError::Gp {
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

    /// The same model with every input kept: each output's GP over all inputs on its own training
    /// set, with its last fitted hyperparameters (a dropped input's `lambda_j` as it was dropped
    /// with) and relevance determination off, so that its refits consider and keep every input.
    /// It predicts like a model that never dropped anything from the hyperparameters this one
    /// found, and lets the cost of relevance determination be measured at equal work
    /// ([`ForwardModel::refit_kept`] on both).
    pub fn with_all_inputs(&self) -> Result<ForwardModel, ModelError> {
        let n_in = self.n_inputs();
        let all: Vec<usize> = (0..n_in).collect();
        let mut m = self.clone();
        m.cfg.relevance = false;
        for (om, name) in m.outputs.iter_mut().zip(&self.output_names) {
            let h = om.gp.hyperparams();
            let hyp = crate::gp::Hyperparams {
                inv_sq_lengthscales: om.lambda_full.clone(),
                ..h
            };
            let targets = om.gp.train_targets().to_vec();
            om.gp = ExactGp::from_flat(om.x.clone(), n_in, targets, hyp).map_err(|source| {
                ModelError::Gp {
                    output: name.clone(),
                    source,
                }
            })?;
            om.kept = all.clone();
        }
        Ok(m)
    }

    /// One warm refit of every output on the inputs it keeps: Algorithm 2's refit without
    /// re-testing dropped inputs, every output in parallel as in [`ForwardModel::update`]. With
    /// `full_budget` the optimiser's stopping tolerances are off, so every refit runs exactly
    /// `refit_iters` iterations: two models then do the same number of likelihood evaluations
    /// whatever their distance from an optimum. The loop refits through `update`; this is what
    /// the `relevance` study and `benches/relevance.rs` time (claim C5d).
    pub fn refit_kept(&mut self, full_budget: bool) -> Result<(), ModelError> {
        let mut c = self.cfg.clone();
        c.retest_every = 0;
        c.retest_on_change = 0;
        if full_budget {
            c.fit.rprop.tol_grad = 0.0;
            c.fit.rprop.tol_value = 0.0;
        }
        let (n_in, now) = (self.n_inputs(), self.next_stamp);
        let names = &self.output_names;
        self.outputs
            .par_iter_mut()
            .enumerate()
            .map(|(i, om)| {
                om.refit(n_in, now, &c.for_output(i))
                    .map_err(|source| ModelError::Gp {
                        output: names[i].clone(),
                        source,
                    })
            })
            .collect::<Result<Vec<()>, _>>()?;
        Ok(())
    }

    /// Checks a model read back from a file before it is used (`sensorimotor predict`): its
    /// settings; names present and distinct; one output model per output name; per output, the
    /// training set's shape (`n x inputs`), stamps, kept inputs (increasing, in range, the GP's
    /// dimension), the GP's training inputs equal to the kept columns of the training set,
    /// finite lambdas and weights, hyperparameters inside the settings' bounds for that output's
    /// data (where the fit leaves them), and a finite factorisation. A failure names the output
    /// and what is wrong ([`ModelError::Corrupt`]).
    pub fn validate(&self) -> Result<(), ModelError> {
        let corrupt = |what: String| Err(ModelError::Corrupt { what });
        self.cfg.validate()?;
        let (n_in, n_out) = (self.n_inputs(), self.n_outputs());
        if n_in == 0 || n_out == 0 {
            return corrupt("no inputs or no outputs".into());
        }
        for (kind, names) in [("input", &self.input_names), ("output", &self.output_names)] {
            for (i, n) in names.iter().enumerate() {
                if n.is_empty() || names[..i].contains(n) {
                    return corrupt(format!("{kind} name `{n}` is empty or given twice"));
                }
            }
        }
        if self.outputs.len() != n_out {
            return corrupt(format!(
                "{} output models for {n_out} output names",
                self.outputs.len()
            ));
        }
        for (om, name) in self.outputs.iter().zip(&self.output_names) {
            let at = |what: String| corrupt(format!("output `{name}`: {what}"));
            let n = om.gp.n_samples();
            if om.x.len() != n * n_in {
                return at(format!(
                    "{} training input values for {n} samples of {n_in} inputs",
                    om.x.len()
                ));
            }
            if om.stamp.len() != n {
                return at(format!("{} stamps for {n} samples", om.stamp.len()));
            }
            let k = &om.kept;
            if k.is_empty()
                || k.windows(2).any(|w| w[0] >= w[1])
                || k.iter().any(|&c| c >= n_in)
                || k.len() != om.gp.dim()
            {
                return at(format!(
                    "kept inputs {k:?} must be increasing indices below {n_in}, one per GP input ({})",
                    om.gp.dim()
                ));
            }
            for (i, &c) in k.iter().enumerate() {
                for s in 0..n {
                    if om.gp.train_input(s)[i].to_bits() != om.x[s * n_in + c].to_bits() {
                        return at(format!(
                            "the GP's input {i} is not input {c} (`{}`) of the training set (sample {s})",
                            self.input_names[c]
                        ));
                    }
                }
            }
            if om.lambda_full.len() != n_in || om.weights.len() != n_in {
                return at(format!(
                    "{} lambdas and {} weights for {n_in} inputs",
                    om.lambda_full.len(),
                    om.weights.len()
                ));
            }
            if let Some(v) = om
                .lambda_full
                .iter()
                .chain(&om.weights)
                .find(|v| !(v.is_finite() && **v >= 0.0))
            {
                return at(format!("a lambda or weight is {v}, not finite and >= 0"));
            }
            if !(om.y_rms.is_finite() && om.y_rms >= 0.0) {
                return at(format!("y_rms = {} is not finite and >= 0", om.y_rms));
            }
            // The hyperparameters where the fit leaves them: inside the bounds relative to
            // this output's own data (a huge `signal_var` would predict garbage).
            let xs: Vec<f64> = (0..n).flat_map(|s| om.gp.train_input(s).to_vec()).collect();
            let scales = crate::gp::DataScales::of(&xs, k.len(), om.gp.train_targets());
            let (lo, hi) = self.cfg.fit.bounds.log_bounds(&scales);
            let h = om.gp.hyperparams();
            let names: Vec<String> = ["signal_var".to_string(), "noise_std".to_string()]
                .into_iter()
                .chain(
                    k.iter()
                        .map(|&c| format!("inv_sq_lengthscale of `{}`", self.input_names[c])),
                )
                .collect();
            for (j, v) in h.to_log().iter().enumerate() {
                let slack = 1e-9 * (1.0 + lo[j].abs().max(hi[j].abs()));
                if !(*v >= lo[j] - slack && *v <= hi[j] + slack) {
                    return at(format!(
                        "{} = {:e} is outside the fit's bounds [{:e}, {:e}] for this output's data",
                        names[j],
                        v.exp(),
                        lo[j].exp(),
                        hi[j].exp()
                    ));
                }
            }
            if !om.gp.log_marginal_likelihood().is_finite()
                || om.gp.alpha().iter().any(|a| !a.is_finite())
            {
                return at("its factorisation is not finite".into());
            }
        }
        Ok(())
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
    /// Log marginal likelihood of output `output`'s last fit before relevance pruning (nats): for
    /// the initial fit, that of the GP over all inputs; for a refit, over the inputs it
    /// considered. NaN for a model loaded from a file that predates it. The kept-input model's is
    /// `self.gp(output).log_marginal_likelihood()` (its hyperparameters frozen at the pruning).
    pub fn log_marginal_likelihood_full(&self, output: usize) -> f64 {
        self.outputs[output].lml_full.unwrap_or(f64::NAN)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_data::{names, sample};
    use crate::model::ReplaceRule;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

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
    fn validate_accepts_a_fitted_model_and_rejects_edited_ones() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let x: Vec<Vec<f64>> = (0..25).map(|_| sample(&mut rng, 3)).collect();
        let y: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0] + 0.3 * r[1], r[2]]).collect();
        let m =
            ForwardModel::fit(&x, &y, names("x", 3), names("y", 2), Default::default()).unwrap();
        m.validate().unwrap();
        let json: serde_json::Value = serde_json::to_value(&m).unwrap();
        let edit = |f: &dyn Fn(&mut serde_json::Value)| {
            let mut j = json.clone();
            f(&mut j);
            serde_json::from_value::<ForwardModel>(j)
                .map_err(|e| e.to_string())
                .and_then(|m| m.validate().map_err(|e| e.to_string()))
                .unwrap_err()
        };
        let e = edit(&|j| j["outputs"][0]["kept"] = serde_json::json!([2, 0]));
        assert!(e.contains("kept inputs") && e.contains("y0"), "{e}");
        let e = edit(&|j| j["outputs"][0]["kept"] = serde_json::json!([7]));
        assert!(e.contains("kept inputs"), "{e}");
        let e = edit(&|j| j["outputs"][0]["gp"]["hyperparams"]["signal_var"] = 1e300.into());
        assert!(e.contains("signal_var") && e.contains("bounds"), "{e}");
        let e = edit(&|j| j["input_names"] = serde_json::json!(["x0", "x1"]));
        assert!(e.contains("training input values"), "{e}");
        let e = edit(&|j| j["output_names"] = serde_json::json!(["y0"]));
        assert!(e.contains("output models"), "{e}");
    }

    #[test]
    fn update_replaces_one_close_sample_under_either_rule() {
        // The world changes at x = (0, 0): the target jumps by 3 (old targets are below 1.4).
        // A poorly predicted sample close to the training set replaces one sample under either
        // rule (which one is `choose`'s business, tested above).
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let x: Vec<Vec<f64>> = (0..30).map(|_| sample(&mut rng, 2)).collect();
        let y: Vec<Vec<f64>> = x.iter().map(|r| vec![r[0].sin() + 0.5 * r[1]]).collect();
        for rule in [ReplaceRule::Nearest, ReplaceRule::Interfering] {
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
    fn refit_every_refits_an_output_only_when_due() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let f = |r: &[f64]| vec![r[0].sin() + 0.5 * r[1], r[1] * r[0]];
        let x: Vec<Vec<f64>> = (0..20).map(|_| sample(&mut rng, 2)).collect();
        let y: Vec<Vec<f64>> = x.iter().map(|r| f(r)).collect();
        let cfg = ForwardModelConfig {
            refit_every: 3,
            tau_q: 0.0, // every sample is learned by every output
            relevance: false,
            ..Default::default()
        };
        let mut m = ForwardModel::fit(&x, &y, names("x", 2), names("y", 2), cfg).unwrap();
        let mut refits = 0;
        for _ in 0..6 {
            let now = m.next_stamp;
            let before: Vec<_> = (0..2).map(|i| m.gp(i).hyperparams()).collect();
            let q = sample(&mut rng, 2);
            m.update(&q, &f(&q)).unwrap();
            for (i, b) in before.iter().enumerate() {
                let due = (now + i as u64) % 3 == 0;
                assert_eq!(m.gp(i).hyperparams() != *b, due, "output {i}, update {now}");
                assert_eq!(m.outputs[i].refit_pending, !due);
                refits += due as usize;
            }
        }
        assert_eq!(refits, 4, "two of six updates per output");
        // the default refits every changed output in every update: nothing is ever pending, so
        // the model files are those without the option
        let mut d =
            ForwardModel::fit(&x, &y, names("x", 2), names("y", 2), Default::default()).unwrap();
        let q = sample(&mut rng, 2);
        d.update(&q, &f(&q)).unwrap();
        assert!(!serde_json::to_string(&d).unwrap().contains("refit_pending"));
        let e = ForwardModelConfig {
            refit_every: 0,
            ..Default::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("refit_every"), "{e}");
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

    /// A model over `(x0, x1)` whose output depends on `x0` only, so `x1` (explored, uniform in
    /// [-1, 1)) is dropped by the initial fit.
    fn x1_dropped(cfg: ForwardModelConfig) -> (ForwardModel, Vec<Vec<f64>>) {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let x: Vec<Vec<f64>> = (0..30).map(|_| sample(&mut rng, 2)).collect();
        let y: Vec<Vec<f64>> = x.iter().map(|r| vec![(2.0 * r[0]).sin()]).collect();
        let m = ForwardModel::fit(&x, &y, names("x", 2), names("y", 1), cfg).unwrap();
        assert_eq!(m.kept_inputs(0), &[0], "{:?}", m.relevance_weights(0));
        (m, x)
    }

    #[test]
    fn a_replacement_opens_the_retest_window_for_n_updates() {
        let cfg = ForwardModelConfig {
            retest_every: 0,
            retest_on_change: 3,
            ..Default::default()
        };
        let (mut m, x) = x1_dropped(cfg.clone());
        let now = m.next_stamp;
        assert!(!m.outputs[0].retests(2, now, &cfg), "no change yet");
        // the world changes at a training input: poorly predicted, close, so a replacement
        let rep = m.update(&x[0], &[3.0]).unwrap();
        assert_eq!(rep.replaced, 1);
        assert_eq!(m.outputs[0].last_change, Some(now));
        // (the re-test may have brought x1 back for the jump; the window is what is tested here,
        // so drop it again: with every input kept there is nothing to re-test)
        assert!(m.outputs[0].retests(2, now, &cfg) || m.kept_inputs(0) == [0, 1]);
        m.outputs[0].kept = vec![0];
        // the replacing update (its refit re-tested) and the next two are in the window ...
        for k in 0..3 {
            assert!(m.outputs[0].retests(2, now + k, &cfg), "update {k} after");
        }
        // ... the third after is not
        assert!(!m.outputs[0].retests(2, now + 3, &cfg));
        assert!(!m.outputs[0].retests(2, now + 100, &cfg));
        // 0 disables it
        let off = ForwardModelConfig {
            retest_on_change: 0,
            ..cfg.clone()
        };
        assert!(!m.outputs[0].retests(2, now, &off));
        // nothing to re-test when every input is kept, or without relevance determination
        let no_rel = ForwardModelConfig {
            relevance: false,
            ..cfg.clone()
        };
        assert!(!m.outputs[0].retests(2, now, &no_rel));
        m.outputs[0].kept = vec![0, 1];
        assert!(!m.outputs[0].retests(2, now, &cfg));
    }

    #[test]
    fn the_retest_timer_still_works() {
        let cfg = ForwardModelConfig {
            retest_every: 3,
            retest_on_change: 0,
            ..Default::default()
        };
        let (mut m, _) = x1_dropped(cfg.clone());
        let now = m.next_stamp;
        let due: Vec<bool> = (0..4)
            .map(|k| {
                m.outputs[0].refits_since_retest = k;
                m.outputs[0].retests(2, now, &cfg)
            })
            .collect();
        assert_eq!(due, [false, false, true, true]);
        let off = ForwardModelConfig {
            retest_every: 0,
            ..cfg
        };
        assert!(!m.outputs[0].retests(2, now, &off));
    }

    #[test]
    fn a_detected_change_brings_a_dropped_input_back() {
        // The world changes: x1 now matters (y gains 1.5 x1). Observed at the training inputs,
        // the new targets are poorly predicted and close to samples, so Algorithm 2 replaces
        // them. Re-testing on change brings x1 back; without it (the paper's procedure, only the
        // kept inputs are re-tested) x1 stays dropped.
        let f = |r: &[f64]| (2.0 * r[0]).sin() + 1.5 * r[1];
        let run = |window: usize| {
            let cfg = ForwardModelConfig {
                retest_every: 0,
                retest_on_change: window,
                ..Default::default()
            };
            let (mut m, x) = x1_dropped(cfg);
            let mut replaced = 0;
            for r in x.iter().take(15) {
                replaced += m.update(r, &[f(r)]).unwrap().replaced;
            }
            assert!(replaced > 0, "the change was not detected");
            m.kept_inputs(0).to_vec()
        };
        assert_eq!(
            run(0),
            [0],
            "without re-tests a dropped input stays dropped"
        );
        assert_eq!(run(10), [0, 1], "the change did not bring x1 back");
    }
}
