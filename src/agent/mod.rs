//! The closed loop of [Paper] Algorithm 1: babble, fit, then for each target optionally plan,
//! steer step by step, execute in the simulator, evaluate the prediction and update the model
//! (Algorithm 2), replanning when the arm leaves the path.
//!
//! ```text
//! S, A, dS <- MotorBabbling()                       Agent::start
//! TrainForwardModel(S, A, dS)                       Agent::start
//! while S_t != S*:                                  Agent::go_to
//!     P <- PlanPathToGoal(S_t, S*)                  (planned mode) Agent::plan_to
//!     for each waypoint S*_{t+1} in P:
//!         A_t <- SteerToState(S_t, S*_{t+1})        control::select_action
//!         ExecuteAction(A_t); S_{t+1} <- state      env::Arm::step
//!         S^_{t+1} <- F(S_t, A_t)                   the selection's prediction
//!         if prediction poor: UpdateForwardModel    model::ForwardModel::update (Algorithm 2)
//! ```
//!
//! Every iteration yields a [`Record`]: robot time, phase, per joint `q`, `qd`, `tau`, target,
//! predicted next `q` and `qd`, the prediction error, model size, samples added and replaced so
//! far, inputs kept per output, and the wall time of the decision split into update, refit,
//! selection and planning.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::control::{select_action_checked, SelectConfig};
use crate::dynamics::Dynamics;
use crate::env::{Arm, TrueModel};
use crate::error::{Inert, SettingError};
use crate::model::{ForwardModel, ForwardModelConfig, ModelKind, UpdateReport};
use crate::plan::{
    in_goal, plan_checked, Constraint, JointRanges, NoOvershootFrom, Plan, RrtStarConfig,
    VelocityLimit,
};
use crate::util::{Checked, Validate};

/// Settings of the loop. Defaults are the paper's (Sec. IV-A).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentConfig {
    /// Motor-babbling samples before the first fit (default: 20, [Paper] Sec. IV-B).
    pub babble_samples: usize,
    /// The forward model (GPs, relevance determination, Algorithm 2).
    pub model: ForwardModelConfig,
    /// Action selection (SteerToState).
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
    /// the move started, [`NoOvershootFrom`]) instead of the replan's own start (default: false).
    /// Measured (`planning_light`, seeds 0-19): it cuts the planned overshoot of seeds 4
    /// and 8 (0.104 to 0.021 rad, 0.043 to 0.028) but leaves seeds 4 and 6 unsettled (C7c 11 and
    /// 17 to never), so it is not the default.
    pub replan_keeps_move_direction: bool,
    /// Overshoot tolerance of the planner's no-overshoot constraint (rad or m; default: 0.0).
    pub overshoot_tolerance: f64,
    /// How Algorithm 2's threshold is scaled (default: [`LearnThreshold::Task`], from the task's
    /// resolution; `rms` is `model.tau_q` times each output's RMS).
    pub learn_threshold: LearnThreshold,
    /// With `learn_threshold = "task"`: the position error (rad or m) the loop must resolve;
    /// default 0.01, a fifth of the 0.05 rad reaching tolerance. See [`LearnThreshold::Task`].
    pub learn_resolution: f64,
    /// Diagnostics: at every decision of the learned loop, also run the same search on the
    /// simulator ([`TrueModel`]) from the same state, and record the action it finds, its true
    /// cost and the model's predicted cost of it ([`Record::true_best`]). This separates a miss
    /// of the search (the model rates the simulator's action better than its own choice) from a
    /// miss of the model (it rates it worse). Costly: about a second per 5-joint decision.
    /// Default false.
    pub diagnose_true_best: bool,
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
    /// `model.tau_q` times each output's RMS over the babbling data (ours, the default until
    /// 2026-12). The RMS of a light joint's outputs is inflated by its wandering while babbling, so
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
            model: ForwardModelConfig::default(),
            select: SelectConfig::default(),
            planner: RrtStarConfig::default(),
            replan_tolerance: 0.05,
            max_replans: 5,
            after_plan: AfterPlan::Replan,
            replan_keeps_move_direction: false,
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
    /// which reads `model.true_step_factor` whatever `model.kind` is.
    pub true_model_baseline: bool,
}

impl AgentConfig {
    /// The keys (relative to the agent's section) that have no effect with these settings in a
    /// study that uses the loop as `uses` says; the harness rejects a value given there
    /// ([`Inert`]).
    pub fn inert(&self, uses: LoopUse) -> Vec<Inert> {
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
        match self.model.kind {
            ModelKind::Gp if !uses.true_model_baseline => out.push(Inert::by(
                "model.true_step_factor",
                "model.kind",
                "= \"gp\" and no true-model baseline runs: the loop's model is the learned GP, not the simulator",
            )),
            ModelKind::Gp => {}
            ModelKind::True => out.push(Inert::by(
                "diagnose_true_best",
                "model.kind",
                "= \"true\": the loop's model is already the simulator",
            )),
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
                "overshoot_tolerance",
            ] {
                out.push(Inert::unused(key, why));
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

/// What the loop was doing in an iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Motor babbling (random actions, no target).
    Babble,
    /// Greedy one-step control toward the target.
    Control,
    /// Following an RRT* plan.
    Plan,
}

impl Phase {
    /// The name written in `trajectory.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Babble => "babble",
            Phase::Control => "control",
            Phase::Plan => "plan",
        }
    }
}

/// One iteration of the loop.
#[derive(Debug, Clone)]
pub struct Record {
    /// Robot (simulated) time at the end of the iteration, s.
    pub time: f64,
    /// What the loop was doing.
    pub phase: Phase,
    /// Joint positions after the action, per controlled joint.
    pub q: Vec<f64>,
    /// Joint velocities after the action.
    pub qd: Vec<f64>,
    /// The commanded action (torque) held over the period.
    pub tau: Vec<f64>,
    /// Target position per joint (NaN while babbling).
    pub target: Vec<f64>,
    /// The model's predicted `q` after the action (NaN while babbling).
    pub pred_q: Vec<f64>,
    /// The model's predicted `qd` after the action.
    pub pred_qd: Vec<f64>,
    /// Prediction error: the largest absolute error over the state components (NaN while
    /// babbling).
    pub pred_err: f64,
    /// Training samples, summed over the output GPs divided by the number of outputs.
    pub model_size: f64,
    /// Samples added so far (summed over outputs).
    pub added: usize,
    /// Samples replaced so far (summed over outputs).
    pub replaced: usize,
    /// Inputs kept per output by relevance determination.
    pub kept: Vec<usize>,
    /// Payload in the gripper during the iteration, kg.
    pub payload_kg: f64,
    /// Wall time of Algorithm 2's sample update, s.
    pub update_s: f64,
    /// Wall time of the hyperparameter refit, s.
    pub refit_s: f64,
    /// Wall time of action selection, s.
    pub select_s: f64,
    /// Wall time of planning in this iteration, s (0 when it did not plan).
    pub plan_s: f64,
    /// The action cost of Eq. (6) the model predicted for the chosen action (NaN while
    /// babbling).
    pub cost_pred: f64,
    /// With `diagnose_true_best`: the action the same search finds on the simulator from the
    /// same state, its cost on the simulator, and the model's predicted cost of it (empty / NaN
    /// otherwise).
    pub true_best: Option<TrueBest>,
}

/// The simulator's answer to one decision of the learned loop (see
/// [`AgentConfig::diagnose_true_best`]).
#[derive(Debug, Clone)]
pub struct TrueBest {
    /// The action the search finds on the simulator.
    pub action: Vec<f64>,
    /// Its cost on the simulator.
    pub cost_true: f64,
    /// Its cost as the learned model predicts it.
    pub cost_pred: f64,
}

impl Record {
    /// The decision time of the real-time claim: update + refit + selection, s.
    pub fn decide_s(&self) -> f64 {
        self.update_s + self.refit_s + self.select_s
    }
}

/// What happened while moving to one target.
#[derive(Debug, Clone)]
pub struct MoveOutcome {
    /// Index of the first record of this move in [`Agent::records`].
    pub first_record: usize,
    /// Number of iterations spent.
    pub iterations: usize,
    /// Iterations until every joint was within `tolerance` of the target and stayed there until
    /// the end of the move (None: never settled).
    pub settled_after: Option<usize>,
    /// Largest overshoot past the target over joints and iterations, in the direction of travel
    /// (rad or m; 0 when no joint passed its target).
    pub overshoot: f64,
    /// Plans made (0 for greedy moves).
    pub plans: usize,
    /// The first plan of the move, for the paper's Fig. 8.
    pub first_plan: Option<Plan>,
}

/// The learning agent wrapped around a simulated arm.
pub struct Agent {
    /// The simulated arm.
    pub arm: Arm,
    /// The learned forward model (fitted to the babbling even with `model.kind = "true"`).
    pub model: ForwardModel,
    /// The simulator as the model, with `model.kind = "true"` (then nothing is learned).
    pub truth: Option<TrueModel>,
    /// Settings.
    pub cfg: Checked<AgentConfig>,
    /// Every iteration so far, babbling included.
    pub records: Vec<Record>,
    /// Robot time of the babbling, s.
    pub babble_robot_s: f64,
    /// Wall time of the first fit, s.
    pub first_fit_s: f64,
    /// Per babbling sample and joint: the safety controller (velocity limit, soft limits) cut the
    /// effort during the sample ([`crate::env::Samples::limited`]).
    pub babble_limited: Vec<Vec<bool>>,
    /// Per joint, what babbling did (amplitude, envelope, spread, fallbacks;
    /// [`crate::env::JointBabble`]).
    pub babble_joints: Vec<crate::env::JointBabble>,
    /// The joints babbling did not move, with the reason ([`crate::env::Samples::unmoved`]).
    pub babble_unmoved: Vec<(String, String)>,
    rng: ChaCha8Rng,
    /// The random stream of the diagnostic searches ([`AgentConfig::diagnose_true_best`]).
    diag_rng: ChaCha8Rng,
    // The sections the hot paths use, checked with `cfg`.
    select: Checked<SelectConfig>,
    planner: Checked<RrtStarConfig>,
    schedule: Vec<(f64, f64)>,
    bounds: Vec<(f64, f64)>,
    iterations: usize,
}

/// Input names of the forward model: `q.<j>`, `qd.<j>`, `tau.<j>`.
pub fn input_names(joints: &[String]) -> Vec<String> {
    let mut v: Vec<String> = joints.iter().map(|j| format!("q.{j}")).collect();
    v.extend(joints.iter().map(|j| format!("qd.{j}")));
    v.extend(joints.iter().map(|j| format!("tau.{j}")));
    v
}

/// Output names of the forward model: `dq.<j>`, `dqd.<j>`.
pub fn output_names(joints: &[String]) -> Vec<String> {
    let mut v: Vec<String> = joints.iter().map(|j| format!("dq.{j}")).collect();
    v.extend(joints.iter().map(|j| format!("dqd.{j}")));
    v
}

impl Agent {
    /// Babbles `cfg.babble_samples` samples from the arm's current state (seeded) and fits the
    /// forward model ([Paper] Algorithm 1, lines 1–2).
    pub fn start(mut arm: Arm, cfg: Checked<AgentConfig>, seed: u64) -> crate::Result<Agent> {
        let t0 = arm.time();
        let samples = arm.babble(cfg.babble_samples, seed)?;
        let babble_robot_s = arm.time() - t0;
        let joints: Vec<String> = arm.joints().iter().map(|j| j.name.clone()).collect();
        let n = joints.len();
        let x: Vec<Vec<f64>> = samples
            .s
            .iter()
            .zip(&samples.a)
            .map(|(s, a)| s.iter().chain(a.iter()).copied().collect())
            .collect();
        let start = Instant::now();
        let model = ForwardModel::fit(
            &x,
            &samples.ds,
            input_names(&joints),
            output_names(&joints),
            cfg.model_config(n),
        )?;
        let first_fit_s = start.elapsed().as_secs_f64();
        let bounds: Vec<(f64, f64)> = arm.joints().iter().map(|j| j.action_bounds).collect();
        let mut records = Vec::with_capacity(samples.s.len());
        let mut time = t0;
        let dt = arm.control_period();
        for k in 0..samples.s.len() {
            time += dt;
            let s1: Vec<f64> = samples.s[k]
                .iter()
                .zip(&samples.ds[k])
                .map(|(s, d)| s + d)
                .collect();
            records.push(Record {
                time,
                phase: Phase::Babble,
                q: s1[..n].to_vec(),
                qd: s1[n..].to_vec(),
                tau: samples.a[k].clone(),
                target: vec![f64::NAN; n],
                pred_q: vec![f64::NAN; n],
                pred_qd: vec![f64::NAN; n],
                pred_err: f64::NAN,
                model_size: 0.0,
                added: 0,
                replaced: 0,
                kept: vec![0; 2 * n],
                payload_kg: arm.payload(),
                update_s: 0.0,
                refit_s: 0.0,
                select_s: 0.0,
                plan_s: 0.0,
                cost_pred: f64::NAN,
                true_best: None,
            });
        }
        let truth = match cfg.model.kind {
            ModelKind::Gp => None,
            ModelKind::True => Some(TrueModel::with_step_factor(
                &arm,
                cfg.model.true_step_factor,
            )?),
        };
        Ok(Agent {
            arm,
            model,
            truth,
            select: Checked::part_of_checked(cfg.select.clone()),
            planner: Checked::part_of_checked(cfg.planner.clone()),
            cfg,
            records,
            babble_robot_s,
            first_fit_s,
            babble_limited: samples.limited.clone(),
            babble_joints: samples.per_joint.clone(),
            babble_unmoved: samples.unmoved(),
            // A stream of its own for the action search, split from the run's seed.
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_a9e7_0000_0001),
            diag_rng: ChaCha8Rng::seed_from_u64(seed ^ 0xd1a9_0000_0000_0007),
            schedule: Vec::new(),
            bounds,
            iterations: 0,
        })
    }

    /// Schedules a payload change: from robot time `at_s` on, the gripper holds `kg`.
    pub fn schedule_payload(&mut self, at_s: f64, kg: f64) {
        self.schedule.push((at_s, kg));
        self.schedule.sort_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// Control iterations so far (babbling excluded).
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Number of controlled joints.
    pub fn n_joints(&self) -> usize {
        self.arm.n_joints()
    }

    fn apply_schedule(&mut self) -> crate::Result<()> {
        let now = self.arm.time();
        while let Some(&(at, kg)) = self.schedule.first() {
            if at <= now + 1e-9 {
                self.arm.set_payload(kg)?;
                self.schedule.remove(0);
            } else {
                break;
            }
        }
        Ok(())
    }

    /// One iteration: steer from the current state toward `steer_to` (a full state), execute,
    /// evaluate the prediction and update the model. `target` is the move's final target
    /// position (recorded).
    fn iterate(
        &mut self,
        steer_to: &[f64],
        target: &[f64],
        phase: Phase,
        plan_s: f64,
    ) -> crate::Result<()> {
        self.apply_schedule()?;
        let n = self.arm.n_joints();
        let s = self.arm.state();
        let t_sel = Instant::now();
        let previous = self
            .records
            .last()
            .filter(|r| r.phase != Phase::Babble)
            .map(|r| r.tau.clone());
        if let Some(t) = self.truth.as_mut() {
            t.sync(&self.arm)?;
        }
        let model: &dyn Dynamics = match &self.truth {
            Some(t) => t,
            None => &self.model,
        };
        let sel = select_action_checked(
            model,
            &s,
            steer_to,
            &self.bounds,
            &self.select,
            previous.as_deref(),
            &mut self.rng,
        )?;
        let select_s = t_sel.elapsed().as_secs_f64();
        let true_best = if self.cfg.diagnose_true_best && self.truth.is_none() {
            Some(self.true_best(&s, steer_to, previous.as_deref())?)
        } else {
            None
        };
        let payload_kg = self.arm.payload();
        let s1 = self.arm.step(&sel.action)?;
        let tau = sel.action.clone();
        // EvaluatePrediction: the selection's predicted next state against the observed one.
        let pred_err = sel
            .predicted_state
            .iter()
            .zip(&s1)
            .map(|(p, o)| (p - o).abs())
            .fold(0.0, f64::max);
        let x: Vec<f64> = s.iter().chain(sel.action.iter()).copied().collect();
        let ds: Vec<f64> = s1.iter().zip(&s).map(|(a, b)| a - b).collect();
        let rep = if self.truth.is_some() {
            UpdateReport::default()
        } else {
            self.model.update(&x, &ds)?
        };
        self.iterations += 1;
        let n_out = self.model.n_outputs();
        let model_size =
            (0..n_out).map(|i| self.model.n_samples(i)).sum::<usize>() as f64 / n_out as f64;
        self.records.push(Record {
            time: self.arm.time(),
            phase,
            q: s1[..n].to_vec(),
            qd: s1[n..].to_vec(),
            tau,
            target: target.to_vec(),
            pred_q: sel.predicted_state[..n].to_vec(),
            pred_qd: sel.predicted_state[n..].to_vec(),
            pred_err,
            model_size,
            added: self.model.total_added(),
            replaced: self.model.total_replaced(),
            kept: (0..n_out)
                .map(|i| self.model.kept_inputs(i).len())
                .collect(),
            payload_kg,
            update_s: rep.update_s,
            refit_s: rep.refit_s,
            select_s,
            plan_s,
            cost_pred: sel.cost,
            true_best,
        });
        Ok(())
    }

    /// [`AgentConfig::diagnose_true_best`]: the same search on the simulator from state `s`,
    /// with a random stream of its own (the learned loop's choices do not change).
    fn true_best(
        &mut self,
        s: &[f64],
        steer_to: &[f64],
        previous: Option<&[f64]>,
    ) -> crate::Result<TrueBest> {
        let truth = TrueModel::of(&self.arm)?;
        let sel = select_action_checked(
            &truth,
            s,
            steer_to,
            &self.bounds,
            &self.select,
            previous,
            &mut self.diag_rng,
        )?;
        let w = self.select.weights(s.len());
        let cost_pred =
            crate::control::action_cost_weighted(&self.model, s, steer_to, &sel.action, &w);
        Ok(TrueBest {
            action: sel.action,
            cost_true: sel.cost,
            cost_pred,
        })
    }

    /// A target must give one finite position per controlled joint (a user's `targets.explicit`
    /// reaches here unchecked against the arm, whose joints are known only once it is loaded).
    fn check_target(&self, target_q: &[f64]) -> crate::Result<()> {
        let n = self.n_joints();
        let reason = if target_q.len() != n {
            format!(
                "has {} positions but the arm has {n} controlled joints: give one per joint (e.g. `targets.explicit` in a spec)",
                target_q.len()
            )
        } else if let Some(v) = target_q.iter().find(|v| !v.is_finite()) {
            format!("holds {v}: every target position must be finite")
        } else {
            return Ok(());
        };
        Err(crate::control::ControlError::InvalidConfig {
            key: "target".into(),
            reason,
        }
        .into())
    }

    /// Greedy steering ([Paper] Sec. IV-B): `iterations` one-step decisions toward the target
    /// position `target_q` at rest.
    pub fn go_to(
        &mut self,
        target_q: &[f64],
        iterations: usize,
        tolerance: f64,
    ) -> crate::Result<MoveOutcome> {
        self.check_target(target_q)?;
        let first = self.records.len();
        let start_q = self.arm.state()[..self.n_joints()].to_vec();
        let goal = goal_state(target_q);
        for _ in 0..iterations {
            self.iterate(&goal, target_q, Phase::Control, 0.0)?;
        }
        Ok(self.outcome(first, &start_q, target_q, tolerance, 0, None))
    }

    /// Plans with RRT* from the current state to the target at rest.
    pub fn plan_to(&mut self, target_q: &[f64]) -> crate::Result<Plan> {
        let origin = self.arm.state()[..self.n_joints()].to_vec();
        self.plan_within_move(target_q, &origin)
    }

    /// Plans with RRT* from the current state to the target at rest, as part of a move that
    /// started at positions `origin`: the no-overshoot constraint keeps the move's direction of
    /// travel ([`NoOvershootFrom`]), so a replan from a state already past the target does not
    /// count going further past as "behind the start".
    fn plan_within_move(&mut self, target_q: &[f64], origin: &[f64]) -> crate::Result<Plan> {
        self.check_target(target_q)?;
        let s = self.arm.state();
        let goal = goal_state(target_q);
        let constraints = self.constraints(origin);
        if let Some(t) = self.truth.as_mut() {
            t.sync(&self.arm)?;
        }
        let model: &dyn Dynamics = match &self.truth {
            Some(t) => t,
            None => &self.model,
        };
        Ok(plan_checked(
            model,
            &s,
            &goal,
            &self.bounds,
            &constraints,
            &self.planner,
            &mut self.rng,
        )?)
    }

    fn constraints(&self, origin: &[f64]) -> Vec<Box<dyn Constraint>> {
        let mut c: Vec<Box<dyn Constraint>> = vec![
            Box::new(NoOvershootFrom {
                origin: origin.to_vec(),
                tolerance: self.cfg.overshoot_tolerance,
            }),
            Box::new(JointRanges {
                ranges: self.arm.joints().iter().map(|j| j.usable_range).collect(),
            }),
        ];
        if let Some(v) = self.arm.config().velocity_limit_rad_s {
            c.push(Box::new(VelocityLimit { limit: v }));
        }
        c
    }

    /// Planned move ([Paper] Sec. IV-F, Algorithm 1): plan with RRT*, steer along the waypoints,
    /// replan when the arm leaves the path or (with [`AfterPlan::Replan`]) when the plan ends
    /// short of the goal, then hold the target greedily for the remaining iterations. At most
    /// `max_replans` plans after the first.
    pub fn go_to_planned(
        &mut self,
        target_q: &[f64],
        iterations: usize,
        tolerance: f64,
    ) -> crate::Result<MoveOutcome> {
        self.check_target(target_q)?;
        let n = self.n_joints();
        let first = self.records.len();
        let start_q = self.arm.state()[..n].to_vec();
        let goal = goal_state(target_q);
        let mut done = 0usize;
        let mut plans = 0usize;
        let mut first_plan = None;
        let mut following = true;
        while done < iterations {
            if following && plans <= self.cfg.max_replans {
                let t = Instant::now();
                let p = if self.cfg.replan_keeps_move_direction {
                    self.plan_within_move(target_q, &start_q)?
                } else {
                    self.plan_to(target_q)?
                };
                let plan_s = t.elapsed().as_secs_f64();
                plans += 1;
                let waypoints = p.waypoints();
                if first_plan.is_none() {
                    first_plan = Some(p);
                }
                let mut left_path = false;
                let mut plan_cost = plan_s;
                // `waypoints()` already leaves out the root (the current state): every one is
                // steered to, the first one included.
                for w in &waypoints {
                    if done >= iterations {
                        break;
                    }
                    self.iterate(w, target_q, Phase::Plan, plan_cost)?;
                    plan_cost = 0.0;
                    done += 1;
                    let q = &self.arm.state()[..n];
                    if q.iter()
                        .zip(&w[..n])
                        .any(|(a, b)| (a - b).abs() > self.cfg.replan_tolerance)
                    {
                        left_path = true;
                        break;
                    }
                }
                if !left_path {
                    // Algorithm 1's `while S_t != S*`: plan again unless the arm is at the goal.
                    let s = self.arm.state();
                    let at_goal = in_goal(
                        &s,
                        &goal,
                        self.planner.goal_tolerance_pos,
                        self.planner.goal_tolerance_vel,
                    );
                    if at_goal || self.cfg.after_plan == AfterPlan::Greedy {
                        following = false;
                    }
                }
            } else {
                self.iterate(&goal, target_q, Phase::Control, 0.0)?;
                done += 1;
            }
        }
        Ok(self.outcome(first, &start_q, target_q, tolerance, plans, first_plan))
    }

    fn outcome(
        &self,
        first: usize,
        start_q: &[f64],
        target_q: &[f64],
        tolerance: f64,
        plans: usize,
        first_plan: Option<Plan>,
    ) -> MoveOutcome {
        let recs = &self.records[first..];
        let (settled_after, overshoot) = settle_and_overshoot(recs, start_q, target_q, tolerance);
        MoveOutcome {
            first_record: first,
            iterations: recs.len(),
            settled_after,
            overshoot,
            plans,
            first_plan,
        }
    }

    /// Mean commanded torque over the last `k` records, per joint.
    pub fn mean_recent_torque(&self, k: usize) -> Vec<f64> {
        let n = self.n_joints();
        let recs = &self.records[self.records.len().saturating_sub(k)..];
        let mut m = vec![0.0; n];
        for r in recs {
            for (mj, tau) in m.iter_mut().zip(&r.tau) {
                *mj += tau / recs.len() as f64;
            }
        }
        m
    }

    /// The model's prediction at the current state for an action (for diagnostics).
    pub fn predict(&self, a: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let s = self.arm.state();
        let mut mean = vec![0.0; s.len()];
        let mut var = vec![0.0; s.len()];
        self.model.predict_mean_var(&s, a, &mut mean, &mut var);
        (mean, var)
    }
}

/// The goal state of a move: the target positions at rest.
pub fn goal_state(target_q: &[f64]) -> Vec<f64> {
    let mut g = target_q.to_vec();
    g.extend(std::iter::repeat_n(0.0, target_q.len()));
    g
}

/// Iterations until all joints are within `tolerance` of the target and stay there, and the
/// largest overshoot past the target in the direction of travel.
pub fn settle_and_overshoot(
    recs: &[Record],
    start_q: &[f64],
    target_q: &[f64],
    tolerance: f64,
) -> (Option<usize>, f64) {
    let within = |r: &Record| {
        r.q.iter()
            .zip(target_q)
            .all(|(q, t)| (q - t).abs() <= tolerance)
    };
    let mut settled = None;
    for k in (0..recs.len()).rev() {
        if within(&recs[k]) {
            settled = Some(k + 1);
        } else {
            break;
        }
    }
    let mut overshoot = 0.0f64;
    for r in recs {
        for j in 0..target_q.len() {
            let dir = (target_q[j] - start_q[j]).signum();
            if dir != 0.0 {
                overshoot = overshoot.max(dir * (r.q[j] - target_q[j]));
            }
        }
    }
    (settled, overshoot)
}
