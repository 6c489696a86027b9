//! `optimisation`: [Paper] Sec. IV-C, Fig. 4, claim C4. In the 2-joint setting, after babbling
//! and a short greedy move, the action cost of Eq. (6) is evaluated on a dense grid over the
//! action box at several (state, target) queries. Rprop from 3 random starts (at most 20
//! iterations each) must find the grid's minimum (C4a) and beat plain gradient descent run from
//! the same starts with the same iteration budget (C4b).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, TargetsConfig};
use crate::agent::{goal_state, Agent, AgentConfig};
use crate::control::{action_cost, select_action, OptimizerKind};
use crate::experiment::study::{Cell, RunOutput, Study, StudyInput, Table};

/// `[params]` of `optimisation`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimisationParams {
    /// The arm (default: PR2 shoulder pan and shoulder lift, the paper's 2-joint setting).
    pub arm: ArmSetup,
    /// The loop.
    pub agent: AgentConfig,
    /// The targets of the warm-up moves; each of their iterations is one query.
    pub targets: TargetsConfig,
    /// Grid points per action dimension (default: 101).
    pub grid_points: usize,
}

impl Default for OptimisationParams {
    fn default() -> Self {
        Self {
            arm: ArmSetup::two_joint(),
            agent: AgentConfig::default(),
            targets: TargetsConfig {
                count: 2,
                iterations: 8,
                ..TargetsConfig::default()
            },
            grid_points: 101,
        }
    }
}

/// The `optimisation` study.
pub struct Optimisation;

impl Study for Optimisation {
    fn default_params(&self) -> toml::Value {
        common::to_value(&OptimisationParams::default())
    }

    fn validate(&self, params: &toml::Value) -> Result<(), String> {
        let p: OptimisationParams = common::parse_params(params)?;
        common::validate_loop(&p.agent, &p.targets)?;
        if p.grid_points < 5 {
            return Err(format!(
                "params.grid_points = {}: must be at least 5",
                p.grid_points
            ));
        }
        Ok(())
    }

    fn run(&self, input: &StudyInput) -> crate::Result<RunOutput> {
        let p: OptimisationParams =
            common::parse_params(&input.params).map_err(super::bad_params)?;
        let arm = common::load_arm(input, &p.arm)?;
        if arm.n_joints() != 2 {
            return Err(super::bad_params(format!(
                "optimisation needs a 2-joint setting (params.arm.joints), the arm has {} controlled joints",
                arm.n_joints()
            )));
        }
        let mut agent = Agent::start(arm, p.agent.clone(), input.seed)?;
        let targets = common::make_targets(&agent.arm, &p.targets, input.seed);
        let bounds: Vec<(f64, f64)> = agent.arm.joints().iter().map(|j| j.action_bounds).collect();
        let joints = common::joint_names(&agent.arm);
        let mut rprop_cfg = p.agent.select.clone();
        rprop_cfg.optimizer = OptimizerKind::Rprop;
        let mut gd_cfg = p.agent.select.clone();
        gd_cfg.optimizer = OptimizerKind::GradientDescent;
        let mut grid_ratio_worst = 0.0f64;
        let mut ratios = Vec::new();
        let (mut sum_rprop, mut sum_gd, mut rprop_wins, mut queries) = (0.0, 0.0, 0usize, 0usize);
        let mut out = RunOutput::default();
        let mut grid_table = Table::default();
        let mut paths_table = Table::default();
        let mut queries_table = Table {
            columns: [
                "target",
                "iteration",
                "grid_min",
                "rprop_cost",
                "gd_cost",
                "rprop_over_grid",
            ]
            .map(String::from)
            .to_vec(),
            ..Table::default()
        };
        for (k, t) in targets.iter().enumerate() {
            for it in 0..p.targets.iterations {
                let s = agent.arm.state();
                let goal = goal_state(t);
                // Dense grid over the action box.
                let g = p.grid_points;
                let mut grid_min = f64::INFINITY;
                let first_query = k == 0 && it == 0;
                for i0 in 0..g {
                    for i1 in 0..g {
                        let a = [
                            lerp(bounds[0], i0 as f64 / (g - 1) as f64),
                            lerp(bounds[1], i1 as f64 / (g - 1) as f64),
                        ];
                        let c = action_cost(&agent.model, &s, &goal, &a, &rprop_cfg);
                        grid_min = grid_min.min(c);
                        if first_query {
                            grid_table
                                .rows
                                .push(vec![Cell::F(a[0]), Cell::F(a[1]), Cell::F(c)]);
                        }
                    }
                }
                // Same starts for both optimisers: the same seeded stream.
                let qseed = input
                    .seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add(queries as u64);
                let mut rec_cfg = rprop_cfg.clone();
                rec_cfg.record_paths = first_query;
                let r = select_action(
                    &agent.model,
                    &s,
                    &goal,
                    &bounds,
                    &rec_cfg,
                    &mut ChaCha8Rng::seed_from_u64(qseed),
                );
                let d = select_action(
                    &agent.model,
                    &s,
                    &goal,
                    &bounds,
                    &gd_cfg,
                    &mut ChaCha8Rng::seed_from_u64(qseed),
                );
                if first_query {
                    for (si, st) in r.starts.iter().enumerate() {
                        for (ii, (a, c)) in st.path.iter().enumerate() {
                            paths_table.rows.push(vec![
                                Cell::I(si as i64),
                                Cell::I(ii as i64),
                                Cell::F(a[0]),
                                Cell::F(a[1]),
                                Cell::F(*c),
                            ]);
                        }
                    }
                }
                let ratio = r.cost / grid_min.max(1e-12);
                grid_ratio_worst = grid_ratio_worst.max(ratio);
                ratios.push(ratio);
                queries_table.rows.push(vec![
                    Cell::I(k as i64),
                    Cell::I(it as i64),
                    Cell::F(grid_min),
                    Cell::F(r.cost),
                    Cell::F(d.cost),
                    Cell::F(ratio),
                ]);
                sum_rprop += r.cost;
                sum_gd += d.cost;
                if r.cost <= d.cost {
                    rprop_wins += 1;
                }
                queries += 1;
                // Move on with the Rprop action, as the loop does (one greedy iteration).
                agent.go_to(t, 1, p.targets.tolerance)?;
            }
        }
        grid_table.columns = vec![
            format!("a.{}", joints[0]),
            format!("a.{}", joints[1]),
            "cost".into(),
        ];
        paths_table.columns = vec![
            "start".into(),
            "iter".into(),
            format!("a.{}", joints[0]),
            format!("a.{}", joints[1]),
            "cost".into(),
        ];
        out.tables.insert("cost_grid".into(), grid_table);
        out.tables.insert("rprop_paths".into(), paths_table);
        out.tables.insert("queries".into(), queries_table);
        let gd_over_rprop = sum_gd / sum_rprop.max(1e-300);
        let m = &mut out.metrics;
        m.insert("queries".into(), queries as f64);
        m.insert("rprop_over_grid_worst".into(), grid_ratio_worst);
        m.insert(
            "rprop_over_grid_mean".into(),
            super::learning::mean(&ratios),
        );
        m.insert("rprop_cost_mean".into(), sum_rprop / queries as f64);
        m.insert("gd_cost_mean".into(), sum_gd / queries as f64);
        m.insert("gd_over_rprop_cost".into(), gd_over_rprop);
        m.insert("rprop_win_rate".into(), rprop_wins as f64 / queries as f64);
        out.claim_values.insert("C4a".into(), grid_ratio_worst);
        out.claim_values.insert("C4b".into(), gd_over_rprop);
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );
        Ok(out)
    }
}

fn lerp((lo, hi): (f64, f64), u: f64) -> f64 {
    lo + (hi - lo) * u
}
