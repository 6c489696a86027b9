//! `relevance`: [Paper] Sec. IV-D, Figs. 5 and 7, claim C5. (a) On all controlled joints,
//! relevance determination converges to own-joint inputs: "in most cases, `dq^i` and `dqdot^i`
//! are governed by `qdot^i` and `tau^i`". C5a counts the outputs whose own joint velocity and
//! torque each have a larger relevance weight than every input of another joint (own position
//! anywhere; [`crate::model::relevance::own_joint_dominates`]); the stricter count of outputs that
//! keep *only* own-joint inputs is the metric `own_joint_output_fraction_strict` and C5a's
//! reference value. (b) In the 2-joint setting the same targets are tracked with and without
//! relevance determination; with it the task converges faster and steadier (smaller integrated
//! tracking error). The paper makes that comparison on two joints only, "as including more joints
//! is hardly computational traceable" without relevance determination; (c) repeats it on all
//! controlled joints (ours): the integrated tracking error without / with. (d) The paper's
//! "reduces computational loads", at equal work (ours): on the with-relevance loop's final
//! training sets, the time of one refit of every output plus one action selection with every
//! input, over the same with each output's kept inputs ([`EqualWork`]); the ratio of the two
//! loops' mean decision times, which learn different numbers of samples, is kept as the metric
//! `all_joints_decide_ratio_without_over_with` and C5d's reference value.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, RunSettings, TargetsConfig};
use crate::agent::{Agent, AgentConfig, Phase};
use crate::control::{select_action_checked, SelectConfig};
use crate::error::SettingError;
use crate::experiment::study::{RunCtx, RunOutput, Study, StudyError, Table};
use crate::model::relevance::own_joint_dominates;
use crate::model::ForwardModel;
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
    /// Iterations after the first fit at which the ARD weights are written (Fig. 5); the final
    /// iteration's, which C5a judges, are written too.
    pub snapshot_iterations: Vec<usize>,
    /// C5d: timed pairs (all inputs, kept inputs) of one refit plus one action selection; the
    /// claim is the ratio of the medians (default: 31, ours, chosen before measuring: an odd
    /// count, about 1 s per seed on the PR2's five joints, and enough that a minority of slow
    /// repetitions cannot move a median). At least 1.
    pub equal_work_repeats: usize,
}

impl Default for RelevanceParams {
    fn default() -> Self {
        Self {
            arm: ArmSetup::default(),
            compare_joints: ArmSetup::two_joint().env.joints,
            agent: AgentConfig::default(),
            targets: TargetsConfig {
                count: 4,
                iterations: 15,
                ..TargetsConfig::default()
            },
            snapshot_iterations: vec![0, 1, 10, 20],
            equal_work_repeats: 31,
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
    /// See [`RelevanceParams::equal_work_repeats`].
    pub equal_work_repeats: usize,
}

impl Study for Relevance {
    const NAME: &'static str = "relevance";
    type Params = RelevanceParams;
    type Ready = RelevanceRun;

    fn inert(&self, p: &RelevanceParams) -> Vec<crate::util::Inert> {
        let mut out = common::loop_inert(&p.agent, Default::default(), &p.targets);
        let all = &p.all_joints_targets;
        if all.count == 0 && all.explicit.is_empty() {
            for k in ["step", "margin", "iterations", "tolerance", "tolerance_m"] {
                out.push(crate::util::Inert::by(
                    format!("all_joints_targets.{k}"),
                    "all_joints_targets.count",
                    "= 0: parts (c, d) are skipped",
                ));
            }
        } else {
            out.extend(crate::util::Inert::all_under(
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
        setup.env.joints = p.compare_joints.clone();
        let compared = common::load_arm(ctx, &setup)?;
        common::check_targets(&compared, &p.run.targets, "targets")?;
        common::note_env(ctx, &p.run.arm, &arm, None)?;
        common::note_env(ctx, &setup, &compared, None)
    }

    fn check(&self, p: RelevanceParams) -> Result<RelevanceRun, SettingError> {
        if p.agent.dynamics != crate::agent::DynamicsKind::Gp {
            return Err(SettingError::rule(
                "agent.dynamics",
                "= \"true\": this study measures the learned model's relevance determination; keep \"gp\"",
            ));
        }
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
        if let Some(reason) = crate::util::limits::over(
            p.equal_work_repeats,
            "MAX_EQUAL_WORK_REPEATS",
            crate::util::limits::MAX_EQUAL_WORK_REPEATS,
            "each repeat is a refit of every output and an action selection, twice",
        ) {
            return Err(SettingError::rule("equal_work_repeats", reason));
        }
        if p.equal_work_repeats == 0 {
            return Err(SettingError::rule(
                "equal_work_repeats",
                "= 0: C5d needs at least one timed pair; give 1 or more (default 31)",
            ));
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
            equal_work_repeats: p.equal_work_repeats,
        })
    }

    fn inputs(&self, pr: &RelevanceRun, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        pr.run.inputs(ctx)
    }

    fn run(&self, pr: &RelevanceRun, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        common::flush_env_notes();
        let p = &pr.run;
        let mut out = RunOutput::default();

        // (a) Convergence of the kept inputs on all joints, with ARD snapshots.
        let arm = common::load_arm(ctx, &p.arm)?;
        let mut agent = Agent::start(arm, p.agent.clone(), ctx.seed)?;
        let targets = common::make_targets(&agent.arm, &p.targets, ctx.seed);
        let mut ard = Table::default();
        let snaps = &pr.snapshot_iterations;
        // (iteration, governed-by-own-joint fraction, strict fraction)
        let mut snapshot_fractions = Vec::new();
        let fractions = |m: &ForwardModel| (own_joint_fraction(m), own_joint_fraction_strict(m));
        if snaps.contains(&0) {
            common::ard_rows(&agent, 0, &mut ard);
            snapshot_fractions.push((0, fractions(agent.learned_model()?)));
        }
        let last_snap = snaps.iter().copied().max().unwrap_or(0);
        let mut ti = 0usize;
        while agent.iterations() < last_snap.max(p.targets.iterations * targets.len()) {
            let t = &targets[(ti / p.targets.iterations) % targets.len()];
            agent.go_to(t, 1, p.targets.tolerance())?;
            ti += 1;
            if snaps.contains(&agent.iterations()) {
                common::ard_rows(&agent, agent.iterations(), &mut ard);
                snapshot_fractions.push((agent.iterations(), fractions(agent.learned_model()?)));
            }
        }
        // The final weights, which C5a judges (Fig. 5 shows them beside the snapshots).
        if !snaps.contains(&agent.iterations()) {
            common::ard_rows(&agent, agent.iterations(), &mut ard);
        }
        let n = agent.n_joints();
        let learned = agent.learned_model()?;
        let total_kept: usize = (0..2 * n).map(|i| learned.kept_inputs(i).len()).sum();
        let (own_fraction, own_strict) = fractions(learned);
        out.tables.insert("ard".into(), ard);
        let joints = common::joint_names(&agent.arm);
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );

        // (b) With against without relevance determination, same seed and targets.
        let mut setup = p.arm.clone();
        setup.env.joints = pr.compare_joints.clone();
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
        m.insert("own_joint_output_fraction_strict".into(), own_strict);
        // The same fractions at the ARD snapshots (Fig. 5's iterations; the claim is at the end).
        for (it, (f, strict)) in snapshot_fractions {
            m.insert(format!("own_joint_output_fraction_at_{it}"), f);
            m.insert(format!("own_joint_output_fraction_strict_at_{it}"), strict);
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
        // What C5b's two loops differ by: the inputs kept, the samples learned, the prediction.
        m.insert("compare_kept_inputs_mean".into(), b.kept_inputs_mean);
        for (k, w) in ["with", "without"].iter().enumerate() {
            m.insert(format!("added_{w}_relevance"), b.added[k] as f64);
            m.insert(format!("pred_err_mean_{w}_relevance"), b.pred_err_mean[k]);
        }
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
            // (d) At equal work, on the with-relevance loop's final training sets.
            let eq = match &c.final_with {
                Some((agent, target)) => {
                    EqualWork::of(agent, target, ctx.seed)?.measure(pr.equal_work_repeats)?
                }
                None => EqualWorkTimes::default(),
            };
            eq.metrics(m);
            out.claim_values.insert("C5c".into(), c.iae_ratio());
            out.claim_values.insert("C5d".into(), eq.ratio());
            out.references.entry("C5d".into()).or_default().insert(
                "old measure: mean decision time of the two loops, without / with".into(),
                c.decide_ratio(),
            );
        }
        out.claim_values.insert("C5a".into(), own_fraction);
        out.references
            .entry("C5a".into())
            .or_default()
            .insert("strict: only own-joint inputs kept".into(), own_strict);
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
    /// The loop with relevance determination at its end, and the last target it steered to
    /// (`None` without targets).
    final_with: Option<(Agent, Vec<f64>)>,
}

impl Comparison {
    fn iae_ratio(&self) -> f64 {
        self.iae[1] / self.iae[0].max(1e-300)
    }
    fn decide_ratio(&self) -> f64 {
        self.decide_mean[1] / self.decide_mean[0].max(1e-300)
    }
}

/// One loop tracking the seeded targets of `targets_cfg` on the joints of `setup`: the agent at
/// its end, the targets, the integrated tracking error and the worst settling (see
/// [`Comparison`]).
struct Tracked {
    agent: Agent,
    targets: Vec<Vec<f64>>,
    iae: f64,
    worst_settle: usize,
}

fn track(
    ctx: &RunCtx,
    setup: &ArmSetup,
    cfg: Checked<AgentConfig>,
    targets_cfg: &TargetsConfig,
) -> Result<Tracked, StudyError> {
    let arm = common::load_arm(ctx, setup)?;
    let mut a = Agent::start(arm, cfg, ctx.seed)?;
    let targets = common::make_targets(&a.arm, targets_cfg, ctx.seed);
    let (mut iae, mut worst_settle) = (0.0, 0);
    for t in &targets {
        let m = a.go_to(t, targets_cfg.iterations, targets_cfg.tolerance())?;
        worst_settle = worst_settle.max(m.settled_after.unwrap_or(targets_cfg.iterations + 1));
        for r in &a.records[m.first_record..] {
            iae +=
                r.q.iter()
                    .zip(t)
                    .map(|(q, t)| (q - t).abs())
                    .fold(0.0, f64::max);
        }
    }
    Ok(Tracked {
        agent: a,
        targets,
        iae,
        worst_settle,
    })
}

/// The loop of parts (c, d) with relevance determination on all controlled joints, at its end,
/// and the last target it steered to: C5d's training sets ([`EqualWork::of`]).
/// `benches/relevance.rs` times the same.
pub fn all_joints_loop(ctx: &RunCtx, pr: &RelevanceRun) -> Result<(Agent, Vec<f64>), StudyError> {
    let t = pr
        .all_joints_targets
        .as_ref()
        .ok_or_else(|| StudyError::Unfit {
            key: "all_joints_targets".into(),
            reason: "count = 0 skips the all-joints comparison; give targets (default 4)".into(),
        })?;
    let tr = track(ctx, &pr.run.arm, pr.run.agent.clone(), t)?;
    let last = tr
        .targets
        .last()
        .cloned()
        .ok_or_else(|| StudyError::Unfit {
            key: "all_joints_targets".into(),
            reason: "no targets to track; give `count` >= 1 or `explicit` targets".into(),
        })?;
    Ok((tr.agent, last))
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
        final_with: None,
    };
    for (k, relevance) in [true, false].into_iter().enumerate() {
        let cfg = if relevance {
            pr.run.agent.clone()
        } else {
            pr.agent_without.clone()
        };
        let tr = track(ctx, setup, cfg, targets_cfg)?;
        let a = tr.agent;
        c.iae[k] = tr.iae;
        c.worst_settle[k] = tr.worst_settle;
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
        let joints = common::joint_names(&a.arm);
        c.tables[k] =
            common::trajectory_table(&joints, &crate::agent::output_names(&joints), &a.records);
        if relevance {
            let n = a.n_joints();
            let learned = a.learned_model()?;
            let kept: usize = (0..2 * n).map(|i| learned.kept_inputs(i).len()).sum();
            c.kept_inputs_mean = kept as f64 / (2 * n) as f64;
            c.final_with = tr.targets.last().cloned().map(|t| (a, t));
        }
    }
    Ok(c)
}

/// C5a's measure: the fraction of the model's outputs whose own joint velocity and torque each
/// have a larger relevance weight ([`ForwardModel::relevance_weights`], as of each output's last
/// fit, over its training set) than every input of another joint
/// ([`own_joint_dominates`]; own position anywhere). An output whose names do not follow the
/// `dq.<j>`/`dqd.<j>` over `q.<j>`/`qd.<j>`/`tau.<j>` layout does not count.
pub fn own_joint_fraction(model: &ForwardModel) -> f64 {
    let n_out = model.n_outputs();
    let own = (0..n_out)
        .filter(|&i| {
            own_joint_dominates(
                &model.relevance_weights(i),
                model.input_names(),
                &model.output_names()[i],
            ) == Some(true)
        })
        .count();
    own as f64 / n_out.max(1) as f64
}

/// The strict measure (C5a's reference): the fraction of the `2n` outputs whose kept inputs are
/// only their own joint's (position, velocity, torque) and include its velocity and torque.
/// Output `i` belongs to joint `i % n`; inputs are `[q, qd, tau]`.
pub fn own_joint_fraction_strict(model: &ForwardModel) -> f64 {
    let n = model.n_outputs() / 2;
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
    own as f64 / (2 * n).max(1) as f64
}

/// C5d at equal work (ours; [Paper] Sec. IV-D says only that relevance determination "reduces
/// computational loads"): the with-relevance loop's final model, and on the same training sets
/// (every output's own) the same model with every input kept
/// ([`ForwardModel::with_all_inputs`]), each doing what a decision of the loop does after
/// learning a sample in every output: one warm refit of every output
/// ([`ForwardModel::refit_kept`], its full `refit_iters` budget, so both run the same number of
/// likelihood evaluations) and one action selection from the loop's last state toward its last
/// target (the loop's search, its full iteration budget, the same random starts). Only the inputs
/// differ.
#[derive(Debug, Clone)]
pub struct EqualWork {
    /// Each output's kept inputs (index 0) and every input (index 1).
    models: [ForwardModel; 2],
    state: Vec<f64>,
    steer_to: Vec<f64>,
    bounds: Vec<(f64, f64)>,
    select: Checked<SelectConfig>,
    previous: Option<Vec<f64>>,
    seed: u64,
}

/// One timed decision: CPU time of the timing thread and wall time, refit and selection (s).
#[derive(Debug, Clone, Copy, Default)]
pub struct DecisionTime {
    /// CPU time of the refit.
    pub refit_cpu_s: f64,
    /// CPU time of the action selection.
    pub select_cpu_s: f64,
    /// Wall time of refit plus selection.
    pub wall_s: f64,
}

/// [`EqualWork::measure`]'s result: medians over the repetitions, index 0 kept inputs, 1 all.
#[derive(Debug, Clone, Default)]
pub struct EqualWorkTimes {
    /// Median CPU time of refit + selection.
    pub cpu_s: [f64; 2],
    /// Of it, the median refit.
    pub refit_cpu_s: [f64; 2],
    /// Of it, the median action selection.
    pub select_cpu_s: [f64; 2],
    /// Median wall time of refit + selection.
    pub wall_s: [f64; 2],
    /// Mean kept inputs per output (index 0) and the model's inputs (index 1).
    pub inputs_mean: [f64; 2],
    /// Mean training-set size per output.
    pub samples_mean: f64,
    /// Timed pairs.
    pub repeats: usize,
}

impl EqualWorkTimes {
    /// C5d: median CPU time with all inputs over that with the kept inputs (NaN if not measured).
    pub fn ratio(&self) -> f64 {
        if self.repeats == 0 {
            return f64::NAN;
        }
        self.cpu_s[1] / self.cpu_s[0].max(1e-300)
    }

    /// The same ratio of median wall times.
    pub fn wall_ratio(&self) -> f64 {
        if self.repeats == 0 {
            return f64::NAN;
        }
        self.wall_s[1] / self.wall_s[0].max(1e-300)
    }

    fn metrics(&self, m: &mut std::collections::BTreeMap<String, f64>) {
        for (k, w) in ["with", "without"].iter().enumerate() {
            m.insert(
                format!("equal_work_decide_cpu_{w}_relevance_s"),
                self.cpu_s[k],
            );
            m.insert(
                format!("equal_work_refit_cpu_{w}_relevance_s"),
                self.refit_cpu_s[k],
            );
            m.insert(
                format!("equal_work_select_cpu_{w}_relevance_s"),
                self.select_cpu_s[k],
            );
            m.insert(
                format!("equal_work_decide_wall_{w}_relevance_s"),
                self.wall_s[k],
            );
            m.insert(
                format!("equal_work_inputs_mean_{w}_relevance"),
                self.inputs_mean[k],
            );
        }
        m.insert("equal_work_samples_mean".into(), self.samples_mean);
        m.insert("equal_work_repeats".into(), self.repeats as f64);
        m.insert("equal_work_ratio_without_over_with".into(), self.ratio());
        m.insert(
            "equal_work_wall_ratio_without_over_with".into(),
            self.wall_ratio(),
        );
    }
}

impl EqualWork {
    /// The fixture from a loop with relevance determination at its end and the target it last
    /// steered to; `seed` seeds the action search's random starts (the same for both models).
    pub fn of(agent: &Agent, target_q: &[f64], seed: u64) -> Result<EqualWork, StudyError> {
        let kept = agent.learned_model()?.clone();
        let all = kept.with_all_inputs()?;
        let mut select = agent.cfg.select.clone();
        // The full iteration budget in both, as for the refit (the search has no value
        // tolerance by default; this also turns off its gradient tolerance).
        select.rprop.tol_grad = 0.0;
        select.gd.tol_grad = 0.0;
        select.gd.tol_value = 0.0;
        // One thread does all the work being timed (see `measure`).
        select.parallel_starts = false;
        let previous = agent
            .records
            .last()
            .filter(|r| r.phase != Phase::Babble)
            .map(|r| r.tau.clone());
        Ok(EqualWork {
            models: [kept, all],
            state: agent.arm.state(),
            steer_to: crate::agent::goal_state(target_q),
            bounds: agent.action_bounds().to_vec(),
            select: select.checked()?,
            previous,
            seed,
        })
    }

    /// The model with each output's kept inputs (`all_inputs = false`) or with every input.
    pub fn model(&self, all_inputs: bool) -> &ForwardModel {
        &self.models[usize::from(all_inputs)]
    }

    /// One refit of every output of `model` (a copy of [`EqualWork::model`], which it changes)
    /// plus one action selection on the refitted model, timed on the calling thread. Run it on
    /// a one-thread pool (as [`EqualWork::measure`] does) for the CPU time to hold all the work.
    pub fn decide(&self, model: &mut ForwardModel) -> Result<DecisionTime, StudyError> {
        let wall = Instant::now();
        let t0 = cpu_time::ThreadTime::now();
        model.refit_kept(true)?;
        let t1 = cpu_time::ThreadTime::now();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let sel = select_action_checked(
            &*model,
            &self.state,
            &self.steer_to,
            &self.bounds,
            &self.select,
            self.previous.as_deref(),
            &mut rng,
        )?;
        let t2 = cpu_time::ThreadTime::now();
        std::hint::black_box(sel);
        Ok(DecisionTime {
            refit_cpu_s: t1.duration_since(t0).as_secs_f64(),
            select_cpu_s: t2.duration_since(t1).as_secs_f64(),
            wall_s: wall.elapsed().as_secs_f64(),
        })
    }

    /// `repeats` timed pairs, interleaved (the pair's order alternates, after one untimed warm-up
    /// pair) on a one-thread pool, so the CPU time of that thread is all the work of a decision
    /// and the other processes of a shared machine do not count in it; the medians of each.
    pub fn measure(&self, repeats: usize) -> Result<EqualWorkTimes, StudyError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| crate::Error::Io {
                context: "building the one-thread pool that times C5d".into(),
                source: std::io::Error::other(e),
            })?;
        let samples: Vec<[DecisionTime; 2]> = pool.install(|| {
            let once = |k: usize| {
                let mut m = self.models[k].clone();
                self.decide(&mut m)
            };
            once(0)?;
            once(1)?;
            (0..repeats)
                .map(|r| {
                    let mut pair = [DecisionTime::default(); 2];
                    for k in if r % 2 == 0 { [0, 1] } else { [1, 0] } {
                        pair[k] = once(k)?;
                    }
                    Ok(pair)
                })
                .collect::<Result<_, StudyError>>()
        })?;
        let median = |k: usize, f: &dyn Fn(&DecisionTime) -> f64| {
            let v: Vec<f64> = samples.iter().map(|p| f(&p[k])).collect();
            crate::util::stats::percentile(&v, 50.0)
        };
        let mut t = EqualWorkTimes {
            repeats,
            ..EqualWorkTimes::default()
        };
        for k in 0..2 {
            t.cpu_s[k] = median(k, &|d| d.refit_cpu_s + d.select_cpu_s);
            t.refit_cpu_s[k] = median(k, &|d| d.refit_cpu_s);
            t.select_cpu_s[k] = median(k, &|d| d.select_cpu_s);
            t.wall_s[k] = median(k, &|d| d.wall_s);
            let m = &self.models[k];
            let kept: usize = (0..m.n_outputs()).map(|i| m.kept_inputs(i).len()).sum();
            t.inputs_mean[k] = kept as f64 / m.n_outputs().max(1) as f64;
        }
        let m = &self.models[0];
        let n: usize = (0..m.n_outputs()).map(|i| m.n_samples(i)).sum();
        t.samples_mean = n as f64 / m.n_outputs().max(1) as f64;
        Ok(t)
    }
}
