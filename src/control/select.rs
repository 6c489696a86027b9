//! SteerToState: the action that minimises the predicted cost of [Paper] Eq. (6), through the
//! squash of Eq. (7), by Rprop from several random starts ([Paper] Sec. III-B, IV-C).

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::cost::{cost, cost_grad_action, state_weights};
use super::squash::Squash;
use super::ControlError;
use crate::dynamics::{ActionResponse, Dynamics};
use crate::optim::{
    GradientDescent, GradientDescentConfig, Minimizer, Objective, Report, Rprop, RpropConfig,
};
use crate::util::{Checked, Validate};

/// Which optimiser minimises the action cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OptimizerKind {
    /// Rprop ([RB1993]), the paper's choice (default).
    #[default]
    Rprop,
    /// Plain gradient descent, the baseline of claim C4 ([Paper] Sec. IV-C).
    GradientDescent,
}

/// A deterministic start of the search, tried besides the random ones (ours, not the paper's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExtraStart {
    /// The zero action (clamped into the box): on a counterbalanced arm, letting go.
    Zero,
    /// The action of the previous decision (when the caller has one): what held the arm last.
    Previous,
    /// Ours, off by default: one Gauss-Newton step from the zero action (clamped into the box),
    /// the action that minimises Eq. (6) for the model's mean linearised there,
    /// `min_a sum_i w_i (S_i + F_i(a0) + J_i (a - a0) - S*_i)^2` with `J = dF/dA` at `a0`,
    /// clamped into the box (for joints the normal equations do not couple, that is the boxed
    /// problem's minimiser). Eq. (6) is a weighted least-squares cost of a model that is nearly
    /// linear in small actions, so this one step lands at (or near) its minimum where Rprop's
    /// sign steps, starting at `rprop.step_init` in every dimension at once, need many halvings
    /// per joint to reach it: on an arm whose light joints need a thousandth of their effort
    /// bound, 20 iterations do not. One Jacobian and an `n x n` solve; no constant of its own
    /// (the ridge [`GN_RIDGE`] only keeps the normal equations from exact singularity). Rprop
    /// then refines it like any start, and the deepest minimum wins as before. The loop's
    /// selection (`agent.select`) has it by default; the planner's selection and the
    /// optimisation study do not (README, "Where we differ from the paper", gives both sides).
    GaussNewton,
}

/// Relative ridge of [`ExtraStart::GaussNewton`]'s normal equations `(J^T W J + D) dA =
/// -J^T W e`, `D` this times the diagonal of `J^T W J` (Marquardt's scaling, so joints whose
/// efforts differ by orders of magnitude are treated alike): it only keeps the factorisation
/// away from exact singularity (two actions the model cannot tell apart), six orders of
/// magnitude above double precision and far below any change of the step that matters.
pub const GN_RIDGE: f64 = 1e-10;

/// How the search gets the action Jacobian `dF/dA` of its gradient (Eq. 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Gradient {
    /// The model's own Jacobian at every iterate ([`Dynamics::predict_mean_action_jacobian`];
    /// default; the paper's: the GP's exact mean gradient, Eq. 5).
    #[default]
    Exact,
    /// The model's Jacobian at each start's first point, then Broyden's rank-one secant update
    /// from each new iterate's exact mean (ours): `J += (dF - J dA) dA^T / |dA|^2` with `dA` the
    /// step in actions and `dF` the change of the model's mean. Every cost is still the model's
    /// exact value; only the direction the search steps in is approximate. For a model whose
    /// Jacobian costs `n` extra mean evaluations (the simulator's finite differences, one control
    /// period of physics each), an iteration then costs one evaluation instead of `n + 1`.
    Secant,
}

/// [`Gradient::Secant`] goes back to the model's own Jacobian when the secant model's error on
/// the last step, `|dF - J dA|_W`, exceeds this fraction of the step's change `|dF|_W` (`W` the
/// cost's weights): when the linear model explains less than half of what happened, the signs
/// of its gradient, which Rprop follows, are no longer to be trusted. A standard restart rule of
/// quasi-Newton methods; one half is chosen a priori, not tuned.
pub const SECANT_MISS_MAX: f64 = 0.5;

/// What the search minimises over the actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CostKind {
    /// The cost of Eq. (6) at the model's predicted mean ([Paper] Sec. III-B).
    Mean,
    /// Ours (default): the expected value of the same cost under the model's predictive distribution,
    /// `E[C] = sum_i w_i ((S_i + mu_i - S*_i)^2 + sigma_i^2)` with `sigma_i^2` the latent
    /// variance of output `i` (the observation noise adds a constant, which moves no minimum).
    /// Where the model has seen no data its mean falls back to the prior's (no change of state)
    /// while its variance rises to the prior's, so the mean cost rewards an action the model
    /// knows nothing about as if it held the arm still; the expected cost charges it what the
    /// model does not know. No constant of its own: both terms are in the cost's units and
    /// weights. For a model without variance (the simulator) it is the mean cost.
    #[default]
    Expected,
}

/// Which action box the closed loop searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionBounds {
    /// The actuators' control ranges ([Paper] Sec. IV-A: the allowed effort limits).
    #[default]
    Paper,
    /// Ours: per joint the envelope its motor babbling used ([`crate::env::JointBabble::envelope`]:
    /// on each side of the effort-free action, the largest amplitude the draw used over the second
    /// half of the samples), inside the control range. A joint whose envelope spans less than
    /// [`crate::env::MIN_ACTION_SPREAD`] of its range (the fraction below which babbling reports
    /// a joint as unmoved) keeps its control range, so no joint is locked by an empty envelope.
    /// The box is fixed when babbling ends: the model is only trusted where it has seen data.
    Babbled,
}

/// Parameters of action selection (SteerToState).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelectConfig {
    /// The action box the closed loop searches (default: [`ActionBounds::Paper`]). Read by the
    /// loop (`agent.select`); a planner's own steering settings must keep the default, since it
    /// steers inside the box the loop gives it.
    pub bounds: ActionBounds,
    /// What the search minimises (default: [`CostKind::Expected`], ours; the paper's is
    /// [`CostKind::Mean`]), and so what [`Selection::cost`] and [`action_cost`] report (README,
    /// "Where we differ from the paper", gives both sides).
    pub cost: CostKind,
    /// Weight of each joint position in `W` (default: 1.0, [Paper] Sec. IV-A).
    pub position_weight: f64,
    /// Weight of each joint velocity in `W` (default: 0.1, [Paper] Sec. IV-A).
    pub velocity_weight: f64,
    /// Random starts of the search; the deepest minimum wins (default: 3, [Paper] Sec. IV-C).
    /// `0` is treated as 1.
    pub starts: usize,
    /// Deterministic starts besides the random ones (default here: `["zero", "previous"]`, ours;
    /// the loop's `agent.select` adds `"gauss_newton"`, see [`ExtraStart::GaussNewton`]; the
    /// paper's is `[]`). With them the chosen action's predicted cost is never worse than what
    /// Rprop finds from letting go or from repeating the last action, so the search cannot kick
    /// a joint that rests on its target when all random starts end in worse local minima (with
    /// the paper's search alone, even the simulator as the model settles no target of the PR2
    /// learning study).
    pub extra_starts: Vec<ExtraStart>,
    /// Iterations per start (overrides `rprop.max_iters` / `gd.max_iters`; default: 20,
    /// [Paper] Sec. IV-C).
    pub max_iters: usize,
    /// The optimiser (default: Rprop, [Paper]; GradientDescent for the C4 comparison).
    pub optimizer: OptimizerKind,
    /// Rprop's step parameters (its `max_iters` and `record_path` are set from this struct).
    /// Default: [`RpropConfig::default`] with `step_init` 0.1 (in units of `s`; the squash's
    /// useful range is about `|s| < 6`), `tol_grad` 1e-6 and `tol_value` 0 (ours). The paper's
    /// `step_init` 1.0 is too large: from the zero start, a first step of 1.0 moves every action
    /// by 46% of its range at once, which sends a light joint (the PR2's wrist) a radian off, and
    /// the step-halving of the remaining 19 iterations rarely recovers; 0.1 is [RB1993]'s own
    /// recommendation and still crosses the box within about ten growing steps. A start stops
    /// at `max_iters` or when the gradient vanishes, not on a value tolerance: the cost tends to
    /// 0 while the arm holds a target, so any absolute value tolerance stops a start at a
    /// multiple of a minimum that is itself below the tolerance (the optimisation study's
    /// `rprop_over_grid_worst` shows it). It costs a few more evaluations.
    pub rprop: RpropConfig,
    /// Gradient descent's parameters (its `max_iters` and `record_path` are set from this struct;
    /// default: [`GradientDescentConfig::default`]).
    pub gd: GradientDescentConfig,
    /// Run the starts on rayon's thread pool (default: false). The result is identical either way
    /// (each start is independent and the reports keep start order); only wall time differs: on
    /// an idle multi-core machine it divides the time by up to `starts`, on an oversubscribed one
    /// it is slower than sequential (the threads compete for the cores the seeds already use).
    pub parallel_starts: bool,
    /// Keep each start's path of `(action, cost)` in the [`Selection`] (Fig. 4; default: false).
    pub record_paths: bool,
    /// How the gradient's action Jacobian is obtained (default: `exact`; see [`Gradient`]).
    pub gradient: Gradient,
}

impl Default for SelectConfig {
    fn default() -> Self {
        Self {
            bounds: ActionBounds::Paper,
            cost: CostKind::Expected,
            position_weight: 1.0,
            velocity_weight: 0.1,
            starts: 3,
            extra_starts: vec![ExtraStart::Zero, ExtraStart::Previous],
            max_iters: 20,
            optimizer: OptimizerKind::Rprop,
            rprop: RpropConfig {
                step_init: 0.1,
                tol_grad: 1e-6,
                tol_value: 0.0,
                ..RpropConfig::default()
            },
            gd: GradientDescentConfig::default(),
            parallel_starts: false,
            record_paths: false,
            gradient: Gradient::Exact,
        }
    }
}

impl SelectConfig {
    /// Rejects weights that are negative or not finite.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (key, v) in [
            ("position_weight", self.position_weight),
            ("velocity_weight", self.velocity_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ControlError::InvalidConfig {
                    key: key.into(),
                    reason: format!("{v} must be finite and >= 0"),
                });
            }
        }
        use crate::util::limits::{self, over};
        for (key, value, name, bound, why) in [
            (
                "starts",
                self.starts,
                "MAX_SELECT_STARTS",
                limits::MAX_SELECT_STARTS,
                "a whole optimisation each, per decision",
            ),
            (
                "max_iters",
                self.max_iters,
                "MAX_SELECT_ITERS",
                limits::MAX_SELECT_ITERS,
                "one model evaluation and gradient each, per start",
            ),
        ] {
            if let Some(reason) = over(value, name, bound, why) {
                return Err(ControlError::InvalidConfig {
                    key: key.into(),
                    reason,
                });
            }
        }
        if self.max_iters == 0 {
            return Err(ControlError::InvalidConfig {
                key: "max_iters".into(),
                reason: "= 0: every start needs at least one iteration".into(),
            });
        }
        if self.cost == CostKind::Expected && self.gradient == Gradient::Secant {
            return Err(ControlError::InvalidConfig {
                key: "gradient".into(),
                reason: "= \"secant\" approximates the mean's Jacobian only; with cost = \"expected\" \
                         use gradient = \"exact\" (the variance's Jacobian is computed with the mean's)"
                    .into(),
            });
        }
        for (i, e) in self.extra_starts.iter().enumerate() {
            if self.extra_starts[..i].contains(e) {
                return Err(ControlError::InvalidConfig {
                    key: "extra_starts".into(),
                    reason: format!(
                        "lists `{}` twice: a start run twice finds the same minimum twice",
                        serde_plain_name(e)
                    ),
                });
            }
        }
        let (section, checked) = match self.optimizer {
            OptimizerKind::Rprop => ("rprop", self.rprop.validate()),
            OptimizerKind::GradientDescent => ("gd", self.gd.validate()),
        };
        checked.map_err(|source| ControlError::Optimiser { section, source })
    }

    /// The keys that have no effect with these settings (relative to this section): the
    /// optimisers' own `max_iters` and `record_path` (every start runs `max_iters` iterations and
    /// records its path by `record_paths`), and, unless the caller runs both optimisers
    /// (`both_optimisers`), the section of the optimiser `optimizer` does not choose.
    pub fn inert(&self, both_optimisers: bool) -> Vec<crate::util::Inert> {
        use crate::util::Inert;
        let mut out = Vec::new();
        for section in ["rprop", "gd"] {
            out.push(Inert::by(
                format!("{section}.max_iters"),
                "max_iters",
                "the iteration budget of every start",
            ));
            out.push(Inert::by(
                format!("{section}.record_path"),
                "record_paths",
                "whether every start keeps its path",
            ));
        }
        if !both_optimisers {
            let (unused, chosen) = match self.optimizer {
                OptimizerKind::Rprop => ("gd", "rprop"),
                OptimizerKind::GradientDescent => ("rprop", "gradient_descent"),
            };
            out.push(Inert::by(
                unused,
                "optimizer",
                format!("= \"{chosen}\": the `{unused}` settings are not used"),
            ));
        }
        out
    }

    /// The diagonal of `W` for a state of length `state_dim`.
    pub fn weights(&self, state_dim: usize) -> Vec<f64> {
        state_weights(state_dim, self.position_weight, self.velocity_weight)
    }
}

/// The spec spelling of an extra start.
fn serde_plain_name(e: &ExtraStart) -> &'static str {
    match e {
        ExtraStart::Zero => "zero",
        ExtraStart::Previous => "previous",
        ExtraStart::GaussNewton => "gauss_newton",
    }
}

impl Validate for SelectConfig {
    type Error = ControlError;
    fn validate(&self) -> Result<(), ControlError> {
        SelectConfig::validate(self)
    }
}

/// One start of the search.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StartReport {
    /// The action the start began at.
    pub initial_action: Vec<f64>,
    /// The best action it found.
    pub final_action: Vec<f64>,
    /// Cost at `final_action`.
    pub cost: f64,
    /// Iterations it used.
    pub iters: usize,
    /// `(action, cost)` at each iterate, if `record_paths` (else empty).
    pub path: Vec<(Vec<f64>, f64)>,
}

/// The selected action and what the model predicts for it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Selection {
    /// The action (inside the bounds).
    pub action: Vec<f64>,
    /// `S + mean dS`: the predicted next state.
    pub predicted_state: Vec<f64>,
    /// Predictive variance of each component of `dS`.
    pub predicted_var: Vec<f64>,
    /// The cost the search minimised at `action` ([`SelectConfig::cost`]: Eq. (6) at the mean,
    /// or its expectation under the predictive variance).
    pub cost: f64,
    /// Iterations, summed over the starts.
    pub iterations: usize,
    /// Per-start reports, in start order.
    pub starts: Vec<StartReport>,
}

/// The objective the optimiser sees: `C(a(s))` with gradient `dC/ds` ([Paper] Eq. 8, corrected:
/// `dC/ds_j = sum_i 2 w_i (S_hat_i - S*_i) dF_i/da_j * da_j/ds_j`). Scratch buffers are owned, so an
/// evaluation allocates nothing.
pub struct ActionObjective<'a> {
    response: Box<dyn ActionResponse + 'a>,
    s: &'a [f64],
    target: &'a [f64],
    w: Vec<f64>,
    squash: Vec<Squash>,
    a: Vec<f64>,
    mean: Vec<f64>,
    jac: Vec<f64>,
    grad_a: Vec<f64>,
    /// [`CostKind::Expected`]: the predictive variance and its action Jacobian (empty otherwise).
    var: Vec<f64>,
    var_jac: Vec<f64>,
    expected: bool,
    /// [`Gradient::Secant`]: the last finite evaluation's action and mean, which the next secant
    /// update starts from (`None` before it, or with [`Gradient::Exact`]).
    secant: Option<(Vec<f64>, Vec<f64>)>,
    gradient: Gradient,
    /// Evaluations so far.
    pub evals: usize,
}

impl<'a> ActionObjective<'a> {
    /// The objective for steering from `s` to `target` with actions in `bounds` and weights `w`.
    pub fn new<D: Dynamics + ?Sized>(
        model: &'a D,
        s: &'a [f64],
        target: &'a [f64],
        bounds: &[(f64, f64)],
        w: Vec<f64>,
    ) -> Self {
        Self::with_response(model.at_state(s), s, target, bounds, w)
    }

    /// The same objective over a model already fixed at `s` ([`Dynamics::at_state`]; several
    /// starts share one).
    pub fn with_response(
        response: Box<dyn ActionResponse + 'a>,
        s: &'a [f64],
        target: &'a [f64],
        bounds: &[(f64, f64)],
        w: Vec<f64>,
    ) -> Self {
        let (ns, na) = (s.len(), bounds.len());
        Self {
            response,
            s,
            target,
            w,
            squash: bounds.iter().map(|&(lo, hi)| Squash::new(lo, hi)).collect(),
            a: vec![0.0; na],
            mean: vec![0.0; ns],
            jac: vec![0.0; ns * na],
            grad_a: vec![0.0; na],
            var: Vec::new(),
            var_jac: Vec::new(),
            expected: false,
            secant: None,
            gradient: Gradient::Exact,
            evals: 0,
        }
    }

    /// The objective minimising the cost `cost` says ([`CostKind`]).
    pub fn with_cost(mut self, cost: CostKind) -> Self {
        self.expected = cost == CostKind::Expected;
        if self.expected {
            self.var = vec![0.0; self.mean.len()];
            self.var_jac = vec![0.0; self.jac.len()];
        }
        self
    }

    /// The objective with the search's Jacobian obtained as `gradient` says.
    pub fn with_gradient(mut self, gradient: Gradient) -> Self {
        self.gradient = gradient;
        self
    }

    /// The model's mean at `self.a` into `self.mean`, and its action Jacobian into `self.jac`:
    /// the model's own, or ([`Gradient::Secant`], after a first finite evaluation) the last one
    /// with Broyden's update along the step from the last finite point.
    fn mean_jacobian(&mut self) {
        let Some((a0, m0)) = self.secant.as_mut() else {
            self.response
                .mean_jacobian(&self.a, &mut self.mean, &mut self.jac);
            if self.gradient == Gradient::Secant && self.mean.iter().all(|m| m.is_finite()) {
                self.secant = Some((self.a.clone(), self.mean.clone()));
            }
            return;
        };
        self.response.mean(&self.a, &mut self.mean);
        if !self.mean.iter().all(|m| m.is_finite()) {
            return;
        }
        let (ns, na) = (self.mean.len(), self.a.len());
        let d2: f64 = self
            .a
            .iter()
            .zip(a0.iter())
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        // The secant residual r = dF - J dA per output, and how much of the change the linear
        // model misses, in the cost's weights.
        let (mut miss, mut change) = (0.0, 0.0);
        for i in 0..ns {
            let df = self.mean[i] - m0[i];
            let mut r = df;
            for j in 0..na {
                r -= self.jac[i * na + j] * (self.a[j] - a0[j]);
            }
            miss += self.w[i] * r * r;
            change += self.w[i] * df * df;
        }
        if miss > SECANT_MISS_MAX * SECANT_MISS_MAX * change {
            // The linear model explains too little of the step: the model's own Jacobian here.
            self.response
                .mean_jacobian(&self.a, &mut self.mean, &mut self.jac);
        } else if d2 > 0.0 {
            for i in 0..ns {
                let row = &mut self.jac[i * na..(i + 1) * na];
                let mut r = self.mean[i] - m0[i];
                for j in 0..na {
                    r -= row[j] * (self.a[j] - a0[j]);
                }
                let r = r / d2;
                for j in 0..na {
                    row[j] += r * (self.a[j] - a0[j]);
                }
            }
        }
        a0.copy_from_slice(&self.a);
        m0.copy_from_slice(&self.mean);
    }

    /// The squashes of the action dimensions.
    pub fn squashes(&self) -> &[Squash] {
        &self.squash
    }

    /// The action of parameter `x`.
    pub fn action_of(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(&self.squash)
            .map(|(&s, q)| q.apply(s))
            .collect()
    }
}

impl Objective for ActionObjective<'_> {
    fn dim(&self) -> usize {
        self.squash.len()
    }

    fn value_grad(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.evals += 1;
        // [Paper] Eq. (7): a_j = c_j + h_j (1 - e^-s_j) / (1 + e^-s_j).
        for (a, (&s, q)) in self.a.iter_mut().zip(x.iter().zip(&self.squash)) {
            *a = q.apply(s);
        }
        if self.expected {
            self.response.mean_var_jacobian(
                &self.a,
                &mut self.mean,
                &mut self.var,
                &mut self.jac,
                &mut self.var_jac,
            );
        } else {
            self.mean_jacobian();
        }
        // [Paper] Eq. (6) and dC/da (exact with the model's own Jacobian).
        let mut c = cost_grad_action(
            self.s,
            &self.mean,
            &self.jac,
            self.target,
            &self.w,
            &mut self.grad_a,
        );
        if self.expected {
            // E[C] = C(mean) + sum_i w_i var_i, and its gradient.
            let na = self.grad_a.len();
            let mut spread = 0.0;
            for (i, (&w, &v)) in self.w.iter().zip(&self.var).enumerate() {
                spread += w * v;
                let row = &self.var_jac[i * na..(i + 1) * na];
                for (g, &dv) in self.grad_a.iter_mut().zip(row) {
                    *g += w * dv;
                }
            }
            c += spread;
        }
        // Chain rule through the squash (last factor of Eq. 8).
        for j in 0..grad.len() {
            grad[j] = self.grad_a[j] * self.squash[j].derivative(x[j]);
        }
        if c.is_finite() {
            c
        } else {
            f64::INFINITY
        }
    }
}

fn check_dims<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
) -> Result<(), ControlError> {
    let (ns, na) = (model.state_dim(), model.action_dim());
    for (what, expected, got) in [
        ("state", ns, s.len()),
        ("target", ns, target.len()),
        ("bounds", na, bounds.len()),
    ] {
        if expected != got {
            return Err(ControlError::DimensionMismatch {
                what: what.into(),
                expected,
                got,
            });
        }
    }
    for (j, &(lo, hi)) in bounds.iter().enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(ControlError::InvalidBounds { dim: j, lo, hi });
        }
    }
    Ok(())
}

/// The cost the search minimises (`cfg.cost`: Eq. (6) at the mean, or its expectation) of
/// action `a` when steering from `s` to `target` (for Fig. 4's cost grid).
///
/// # Panics
/// If the lengths disagree with the model's dimensions (a caller bug).
pub fn action_cost<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    target: &[f64],
    a: &[f64],
    cfg: &SelectConfig,
) -> f64 {
    assert_eq!(a.len(), model.action_dim(), "action_cost: action length");
    assert_eq!(s.len(), model.state_dim(), "action_cost: state length");
    assert_eq!(
        target.len(),
        model.state_dim(),
        "action_cost: target length"
    );
    let (mut mean, mut var) = (vec![0.0; model.state_dim()], vec![0.0; model.state_dim()]);
    predict_for_cost(model, s, a, cfg.cost, &mut mean, &mut var);
    cost_of(cfg.cost, s, &mean, &var, target, &cfg.weights(s.len()))
}

/// What the cost `kind` needs of the prediction at `(s, a)`: the mean of `dS`, and its variance
/// for [`CostKind::Expected`] (left at zero for [`CostKind::Mean`], which does not read it).
pub(crate) fn predict_for_cost<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    a: &[f64],
    kind: CostKind,
    mean: &mut [f64],
    var: &mut [f64],
) {
    match kind {
        CostKind::Mean => {
            model.predict_mean(s, a, mean);
            var.fill(0.0);
        }
        CostKind::Expected => model.predict_mean_var(s, a, mean, var),
    }
}

/// The cost `kind` names from a predicted mean and variance of `dS` ([`CostKind`]).
pub(crate) fn cost_of(
    kind: CostKind,
    s: &[f64],
    mean: &[f64],
    var: &[f64],
    target: &[f64],
    w: &[f64],
) -> f64 {
    let c = cost(s, mean, target, w);
    match kind {
        CostKind::Mean => c,
        CostKind::Expected => c + w.iter().zip(var).map(|(w, v)| w * v).sum::<f64>(),
    }
}

/// SteerToState ([Paper] Sec. III-B): the action in `bounds` minimising the predicted cost of
/// steering from `s` to `target`, by `cfg.optimizer` from `cfg.starts` random starts of at most
/// `cfg.max_iters` iterations each; the deepest minimum wins (ties: the earliest start).
///
/// Starts are drawn uniformly in the action box (the parameter is the squash's inverse of that
/// action, clamped to `|s| <= S_MAX`), so they cover the box, not a bell around its centre.
/// Deterministic for a given `rng` state. Checks `cfg` on every call: for callers outside the
/// loop (the loop and the planner check once and call [`select_action_checked`]).
///
/// ```
/// use rand::SeedableRng;
/// use sensorimotor::control::{select_action, SelectConfig};
/// use sensorimotor::dynamics::Dynamics;
/// // One joint, a unit mass over a 0.1 s period: dq = 0.1 (v + 0.1 a), dv = 0.1 a.
/// struct Mass;
/// impl Dynamics for Mass {
///     fn state_dim(&self) -> usize { 2 }
///     fn action_dim(&self) -> usize { 1 }
///     fn predict_mean(&self, s: &[f64], a: &[f64], m: &mut [f64]) {
///         m[0] = 0.1 * (s[1] + 0.1 * a[0]);
///         m[1] = 0.1 * a[0];
///     }
///     fn predict_mean_action_jacobian(&self, s: &[f64], a: &[f64], m: &mut [f64], j: &mut [f64]) {
///         self.predict_mean(s, a, m);
///         j.copy_from_slice(&[0.01, 0.1]);
///     }
///     fn predict_mean_var(&self, s: &[f64], a: &[f64], m: &mut [f64], v: &mut [f64]) {
///         self.predict_mean(s, a, m);
///         v.fill(0.0);
///     }
/// }
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
/// let sel = select_action(&Mass, &[0.0, 0.0], &[0.5, 0.0], &[(-7.0, 7.0)], &SelectConfig::default(), &mut rng)?;
/// // Pushing toward the target costs velocity; the optimum of Eq. (6) trades them off.
/// assert!(sel.action[0] > 0.0 && sel.action[0] <= 7.0);
/// // At most max_iters per start: 3 random starts and the zero-torque start (no previous action).
/// let cfg = SelectConfig::default();
/// assert!(sel.predicted_state[0] > 0.0 && sel.iterations <= cfg.max_iters * (cfg.starts + 1));
/// # Ok::<(), sensorimotor::control::ControlError>(())
/// ```
///
/// # Errors
/// A setting out of range, a dimension mismatch or invalid bounds, as a [`ControlError`].
pub fn select_action<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
    cfg: &SelectConfig,
    rng: &mut impl Rng,
) -> Result<Selection, ControlError> {
    cfg.validate()?;
    check_dims(model, s, target, bounds)?;
    let starts = draw_starts(bounds, cfg, None, rng);
    search(model, s, target, bounds, cfg, starts)
}

/// [`select_action`] with settings checked once by the caller: the loop's and the planner's
/// hot path (one call per control step and per tree extension). `previous` is the previous
/// decision's action, the start of [`ExtraStart::Previous`] (ignored without it, or when
/// `cfg.extra_starts` does not ask for it).
pub fn select_action_checked<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
    cfg: &Checked<SelectConfig>,
    previous: Option<&[f64]>,
    rng: &mut impl Rng,
) -> Result<Selection, ControlError> {
    check_dims(model, s, target, bounds)?;
    let starts = draw_starts(bounds, cfg, previous, rng);
    search(model, s, target, bounds, cfg, starts)
}

/// A start of the search: an action, or the Gauss-Newton start, which needs the model at the
/// state and so is resolved by [`search`].
enum Start {
    At(Vec<f64>),
    GaussNewton,
}

/// The starts of a search in valid `bounds`: the random ones first (the same random numbers
/// with or without extra starts), then the extra ones in `cfg.extra_starts`' order.
fn draw_starts(
    bounds: &[(f64, f64)],
    cfg: &SelectConfig,
    previous: Option<&[f64]>,
    rng: &mut impl Rng,
) -> Vec<Start> {
    let mut starts: Vec<Start> = (0..cfg.starts.max(1))
        .map(|_| {
            Start::At(
                bounds
                    .iter()
                    .map(|&(lo, hi)| if hi > lo { rng.gen_range(lo..=hi) } else { lo })
                    .collect(),
            )
        })
        .collect();
    for e in &cfg.extra_starts {
        match (e, previous) {
            (ExtraStart::Zero, _) => starts.push(Start::At(zero_action(bounds))),
            (ExtraStart::Previous, Some(p)) if p.len() == bounds.len() => {
                starts.push(Start::At(p.to_vec()))
            }
            (ExtraStart::Previous, _) => {}
            (ExtraStart::GaussNewton, _) => starts.push(Start::GaussNewton),
        }
    }
    starts
}

/// The zero action clamped into `bounds`.
fn zero_action(bounds: &[(f64, f64)]) -> Vec<f64> {
    bounds
        .iter()
        .map(|&(lo, hi)| 0.0f64.clamp(lo, hi))
        .collect()
}

/// [`ExtraStart::GaussNewton`]: from the zero action `a0`, the minimiser of Eq. (6) for the
/// model's mean linearised at `a0`, clamped into `bounds`; `None` if the model's mean or
/// Jacobian there is not finite or the normal equations cannot be factored.
fn gauss_newton_start(
    response: &dyn ActionResponse,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
    w: &[f64],
) -> Option<Vec<f64>> {
    let (ns, na) = (s.len(), bounds.len());
    let a0 = zero_action(bounds);
    let (mut mean, mut jac) = (vec![0.0; ns], vec![0.0; ns * na]);
    response.mean_jacobian(&a0, &mut mean, &mut jac);
    if !(mean.iter().chain(&jac).all(|v| v.is_finite())) {
        return None;
    }
    // An action fixed by its bounds (lo == hi) cannot move: its column leaves the problem, so
    // the other actions do not compensate for a step it will not take.
    for (j, &(lo, hi)) in bounds.iter().enumerate() {
        if hi <= lo {
            (0..ns).for_each(|i| jac[i * na + j] = 0.0);
        }
    }
    // Normal equations (J^T W J + D) d = -J^T W e, e = S + F(a0) - S*, D = GN_RIDGE diag(J^T W J).
    let (mut h, mut g) = (vec![0.0; na * na], vec![0.0; na]);
    for i in 0..ns {
        let e = s[i] + mean[i] - target[i];
        let row = &jac[i * na..(i + 1) * na];
        for j in 0..na {
            g[j] -= w[i] * row[j] * e;
            for k in 0..=j {
                h[j * na + k] += w[i] * row[j] * row[k];
            }
        }
    }
    for j in 0..na {
        let d = &mut h[j * na + j];
        // An action the linear model does not depend on, or a fixed one (a zero column of J,
        // so g_j = 0 too), keeps its start.
        *d = if *d > 0.0 { *d * (1.0 + GN_RIDGE) } else { 1.0 };
    }
    if !crate::gp::linalg::cholesky_in_place(&mut h, na) {
        return None;
    }
    crate::gp::linalg::solve_lower_in_place(&h, na, &mut g);
    crate::gp::linalg::solve_upper_t_in_place(&h, na, &mut g);
    let a: Vec<f64> = a0
        .iter()
        .zip(&g)
        .zip(bounds)
        .map(|((&a, &d), &(lo, hi))| (a + d).clamp(lo, hi))
        .collect();
    a.iter().all(|v| v.is_finite()).then_some(a)
}

/// One start: the optimiser from `a0` (its own objective and scratch, so starts can run in
/// parallel).
fn run_start(
    response: &dyn ActionResponse,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
    cfg: &SelectConfig,
    a0: &[f64],
) -> StartReport {
    let minimizer: Box<dyn Minimizer> = match cfg.optimizer {
        OptimizerKind::Rprop => {
            let mut c = cfg.rprop.clone();
            c.max_iters = cfg.max_iters;
            c.record_path = cfg.record_paths;
            Box::new(Rprop(c))
        }
        OptimizerKind::GradientDescent => {
            let mut c = cfg.gd.clone();
            c.max_iters = cfg.max_iters;
            c.record_path = cfg.record_paths;
            Box::new(GradientDescent(c))
        }
    };
    let mut obj =
        ActionObjective::with_response(Box::new(response), s, target, bounds, cfg.weights(s.len()))
            .with_gradient(cfg.gradient)
            .with_cost(cfg.cost);
    let x0: Vec<f64> = a0
        .iter()
        .zip(obj.squashes())
        .map(|(&a, q)| q.inverse(a))
        .collect();
    let rep: Report = minimizer.minimize(&mut obj, &x0);
    let value = if rep.value.is_finite() {
        rep.value
    } else {
        f64::INFINITY
    };
    StartReport {
        initial_action: obj.action_of(&x0),
        final_action: obj.action_of(&rep.x),
        cost: value,
        iters: rep.iters,
        path: rep
            .path
            .iter()
            .map(|(x, v)| (obj.action_of(x), *v))
            .collect(),
    }
}

/// SteerToState from given initial actions (one start each; e.g. warm starts, or Fig. 4's
/// initialisations) instead of `cfg`'s starts. Actions outside the box are clamped to it.
pub fn select_action_from<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
    cfg: &SelectConfig,
    initial_actions: &[Vec<f64>],
) -> Result<Selection, ControlError> {
    cfg.validate()?;
    check_dims(model, s, target, bounds)?;
    if initial_actions.is_empty() {
        return Err(ControlError::InvalidConfig {
            key: "starts".into(),
            reason: "no initial action given".into(),
        });
    }
    let na = model.action_dim();
    for a0 in initial_actions {
        if a0.len() != na {
            return Err(ControlError::DimensionMismatch {
                what: "initial action".into(),
                expected: na,
                got: a0.len(),
            });
        }
    }
    let starts: Vec<Start> = initial_actions.iter().cloned().map(Start::At).collect();
    search(model, s, target, bounds, cfg, starts)
}

/// The search from `starts` (one or more; each action of the action's length), with settings,
/// dimensions and bounds the caller checked.
fn search<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    target: &[f64],
    bounds: &[(f64, f64)],
    cfg: &SelectConfig,
    starts: Vec<Start>,
) -> Result<Selection, ControlError> {
    // The state's part of the model is computed once and shared by the starts.
    let response = model.at_state(s);
    let initial_actions: Vec<Vec<f64>> = starts
        .into_iter()
        .filter_map(|st| match st {
            Start::At(a) => Some(a),
            Start::GaussNewton => {
                gauss_newton_start(&*response, s, target, bounds, &cfg.weights(s.len()))
            }
        })
        .collect();
    let run = |a0: &Vec<f64>| run_start(&*response, s, target, bounds, cfg, a0);
    let reports: Vec<StartReport> = if cfg.parallel_starts && initial_actions.len() > 1 {
        initial_actions.par_iter().map(run).collect()
    } else {
        initial_actions.iter().map(run).collect()
    };
    let mut best: Option<(usize, f64)> = None;
    let mut iterations = 0;
    for (k, r) in reports.iter().enumerate() {
        iterations += r.iters;
        if best.is_none_or(|(_, b)| r.cost < b) {
            best = Some((k, r.cost));
        }
    }
    let k = best.map_or(0, |(k, _)| k);
    let action = reports[k].final_action.clone();
    let ns = model.state_dim();
    let (mut mean, mut var) = (vec![0.0; ns], vec![0.0; ns]);
    model.predict_mean_var(s, &action, &mut mean, &mut var);
    let c = cost_of(cfg.cost, s, &mean, &var, target, &cfg.weights(s.len()));
    let predicted_state = s.iter().zip(&mean).map(|(a, b)| a + b).collect();
    Ok(Selection {
        action,
        predicted_state,
        predicted_var: var,
        cost: c,
        iterations,
        starts: reports,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// `dS = (a, a)`: one joint whose velocity and position both move with the action.
    struct Linear;
    impl Dynamics for Linear {
        fn state_dim(&self) -> usize {
            2
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn predict_mean(&self, _s: &[f64], a: &[f64], m: &mut [f64]) {
            m.fill(0.1 * a[0]);
        }
        fn predict_mean_action_jacobian(&self, s: &[f64], a: &[f64], m: &mut [f64], j: &mut [f64]) {
            self.predict_mean(s, a, m);
            j.fill(0.1);
        }
        fn predict_mean_var(&self, s: &[f64], a: &[f64], m: &mut [f64], v: &mut [f64]) {
            self.predict_mean(s, a, m);
            v.fill(0.0);
        }
    }

    #[test]
    fn checked_settings_select_exactly_what_the_checking_entry_does() {
        let cfg = SelectConfig::default();
        let checked = cfg.clone().checked().unwrap();
        let (s, t, b) = ([0.0, 0.0], [0.3, 0.0], [(-3.0, 3.0)]);
        let mut r1 = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let a = select_action(&Linear, &s, &t, &b, &cfg, &mut r1).unwrap();
        let c = select_action_checked(&Linear, &s, &t, &b, &checked, None, &mut r2).unwrap();
        assert_eq!(a.action, c.action);
        assert_eq!(a.cost, c.cost);
    }

    /// [`Linear`], counting the Jacobians asked for.
    struct CountingLinear(std::sync::atomic::AtomicUsize);
    impl Dynamics for CountingLinear {
        fn state_dim(&self) -> usize {
            2
        }
        fn action_dim(&self) -> usize {
            1
        }
        fn predict_mean(&self, s: &[f64], a: &[f64], m: &mut [f64]) {
            Linear.predict_mean(s, a, m)
        }
        fn predict_mean_action_jacobian(&self, s: &[f64], a: &[f64], m: &mut [f64], j: &mut [f64]) {
            self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            Linear.predict_mean_action_jacobian(s, a, m, j)
        }
        fn predict_mean_var(&self, s: &[f64], a: &[f64], m: &mut [f64], v: &mut [f64]) {
            Linear.predict_mean_var(s, a, m, v)
        }
    }

    #[test]
    fn the_secant_search_on_a_linear_model_asks_one_jacobian_per_start_and_agrees() {
        // On a linear model the secant update leaves the exact Jacobian exact (up to rounding),
        // so both searches end at the same optimum.
        let (s, t, b) = ([0.0, 0.0], [0.3, 0.0], [(-3.0, 3.0)]);
        let exact = SelectConfig {
            cost: CostKind::Mean,
            ..SelectConfig::default()
        };
        let secant = SelectConfig {
            gradient: Gradient::Secant,
            cost: CostKind::Mean,
            ..SelectConfig::default()
        };
        let m = CountingLinear(Default::default());
        let mut r1 = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let e = select_action(&m, &s, &t, &b, &exact, &mut r1).unwrap();
        let exact_jacobians = m.0.swap(0, std::sync::atomic::Ordering::Relaxed);
        let c = select_action(&m, &s, &t, &b, &secant, &mut r2).unwrap();
        let secant_jacobians = m.0.load(std::sync::atomic::Ordering::Relaxed);
        assert_eq!(exact_jacobians, e.iterations);
        // Three random starts and the zero start, one Jacobian each.
        assert_eq!(secant_jacobians, 4);
        assert!((e.action[0] - c.action[0]).abs() <= 1e-9, "{e:?} vs {c:?}");
        assert!((e.cost - c.cost).abs() <= 1e-12);
    }

    #[test]
    fn bad_settings_fail_the_check_naming_the_section() {
        let mut cfg = SelectConfig::default();
        cfg.rprop.tol_value = -1.0;
        let e = cfg.checked().unwrap_err();
        assert!(
            matches!(
                e,
                ControlError::Optimiser {
                    section: "rprop",
                    ..
                }
            ),
            "{e}"
        );
        let key = crate::Error::from(e).setting_key();
        assert_eq!(key.as_deref(), Some("rprop.tol_value"));
    }

    /// Three double integrators over a 0.5 s period, of inertia 1, 0.01 and 0.001 (a heavy
    /// joint and two light ones), each with a ±5 effort box and cross-coupled through
    /// `M^-1 = diag(1/I) + 0.2 (1/I_j I_k)^(1/2)`: linear in the action, so Eq. (6) at the mean
    /// is an exact least-squares problem with one minimum.
    struct Integrators;
    const INERTIA: [f64; 3] = [1.0, 0.01, 0.001];
    const PERIOD: f64 = 0.5;
    fn integrators_minv(j: usize, k: usize) -> f64 {
        let c = 0.2 / (INERTIA[j] * INERTIA[k]).sqrt();
        if j == k {
            1.0 / INERTIA[j] + c
        } else {
            c
        }
    }
    impl Dynamics for Integrators {
        fn state_dim(&self) -> usize {
            6
        }
        fn action_dim(&self) -> usize {
            3
        }
        fn predict_mean(&self, s: &[f64], a: &[f64], m: &mut [f64]) {
            for j in 0..3 {
                let acc: f64 = (0..3).map(|k| integrators_minv(j, k) * a[k]).sum();
                m[j] = s[3 + j] * PERIOD + 0.5 * acc * PERIOD * PERIOD;
                m[3 + j] = acc * PERIOD;
            }
        }
        fn predict_mean_action_jacobian(
            &self,
            s: &[f64],
            a: &[f64],
            m: &mut [f64],
            jac: &mut [f64],
        ) {
            self.predict_mean(s, a, m);
            for j in 0..3 {
                for k in 0..3 {
                    jac[j * 3 + k] = 0.5 * integrators_minv(j, k) * PERIOD * PERIOD;
                    jac[(3 + j) * 3 + k] = integrators_minv(j, k) * PERIOD;
                }
            }
        }
        fn predict_mean_var(&self, s: &[f64], a: &[f64], m: &mut [f64], v: &mut [f64]) {
            self.predict_mean(s, a, m);
            v.fill(0.0);
        }
    }

    #[test]
    fn the_gauss_newton_start_reaches_the_least_squares_minimum_the_other_starts_miss() {
        // Moving, off target: the minimum needs efforts of very different sizes per joint.
        let s = [0.0, 0.0, 0.0, 0.3, -0.4, 0.5];
        let t = [0.2, 0.1, -0.1, 0.0, 0.0, 0.0];
        let b = [(-5.0, 5.0); 3];
        let paper = SelectConfig {
            cost: CostKind::Mean,
            ..SelectConfig::default()
        };
        let gn = SelectConfig {
            extra_starts: vec![
                ExtraStart::Zero,
                ExtraStart::Previous,
                ExtraStart::GaussNewton,
            ],
            ..paper.clone()
        };
        // The exact minimum: a dense solve of the normal equations, independent of the search.
        let w = paper.weights(6);
        let (mut m0, mut jac) = ([0.0; 6], [0.0; 18]);
        Integrators.predict_mean_action_jacobian(&s, &[0.0; 3], &mut m0, &mut jac);
        let mut h = [[0.0; 4]; 3];
        for j in 0..3 {
            for i in 0..6 {
                h[j][3] -= w[i] * jac[i * 3 + j] * (s[i] + m0[i] - t[i]);
                for k in 0..3 {
                    h[j][k] += w[i] * jac[i * 3 + j] * jac[i * 3 + k];
                }
            }
        }
        for p in 0..3 {
            for r in 0..3 {
                if r != p {
                    let f = h[r][p] / h[p][p];
                    for c in 0..4 {
                        h[r][c] -= f * h[p][c];
                    }
                }
            }
        }
        let a_min: Vec<f64> = (0..3).map(|j| h[j][3] / h[j][j]).collect();
        assert!(
            a_min.iter().all(|a| a.abs() < 5.0),
            "{a_min:?} inside the box"
        );
        let c_min = action_cost(&Integrators, &s, &t, &a_min, &paper);
        let mut worst_paper: f64 = 0.0;
        for seed in 0..10 {
            let mut r1 = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let mut r2 = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let p = select_action(&Integrators, &s, &t, &b, &paper, &mut r1).unwrap();
            let g = select_action(&Integrators, &s, &t, &b, &gn, &mut r2).unwrap();
            worst_paper = worst_paper.max(p.cost / c_min);
            assert!(
                g.cost <= c_min * (1.0 + 1e-9),
                "seed {seed}: {} vs {c_min}",
                g.cost
            );
            // The start itself is the minimiser (up to the squash's round trip); Rprop may move
            // along the cost's flattest direction without raising it.
            let start = &g.starts.last().unwrap().initial_action;
            // (The ridge alone moves it by about 4e-10 relative on this problem.)
            for (x, y) in start.iter().zip(&a_min) {
                assert!(
                    (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
                    "{start:?} vs {a_min:?}"
                );
            }
            // The random starts are the same numbers with or without the extra start.
            assert_eq!(p.starts[0].initial_action, g.starts[0].initial_action);
        }
        // Without it, 20 iterations from the other starts stop above the minimum on some seed,
        // so the start is what reaches it.
        assert!(worst_paper > 1.05, "worst ratio {worst_paper}");
    }

    #[test]
    fn a_fixed_action_leaves_the_gauss_newton_step_to_the_others() {
        // The heavy joint fixed at zero (lo == hi): the start is the minimiser over the two
        // light joints alone, not the three-joint minimiser with the heavy joint clamped back.
        let (s, t) = (
            [0.0, 0.0, 0.0, 0.3, -0.4, 0.5],
            [0.2, 0.1, -0.1, 0.0, 0.0, 0.0],
        );
        let w = SelectConfig::default().weights(6);
        let fixed = [(0.0, 0.0), (-5.0, 5.0), (-5.0, 5.0)];
        let r = Integrators.at_state(&s);
        let a = gauss_newton_start(&*r, &s, &t, &fixed, &w).unwrap();
        assert_eq!(a[0], 0.0);
        // At the two-joint minimiser the cost's gradient in the free actions vanishes.
        let cost_at = |a1: f64, a2: f64| {
            let mut m = [0.0; 6];
            Integrators.predict_mean(&s, &[0.0, a1, a2], &mut m);
            cost(&s, &m, &t, &w)
        };
        let h = 1e-7;
        for (da1, da2) in [(h, 0.0), (0.0, h)] {
            let slope =
                (cost_at(a[1] + da1, a[2] + da2) - cost_at(a[1] - da1, a[2] - da2)) / (2.0 * h);
            assert!(slope.abs() < 1e-5, "slope {slope} at {a:?}");
        }
        // With the heavy joint free the start differs in the light joints.
        let free = gauss_newton_start(&*r, &s, &t, &[(-5.0, 5.0); 3], &w).unwrap();
        assert!((free[1] - a[1]).abs() > 1e-4, "{free:?} vs {a:?}");
    }

    #[test]
    fn the_gauss_newton_start_is_clamped_into_the_box() {
        let s = [0.0; 6];
        let w = SelectConfig::default().weights(6);
        let b = [(-1.0, 1.0), (-0.5, 0.5), (-0.5, 0.5)];
        let start = |t: &[f64]| gauss_newton_start(&*Integrators.at_state(&s), &s, t, &b, &w);
        // A target far beyond what the box reaches: the linear minimiser lies outside it.
        let far = start(&[50.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        assert!(
            far.iter()
                .zip(&b)
                .all(|(x, &(lo, hi))| lo <= *x && *x <= hi),
            "{far:?}"
        );
        assert!(
            far.iter()
                .zip(&b)
                .any(|(x, &(lo, hi))| *x == lo || *x == hi),
            "{far:?}"
        );
        // A near one: strictly inside.
        let near = start(&[0.01, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
        assert!(
            near.iter().zip(&b).all(|(x, &(lo, hi))| lo < *x && *x < hi),
            "{near:?}"
        );
        // The search tries it after the others when asked, and not by default.
        let gn = SelectConfig {
            extra_starts: vec![ExtraStart::Zero, ExtraStart::GaussNewton],
            ..SelectConfig::default()
        };
        let t = [0.01, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let sel = select_action(&Integrators, &s, &t, &b, &gn, &mut rng).unwrap();
        assert_eq!(sel.starts.len(), gn.starts + 2);
        let tried = &sel.starts.last().unwrap().initial_action;
        assert!(
            tried.iter().zip(&near).all(|(x, y)| (x - y).abs() <= 1e-12),
            "{tried:?}"
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let cfg = SelectConfig::default();
        let sel = select_action(&Integrators, &s, &t, &b, &cfg, &mut rng).unwrap();
        assert_eq!(sel.starts.len(), cfg.starts + 1);
    }
}
