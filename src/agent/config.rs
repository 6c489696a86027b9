//! The loop's settings ([`AgentConfig`]), their checks and which of them a study leaves without
//! effect ([`AgentConfig::inert`]).

use serde::{Deserialize, Serialize};

use crate::control::{ExtraStart, SelectConfig};
use crate::error::SettingError;
use crate::model::ForwardModelConfig;
use crate::plan::RrtStarConfig;
use crate::util::Inert;
use crate::util::Validate;

/// Settings of the loop. Defaults are the paper's (Sec. IV-A).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentConfig {
    /// Motor-babbling samples before the first fit (default: 20, [Paper] Sec. IV-B).
    pub babble_samples: usize,
    /// The model the loop acts on (default: [`DynamicsKind::Gp`], the learned forward model;
    /// [`DynamicsKind::True`]: the simulator).
    pub dynamics: DynamicsKind,
    /// With `dynamics = "true"`: the rollouts' physics timestep as a multiple of the model's
    /// (default 1: the simulator itself; larger is cheaper and approximate, see
    /// [`TrueModel::with_step_factor`](crate::env::TrueModel::with_step_factor)).
    pub true_step_factor: usize,
    /// The forward model (GPs, relevance determination, Algorithm 2), with `dynamics = "gp"`.
    pub model: ForwardModelConfig,
    /// Action selection (SteerToState) of the loop's greedy steps (default:
    /// [`SelectConfig::default`] with the Gauss–Newton start added, `extra_starts = ["zero",
    /// "previous", "gauss_newton"]`, ours; the paper's search is the random starts alone). A
    /// planned move (its steps along the plan and its hold at the goal) steers with the planner's
    /// own `planner.select` instead, the selection that built the plan.
    pub select: SelectConfig,
    /// The RRT* planner (PlanPathToGoal), used by planned moves.
    pub planner: RrtStarConfig,
    /// The arm has left the planned path when a joint is further than this from the waypoint it
    /// was steered to (rad or m; default: 0.05). Then the loop replans from where the arm is.
    pub replan_tolerance: f64,
    /// Replans allowed per target before the loop falls back to greedy steering (default: 5).
    pub max_replans: usize,
    /// What a planned move does once the arm has followed a whole plan (default:
    /// [`AfterPlan::Replan`], [Paper] Algorithm 1).
    pub after_plan: AfterPlan,
    /// A replan within a move judges "no overshoot" by the move's direction of travel (from where
    /// the move started, [`NoOvershootFrom`](crate::plan::NoOvershootFrom)) instead of the
    /// replan's own start (default: false).
    /// It cuts the planned overshoot of some moves but leaves others unsettled (a replan that
    /// may not cross the move's start cannot correct an early overshoot), so it is not the
    /// default.
    pub replan_keeps_move_direction: bool,
    /// Each step along a plan is chosen under the plan's own no-overshoot constraint
    /// ([`super::step_not_past`]: the search's action unless the model predicts it past the
    /// target, else the cheapest admissible one) instead of freely toward the waypoint (ours;
    /// default false: the paper follows the plan's waypoints). It removes overshoot where the
    /// model predicts it, but a step the constraint holds back can stall the move short of its
    /// waypoint, so it is not the default.
    pub plan_steps_not_past: bool,
    /// Overshoot tolerance of the planner's no-overshoot constraint (rad or m; default: 0.0).
    pub overshoot_tolerance: f64,
    /// How Algorithm 2's threshold is scaled (default: [`LearnThreshold::Task`], from the task's
    /// resolution; `rms` is `model.tau_q` times each output's RMS).
    pub learn_threshold: LearnThreshold,
    /// With `learn_threshold = "task"`: the position error (rad or m) the loop must resolve;
    /// default 0.01, a fifth of the 0.05 rad reaching tolerance (the planning study's default is
    /// 0.002, a fifth of the overshoot it must resolve:
    /// [`PLANNING_LEARN_RESOLUTION`](crate::studies::planning::PLANNING_LEARN_RESOLUTION)). See
    /// [`LearnThreshold::Task`].
    pub learn_resolution: f64,
    /// Diagnostics: at every decision of the learned loop, also run the same search on the
    /// simulator ([`TrueModel`](crate::env::TrueModel)) from the same state, and record the action it finds, its true
    /// cost and the model's predicted cost of it ([`Record::true_best`](super::Record::true_best)). This separates a miss
    /// of the search (the model rates the simulator's action better than its own choice) from a
    /// miss of the model (it rates it worse). Costly: about a second per 5-joint decision.
    /// Default false.
    pub diagnose_true_best: bool,
}

/// Which one-step model the loop acts on (`agent.dynamics`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DynamicsKind {
    /// The learned forward model: one GP per output, fitted to the babbling and updated by
    /// Algorithm 2 (default; the paper's).
    #[default]
    Gp,
    /// The simulator itself ([`TrueModel`](crate::env::TrueModel)): the baseline that separates
    /// what learning loses from what the controller's structure loses. Babbling still runs (so
    /// the arm and the targets are those of the learned run), but no GP is fitted and nothing
    /// is learned.
    True,
}

/// What a planned move does once the arm has followed every waypoint of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AfterPlan {
    /// [Paper] Algorithm 1 (`while S_t != S*`: plan from the current state, follow the plan):
    /// while the arm is not within the planner's goal tolerances (`planner.goal_tolerance_pos`,
    /// `planner.goal_tolerance_vel`), plan again from where it is, up to `max_replans`; at the
    /// goal (or out of replans) hold the target greedily.
    #[default]
    Replan,
    /// Hold the target greedily as soon as a plan has been followed, wherever the arm is (ours:
    /// a plan that ends short of the goal, or an arm that drifts from its last waypoint, hands a
    /// moving arm to the greedy controller).
    Greedy,
}

/// How the loop scales Algorithm 2's prediction-error threshold `tau_q`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LearnThreshold {
    /// `model.tau_q` times each output's RMS over the babbling data (ours). The RMS of a light joint's outputs is inflated by its wandering while babbling, so
    /// its dead band can exceed what the task resolves: a joint resting 0.06 rad off its target,
    /// predicted on target, teaches the model nothing.
    Rms,
    /// From the task (ours): output `i` learns when its prediction error costs more under the
    /// action cost's weights `W` than a position error of `learn_resolution`, i.e. when
    /// `|y_i - y_hat_i| > learn_resolution * sqrt(w_position / w_i)` (0.01 rad for positions,
    /// 0.032 rad/s for velocities with the paper's W). Chosen a priori from the tolerance, not by
    /// sweeping C3.
    #[default]
    Task,
}

impl Validate for AgentConfig {
    type Error = SettingError;

    /// Checks the loop's own settings, then each section's (`model`, `select`, `planner`), so a
    /// bad setting fails before babbling with an error naming it (not mid-run). The key is
    /// relative to the agent settings (`select.rprop.tol_value`).
    fn validate(&self) -> Result<(), SettingError> {
        if self.babble_samples < 2 {
            return Err(SettingError::rule(
                "babble_samples",
                format!("= {}: must be at least 2", self.babble_samples),
            ));
        }
        // The babbling samples are the first fit's training set: more than the model's budget
        // would be simulated only to be refused by the fit.
        if self.babble_samples > self.model.max_samples {
            return Err(SettingError::rule(
                "babble_samples",
                format!(
                    "= {} is above the model's budget `model.max_samples` = {}: the first fit takes every babbling sample; lower it or raise the budget (at most {})",
                    self.babble_samples,
                    self.model.max_samples,
                    crate::util::limits::MAX_MODEL_SAMPLES
                ),
            ));
        }
        if self.true_step_factor == 0 {
            return Err(SettingError::rule(
                "true_step_factor",
                "= 0: must be at least 1 (1 = the simulator itself)",
            ));
        }
        if self.select.starts == 0 {
            return Err(SettingError::rule(
                "select.starts",
                "= 0: must be at least 1",
            ));
        }
        if let Some(reason) = crate::util::limits::over(
            self.max_replans,
            "MAX_PLAN_REPEATS",
            crate::util::limits::MAX_PLAN_REPEATS,
            "a whole RRT* plan each, per target",
        ) {
            return Err(SettingError::rule("max_replans", reason));
        }
        if !(self.replan_tolerance > 0.0) {
            return Err(SettingError::rule("replan_tolerance", "must be > 0"));
        }
        if !(self.learn_resolution.is_finite() && self.learn_resolution > 0.0) {
            return Err(SettingError::rule(
                "learn_resolution",
                format!("= {}: must be finite and > 0 (rad)", self.learn_resolution),
            ));
        }
        self.model
            .validate()
            .map_err(|e| SettingError::of(e).under("model"))?;
        self.select
            .validate()
            .map_err(|e| SettingError::of(e).under("select"))?;
        self.planner
            .validate()
            .map_err(|e| SettingError::of(e).under("planner"))?;
        Ok(())
    }
}

impl Default for AgentConfig {
    fn default() -> Self {
        Self {
            babble_samples: 20,
            dynamics: DynamicsKind::Gp,
            true_step_factor: 1,
            model: ForwardModelConfig::default(),
            select: SelectConfig {
                extra_starts: vec![
                    ExtraStart::Zero,
                    ExtraStart::Previous,
                    ExtraStart::GaussNewton,
                ],
                ..SelectConfig::default()
            },
            planner: RrtStarConfig::default(),
            replan_tolerance: 0.05,
            max_replans: 5,
            after_plan: AfterPlan::Replan,
            replan_keeps_move_direction: false,
            plan_steps_not_past: false,
            overshoot_tolerance: 0.0,
            learn_threshold: LearnThreshold::Task,
            learn_resolution: 0.01,
            diagnose_true_best: false,
        }
    }
}

/// What a study does with the loop, which decides which of its settings have an effect
/// ([`AgentConfig::inert`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct LoopUse {
    /// The study makes planned moves (`Agent::go_to_planned`): the planner and the replanning
    /// settings are read.
    pub plans: bool,
    /// The study runs both optimisers of action selection itself (the optimisation study), so
    /// neither optimiser's section is unused.
    pub both_optimisers: bool,
    /// The study also runs the loop with the simulator as the model (its true-model baseline),
    /// which reads `true_step_factor` whatever `dynamics` is.
    pub true_model_baseline: bool,
}

impl AgentConfig {
    /// The keys (relative to the agent's section) that have no effect with these settings in a
    /// study that uses the loop as `uses` says; the harness rejects a value given there
    /// ([`Inert`]).
    pub fn inert(&self, uses: LoopUse) -> Vec<Inert> {
        let mut out = match self.dynamics {
            DynamicsKind::Gp => self.learning_inert(uses),
            DynamicsKind::True => {
                let why = "= \"true\": the loop acts on the simulator; no GP is fitted and nothing is learned";
                let mut v: Vec<Inert> = ["model", "learn_threshold", "learn_resolution"]
                    .into_iter()
                    .map(|k| Inert::by(k, "dynamics", why))
                    .collect();
                v.push(Inert::by(
                    "diagnose_true_best",
                    "dynamics",
                    "= \"true\": the loop's model is already the simulator",
                ));
                v
            }
        };
        out.push(Inert::unused(
            "select.record_paths",
            "the loop keeps no search paths (the optimisation study records Fig. 4's itself)",
        ));
        out.extend(Inert::all_under(
            self.select.inert(uses.both_optimisers),
            "select",
        ));
        if uses.plans {
            out.extend(Inert::all_under(self.planner.inert(), "planner"));
        } else {
            let why = "this study makes no planned moves (the planning studies do)";
            for key in [
                "planner",
                "replan_tolerance",
                "max_replans",
                "after_plan",
                "replan_keeps_move_direction",
                "plan_steps_not_past",
                "overshoot_tolerance",
            ] {
                out.push(Inert::unused(key, why));
            }
        }
        out
    }

    /// The inert keys of the learned loop (`dynamics = "gp"`): the forward model's settings
    /// that its thresholds, relevance determination and noise prior govern, and the simulator's
    /// step factor when no true-model baseline reads it.
    fn learning_inert(&self, uses: LoopUse) -> Vec<Inert> {
        let mut out = vec![Inert::unused(
            "model.fit.rprop.record_path",
            "the fit keeps no optimiser path",
        )];
        match self.learn_threshold {
            LearnThreshold::Task => {
                let why = "= \"task\": each output's threshold is `learn_resolution` scaled by the action cost's weights";
                out.push(Inert::by("model.tau_q_abs", "learn_threshold", why));
                out.push(Inert::by("model.tau_q", "learn_threshold", why));
            }
            LearnThreshold::Rms => {
                out.push(Inert::by(
                    "learn_resolution",
                    "learn_threshold",
                    "= \"rms\": the thresholds are `model.tau_q` times each output's RMS (or `model.tau_q_abs`)",
                ));
                if self.model.tau_q_abs.is_empty() {
                    out.push(Inert::by(
                        "model.noise_below_threshold",
                        "model.tau_q_abs",
                        "= []: the noise cap applies only to thresholds given in the outputs' units",
                    ));
                } else {
                    out.push(Inert::by(
                        "model.tau_q",
                        "model.tau_q_abs",
                        "each output's threshold is given in its own units",
                    ));
                }
            }
        }
        if !uses.true_model_baseline {
            out.push(Inert::by(
                "true_step_factor",
                "dynamics",
                "= \"gp\" and no true-model baseline runs: the loop's model is the learned GP, not the simulator",
            ));
        }
        if !self.model.relevance {
            for key in [
                "model.relevance_threshold",
                "model.retest_every",
                "model.retest_on_change",
            ] {
                out.push(Inert::by(
                    key,
                    "model.relevance",
                    "= false: every GP keeps every input",
                ));
            }
        }
        if !self.model.fit.noise_prior.enabled {
            for key in [
                "model.fit.noise_prior.log_std",
                "model.fit.noise_prior.median_rel",
                "model.fit.noise_prior.in_refits",
            ] {
                out.push(Inert::by(
                    key,
                    "model.fit.noise_prior.enabled",
                    "= false: the fit uses the plain likelihood",
                ));
            }
        }
        out
    }

    /// The forward model's settings with the loop's thresholds filled in
    /// ([`LearnThreshold::Task`]) for a state of `2 * n_joints` components.
    pub fn model_config(&self, n_joints: usize) -> ForwardModelConfig {
        let mut m = self.model.clone();
        if self.learn_threshold == LearnThreshold::Task {
            let w = self.select.weights(2 * n_joints);
            let wp = self.select.position_weight;
            m.tau_q_abs = w
                .iter()
                .map(|&wi| {
                    if wi > 0.0 {
                        self.learn_resolution * (wp / wi).sqrt()
                    } else {
                        // an output the cost ignores is never worth learning
                        f64::MAX
                    }
                })
                .collect();
        }
        m
    }
}
