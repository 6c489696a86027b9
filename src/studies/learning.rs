//! `learning`: [Paper] Sec. IV-B, Fig. 3. Babble, fit, then reach a sequence of targets greedily
//! on all controlled joints. Claims C1 (babbling + first fit under 12 s), C2 (every decision well
//! inside one control period) and C3 (each target reached within a few iterations; the greedy
//! controller's overshoot at onset is recorded).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::baselines::{self, Baselines, PidRun};
use super::common::{self, ArmSetup, RunSettings, TargetsConfig};
use crate::agent::{Agent, AgentConfig};
use crate::error::SettingError;
use crate::experiment::study::{RunCtx, RunOutput, Study, StudyError};
use crate::util::stats::mean;
use crate::util::{Checked, Validate};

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
    /// The true-model and PID references ([`Baselines`]).
    pub baselines: Baselines,
}

/// `learning`'s checked params.
#[derive(Debug, Clone)]
pub struct LearningReady {
    /// The loop's checked settings.
    pub run: RunSettings,
    /// The references.
    pub baselines: Checked<Baselines>,
}

/// The `learning` study.
pub struct Learning;

/// What reaching a sequence of targets did (the learned loop or the true-model baseline).
struct Reach {
    /// Per target: iterations until settled and staying (`None`: never).
    settled: Vec<Option<usize>>,
    overshoots: Vec<f64>,
    final_err: f64,
    errs: Vec<f64>,
    /// Per joint: targets it settled on within the move.
    joint_settled: Vec<usize>,
    /// Per record of the agent: the index of its target (None while babbling).
    target_of: Vec<Option<usize>>,
}

impl Reach {
    fn run(
        agent: &mut Agent,
        targets: &[Vec<f64>],
        it: usize,
        tol: crate::env::Tolerance,
    ) -> crate::Result<Reach> {
        let tols = tol.per_joint(agent.arm.joints());
        let n = agent.n_joints();
        let mut r = Reach {
            settled: Vec::new(),
            overshoots: Vec::new(),
            final_err: 0.0,
            errs: Vec::new(),
            joint_settled: vec![0; n],
            target_of: vec![None; agent.records.len()],
        };
        for (k, t) in targets.iter().enumerate() {
            let m = agent.go_to(t, it, tol)?;
            let recs = &agent.records[m.first_record..];
            r.target_of.extend(std::iter::repeat_n(Some(k), recs.len()));
            if let Some(last) = recs.last() {
                r.final_err = r.final_err.max(max_abs_err(&last.q, t));
            }
            r.errs.extend(recs.iter().map(|x| max_abs_err(&x.q, t)));
            for (j, c) in r.joint_settled.iter_mut().enumerate() {
                let tail_ok = recs
                    .iter()
                    .rev()
                    .take_while(|x| (x.q[j] - t[j]).abs() <= tols[j])
                    .count();
                if tail_ok > 0 && recs.len() - tail_ok < it.max(1) {
                    *c += 1;
                }
            }
            r.settled.push(m.settled_after);
            r.overshoots.push(m.overshoot);
        }
        Ok(r)
    }

    /// C3's measure: the worst iterations to settle, a target never settled counting as
    /// `iterations + 1`.
    fn worst(&self, it: usize) -> usize {
        self.settled
            .iter()
            .map(|s| s.unwrap_or(it + 1))
            .max()
            .unwrap_or(0)
    }

    /// The metrics of a reach, under `prefix`.
    fn metrics(&self, agent: &Agent, it: usize, prefix: &str, m: &mut BTreeMap<String, f64>) {
        let settles: Vec<f64> = self.settled.iter().flatten().map(|&k| k as f64).collect();
        let unsettled = self.settled.iter().filter(|s| s.is_none()).count();
        let period = agent.arm.control_period();
        let mut put = |k: &str, v: f64| {
            m.insert(format!("{prefix}{k}"), v);
        };
        put("targets", self.settled.len() as f64);
        put("targets_unsettled", unsettled as f64);
        put("settle_iters_worst", self.worst(it) as f64);
        put("settle_s_worst", self.worst(it) as f64 * period);
        put("settle_iters_mean", mean(&settles));
        put("final_err_max_rad", self.final_err);
        put("tracking_err_mean_rad", mean(&self.errs));
        put(
            "overshoot_max_rad",
            self.overshoots.iter().copied().fold(0.0, f64::max),
        );
        put("overshoot_mean_rad", mean(&self.overshoots));
        for (j, name) in common::joint_names(&agent.arm).iter().enumerate() {
            put(
                &format!("settled_fraction.{name}"),
                self.joint_settled[j] as f64 / self.settled.len().max(1) as f64,
            );
        }
    }
}

impl Study for Learning {
    const NAME: &'static str = "learning";
    type Params = LearningParams;
    type Ready = LearningReady;

    fn inert(&self, p: &LearningParams) -> Vec<crate::util::Inert> {
        common::control_inert(&p.agent, Default::default(), &p.targets, &p.baselines, true)
    }

    fn preflight(&self, p: &LearningReady, ctx: &RunCtx) -> Result<(), StudyError> {
        let arm = common::preflight_loop(ctx, &p.run)?;
        p.baselines.check_against(&arm)?;
        common::note_env(ctx, &p.run.arm, &arm, Some(&p.baselines.pid_gains))
    }

    fn check(&self, p: LearningParams) -> Result<LearningReady, SettingError> {
        Ok(LearningReady {
            run: common::check_run_settings(p.arm, p.agent, p.targets)?,
            baselines: p.baselines.checked().map_err(|e| e.under("baselines"))?,
        })
    }

    fn inputs(&self, p: &LearningReady, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        p.run.inputs(ctx)
    }

    fn run(&self, p: &LearningReady, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        common::flush_env_notes();
        let (run, b) = (&p.run, &p.baselines);
        let (it, tol) = (run.targets.iterations, run.targets.tolerance());
        let arm = common::load_arm(ctx, &run.arm)?;
        let period = arm.control_period();
        let mut agent = Agent::start(arm, run.agent.clone(), ctx.seed)?;
        let targets = common::make_targets(&agent.arm, &run.targets, ctx.seed);
        let mut out = RunOutput::default();
        let reach = Reach::run(&mut agent, &targets, it, tol)?;
        let control: Vec<_> = agent
            .records
            .iter()
            .filter(|r| r.phase != crate::agent::Phase::Babble)
            .collect();
        let decide: Vec<f64> = control.iter().map(|r| r.decide_s()).collect();
        let c1 = agent.babble_robot_s + agent.first_fit_s;
        let p99 = crate::util::stats::percentile(&decide, 99.0);
        let max_decide = decide.iter().copied().fold(0.0, f64::max);
        let m = &mut out.metrics;
        m.insert("babble_robot_s".into(), agent.babble_robot_s);
        m.insert("first_fit_s".into(), agent.first_fit_s);
        m.insert("babble_plus_fit_s".into(), c1);
        m.insert(
            "decide_p50_s".into(),
            crate::util::stats::percentile(&decide, 50.0),
        );
        m.insert("decide_p99_s".into(), p99);
        m.insert("decide_max_s".into(), max_decide);
        m.insert("decide_p99_over_period".into(), p99 / period);
        reach.metrics(&agent, it, "", m);
        m.insert(
            "model_size_final".into(),
            control.last().map(|r| r.model_size).unwrap_or(0.0),
        );
        m.insert("samples_added".into(), agent.total_added() as f64);
        m.insert("samples_replaced".into(), agent.total_replaced() as f64);
        baselines::babble_limited_metrics(&agent, m);
        babble_metrics(&agent, ctx.seed, m);
        baselines::prediction_metrics(&agent, "", m);
        baselines::diagnosis_metrics(&agent, m);
        let worst_settle = reach.worst(it);
        out.claim_values.insert("C1".into(), c1);
        out.claim_values.insert("C2".into(), p99 / period);
        out.claim_values.insert("C3".into(), worst_settle as f64);
        let unsettled = reach.settled.iter().filter(|s| s.is_none()).count();
        if unsettled > 0 {
            out.claim_censored.insert(
                "C3".into(),
                format!(
                    "{unsettled} of {} target(s) never settled within {it} iteration(s) (counted as {})",
                    reach.settled.len(),
                    it + 1
                ),
            );
        }
        out.claim_params.insert(
            "C3".into(),
            BTreeMap::from([
                ("tolerance".into(), tol.rad),
                ("iterations".into(), it as f64),
                ("period_s".into(), period),
            ]),
        );
        out.claim_params
            .insert("C2".into(), BTreeMap::from([("period_s".into(), period)]));
        out.claim_notes.insert(
            "C3".into(),
            format!(
                "greedy overshoot at onset recorded: max {:.3} rad, mean {:.3} rad over {} targets",
                reach.overshoots.iter().copied().fold(0.0, f64::max),
                mean(&reach.overshoots),
                targets.len()
            ),
        );
        let joints = common::joint_names(&agent.arm);
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );
        out.tables.insert(
            "decisions".into(),
            baselines::decisions_table(&agent, &reach.target_of),
        );
        let refs = out.references.entry("C3".into()).or_default();
        // The same targets with the simulator as the model.
        if b.true_model && ctx.true_model {
            let mut truth = baselines::start_true_model(ctx, run, b)?;
            let t2 = common::make_targets(&truth.arm, &run.targets, ctx.seed);
            let r2 = Reach::run(&mut truth, &t2, it, tol)?;
            r2.metrics(&truth, it, "true_model.", &mut out.metrics);
            refs.insert("true model".into(), r2.worst(it) as f64);
            out.tables.insert(
                "true_model_trajectory".into(),
                common::trajectory_table(
                    &joints,
                    &crate::agent::output_names(&joints),
                    &truth.records,
                ),
            );
        }
        // The same targets with the arm's stock PID.
        if b.pid {
            match PidRun::run(ctx, run, b, &targets)? {
                Ok(pid) => {
                    pid.metrics(it, &mut out.metrics);
                    refs.insert(
                        "stock PID (control periods)".into(),
                        pid.settle_s_worst(it) / pid.period,
                    );
                }
                Err(e) => {
                    out.claim_notes
                        .entry("C3".into())
                        .or_default()
                        .push_str(&format!("; no stock PID reference ({e})"));
                }
            }
        }
        if refs.is_empty() {
            out.references.remove("C3");
        }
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

/// Per joint, what babbling did, as metrics: `babble_amplitude.<joint>` (the draw's amplitude
/// after the last sample, a fraction of the bound), `babble_action_spread.<joint>` (the span of
/// its actions over the width of its bounds) and `babble_unmoved.<joint>` (1 when babbling did
/// not move it, [`crate::env::Samples::unmoved`]) and `action_box_fraction.<joint>` (the width
/// of the action box the loop searches over the width of its bounds: 1 with the paper's
/// `agent.select.bounds`); each joint babbling did not move is also reported on stderr, one line
/// with the reason.
pub fn babble_metrics(agent: &Agent, seed: u64, m: &mut BTreeMap<String, f64>) {
    let names = common::joint_names(&agent.arm);
    let full = agent.arm.joints().iter().map(|j| j.action_bounds);
    for ((name, (lo, hi)), full) in names.iter().zip(agent.action_bounds()).zip(full) {
        m.insert(
            format!("action_box_fraction.{name}"),
            (hi - lo) / (full.1 - full.0),
        );
    }
    for (name, b) in names.iter().zip(&agent.babble_joints) {
        m.insert(format!("babble_amplitude.{name}"), b.amplitude_end);
        m.insert(format!("babble_action_spread.{name}"), b.spread);
        let unmoved = agent.babble_unmoved.iter().any(|(j, _)| j == name);
        m.insert(
            format!("babble_unmoved.{name}"),
            f64::from(u8::from(unmoved)),
        );
    }
    for (joint, why) in &agent.babble_unmoved {
        eprintln!("warning: seed {seed}: babbling did not move joint `{joint}`: {why}");
    }
}
