//! `learning`: [Paper] Sec. IV-B, Fig. 3. Babble, fit, then reach a sequence of targets greedily
//! on all controlled joints. Claims C1 (babbling + first fit under 12 s), C2 (every decision well
//! inside one control period) and C3 (each target reached within a few iterations; the greedy
//! controller's overshoot at onset is recorded).

use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, Loop, TargetsConfig};
use crate::agent::{Agent, AgentConfig};
use crate::error::SettingError;
use crate::experiment::study::{RunCtx, RunOutput, Study, StudyError};

/// `[params]` of `learning`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearningParams {
    /// The arm.
    pub arm: ArmSetup,
    /// The loop.
    pub agent: AgentConfig,
    /// The targets.
    pub targets: TargetsConfig,
}

/// The `learning` study.
pub struct Learning;

impl Study for Learning {
    const NAME: &'static str = "learning";
    type Params = LearningParams;
    type Ready = Loop;

    fn check(&self, p: LearningParams) -> Result<Loop, SettingError> {
        common::check_loop(p.arm, p.agent, p.targets)
    }

    fn inputs(&self, p: &Loop, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        p.inputs(ctx)
    }

    fn run(&self, p: &Loop, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        let arm = common::load_arm(ctx, &p.arm)?;
        let period = arm.control_period();
        let mut agent = Agent::start(arm, p.agent.clone(), ctx.seed)?;
        let targets = common::make_targets(&agent.arm, &p.targets, ctx.seed);
        let mut out = RunOutput::default();
        let mut worst_settle = 0usize;
        let mut unsettled = 0usize;
        let mut overshoots = Vec::new();
        let mut settles = Vec::new();
        let mut final_err = 0.0f64;
        let mut mean_err = Vec::new();
        let n = agent.n_joints();
        let mut joint_settled = vec![0usize; n];
        for t in &targets {
            let m = agent.go_to(t, p.targets.iterations, p.targets.tolerance)?;
            let recs = &agent.records[m.first_record..];
            if let Some(last) = recs.last() {
                final_err = final_err.max(max_abs_err(&last.q, t));
            }
            mean_err.extend(recs.iter().map(|r| max_abs_err(&r.q, t)));
            for (j, c) in joint_settled.iter_mut().enumerate() {
                let tail_ok = recs
                    .iter()
                    .rev()
                    .take_while(|r| (r.q[j] - t[j]).abs() <= p.targets.tolerance)
                    .count();
                if tail_ok > 0 && recs.len() - tail_ok < p.targets.iterations.max(1) {
                    *c += 1;
                }
            }
            match m.settled_after {
                Some(k) => {
                    worst_settle = worst_settle.max(k);
                    settles.push(k as f64);
                }
                None => {
                    unsettled += 1;
                    worst_settle = worst_settle.max(p.targets.iterations + 1);
                }
            }
            overshoots.push(m.overshoot);
        }
        let control: Vec<_> = agent
            .records
            .iter()
            .filter(|r| r.phase != crate::agent::Phase::Babble)
            .collect();
        let decide: Vec<f64> = control.iter().map(|r| r.decide_s()).collect();
        let c1 = agent.babble_robot_s + agent.first_fit_s;
        let p99 = common::percentile(&decide, 99.0);
        let max_decide = decide.iter().copied().fold(0.0, f64::max);
        let m = &mut out.metrics;
        m.insert("babble_robot_s".into(), agent.babble_robot_s);
        m.insert("first_fit_s".into(), agent.first_fit_s);
        m.insert("babble_plus_fit_s".into(), c1);
        m.insert("decide_p50_s".into(), common::percentile(&decide, 50.0));
        m.insert("decide_p99_s".into(), p99);
        m.insert("decide_max_s".into(), max_decide);
        m.insert("decide_p99_over_period".into(), p99 / period);
        m.insert("targets".into(), targets.len() as f64);
        m.insert("targets_unsettled".into(), unsettled as f64);
        m.insert("settle_iters_worst".into(), worst_settle as f64);
        m.insert("settle_iters_mean".into(), mean(&settles));
        m.insert("final_err_max_rad".into(), final_err);
        m.insert("tracking_err_mean_rad".into(), mean(&mean_err));
        let joints_now = common::joint_names(&agent.arm);
        for (j, name) in joints_now.iter().enumerate() {
            m.insert(
                format!("settled_fraction.{name}"),
                joint_settled[j] as f64 / targets.len() as f64,
            );
        }
        m.insert(
            "overshoot_max_rad".into(),
            overshoots.iter().copied().fold(0.0, f64::max),
        );
        m.insert("overshoot_mean_rad".into(), mean(&overshoots));
        m.insert(
            "model_size_final".into(),
            control.last().map(|r| r.model_size).unwrap_or(0.0),
        );
        m.insert("samples_added".into(), agent.model.total_added() as f64);
        m.insert(
            "samples_replaced".into(),
            agent.model.total_replaced() as f64,
        );
        out.claim_values.insert("C1".into(), c1);
        out.claim_values.insert("C2".into(), p99 / period);
        out.claim_values.insert("C3".into(), worst_settle as f64);
        out.claim_notes.insert(
            "C3".into(),
            format!(
                "greedy overshoot at onset recorded: max {:.3} rad, mean {:.3} rad over {} targets",
                overshoots.iter().copied().fold(0.0, f64::max),
                mean(&overshoots),
                targets.len()
            ),
        );
        let joints = common::joint_names(&agent.arm);
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );
        Ok(out)
    }
}

/// The largest absolute difference between positions and targets.
pub(crate) fn max_abs_err(q: &[f64], t: &[f64]) -> f64 {
    q.iter()
        .zip(t)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

pub(crate) fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}
