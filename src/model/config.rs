//! [`ForwardModelConfig`] (the forward model's settings) and [`ReplaceRule`] (Algorithm 2's choice
//! of the sample to replace).

use serde::{Deserialize, Serialize};

use super::ModelError;
use crate::gp::GpFitConfig;
use crate::optim::RpropConfig;

/// Which training sample Algorithm 2 replaces when a poorly predicted sample lands close to the
/// training set (some `k(x, X_i) / sf > tau_k`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplaceRule {
    /// The most correlated sample, `arg max_i k(x, X_i)`: [Paper] Algorithm 2 taken literally.
    Nearest,
    /// "The interfering data point" ([Paper] Sec. III-A.3, the default): of the samples closer
    /// than `tau_k`, the one whose target conflicts most with the new observation. While the arm
    /// holds still after a change, the nearest sample is the previous iteration's, already
    /// recorded under the change; this rule removes a stale one instead. (`most_conflicting`
    /// is accepted as another name.)
    #[default]
    #[serde(alias = "most_conflicting")]
    Interfering,
}

impl ReplaceRule {
    /// The sample to remove for a new observation `y`, given each training sample's correlation
    /// `corr[i] = k(x, X_i) / sf` with the new input and its target `targets[i]`; `None` if no
    /// correlation exceeds `tau_k` (the new sample is then only added). Ties: the first.
    pub fn choose(self, corr: &[f64], targets: &[f64], y: f64, tau_k: f64) -> Option<usize> {
        let score = |i: usize| match self {
            ReplaceRule::Nearest => corr[i],
            ReplaceRule::Interfering => (targets[i] - y).abs(),
        };
        (0..corr.len())
            .filter(|&i| corr[i] > tau_k)
            .fold(None, |best, i| match best {
                Some(b) if score(b) >= score(i) => Some(b),
                _ => Some(i),
            })
    }
}

/// The GP fit's settings, by their field name in the flat layout of [`ForwardModelConfig`] (a
/// model file of `sensorimotor fit --out` in that layout still reads) and their path in its `fit`
/// section. In order: `rprop` before `fit_iters`, which is its `max_iters`.
pub const MOVED_INTO_FIT: &[(&str, &str)] = &[
    ("rprop", "fit.rprop"),
    ("fit_iters", "fit.rprop.max_iters"),
    ("bounds", "fit.bounds"),
    ("start_noise_frac", "fit.start_noise_frac"),
    ("linear_start", "fit.linear_start"),
    ("polish_max_samples", "fit.polish_max_samples"),
    ("polish_thresholds", "fit.polish_thresholds"),
    ("polish_noise_factors", "fit.polish_noise_factors"),
    ("restarts", "fit.restarts"),
    ("small_restarts", "fit.small_restarts"),
    ("small_max_samples", "fit.small_max_samples"),
    ("seed", "fit.seed"),
    ("start_tol_value", "fit.start_tol_value"),
    ("screen_samples", "fit.screen_samples"),
    ("screen_iters", "fit.screen_iters"),
    ("noise_prior", "fit.noise_prior"),
];

/// The loop's choice of the model it acts on, by its field name in files of `sensorimotor fit
/// --out` that carry it beside the forward model's settings, and its key in the agent's
/// settings (`agent.<key>`): it is the agent's setting, not the forward model's.
pub const MOVED_TO_AGENT: &[(&str, &str)] = &[
    ("kind", "dynamics"),
    ("true_step_factor", "true_step_factor"),
];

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
    /// say so; 0 = never (default), which is the paper's procedure: each refit considers only the
    /// inputs kept at the previous one ([Paper] Sec. IV-D). Ours, kept as an option: a timer
    /// re-tests whether or not anything changed; on the PR2 the weak cross-joint inputs it brings
    /// back lower the `relevance` study's strict own-joint fraction.
    pub retest_every: usize,
    /// Re-test on change (ours; the paper leaves open how dropped inputs come back when the world
    /// changes): when Algorithm 2 replaces one of an output's samples (a poorly predicted
    /// observation close to a training sample, i.e. the world changed there), every refit of that
    /// output in this many updates from the replacement (the window; the replacing update
    /// included) considers its dropped inputs again, as [`Self::retest_every`] does. 0 = never.
    /// Default: 10, one move's budget of the reaching claims (C3, C6b: 10 iterations), so that the
    /// samples of the first move after a change (which explore the inputs the change may have
    /// made relevant, e.g. the position of a joint that now carries an uncompensated payload) are
    /// all tested (README, "Where we differ from the paper", gives both sides). The window's
    /// length matters little on the PR2, because Algorithm 2 also replaces samples in a static
    /// world (where the learned model is poor near samples it has, e.g. while holding a target),
    /// so the window is open most of the time.
    pub retest_on_change: usize,
    /// Algorithm 2's prediction-error threshold `tau_q`, **relative to each output's RMS** over
    /// the initial training set (outputs have different units: `dq` vs `dqdot`): a sample is
    /// learned when `|y - y_hat| > tau_q * rms(y)` (default: 0.05, ours; the paper gives no value).
    pub tau_q: f64,
    /// Algorithm 2's thresholds in each output's own units, one per output (default: empty, i.e.
    /// `tau_q * rms`). When given, a sample is learned for output `i` when `|y_i - y_hat_i| >
    /// tau_q_abs[i]`. The loop fills it from the task with `agent.learn_threshold = "task"`.
    pub tau_q_abs: Vec<f64>,
    /// Caps each output's GP noise std at its `tau_q_abs` threshold (default: true; only with
    /// `tau_q_abs`). A sample is learned because its error exceeds the threshold; a noise std
    /// above it lets the GP explain that error as noise instead, so the model never fits the
    /// sample (a joint can then rest off its target by the noise std for a whole move).
    pub noise_below_threshold: bool,
    /// Algorithm 2's closeness threshold `tau_k`, **relative to the signal variance** (a
    /// correlation in (0, 1)): a training sample is close to the new one when `k(x, X_i) / sf >
    /// tau_k` (default: 0.99, ours). With the squared-exponential kernel,
    /// `k / sf = exp(-d^2 / 2)` for a distance of `d` length scales: 0.99 means within 0.14 length
    /// scales, where the fitted function itself can hardly differ, so a conflicting observation
    /// there is a change of the world; at 0.9 (0.46 length scales) ordinary model error counted
    /// as change, and each new sample near a resting joint replaced the last one instead of adding
    /// to it, so the model never gathered the data near the target.
    pub tau_k: f64,
    /// Which sample Algorithm 2 removes when the new one lands close to the training set
    /// (default: [`ReplaceRule::Interfering`], the paper's stated intent; `nearest` is its
    /// Algorithm 2 taken literally).
    pub replace: ReplaceRule,
    /// Training-set budget per output (default: 300, ours; the paper has none). When full, adding
    /// a sample that replaces nothing first evicts that output's **oldest** sample (FIFO): the
    /// world may have changed since it was recorded, and it keeps the newest experience.
    pub max_samples: usize,
    /// How each output's GP is fitted ([`GpFitConfig`], its defaults): the optimiser, the
    /// hyperparameter bounds, the starts. `fit.rprop.max_iters` is the initial fit's Rprop budget
    /// per start (default: 200, a budget that rarely binds, as the fit stops once it gains under
    /// 0.01 nats in 5 iterations; >= 1); each refit runs [`Self::refit_iters`] instead. Output
    /// `i`'s random starts are seeded with `fit.seed + i`.
    pub fit: GpFitConfig,
    /// Rprop iterations of each warm-started refit after an update (default: 20).
    pub refit_iters: usize,
    /// Refit an output even when its training set did not change in an update (default: false:
    /// the objective is then identical and the warm start already sits at its optimum).
    pub refit_unchanged: bool,
    /// Output `i` refits only in the updates `t` with `(t + i) % refit_every == 0` (`t` counts
    /// samples, babbling included), then if its training set changed since its last refit; in
    /// the others Algorithm 2 still adds, removes and replaces samples (rank-one) under the last
    /// hyperparameters. Default 1: every update that changed the output refits ([Paper]
    /// Algorithm 2). Larger (ours, an option): each update refits about `outputs / refit_every`
    /// outputs, staggered, so a decision's refit cost falls by that factor (>= 1).
    pub refit_every: usize,
}

impl Default for ForwardModelConfig {
    fn default() -> Self {
        ForwardModelConfig {
            relevance: true,
            relevance_threshold: 0.01,
            retest_every: 0,
            retest_on_change: 10,
            tau_q: 0.05,
            tau_q_abs: Vec::new(),
            noise_below_threshold: true,
            tau_k: 0.99,
            replace: ReplaceRule::Interfering,
            max_samples: 300,
            fit: GpFitConfig::default(),
            refit_iters: 20,
            refit_unchanged: false,
            refit_every: 1,
        }
    }
}

impl ForwardModelConfig {
    /// Brings serialised settings in the flat layout (the fit's settings beside the model's, see
    /// [`MOVED_INTO_FIT`]) into the current one, in place; settings already in the current
    /// layout are left as they are; the loop's settings such a file carries ([`MOVED_TO_AGENT`])
    /// are dropped (a model file's model is the GP). For reading model files: a spec in the flat
    /// layout is an error naming the new keys instead.
    pub fn upgrade_flat_json(cfg: &mut serde_json::Value) {
        let Some(obj) = cfg.as_object_mut() else {
            return;
        };
        for (old, _) in MOVED_TO_AGENT {
            obj.remove(*old);
        }
        for (old, new) in MOVED_INTO_FIT {
            let Some(v) = obj.remove(*old) else {
                continue;
            };
            let mut parts: Vec<&str> = new.split('.').collect();
            let last = parts.pop().expect("a path has a last part");
            let mut at = &mut *obj;
            for p in parts {
                let entry = at
                    .entry(p)
                    .or_insert_with(|| serde_json::Value::Object(Default::default()));
                let Some(inner) = entry.as_object_mut() else {
                    return;
                };
                at = inner;
            }
            at.insert(last.to_string(), v);
        }
    }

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
        if self.tau_q_abs.iter().any(|t| !(t.is_finite() && *t >= 0.0)) {
            return bad("tau_q_abs", "every threshold must be finite and >= 0");
        }
        if !(self.tau_k > 0.0 && self.tau_k <= 1.0) {
            return bad("tau_k", "must lie in (0, 1] (a correlation)");
        }
        if self.max_samples < 2 {
            return bad("max_samples", "must be >= 2");
        }
        let max = crate::util::limits::MAX_MODEL_SAMPLES;
        if self.max_samples > max {
            return Err(ModelError::InvalidConfig {
                key: "max_samples",
                reason: format!(
                    "{} is above MAX_MODEL_SAMPLES = {max}: the exact GP's fit costs O(N^3) per likelihood evaluation",
                    self.max_samples
                ),
            });
        }
        if self.refit_every == 0 {
            return bad(
                "refit_every",
                "must be >= 1 (1 = every update, the paper's)",
            );
        }
        if self.fit.rprop.max_iters == 0 {
            return Err(ModelError::FitConfig {
                key: "rprop.max_iters",
                reason: "must be >= 1 (Rprop iterations per start of the initial fit)".into(),
            });
        }
        use crate::util::limits::{self, over};
        let iters = "Rprop iterations per start, one likelihood evaluation each";
        let starts = "a whole fit of the output each";
        if let Some(reason) = over(
            self.refit_iters,
            "MAX_MODEL_FIT_ITERS",
            limits::MAX_MODEL_FIT_ITERS,
            iters,
        ) {
            return Err(ModelError::InvalidConfig {
                key: "refit_iters",
                reason,
            });
        }
        let f = &self.fit;
        for (key, value, name, bound, why) in [
            (
                "rprop.max_iters",
                f.rprop.max_iters,
                "MAX_MODEL_FIT_ITERS",
                limits::MAX_MODEL_FIT_ITERS,
                iters,
            ),
            (
                "screen_iters",
                f.screen_iters,
                "MAX_MODEL_FIT_ITERS",
                limits::MAX_MODEL_FIT_ITERS,
                iters,
            ),
            (
                "restarts",
                f.restarts,
                "MAX_MODEL_RESTARTS",
                limits::MAX_MODEL_RESTARTS,
                starts,
            ),
            (
                "small_restarts",
                f.small_restarts,
                "MAX_MODEL_RESTARTS",
                limits::MAX_MODEL_RESTARTS,
                starts,
            ),
            (
                "screen_samples",
                f.screen_samples,
                "MAX_MODEL_SAMPLES",
                limits::MAX_MODEL_SAMPLES,
                "the screening subsample is fitted like a training set",
            ),
            (
                "polish_thresholds",
                f.polish_thresholds.len(),
                "MAX_POLISH_STARTS",
                limits::MAX_POLISH_STARTS,
                "entries, one extra start of the initial fit each",
            ),
            (
                "polish_noise_factors",
                f.polish_noise_factors.len(),
                "MAX_POLISH_STARTS",
                limits::MAX_POLISH_STARTS,
                "entries, one extra start of the initial fit each",
            ),
        ] {
            if let Some(reason) = over(value, name, bound, why) {
                return Err(ModelError::FitConfig { key, reason });
            }
        }
        self.fit.validate().map_err(|e| match e {
            crate::gp::GpError::InvalidConfig { key, reason } => {
                ModelError::FitConfig { key, reason }
            }
            e => ModelError::FitConfig {
                key: "",
                reason: e.to_string(),
            },
        })
    }

    /// The settings of output `i`'s GP: its noise capped at its threshold when
    /// `noise_below_threshold` (see [`ForwardModelConfig::tau_q_abs`]).
    pub(super) fn for_output(&self, i: usize) -> std::borrow::Cow<'_, ForwardModelConfig> {
        match self.tau_q_abs.get(i) {
            Some(&t) if self.noise_below_threshold && t > 0.0 && t < f64::MAX => {
                let mut c = self.clone();
                c.fit.bounds.noise_std_max_abs = Some(match self.fit.bounds.noise_std_max_abs {
                    Some(b) => b.min(t),
                    None => t,
                });
                std::borrow::Cow::Owned(c)
            }
            _ => std::borrow::Cow::Borrowed(self),
        }
    }

    /// The GP fit settings for `iters` Rprop iterations per start and random-start seed `seed`.
    pub(super) fn gp_cfg(&self, iters: usize, seed: u64) -> GpFitConfig {
        GpFitConfig {
            seed,
            rprop: RpropConfig {
                max_iters: iters,
                ..self.fit.rprop.clone()
            },
            ..self.fit.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_settings_read_as_the_nested_ones() {
        let nested = ForwardModelConfig::default();
        let mut flat = serde_json::to_value(&nested).unwrap();
        let fit = flat.as_object_mut().unwrap().remove("fit").unwrap();
        let o = flat.as_object_mut().unwrap();
        for (k, v) in fit.as_object().unwrap() {
            o.insert(k.clone(), v.clone());
        }
        o.insert("fit_iters".into(), serde_json::json!(7));
        o.insert("kind".into(), serde_json::json!("gp"));
        o.insert("true_step_factor".into(), serde_json::json!(1));
        ForwardModelConfig::upgrade_flat_json(&mut flat);
        let back: ForwardModelConfig = serde_json::from_value(flat).unwrap();
        assert_eq!(back.fit.rprop.max_iters, 7);
        let mut want = serde_json::to_value(&nested).unwrap();
        want["fit"]["rprop"]["max_iters"] = serde_json::json!(7);
        assert_eq!(serde_json::to_value(&back).unwrap(), want);
        // The current layout is left alone.
        let mut cur = serde_json::to_value(&nested).unwrap();
        ForwardModelConfig::upgrade_flat_json(&mut cur);
        assert_eq!(cur, serde_json::to_value(&nested).unwrap());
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
            ReplaceRule::Interfering.choose(&corr, &targets, 3.0, 0.9),
            Some(3)
        );
        for rule in [ReplaceRule::Nearest, ReplaceRule::Interfering] {
            assert_eq!(rule.choose(&corr, &targets, 3.0, 0.995), None);
            assert_eq!(rule.choose(&[], &[], 3.0, 0.9), None);
        }
    }
}
