//! What the control studies report beside the learned loop ([`Baselines`]):
//!
//! - the **true model**: the same loop, the same search, on the same targets, with the simulator
//!   itself as the model (`agent.dynamics = "true"`). What it misses, the controller's structure
//!   misses; what it reaches and the learned loop does not, learning loses;
//! - the **stock PID**: the arm's own joint controller (the PR2's `r_arm_controller` gains from
//!   the model's `pid:<joint>` numerics, or `pid_gains` here), at every physics step, with the
//!   same effort bounds and safety controller: what a user has without learning anything;
//! - **diagnostics** of the learned loop: per decision, its prediction error and the predicted
//!   and observed cost of the chosen action (`decisions.csv`); per joint, the share of babbling
//!   samples in which the safety controller cut the effort (the joint hit its velocity limit or
//!   a soft limit).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::common::{self, RunSettings};
use crate::agent::{goal_state, Agent, AgentConfig, Phase, Record};
use crate::control::Gradient;
use crate::env::{Arm, PidGains, PidOutcome};
use crate::error::SettingError;
use crate::experiment::study::{Cell, RunCtx, Table};
use crate::util::{Checked, Validate};

/// `[params.baselines]` of a control study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Baselines {
    /// Repeat the study with the simulator as the model and report its claim values beside the
    /// learned loop's (default: true). About a second per 5-joint decision: `run all` skips it
    /// unless `--true-model true`; sweeps never run it (sweep `agent.dynamics` instead).
    pub true_model: bool,
    /// Drive the same targets with the arm's stock joint PID (default: true). Skipped, with a
    /// note, on an arm without gains for every controlled joint.
    pub pid: bool,
    /// PID gains by joint name, replacing the model's `pid:<joint>` numerics (for arms without
    /// them, or to compare gains).
    pub pid_gains: BTreeMap<String, PidGains>,
    /// How the true model's searches (the loop's and the planner's) get their action Jacobian
    /// (default: `secant`; `exact` is the learned loop's own rule). It governs the true-model
    /// run alone, in place of `agent.select.gradient` and `agent.planner.select.gradient`.
    /// The simulator's Jacobian is `n + 1` control periods of physics (finite differences), so
    /// `exact` costs `n + 1` rollouts per Rprop iteration and `secant` one after each start's
    /// first; the costs the search compares are the simulator's exact values either way
    /// ([`Gradient::Secant`]).
    pub true_model_gradient: Gradient,
}

impl Default for Baselines {
    fn default() -> Self {
        Baselines {
            true_model: true,
            pid: true,
            pid_gains: BTreeMap::new(),
            true_model_gradient: Gradient::Secant,
        }
    }
}

impl Baselines {
    /// The keys (relative to this section) that have no effect with these settings, in a study
    /// that runs the PID baseline when `runs_pid` (the adaptation study does not).
    pub fn inert(&self, runs_pid: bool) -> Vec<crate::util::Inert> {
        use crate::util::Inert;
        if !runs_pid {
            let why = "this study runs no PID baseline";
            return vec![Inert::unused("pid", why), Inert::unused("pid_gains", why)];
        }
        if !self.pid {
            return vec![Inert::by(
                "pid_gains",
                "pid",
                "= false: the PID baseline does not run",
            )];
        }
        Vec::new()
    }
}

impl Baselines {
    /// Every joint `pid_gains` names must be a controlled joint of `arm` (gains for any other
    /// would be silently ignored).
    pub fn check_against(&self, arm: &Arm) -> Result<(), crate::experiment::study::StudyError> {
        let names: Vec<&str> = arm.joints().iter().map(|j| j.name.as_str()).collect();
        match self.pid_gains.keys().find(|j| !names.contains(&j.as_str())) {
            Some(j) => Err(crate::experiment::study::StudyError::Unfit {
                key: format!("baselines.pid_gains.{j}"),
                reason: format!(
                    "names no controlled joint of the arm ({}): its gains would be ignored",
                    names.join(", ")
                ),
            }),
            None => Ok(()),
        }
    }
}

impl Validate for Baselines {
    type Error = SettingError;
    fn validate(&self) -> Result<(), SettingError> {
        for (j, g) in &self.pid_gains {
            g.validate(j)
                .map_err(|e| SettingError::of(e).under("pid_gains"))?;
        }
        Ok(())
    }
}

/// The loop's settings with the simulator as the model, its searches' Jacobian as
/// `b.true_model_gradient` says.
pub fn true_model_agent(cfg: &Checked<AgentConfig>, b: &Baselines) -> Checked<AgentConfig> {
    let mut c = (**cfg).clone();
    c.dynamics = crate::agent::DynamicsKind::True;
    c.diagnose_true_best = false;
    c.select.gradient = b.true_model_gradient;
    c.planner.select.gradient = b.true_model_gradient;
    // The simulator has no predictive variance: its expected cost is its mean cost, and the mean
    // cost is the one the secant rule approximates.
    c.select.cost = crate::control::CostKind::Mean;
    c.planner.select.cost = crate::control::CostKind::Mean;
    // Switching the model the loop acts on, the Jacobian rule and a cost that is the same for
    // this model changes no checked value.
    Checked::part_of_checked(c)
}

/// Starts the agent of the true-model baseline on the same arm set-up and seed as the learned
/// loop: the same babbling, so the same state and the same targets.
pub fn start_true_model(ctx: &RunCtx, p: &RunSettings, b: &Baselines) -> crate::Result<Agent> {
    let arm = common::load_arm(ctx, &p.arm)?;
    Agent::start(arm, true_model_agent(&p.agent, b), ctx.seed)
}

/// Why the stock-PID reference does not run: a controlled joint has no gains, neither in
/// `pid_gains` nor as the model's `pid:<joint>` numeric. Not a failure of the study: it reports
/// the learned loop without that reference and says why in the claim's note.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no gains for `{joint}`")]
pub struct NoPidGains {
    /// The first controlled joint without gains.
    pub joint: String,
}

/// Each controlled joint's PID gains (`pid_gains` first, then the model's), or the first joint
/// without any.
pub fn pid_gains(arm: &Arm, b: &Baselines) -> crate::Result<Result<Vec<PidGains>, NoPidGains>> {
    let model = arm.model_pid_gains()?;
    Ok(arm
        .joints()
        .iter()
        .zip(model)
        .map(|(j, m)| {
            b.pid_gains
                .get(&j.name)
                .copied()
                .or(m)
                .ok_or_else(|| NoPidGains {
                    joint: j.name.clone(),
                })
        })
        .collect())
}

/// The stock PID on the learned loop's targets, from the state the learned loop starts from
/// (the same babbling), each target held for `periods` control periods.
pub struct PidRun {
    /// One outcome per target.
    pub moves: Vec<PidOutcome>,
    /// The control period, s.
    pub period: f64,
}

impl PidRun {
    /// Runs it; `Ok(Err(_))` names the joint that has no gains.
    pub fn run(
        ctx: &RunCtx,
        p: &RunSettings,
        b: &Baselines,
        targets: &[Vec<f64>],
    ) -> crate::Result<Result<PidRun, NoPidGains>> {
        let mut arm = common::load_arm(ctx, &p.arm)?;
        let gains = match pid_gains(&arm, b)? {
            Ok(g) => g,
            Err(e) => return Ok(Err(e)),
        };
        arm.babble(p.agent.babble_samples, ctx.seed)?;
        let mut moves = Vec::with_capacity(targets.len());
        for t in targets {
            moves.push(arm.run_pid(t, &gains, p.targets.iterations, p.targets.tolerance())?);
        }
        Ok(Ok(PidRun {
            moves,
            period: arm.control_period(),
        }))
    }

    /// The worst settling time over the targets, s; a target never settled counts as the whole
    /// move plus one period (as the learned loop's `iterations + 1`).
    pub fn settle_s_worst(&self, periods: usize) -> f64 {
        self.moves
            .iter()
            .map(|m| m.settle_s.unwrap_or((periods + 1) as f64 * self.period))
            .fold(0.0, f64::max)
    }

    /// Writes its metrics under `pid.`.
    pub fn metrics(&self, periods: usize, m: &mut BTreeMap<String, f64>) {
        m.insert("pid.settle_s_worst".into(), self.settle_s_worst(periods));
        m.insert(
            "pid.targets_unsettled".into(),
            self.moves.iter().filter(|x| x.settle_s.is_none()).count() as f64,
        );
        m.insert(
            "pid.overshoot_max_rad".into(),
            self.moves.iter().map(|x| x.overshoot).fold(0.0, f64::max),
        );
        m.insert(
            "pid.final_err_max_rad".into(),
            self.moves.iter().map(|x| x.final_err).fold(0.0, f64::max),
        );
    }
}

/// Per joint, the share of babbling samples in which the safety controller cut the effort, as
/// metrics `babble_limited_fraction.<joint>`.
pub fn babble_limited_metrics(agent: &Agent, m: &mut BTreeMap<String, f64>) {
    let n = agent.n_joints();
    let k = agent.babble_limited.len().max(1) as f64;
    for (j, name) in common::joint_names(&agent.arm).iter().enumerate().take(n) {
        let hits = agent.babble_limited.iter().filter(|s| s[j]).count() as f64;
        m.insert(format!("babble_limited_fraction.{name}"), hits / k);
    }
}

/// Per joint, the median absolute prediction error of the next position over the control
/// iterations, as metrics `<prefix>pred_err_q_median.<joint>`.
pub fn prediction_metrics(agent: &Agent, prefix: &str, m: &mut BTreeMap<String, f64>) {
    let recs: Vec<&Record> = agent
        .records
        .iter()
        .filter(|r| r.phase != Phase::Babble)
        .collect();
    for (j, name) in common::joint_names(&agent.arm).iter().enumerate() {
        let e: Vec<f64> = recs.iter().map(|r| (r.q[j] - r.pred_q[j]).abs()).collect();
        m.insert(
            format!("{prefix}pred_err_q_median.{name}"),
            crate::util::stats::percentile(&e, 50.0),
        );
    }
}

/// With `diagnose_true_best`: over the learned loop's decisions, the share where the model itself
/// rates the simulator's best action cheaper than its own choice (`diag.search_miss_fraction`:
/// the search missed), the share where it rates it dearer although it is better on the simulator
/// (`diag.model_miss_fraction`: the model misled the search), and the observed cost the choices
/// lost against the simulator's best (`diag.regret_sum`, with `diag.cost_observed_sum`).
pub fn diagnosis_metrics(agent: &Agent, m: &mut BTreeMap<String, f64>) {
    let n = agent.n_joints();
    let w = agent.cfg.select.weights(2 * n);
    let (mut k, mut search, mut model) = (0usize, 0usize, 0usize);
    let (mut regret, mut total) = (0.0, 0.0);
    for r in &agent.records {
        let Some(b) = &r.true_best else { continue };
        let goal = goal_state(&r.target);
        let s1: Vec<f64> = r.q.iter().chain(&r.qd).copied().collect();
        let observed: f64 = (0..2 * n).map(|i| w[i] * (s1[i] - goal[i]).powi(2)).sum();
        k += 1;
        total += observed;
        regret += (observed - b.cost_true).max(0.0);
        if b.cost_pred < r.cost_pred {
            search += 1;
        } else if b.cost_true < observed {
            model += 1;
        }
    }
    if k > 0 {
        m.insert("diag.decisions".into(), k as f64);
        m.insert("diag.search_miss_fraction".into(), search as f64 / k as f64);
        m.insert("diag.model_miss_fraction".into(), model as f64 / k as f64);
        m.insert("diag.regret_sum".into(), regret);
        m.insert("diag.cost_observed_sum".into(), total);
    }
}

/// `decisions.csv`: one row per control decision of the learned loop: the move (target index),
/// per joint the position error after the step and its prediction error, the predicted and the
/// observed cost of the chosen action under `W`, and with `diagnose_true_best` the simulator's
/// best action by the same search, its true cost and the model's predicted cost of it.
pub fn decisions_table(agent: &Agent, targets_of_records: &[Option<usize>]) -> Table {
    let joints = common::joint_names(&agent.arm);
    let n = joints.len();
    let mut columns = vec!["iteration".to_string(), "target".to_string()];
    for j in &joints {
        columns.push(format!("err_q.{j}"));
        columns.push(format!("pred_err_q.{j}"));
        columns.push(format!("pred_err_qd.{j}"));
    }
    for c in [
        "cost_pred",
        "cost_observed",
        "true_best_cost",
        "true_best_cost_pred",
    ] {
        columns.push(c.into());
    }
    for j in &joints {
        columns.push(format!("true_best_tau.{j}"));
    }
    let w = agent.cfg.select.weights(2 * n);
    let mut rows = Vec::new();
    let mut it = 0i64;
    for (r, t) in agent.records.iter().zip(targets_of_records) {
        let Some(t) = t else { continue };
        if r.phase == Phase::Babble {
            continue;
        }
        it += 1;
        let goal = goal_state(&r.target);
        let s1: Vec<f64> = r.q.iter().chain(&r.qd).copied().collect();
        let observed: f64 = (0..2 * n).map(|i| w[i] * (s1[i] - goal[i]).powi(2)).sum();
        let mut row = vec![Cell::I(it), Cell::I(*t as i64)];
        for j in 0..n {
            row.push(Cell::F(r.q[j] - r.target[j]));
            row.push(Cell::F(r.q[j] - r.pred_q[j]));
            row.push(Cell::F(r.qd[j] - r.pred_qd[j]));
        }
        row.push(Cell::F(r.cost_pred));
        row.push(Cell::F(observed));
        match &r.true_best {
            Some(b) => {
                row.push(Cell::F(b.cost_true));
                row.push(Cell::F(b.cost_pred));
                row.extend(b.action.iter().map(|&a| Cell::F(a)));
            }
            None => {
                row.push(Cell::F(f64::NAN));
                row.push(Cell::F(f64::NAN));
                row.extend((0..n).map(|_| Cell::F(f64::NAN)));
            }
        }
        rows.push(row);
    }
    Table { columns, rows }
}
