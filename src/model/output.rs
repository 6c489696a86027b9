//! One output's GP with its own training set and relevance state: training with relevance
//! determination ([Paper] Sec. III-A.2), removal of a sample and the warm refit of Algorithm 2.

use serde::{Deserialize, Serialize};

use super::relevance::sensitivity_weights;
use super::ForwardModelConfig;
use crate::gp::{DataScales, ExactGp, Hyperparams};

/// One output's GP, its own training set (full inputs) and its relevance state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct OutputModel {
    /// Training inputs over **all** model inputs, row-major `n x n_inputs`.
    pub(super) x: Vec<f64>,
    /// Insertion stamp of each sample (for the FIFO budget).
    pub(super) stamp: Vec<u64>,
    /// Kept input indices, increasing.
    pub(super) kept: Vec<usize>,
    /// Last fitted `lambda_j` of every input (dropped inputs keep the value they were dropped with).
    pub(super) lambda_full: Vec<f64>,
    /// Last relevance weight of every input (0 for dropped).
    pub(super) weights: Vec<f64>,
    /// RMS of the targets at the initial fit (scale of `tau_q`).
    pub(super) y_rms: f64,
    /// Refits since dropped inputs were last reconsidered.
    pub(super) refits_since_retest: usize,
    /// The update (the model's sample stamp at that update) in which Algorithm 2 last replaced one
    /// of this output's samples, i.e. detected a change ([`ForwardModelConfig::retest_on_change`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) last_change: Option<u64>,
    /// The training set changed since the last refit, which is not yet due
    /// ([`ForwardModelConfig::refit_every`]; always false with a refit every update).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub(super) refit_pending: bool,
    /// Log marginal likelihood of the last fit over the inputs it considered, before pruning (nats;
    /// for the initial fit: over all inputs). `None` in models written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) lml_full: Option<f64>,
    /// The GP over the kept inputs (holds the targets).
    pub(super) gp: ExactGp,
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
    pub(super) fn train(
        x: Vec<f64>,
        stamp: Vec<u64>,
        y: Vec<f64>,
        n_in: usize,
        consider: Vec<usize>,
        start: Option<(&Hyperparams, &[f64])>,
        iters: usize,
        seed: u64,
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
            &cfg.gp_cfg(iters, seed),
        )?;
        let n = gp.n_samples();
        let lml_full = Some(gp.log_marginal_likelihood());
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
                .filter(|&k| k == imax || (w[k] >= cfg.relevance_threshold && w[k] > 0.0))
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
            last_change: None,
            refit_pending: false,
            lml_full,
            gp,
        };
        Ok((om, y_rms))
    }

    pub(super) fn n(&self) -> usize {
        self.gp.n_samples()
    }

    /// Removes sample `i` from the training set (rank-one on the GP).
    pub(super) fn remove(&mut self, i: usize, n_in: usize) -> Result<(), crate::gp::GpError> {
        self.gp.remove_sample(i)?;
        self.x.drain(i * n_in..(i + 1) * n_in);
        self.stamp.remove(i);
        Ok(())
    }

    /// Whether a refit in update `now` reconsiders the dropped inputs: on the timer
    /// ([`ForwardModelConfig::retest_every`]) or within the window after a detected change
    /// ([`ForwardModelConfig::retest_on_change`]).
    pub(super) fn retests(&self, n_in: usize, now: u64, cfg: &ForwardModelConfig) -> bool {
        let timer = cfg.retest_every > 0 && self.refits_since_retest + 1 >= cfg.retest_every;
        let change = cfg.retest_on_change > 0
            && self
                .last_change
                .is_some_and(|t| now.saturating_sub(t) < cfg.retest_on_change as u64);
        cfg.relevance && self.kept.len() < n_in && (timer || change)
    }

    /// The warm refit of Algorithm 2 in update `now`, re-testing the dropped inputs when
    /// [`OutputModel::retests`] says so.
    pub(super) fn refit(
        &mut self,
        n_in: usize,
        now: u64,
        cfg: &ForwardModelConfig,
    ) -> Result<(), crate::gp::GpError> {
        let retest = self.retests(n_in, now, cfg);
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
            0, // a warm refit draws no random starts
            cfg,
        )?;
        om.y_rms = self.y_rms;
        om.last_change = self.last_change;
        om.refits_since_retest = if retest {
            0
        } else {
            self.refits_since_retest + 1
        };
        *self = om;
        Ok(())
    }
}
