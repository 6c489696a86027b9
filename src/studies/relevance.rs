//! `relevance`: [Paper] Sec. IV-D, Figs. 5 and 7, claim C5. (a) On all controlled joints,
//! relevance determination converges to own-joint inputs: for most outputs `dq_i`, `dqd_i` the
//! kept inputs are the joint's own velocity and torque (its own position allowed). (b) In the
//! 2-joint setting the same targets are tracked with and without relevance determination; with it
//! the task converges faster and steadier (smaller integrated tracking error).

use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, Loop, TargetsConfig};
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
    /// Targets of both parts.
    pub targets: TargetsConfig,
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
        }
    }
}

/// The `relevance` study.
pub struct Relevance;

/// The checked `[params]` of `relevance`.
#[derive(Debug, Clone)]
pub struct RelevanceRun {
    /// The loop's settings (relevance determination on).
    pub run: Loop,
    /// The same agent with relevance determination off (part (b)).
    pub agent_without: Checked<AgentConfig>,
    /// See [`RelevanceParams::compare_joints`].
    pub compare_joints: Vec<String>,
    /// See [`RelevanceParams::snapshot_iterations`].
    pub snapshot_iterations: Vec<usize>,
}

impl Study for Relevance {
    const NAME: &'static str = "relevance";
    type Params = RelevanceParams;
    type Ready = RelevanceRun;

    fn check(&self, p: RelevanceParams) -> Result<RelevanceRun, SettingError> {
        if !p.agent.model.relevance {
            return Err(SettingError::rule(
                "agent.model.relevance",
                "= false: this study compares with and without; keep it true",
            ));
        }
        let mut without = p.agent.clone();
        without.model.relevance = false;
        Ok(RelevanceRun {
            agent_without: without.checked().map_err(|e| e.under("agent"))?,
            run: common::check_loop(p.arm, p.agent, p.targets)?,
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
        let mut iae = [0.0f64; 2];
        let mut worst_settle = [0usize; 2];
        let mut decide_mean = [0.0f64; 2];
        for (k, relevance) in [true, false].into_iter().enumerate() {
            let cfg = if relevance {
                p.agent.clone()
            } else {
                pr.agent_without.clone()
            };
            let arm = common::load_arm(ctx, &setup)?;
            let mut a = Agent::start(arm, cfg, ctx.seed)?;
            let targets = common::make_targets(&a.arm, &p.targets, ctx.seed);
            for t in &targets {
                let m = a.go_to(t, p.targets.iterations, p.targets.tolerance)?;
                worst_settle[k] =
                    worst_settle[k].max(m.settled_after.unwrap_or(p.targets.iterations + 1));
                for r in &a.records[m.first_record..] {
                    iae[k] +=
                        r.q.iter()
                            .zip(t)
                            .map(|(q, t)| (q - t).abs())
                            .fold(0.0, f64::max);
                }
            }
            let ctl: Vec<f64> = a
                .records
                .iter()
                .filter(|r| r.phase != Phase::Babble)
                .map(|r| r.decide_s())
                .collect();
            decide_mean[k] = super::learning::mean(&ctl);
            let joints = common::joint_names(&a.arm);
            let table =
                common::trajectory_table(&joints, &crate::agent::output_names(&joints), &a.records);
            out.tables.insert(
                if relevance {
                    "trajectory_relevance"
                } else {
                    "trajectory_no_relevance"
                }
                .into(),
                table,
            );
        }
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
        out.claim_values.insert("C5a".into(), own_fraction);
        out.claim_values
            .insert("C5b".into(), iae[1] / iae[0].max(1e-300));
        Ok(out)
    }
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
