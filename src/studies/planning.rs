//! `planning`: [Paper] Sec. IV-F, Figs. 7 and 8, claim C7. The same targets are reached twice
//! from the same seed: greedily, and by following RRT* plans made on the learned model under a
//! no-overshoot constraint. Following the plan must reach the targets with (near) zero overshoot
//! where the greedy controller overshoots.
//!
//! Two named experiments run it: `planning` on the damped shoulder pair (pan, lift)
//! and `planning_light` on a light pair (forearm roll, wrist flex), where the greedy controller
//! does overshoot. Beside the learned loop's values the study reports the same comparison with
//! the simulator as the model (`true model`: C7a, C7b, C7c; with `--true-model true`) and the
//! stock PID's overshoot on the same targets (C7b), so that a miss can be put on the learned
//! model or not.

use serde::{Deserialize, Serialize};

use super::baselines::{self, Baselines, PidRun};
use super::common::{self, ArmSetup, RunSettings, TargetsConfig};
use crate::agent::{Agent, AgentConfig};
use crate::error::SettingError;
use crate::experiment::study::columns as col;
use crate::experiment::study::{Cell, RunCtx, RunOutput, Study, StudyError, Table};
use crate::util::{Checked, Validate};

/// `[params]` of `planning`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanningParams {
    /// The arm (default: PR2 shoulder pan and lift).
    pub arm: ArmSetup,
    /// The loop (the planner's settings are `agent.planner`). Its default differs from the
    /// loop's in one setting, `agent.learn_resolution` = [`PLANNING_LEARN_RESOLUTION`].
    pub agent: AgentConfig,
    /// The targets.
    pub targets: TargetsConfig,
    /// Greedy warm-up targets visited before the comparison, so both runs start from a model
    /// that has seen some motion (default: 1).
    pub warmup_targets: usize,
    /// The true-model and PID references ([`Baselines`]).
    pub baselines: Baselines,
}

/// `agent.learn_resolution` of the planning study (rad): a fifth of the 0.01 rad overshoot the
/// task must resolve (claim C7a), by the same rule that sets the loop's default (0.01 rad, a fifth
/// of the 0.05 rad reaching tolerance; see [`AgentConfig::learn_resolution`]). Chosen from that
/// rule, not by sweeping C7a. With the loop's 0.01 rad a light joint can rest 0.01-0.03 rad past
/// its target for a whole move while every one-period prediction error stays under 0.01 rad, so
/// the model never learns the rest it mispredicts (README, "Where we differ from the paper",
/// gives both resolutions side by side).
pub const PLANNING_LEARN_RESOLUTION: f64 = 0.002;

impl Default for PlanningParams {
    fn default() -> Self {
        Self {
            arm: ArmSetup::two_joint(),
            agent: AgentConfig {
                learn_resolution: PLANNING_LEARN_RESOLUTION,
                ..AgentConfig::default()
            },
            targets: TargetsConfig {
                count: 3,
                iterations: 20,
                ..TargetsConfig::default()
            },
            warmup_targets: 1,
            baselines: Baselines::default(),
        }
    }
}

/// The `planning` study.
pub struct Planning;

/// The checked `[params]` of `planning`.
#[derive(Debug, Clone)]
pub struct PlanningRun {
    /// The loop's settings.
    pub run: RunSettings,
    /// See [`PlanningParams::warmup_targets`].
    pub warmup_targets: usize,
    /// The references.
    pub baselines: Checked<Baselines>,
}

impl Study for Planning {
    const NAME: &'static str = "planning";
    type Params = PlanningParams;
    type Ready = PlanningRun;

    fn inert(&self, p: &PlanningParams) -> Vec<crate::util::Inert> {
        let uses = crate::agent::LoopUse {
            plans: true,
            ..Default::default()
        };
        common::control_inert(&p.agent, uses, &p.targets, &p.baselines, true)
    }

    fn preflight(&self, p: &PlanningRun, ctx: &RunCtx) -> Result<(), StudyError> {
        let arm = common::preflight_loop(ctx, &p.run)?;
        p.baselines.check_against(&arm)?;
        common::note_env(ctx, &p.run.arm, &arm, Some(&p.baselines.pid_gains))
    }

    fn check(&self, p: PlanningParams) -> Result<PlanningRun, SettingError> {
        let run = common::check_run_settings(p.arm, p.agent, p.targets)?;
        if p.warmup_targets >= run.targets.len() {
            return Err(SettingError::rule(
                "warmup_targets",
                "must be smaller than the number of targets",
            ));
        }
        Ok(PlanningRun {
            run,
            warmup_targets: p.warmup_targets,
            baselines: p.baselines.checked().map_err(|e| e.under("baselines"))?,
        })
    }

    fn inputs(&self, pr: &PlanningRun, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        pr.run.inputs(ctx)
    }

    fn run(&self, pr: &PlanningRun, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        common::flush_env_notes();
        let p = &pr.run;
        let b = &pr.baselines;
        let mut out = RunOutput::default();
        let learned = Comparison::run(pr, ctx, &p.agent)?;
        let joints = learned.joints.clone();
        if let Some(pl) = &learned.tree {
            out.tables.insert("tree".into(), tree_table(&joints, pl));
        }
        let plan_s = &learned.plan_s;
        let m = &mut out.metrics;
        learned.metrics("", m);
        m.insert("plans".into(), plan_s.len() as f64);
        m.insert("plan_mean_s".into(), crate::util::stats::mean(plan_s));
        m.insert(
            "plan_max_s".into(),
            plan_s.iter().copied().fold(0.0, f64::max),
        );
        out.claim_values
            .insert("C7a".into(), learned.overshoot[PLANNED]);
        out.claim_values
            .insert("C7b".into(), learned.overshoot[GREEDY]);
        out.claim_values
            .insert("C7c".into(), learned.worst_settle[PLANNED] as f64);
        let it = p.targets.iterations;
        if learned.unsettled[PLANNED] > 0 {
            out.claim_censored.insert(
                "C7c".into(),
                format!(
                    "{} planned move(s) never settled within {it} iteration(s) (counted as {})",
                    learned.unsettled[PLANNED],
                    it + 1
                ),
            );
        }
        let tolerance = p.targets.tolerance;
        for id in ["C7a", "C7b", "C7c"] {
            out.claim_params.insert(
                id.into(),
                std::collections::BTreeMap::from([
                    ("tolerance".into(), tolerance),
                    ("iterations".into(), it as f64),
                ]),
            );
        }
        // The same comparison with the simulator as the model.
        if b.true_model && ctx.true_model {
            let truth = Comparison::run(pr, ctx, &baselines::true_model_agent(&p.agent, b))?;
            truth.metrics("true_model.", &mut out.metrics);
            let mut put = |id: &str, v: f64| {
                out.references
                    .entry(id.into())
                    .or_default()
                    .insert("true model".into(), v);
            };
            put("C7a", truth.overshoot[PLANNED]);
            put("C7b", truth.overshoot[GREEDY]);
            put("C7c", truth.worst_settle[PLANNED] as f64);
            out.tables.insert(
                "true_model_trajectory".into(),
                truth.trajectory[PLANNED].clone(),
            );
            out.tables.insert(
                "true_model_trajectory_greedy".into(),
                truth.trajectory[GREEDY].clone(),
            );
        }
        // The stock PID's overshoot on the compared targets (C7b's reference).
        if b.pid {
            match PidRun::run(ctx, p, b, &learned.targets)? {
                Ok(pid) => {
                    let compared = &pid.moves[pr.warmup_targets.min(pid.moves.len())..];
                    let ov = compared.iter().map(|x| x.overshoot).fold(0.0, f64::max);
                    out.metrics.insert("pid.overshoot_max_rad".into(), ov);
                    out.references
                        .entry("C7b".into())
                        .or_default()
                        .insert("stock PID".into(), ov);
                }
                Err(e) => {
                    out.claim_notes
                        .insert("C7b".into(), format!("no stock PID reference ({e})"));
                }
            }
        }
        let [greedy, planned] = learned.trajectory;
        out.tables.insert("trajectory_greedy".into(), greedy);
        out.trajectory = planned;
        Ok(out)
    }
}

/// Index of the greedy run in a [`Comparison`].
const GREEDY: usize = 0;
/// Index of the planned run in a [`Comparison`].
const PLANNED: usize = 1;

/// The same targets reached greedily and by following plans, from the same seed, with one model.
struct Comparison {
    joints: Vec<String>,
    /// Every target, the warm-up ones included.
    targets: Vec<Vec<f64>>,
    /// Largest overshoot over the compared targets: greedy, planned.
    overshoot: [f64; 2],
    /// Worst iterations to settle over the compared targets (`iterations + 1`: never).
    worst_settle: [usize; 2],
    /// Compared targets that never settled: greedy, planned.
    unsettled: [usize; 2],
    /// The trajectories: greedy, planned.
    trajectory: [Table; 2],
    /// The first plan of the planned run.
    tree: Option<crate::plan::Plan>,
    /// The planning times of the planned run, s.
    plan_s: Vec<f64>,
}

impl Comparison {
    fn run(
        pr: &PlanningRun,
        ctx: &RunCtx,
        agent_cfg: &Checked<AgentConfig>,
    ) -> crate::Result<Comparison> {
        let p = &pr.run;
        let mut overshoot = [0.0f64; 2];
        let mut worst_settle = [0usize; 2];
        let mut unsettled = [0usize; 2];
        let mut tree = None;
        let mut plan_s = Vec::new();
        let mut trajectory: [Table; 2] = Default::default();
        let mut joints = Vec::new();
        let mut all_targets = Vec::new();
        for (k, planned) in [false, true].into_iter().enumerate() {
            let arm = common::load_arm(ctx, &p.arm)?;
            let mut agent = Agent::start(arm, agent_cfg.clone(), ctx.seed)?;
            let targets = common::make_targets(&agent.arm, &p.targets, ctx.seed);
            for (i, t) in targets.iter().enumerate() {
                if i < pr.warmup_targets {
                    agent.go_to(t, p.targets.iterations, p.targets.tolerance())?;
                    continue;
                }
                let m = if planned {
                    agent.go_to_planned(t, p.targets.iterations, p.targets.tolerance())?
                } else {
                    agent.go_to(t, p.targets.iterations, p.targets.tolerance())?
                };
                overshoot[k] = overshoot[k].max(m.overshoot);
                worst_settle[k] =
                    worst_settle[k].max(m.settled_after.unwrap_or(p.targets.iterations + 1));
                unsettled[k] += usize::from(m.settled_after.is_none());
                if planned && tree.is_none() {
                    tree = m.first_plan.clone();
                }
            }
            joints = common::joint_names(&agent.arm);
            trajectory[k] = common::trajectory_table(
                &joints,
                &crate::agent::output_names(&joints),
                &agent.records,
            );
            if planned {
                plan_s = agent
                    .records
                    .iter()
                    .filter(|r| r.plan_s > 0.0)
                    .map(|r| r.plan_s)
                    .collect();
            }
            all_targets = targets;
        }
        Ok(Comparison {
            joints,
            targets: all_targets,
            overshoot,
            worst_settle,
            unsettled,
            trajectory,
            tree,
            plan_s,
        })
    }

    /// The comparison's metrics, under `prefix`.
    fn metrics(&self, prefix: &str, m: &mut std::collections::BTreeMap<String, f64>) {
        let mut put = |k: &str, v: f64| {
            m.insert(format!("{prefix}{k}"), v);
        };
        put("overshoot_greedy_rad", self.overshoot[GREEDY]);
        put("overshoot_planned_rad", self.overshoot[PLANNED]);
        put("settle_worst_greedy", self.worst_settle[GREEDY] as f64);
        put("settle_worst_planned", self.worst_settle[PLANNED] as f64);
    }
}

/// The RRT* tree as `tree.csv` (Fig. 8).
fn tree_table(joints: &[String], plan: &crate::plan::Plan) -> Table {
    let n = joints.len();
    let mut columns: Vec<String> = ["node", "parent", "on_path", "cost", "variance"]
        .map(String::from)
        .to_vec();
    for j in joints {
        columns.push(col::joint(col::Q, j));
        columns.push(col::joint(col::QD, j));
        columns.push(col::joint(col::TAU, j));
    }
    let on_path: std::collections::HashSet<usize> = plan.path.iter().copied().collect();
    let rows = plan
        .tree
        .iter()
        .enumerate()
        .map(|(i, nd)| {
            let mut r = vec![
                Cell::I(i as i64),
                Cell::I(nd.parent.map(|p| p as i64).unwrap_or(-1)),
                Cell::I(on_path.contains(&i) as i64),
                Cell::F(nd.cost),
                Cell::F(nd.variance),
            ];
            for j in 0..n {
                r.push(Cell::F(nd.state[j]));
                r.push(Cell::F(nd.state[n + j]));
                r.push(Cell::F(nd.action.get(j).copied().unwrap_or(0.0)));
            }
            r
        })
        .collect();
    Table { columns, rows }
}
