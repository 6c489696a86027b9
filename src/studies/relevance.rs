//! `relevance`: [Paper] Sec. IV-D, Figs. 5 and 7, claim C5. (a) On all controlled joints,
//! relevance determination converges to own-joint inputs: for most outputs `dq_i`, `dqd_i` the
//! kept inputs are the joint's own velocity and torque (its own position allowed). (b) In the
//! 2-joint setting the same targets are tracked with and without relevance determination; with it
//! the task converges faster and steadier (smaller integrated tracking error). The paper makes
//! that comparison on two joints only, "as including more joints is hardly computational
//! traceable" without relevance determination; (c, d) repeat it on all controlled joints (ours):
//! the integrated tracking error without / with (C5c) and the mean decision time without / with
//! (C5d, the paper's "reduce computational loads"), both measured in the same run.

use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, RunSettings, TargetsConfig};
use crate::agent::{Agent, AgentConfig, Phase};
use crate::error::SettingError;
use crate::experiment::study::{RunCtx, RunOutput, Study, StudyError, Table};
use crate::util::{Checked, Validate};

/// `[params]` of `relevance`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RelevanceParams {
    /// The arm of part (a) (default: the PR2's five controlled joints).
    pub arm: ArmSetup,
    /// Joints of part (b), the with/without comparison (default: shoulder pan and lift).
    pub compare_joints: Vec<String>,
    /// The loop.
    pub agent: AgentConfig,
    /// Targets of parts (a) and (b).
    pub targets: TargetsConfig,
    /// Targets of parts (c, d), the with/without comparison on all controlled joints (the arm
    /// of part (a)); `count = 0` skips it (no C5c, C5d). Default: 4 targets of 15 iterations,
    /// as part (a) (on the PR2 and this machine it adds about 1 s per seed, both runs).
    pub all_joints_targets: TargetsConfig,
    /// Iterations after the first fit at which the ARD weights are written (Fig. 5).
    pub snapshot_iterations: Vec<usize>,
}

impl Default for RelevanceParams {
    fn default() -> Self {
        Self {
            arm: ArmSetup::default(),
            compare_joints: ArmSetup::two_joint().joints,
            agent: AgentConfig::default(),
            targets: TargetsConfig {
                count: 4,
                iterations: 15,
                ..TargetsConfig::default()
            },
            snapshot_iterations: vec![0, 1, 10, 20],
            all_joints_targets: TargetsConfig {
                count: 4,
                iterations: 15,
                ..TargetsConfig::default()
            },
        }
    }
}

/// The `relevance` study.
pub struct Relevance;

/// The checked `[params]` of `relevance`.
#[derive(Debug, Clone)]
pub struct RelevanceRun {
    /// The loop's settings (relevance determination on).
    pub run: RunSettings,
    /// The same agent with relevance determination off (part (b)).
    pub agent_without: Checked<AgentConfig>,
    /// See [`RelevanceParams::compare_joints`].
    pub compare_joints: Vec<String>,
    /// See [`RelevanceParams::snapshot_iterations`].
    pub snapshot_iterations: Vec<usize>,
    /// See [`RelevanceParams::all_joints_targets`] (`None`: skipped).
    pub all_joints_targets: Option<Checked<TargetsConfig>>,
}

impl Study for Relevance {
    const NAME: &'static str = "relevance";
    type Params = RelevanceParams;
    type Ready = RelevanceRun;

    fn inert(&self, p: &RelevanceParams) -> Vec<crate::error::Inert> {
        let mut out = common::loop_inert(&p.agent, Default::default(), &p.targets);
        let all = &p.all_joints_targets;
        if all.count == 0 && all.explicit.is_empty() {
            for k in ["step", "margin", "iterations", "tolerance"] {
                out.push(crate::error::Inert::by(
                    format!("all_joints_targets.{k}"),
                    "all_joints_targets.count",
                    "= 0: parts (c, d) are skipped",
                ));
            }
        } else {
            out.extend(crate::error::Inert::all_under(
                all.inert(),
                "all_joints_targets",
            ));
        }
        out
    }

    fn preflight(&self, p: &RelevanceRun, ctx: &RunCtx) -> Result<(), StudyError> {
        let arm = common::preflight_loop(ctx, &p.run)?;
        if let Some(t) = &p.all_joints_targets {
            common::check_targets(&arm, t, "all_joints_targets")?;
        }
        // Part (b) on the compared joints.
        let mut setup = p.run.arm.clone();
        setup.joints = p.compare_joints.clone();
        let arm = common::load_arm(ctx, &setup)?;
        common::check_targets(&arm, &p.run.targets, "targets")
    }

    fn check(&self, p: RelevanceParams) -> Result<RelevanceRun, SettingError> {
        if !p.agent.model.relevance {
            return Err(SettingError::rule(
                "agent.model.relevance",
                "= false: this study compares with and without; keep it true",
            ));
        }
        if let Some(&it) = p.snapshot_iterations.iter().max() {
            if let Some(reason) = crate::util::limits::over(
                it,
                "MAX_RUN_ITERATIONS",
                crate::util::limits::MAX_RUN_ITERATIONS,
                "the run goes on until its last snapshot, a control iteration each",
            ) {
                return Err(SettingError::rule("snapshot_iterations", reason));
            }
        }
        let mut without = p.agent.clone();
        without.model.relevance = false;
        let all_joints_targets =
            if p.all_joints_targets.count == 0 && p.all_joints_targets.explicit.is_empty() {
                None
            } else {
                Some(
                    p.all_joints_targets
                        .checked()
                        .map_err(|e| e.under("all_joints_targets"))?,
                )
            };
        Ok(RelevanceRun {
            all_joints_targets,
            agent_without: without.checked().map_err(|e| e.under("agent"))?,
            run: common::check_run_settings(p.arm, p.agent, p.targets)?,
            compare_joints: p.compare_joints,
            snapshot_iterations: p.snapshot_iterations,
        })
    }

    fn inputs(&self, pr: &RelevanceRun, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        pr.run.inputs(ctx)
    }

    fn run(&self, pr: &RelevanceRun, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        let p = &pr.run;
        let mut out = RunOutput::default();

        // (a) Convergence of the kept inputs on all joints, with ARD snapshots.
        let arm = common::load_arm(ctx, &p.arm)?;
        let mut agent = Agent::start(arm, p.agent.clone(), ctx.seed)?;
        let targets = common::make_targets(&agent.arm, &p.targets, ctx.seed);
        let mut ard = Table::default();
        let snaps = &pr.snapshot_iterations;
        let mut snapshot_fractions = Vec::new();
        if snaps.contains(&0) {
            common::ard_rows(&agent, 0, &mut ard);
            snapshot_fractions.push((0, own_joint_fraction(&agent.model, agent.n_joints())));
        }
        let last_snap = snaps.iter().copied().max().unwrap_or(0);
        let mut ti = 0usize;
        while agent.iterations() < last_snap.max(p.targets.iterations * targets.len()) {
            let t = &targets[(ti / p.targets.iterations) % targets.len()];
            agent.go_to(t, 1, p.targets.tolerance)?;
            ti += 1;
            if snaps.contains(&agent.iterations()) {
                common::ard_rows(&agent, agent.iterations(), &mut ard);
                snapshot_fractions.push((
                    agent.iterations(),
                    own_joint_fraction(&agent.model, agent.n_joints()),
                ));
            }
        }
        let n = agent.n_joints();
        let total_kept: usize = (0..2 * n).map(|i| agent.model.kept_inputs(i).len()).sum();
        let own_fraction = own_joint_fraction(&agent.model, n);
        out.tables.insert("ard".into(), ard);
        let joints = common::joint_names(&agent.arm);
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );

        // (b) With against without relevance determination, same seed and targets.
        let mut setup = p.arm.clone();
        setup.joints = pr.compare_joints.clone();
        let b = compare(ctx, &setup, pr, &p.targets)?;
        out.tables
            .insert("trajectory_relevance".into(), b.tables[0].clone());
        out.tables
            .insert("trajectory_no_relevance".into(), b.tables[1].clone());
        // (c, d) The same on all controlled joints.
        let c = match &pr.all_joints_targets {
            Some(t) => {
                let c = compare(ctx, &p.arm, pr, t)?;
                let [with, without] = c.tables.clone();
                out.tables
                    .insert("trajectory_all_joints_relevance".into(), with);
                out.tables
                    .insert("trajectory_all_joints_no_relevance".into(), without);
                Some(c)
            }
            None => None,
        };
        let (iae, worst_settle, decide_mean) = (b.iae, b.worst_settle, b.decide_mean);
        let m = &mut out.metrics;
        m.insert("own_joint_output_fraction".into(), own_fraction);
        // The same fraction at the ARD snapshots (Fig. 5's iterations; the claim is at the end).
        for (it, f) in snapshot_fractions {
            m.insert(format!("own_joint_output_fraction_at_{it}"), f);
        }
        m.insert(
            "kept_inputs_mean".into(),
            total_kept as f64 / (2 * n) as f64,
        );
        m.insert("iae_with_relevance".into(), iae[0]);
        m.insert("iae_without_relevance".into(), iae[1]);
        m.insert(
            "iae_ratio_without_over_with".into(),
            iae[1] / iae[0].max(1e-300),
        );
        m.insert("settle_worst_with_relevance".into(), worst_settle[0] as f64);
        m.insert(
            "settle_worst_without_relevance".into(),
            worst_settle[1] as f64,
        );
        m.insert("decide_mean_with_relevance_s".into(), decide_mean[0]);
        m.insert("decide_mean_without_relevance_s".into(), decide_mean[1]);
        if let Some(c) = &c {
            m.insert("all_joints_iae_with_relevance".into(), c.iae[0]);
            m.insert("all_joints_iae_without_relevance".into(), c.iae[1]);
            m.insert(
                "all_joints_iae_ratio_without_over_with".into(),
                c.iae_ratio(),
            );
            m.insert(
                "all_joints_settle_worst_with_relevance".into(),
                c.worst_settle[0] as f64,
            );
            m.insert(
                "all_joints_settle_worst_without_relevance".into(),
                c.worst_settle[1] as f64,
            );
            m.insert(
                "all_joints_decide_mean_with_relevance_s".into(),
                c.decide_mean[0],
            );
            m.insert(
                "all_joints_decide_mean_without_relevance_s".into(),
                c.decide_mean[1],
            );
            m.insert(
                "all_joints_decide_ratio_without_over_with".into(),
                c.decide_ratio(),
            );
            // What the decision time is made of, and why it differs: the refit dominates, and it
            // runs once per learned sample.
            for (k, w) in ["with", "without"].iter().enumerate() {
                m.insert(
                    format!("all_joints_refit_mean_{w}_relevance_s"),
                    c.refit_mean[k],
                );
                m.insert(
                    format!("all_joints_select_mean_{w}_relevance_s"),
                    c.select_mean[k],
                );
                m.insert(format!("all_joints_added_{w}_relevance"), c.added[k] as f64);
                m.insert(
                    format!("all_joints_replaced_{w}_relevance"),
                    c.replaced[k] as f64,
                );
                m.insert(
                    format!("all_joints_pred_err_mean_{w}_relevance"),
                    c.pred_err_mean[k],
                );
            }
            m.insert("all_joints_kept_inputs_mean".into(), c.kept_inputs_mean);
            out.claim_values.insert("C5c".into(), c.iae_ratio());
            out.claim_values.insert("C5d".into(), c.decide_ratio());
        }
        out.claim_values.insert("C5a".into(), own_fraction);
        out.claim_values
            .insert("C5b".into(), iae[1] / iae[0].max(1e-300));
        Ok(out)
    }
}

/// One with/without comparison: index 0 with relevance determination, 1 without.
struct Comparison {
    /// Integrated tracking error: the sum over control iterations of the largest joint error
    /// `max_j |q_j - target_j|` (rad · iterations).
    iae: [f64; 2],
    /// The worst iterations until a target is reached and stays (budget + 1 when not).
    worst_settle: [usize; 2],
    /// Mean decision time (update + refit + action selection) over the control iterations (s).
    decide_mean: [f64; 2],
    /// Of it, the mean refit time and the mean action-selection time (s).
    refit_mean: [f64; 2],
    select_mean: [f64; 2],
    /// Samples learned (added) and, of them, samples replaced, summed over outputs.
    added: [usize; 2],
    replaced: [usize; 2],
    /// Mean prediction error over the control iterations (the largest over the state).
    pred_err_mean: [f64; 2],
    /// Mean number of kept inputs per output at the end, with relevance determination.
    kept_inputs_mean: f64,
    /// The trajectories.
    tables: [Table; 2],
}

impl Comparison {
    fn iae_ratio(&self) -> f64 {
        self.iae[1] / self.iae[0].max(1e-300)
    }
    fn decide_ratio(&self) -> f64 {
        self.decide_mean[1] / self.decide_mean[0].max(1e-300)
    }
}

/// Tracks the same seeded targets on the joints of `setup`, with then without relevance
/// determination, from the same seed (the same babbling).
fn compare(
    ctx: &RunCtx,
    setup: &ArmSetup,
    pr: &RelevanceRun,
    targets_cfg: &TargetsConfig,
) -> Result<Comparison, StudyError> {
    let mut c = Comparison {
        iae: [0.0; 2],
        worst_settle: [0; 2],
        decide_mean: [0.0; 2],
        refit_mean: [0.0; 2],
        select_mean: [0.0; 2],
        added: [0; 2],
        replaced: [0; 2],
        pred_err_mean: [0.0; 2],
        kept_inputs_mean: 0.0,
        tables: [Table::default(), Table::default()],
    };
    for (k, relevance) in [true, false].into_iter().enumerate() {
        let cfg = if relevance {
            pr.run.agent.clone()
        } else {
            pr.agent_without.clone()
        };
        let arm = common::load_arm(ctx, setup)?;
        let mut a = Agent::start(arm, cfg, ctx.seed)?;
        let targets = common::make_targets(&a.arm, targets_cfg, ctx.seed);
        for t in &targets {
            let m = a.go_to(t, targets_cfg.iterations, targets_cfg.tolerance)?;
            c.worst_settle[k] =
                c.worst_settle[k].max(m.settled_after.unwrap_or(targets_cfg.iterations + 1));
            for r in &a.records[m.first_record..] {
                c.iae[k] +=
                    r.q.iter()
                        .zip(t)
                        .map(|(q, t)| (q - t).abs())
                        .fold(0.0, f64::max);
            }
        }
        let ctl: Vec<&crate::agent::Record> = a
            .records
            .iter()
            .filter(|r| r.phase != Phase::Babble)
            .collect();
        let mean_of = |f: &dyn Fn(&crate::agent::Record) -> f64| {
            crate::util::stats::mean(&ctl.iter().map(|r| f(r)).collect::<Vec<_>>())
        };
        c.decide_mean[k] = mean_of(&|r| r.decide_s());
        c.refit_mean[k] = mean_of(&|r| r.refit_s);
        c.select_mean[k] = mean_of(&|r| r.select_s);
        c.pred_err_mean[k] = mean_of(&|r| r.pred_err);
        if let Some(r) = a.records.last() {
            c.added[k] = r.added;
            c.replaced[k] = r.replaced;
        }
        if relevance {
            let n = a.n_joints();
            let kept: usize = (0..2 * n).map(|i| a.model.kept_inputs(i).len()).sum();
            c.kept_inputs_mean = kept as f64 / (2 * n) as f64;
        }
        let joints = common::joint_names(&a.arm);
        c.tables[k] =
            common::trajectory_table(&joints, &crate::agent::output_names(&joints), &a.records);
    }
    Ok(c)
}

/// C5a's measure: the fraction of the `2n` outputs whose kept inputs are only their own joint's
/// (position, velocity, torque) and include its velocity and torque. Output `i` belongs to joint
/// `i % n`; inputs are `[q, qd, tau]`.
fn own_joint_fraction(model: &crate::model::ForwardModel, n: usize) -> f64 {
    let own = (0..2 * n)
        .filter(|&i| {
            let j = i % n;
            let kept = model.kept_inputs(i);
            let own_set = [j, n + j, 2 * n + j];
            kept.iter().all(|k| own_set.contains(k))
                && kept.contains(&(n + j))
                && kept.contains(&(2 * n + j))
        })
        .count();
    own as f64 / (2 * n) as f64
}
