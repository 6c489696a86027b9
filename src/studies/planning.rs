//! `planning`: [Paper] Sec. IV-F, Figs. 7 and 8, claim C7. The same targets are reached twice
//! from the same seed: greedily, and by following RRT* plans made on the learned model under a
//! no-overshoot constraint. Following the plan must reach the targets with (near) zero overshoot
//! where the greedy controller overshoots.

use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, Loop, TargetsConfig};
use crate::agent::{Agent, AgentConfig};
use crate::error::SettingError;
use crate::experiment::study::columns as col;
use crate::experiment::study::{Cell, RunCtx, RunOutput, Study, StudyError, Table};

/// `[params]` of `planning`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanningParams {
    /// The arm (default: PR2 shoulder pan and lift).
    pub arm: ArmSetup,
    /// The loop (the planner's settings are `agent.planner`).
    pub agent: AgentConfig,
    /// The targets.
    pub targets: TargetsConfig,
    /// Greedy warm-up targets visited before the comparison, so both runs start from a model
    /// that has seen some motion (default: 1).
    pub warmup_targets: usize,
}

impl Default for PlanningParams {
    fn default() -> Self {
        Self {
            arm: ArmSetup::two_joint(),
            agent: AgentConfig::default(),
            targets: TargetsConfig {
                count: 3,
                iterations: 20,
                ..TargetsConfig::default()
            },
            warmup_targets: 1,
        }
    }
}

/// The `planning` study.
pub struct Planning;

/// The checked `[params]` of `planning`.
#[derive(Debug, Clone)]
pub struct PlanningRun {
    /// The loop's settings.
    pub run: Loop,
    /// See [`PlanningParams::warmup_targets`].
    pub warmup_targets: usize,
}

impl Study for Planning {
    const NAME: &'static str = "planning";
    type Params = PlanningParams;
    type Ready = PlanningRun;

    fn check(&self, p: PlanningParams) -> Result<PlanningRun, SettingError> {
        let run = common::check_loop(p.arm, p.agent, p.targets)?;
        if p.warmup_targets >= run.targets.count.max(run.targets.explicit.len()) {
            return Err(SettingError::rule(
                "warmup_targets",
                "must be smaller than the number of targets",
            ));
        }
        Ok(PlanningRun {
            run,
            warmup_targets: p.warmup_targets,
        })
    }

    fn inputs(&self, pr: &PlanningRun, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        pr.run.inputs(ctx)
    }

    fn run(&self, pr: &PlanningRun, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        let p = &pr.run;
        let mut out = RunOutput::default();
        let mut overshoot = [0.0f64; 2];
        let mut worst_settle = [0usize; 2];
        let mut tree = None;
        let mut plan_s = Vec::new();
        for (k, planned) in [false, true].into_iter().enumerate() {
            let arm = common::load_arm(ctx, &p.arm)?;
            let mut agent = Agent::start(arm, p.agent.clone(), ctx.seed)?;
            let targets = common::make_targets(&agent.arm, &p.targets, ctx.seed);
            for (i, t) in targets.iter().enumerate() {
                if i < pr.warmup_targets {
                    agent.go_to(t, p.targets.iterations, p.targets.tolerance)?;
                    continue;
                }
                let m = if planned {
                    agent.go_to_planned(t, p.targets.iterations, p.targets.tolerance)?
                } else {
                    agent.go_to(t, p.targets.iterations, p.targets.tolerance)?
                };
                overshoot[k] = overshoot[k].max(m.overshoot);
                worst_settle[k] =
                    worst_settle[k].max(m.settled_after.unwrap_or(p.targets.iterations + 1));
                if planned && tree.is_none() {
                    tree = m.first_plan.clone();
                }
            }
            let joints = common::joint_names(&agent.arm);
            let table = common::trajectory_table(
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
                if let Some(pl) = &tree {
                    out.tables.insert("tree".into(), tree_table(&joints, pl));
                }
                out.trajectory = table;
            } else {
                out.tables.insert("trajectory_greedy".into(), table);
            }
        }
        let m = &mut out.metrics;
        m.insert("overshoot_greedy_rad".into(), overshoot[0]);
        m.insert("overshoot_planned_rad".into(), overshoot[1]);
        m.insert("settle_worst_greedy".into(), worst_settle[0] as f64);
        m.insert("settle_worst_planned".into(), worst_settle[1] as f64);
        m.insert("plans".into(), plan_s.len() as f64);
        m.insert("plan_mean_s".into(), super::learning::mean(&plan_s));
        m.insert(
            "plan_max_s".into(),
            plan_s.iter().copied().fold(0.0, f64::max),
        );
        out.claim_values.insert("C7a".into(), overshoot[1]);
        out.claim_values.insert("C7b".into(), overshoot[0]);
        out.claim_values
            .insert("C7c".into(), worst_settle[1] as f64);
        Ok(out)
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
