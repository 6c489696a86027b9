//! `optimisation`: [Paper] Sec. IV-C, Fig. 4, claim C4. In the 2-joint setting, after babbling
//! and a short greedy move, the action cost of Eq. (6) is evaluated on a dense grid over the
//! action box at several (state, target) queries. Rprop from 3 random starts (at most 20
//! iterations each) must find the grid's minimum (C4a) and beat plain gradient descent run from
//! the same starts with the same iteration budget (C4b).
//!
//! C4a is judged on the cost excess over the grid minimum, relative to the grid minimum but not
//! below a floor `cost_floor` (default 1e-4, the cost of a 0.01 rad position error under the
//! weights `W`, a fifth of the 0.05 rad tolerance): `(C_rprop - C_grid) / max(C_grid, floor)`.
//! The plain ratio `C_rprop / C_grid` compares noise when both
//! costs are near zero (2.4e-7 against 4.0e-7 rad² while holding a target); it stays a metric,
//! `rprop_over_grid_worst`. Setting `cost_floor = 0` gives the plain relative excess.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::common::{self, ArmSetup, RunSettings, TargetsConfig};
use crate::agent::{goal_state, Agent, AgentConfig};
use crate::control::{action_cost, select_action_checked, OptimizerKind, SelectConfig};
use crate::error::SettingError;
use crate::experiment::study::{Cell, RunCtx, RunOutput, Study, StudyError, Table};
use crate::util::{Checked, Validate};

/// `[params]` of `optimisation`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimisationParams {
    /// The arm (default: PR2 shoulder pan and shoulder lift, the paper's 2-joint setting).
    pub arm: ArmSetup,
    /// The loop (default: [`AgentConfig::default`] with the search's starts without the
    /// Gauss–Newton one, `agent.select.extra_starts = ["zero", "previous"]`: C4 compares two
    /// optimisers from the same starts, and a start at the minimiser of the linearised cost
    /// leaves neither anything to find, so the comparison would measure the start instead).
    pub agent: AgentConfig,
    /// The targets of the warm-up moves; each of their iterations is one query.
    pub targets: TargetsConfig,
    /// Grid points per action dimension (default: 101).
    pub grid_points: usize,
    /// The floor `ε` of C4a's denominator, `(C_rprop - C_grid) / max(C_grid, ε)` (default 1e-4:
    /// the cost of a 0.01 rad position error under the weights `W`, a fifth of the 0.05 rad
    /// target tolerance; below it, a cost difference is not a miss of the target). Must be
    /// finite and >= 0 (0: the excess relative to the grid minimum itself).
    pub cost_floor: f64,
}

impl Default for OptimisationParams {
    fn default() -> Self {
        Self {
            arm: ArmSetup::two_joint(),
            agent: AgentConfig {
                select: SelectConfig::default(),
                ..AgentConfig::default()
            },
            targets: TargetsConfig {
                count: 2,
                iterations: 8,
                ..TargetsConfig::default()
            },
            grid_points: 101,
            cost_floor: 1e-4,
        }
    }
}

/// The `optimisation` study.
pub struct Optimisation;

/// The checked `[params]` of `optimisation`: the loop, and the two optimisers compared, each
/// the loop's action selection with its `optimizer` set.
#[derive(Debug, Clone)]
pub struct OptimisationRun {
    /// The loop's settings.
    pub run: RunSettings,
    /// See [`OptimisationParams::grid_points`].
    pub grid_points: usize,
    /// See [`OptimisationParams::cost_floor`].
    pub cost_floor: f64,
    /// Rprop, as the loop runs it.
    pub rprop: Checked<SelectConfig>,
    /// The same, keeping each start's path (the first query, Fig. 4).
    pub rprop_recording: Checked<SelectConfig>,
    /// Gradient descent from the same starts with the same budget (C4b).
    pub gd: Checked<SelectConfig>,
}

impl Study for Optimisation {
    const NAME: &'static str = "optimisation";
    type Params = OptimisationParams;
    type Ready = OptimisationRun;

    fn inert(&self, p: &OptimisationParams) -> Vec<crate::util::Inert> {
        let uses = crate::agent::LoopUse {
            both_optimisers: true,
            ..Default::default()
        };
        common::loop_inert(&p.agent, uses, &p.targets)
    }

    fn preflight(&self, p: &OptimisationRun, ctx: &RunCtx) -> Result<(), StudyError> {
        let arm = common::preflight_loop(ctx, &p.run)?;
        common::note_env(ctx, &p.run.arm, &arm, None)
    }

    fn check(&self, p: OptimisationParams) -> Result<OptimisationRun, SettingError> {
        if p.agent.dynamics != crate::agent::DynamicsKind::Gp {
            return Err(SettingError::rule(
                "agent.dynamics",
                "= \"true\": this study compares the optimisers on the learned model; keep \"gp\"",
            ));
        }
        if p.grid_points < 5 {
            return Err(SettingError::rule(
                "grid_points",
                format!("= {}: must be at least 5", p.grid_points),
            ));
        }
        if p.grid_points > crate::util::limits::MAX_GRID_POINTS {
            return Err(SettingError::rule(
                "grid_points",
                format!(
                    "= {} is above MAX_GRID_POINTS = {}: the grid costs grid_points^2 model evaluations per query",
                    p.grid_points,
                    crate::util::limits::MAX_GRID_POINTS
                ),
            ));
        }
        if !(p.cost_floor.is_finite() && p.cost_floor >= 0.0) {
            return Err(SettingError::rule(
                "cost_floor",
                format!("= {}: must be finite and >= 0", p.cost_floor),
            ));
        }
        let with = |optimizer, record_paths| {
            let mut c = p.agent.select.clone();
            c.optimizer = optimizer;
            c.record_paths = record_paths;
            c.checked()
                .map_err(|e| SettingError::of(e).under("agent.select"))
        };
        Ok(OptimisationRun {
            rprop: with(OptimizerKind::Rprop, false)?,
            rprop_recording: with(OptimizerKind::Rprop, true)?,
            gd: with(OptimizerKind::GradientDescent, false)?,
            grid_points: p.grid_points,
            cost_floor: p.cost_floor,
            run: common::check_run_settings(p.arm, p.agent, p.targets)?,
        })
    }

    fn inputs(&self, p: &OptimisationRun, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        p.run.inputs(ctx)
    }

    fn run(&self, p: &OptimisationRun, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        common::flush_env_notes();
        let arm = common::load_arm(ctx, &p.run.arm)?;
        if arm.n_joints() != 2 {
            return Err(StudyError::Unfit {
                key: "arm.env.joints".into(),
                reason: format!(
                    "optimisation needs a 2-joint setting, the arm has {} controlled joints",
                    arm.n_joints()
                ),
            });
        }
        let mut agent = Agent::start(arm, p.run.agent.clone(), ctx.seed)?;
        let targets = common::make_targets(&agent.arm, &p.run.targets, ctx.seed);
        let bounds: Vec<(f64, f64)> = agent.action_bounds().to_vec();
        let joints = common::joint_names(&agent.arm);
        let mut q = Queries {
            cost_floor: p.cost_floor,
            ..Queries::default()
        };
        for (k, t) in targets.iter().enumerate() {
            for it in 0..p.run.targets.iterations {
                let s = agent.arm.state();
                let goal = goal_state(t);
                let first_query = k == 0 && it == 0;
                // Dense grid over the action box (kept as a table for the first query, Fig. 4).
                let grid = first_query.then_some(&mut q.grid);
                let learned = agent.learned_model()?;
                let grid_min = cost_grid(learned, &s, &goal, &bounds, p, grid);
                // Same starts for both optimisers: the same seeded stream.
                let qseed = ctx
                    .seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add(q.queries as u64);
                let rprop = if first_query {
                    &p.rprop_recording
                } else {
                    &p.rprop
                };
                let select = |cfg| {
                    let mut rng = ChaCha8Rng::seed_from_u64(qseed);
                    select_action_checked(learned, &s, &goal, &bounds, cfg, None, &mut rng)
                };
                let r = select(rprop)?;
                let d = select(&p.gd)?;
                if first_query {
                    q.record_paths(&r);
                }
                q.add(k, it, grid_min, r.cost, d.cost);
                // Move on with the Rprop action, as the loop does (one greedy iteration).
                agent.go_to(t, 1, p.run.targets.tolerance())?;
            }
        }
        let mut out = q.finish(&joints);
        let budget = std::collections::BTreeMap::from([
            ("starts".to_string(), p.rprop.starts as f64),
            ("max_iters".to_string(), p.rprop.max_iters as f64),
            ("cost_floor".to_string(), p.cost_floor),
        ]);
        out.claim_params.insert("C4a".into(), budget.clone());
        out.claim_params.insert("C4b".into(), budget);
        out.trajectory = common::trajectory_table(
            &joints,
            &crate::agent::output_names(&joints),
            &agent.records,
        );
        Ok(out)
    }
}

/// The minimum of the action cost over a `grid_points`² grid of the action box; every grid
/// point is pushed onto `table` when one is given.
fn cost_grid(
    model: &crate::model::ForwardModel,
    s: &[f64],
    goal: &[f64],
    bounds: &[(f64, f64)],
    p: &OptimisationRun,
    mut table: Option<&mut Table>,
) -> f64 {
    let g = p.grid_points;
    let mut grid_min = f64::INFINITY;
    for i0 in 0..g {
        for i1 in 0..g {
            let a = [
                lerp(bounds[0], i0 as f64 / (g - 1) as f64),
                lerp(bounds[1], i1 as f64 / (g - 1) as f64),
            ];
            let c = action_cost(model, s, goal, &a, &p.rprop);
            grid_min = grid_min.min(c);
            if let Some(t) = table.as_deref_mut() {
                t.rows.push(vec![Cell::F(a[0]), Cell::F(a[1]), Cell::F(c)]);
            }
        }
    }
    grid_min
}

/// What the queries measured, and the tables of Fig. 4.
struct Queries {
    grid: Table,
    paths: Table,
    table: Table,
    ratios: Vec<f64>,
    ratio_worst: f64,
    /// The worst plain ratio over the onset queries (the first of each target).
    ratio_worst_onset: f64,
    /// C4a's floor (see [`OptimisationParams::cost_floor`]).
    cost_floor: f64,
    /// The worst relative excess (C4a).
    excess_worst: f64,
    excesses: Vec<f64>,
    sum_rprop: f64,
    sum_gd: f64,
    rprop_wins: usize,
    queries: usize,
}

impl Default for Queries {
    fn default() -> Self {
        Queries {
            grid: Table::default(),
            paths: Table::default(),
            table: Table {
                columns: [
                    "target",
                    "iteration",
                    "grid_min",
                    "rprop_cost",
                    "gd_cost",
                    "rprop_over_grid",
                    "rprop_excess",
                ]
                .map(String::from)
                .to_vec(),
                ..Table::default()
            },
            ratios: Vec::new(),
            ratio_worst: 0.0,
            ratio_worst_onset: 0.0,
            cost_floor: 1e-4,
            excess_worst: f64::NEG_INFINITY,
            excesses: Vec::new(),
            sum_rprop: 0.0,
            sum_gd: 0.0,
            rprop_wins: 0,
            queries: 0,
        }
    }
}

impl Queries {
    /// Each start's path of the first query (Fig. 4).
    fn record_paths(&mut self, r: &crate::control::Selection) {
        for (si, st) in r.starts.iter().enumerate() {
            for (ii, (a, c)) in st.path.iter().enumerate() {
                self.paths.rows.push(vec![
                    Cell::I(si as i64),
                    Cell::I(ii as i64),
                    Cell::F(a[0]),
                    Cell::F(a[1]),
                    Cell::F(*c),
                ]);
            }
        }
    }

    /// One query: the grid's minimum and the two optimisers' costs.
    fn add(&mut self, target: usize, iteration: usize, grid_min: f64, rprop: f64, gd: f64) {
        let ratio = rprop / grid_min.max(1e-12);
        self.ratio_worst = self.ratio_worst.max(ratio);
        if iteration == 0 {
            self.ratio_worst_onset = self.ratio_worst_onset.max(ratio);
        }
        self.ratios.push(ratio);
        let excess = relative_excess(rprop, grid_min, self.cost_floor);
        self.excess_worst = self.excess_worst.max(excess);
        self.excesses.push(excess);
        self.table.rows.push(vec![
            Cell::I(target as i64),
            Cell::I(iteration as i64),
            Cell::F(grid_min),
            Cell::F(rprop),
            Cell::F(gd),
            Cell::F(ratio),
            Cell::F(excess),
        ]);
        self.sum_rprop += rprop;
        self.sum_gd += gd;
        if rprop <= gd {
            self.rprop_wins += 1;
        }
        self.queries += 1;
    }

    /// The tables, metrics and claim values.
    fn finish(mut self, joints: &[String]) -> RunOutput {
        self.grid.columns = vec![
            format!("a.{}", joints[0]),
            format!("a.{}", joints[1]),
            "cost".into(),
        ];
        self.paths.columns = vec![
            "start".into(),
            "iter".into(),
            format!("a.{}", joints[0]),
            format!("a.{}", joints[1]),
            "cost".into(),
        ];
        let mut out = RunOutput::default();
        out.tables.insert("cost_grid".into(), self.grid);
        out.tables.insert("rprop_paths".into(), self.paths);
        out.tables.insert("queries".into(), self.table);
        let n = self.queries as f64;
        let gd_over_rprop = self.sum_gd / self.sum_rprop.max(1e-300);
        let m = &mut out.metrics;
        m.insert("queries".into(), n);
        // The plain ratio C_rprop / C_grid, worst over all queries and over each target's first.
        m.insert("rprop_over_grid_worst".into(), self.ratio_worst);
        m.insert("rprop_over_grid_worst_onset".into(), self.ratio_worst_onset);
        m.insert("rprop_excess_worst".into(), self.excess_worst);
        m.insert(
            "rprop_excess_mean".into(),
            crate::util::stats::mean(&self.excesses),
        );
        m.insert(
            "rprop_over_grid_mean".into(),
            crate::util::stats::mean(&self.ratios),
        );
        m.insert("rprop_cost_mean".into(), self.sum_rprop / n);
        m.insert("gd_cost_mean".into(), self.sum_gd / n);
        m.insert("gd_over_rprop_cost".into(), gd_over_rprop);
        m.insert("rprop_win_rate".into(), self.rprop_wins as f64 / n);
        out.claim_values.insert("C4a".into(), self.excess_worst);
        out.claim_values.insert("C4b".into(), gd_over_rprop);
        out
    }
}

/// C4a's measure of one query: Rprop's cost in excess of the grid minimum, relative to the grid
/// minimum but not below `floor`: `(rprop - grid_min) / max(grid_min, floor)`. Negative when
/// Rprop beats the grid (it searches between the grid points). With `floor = 0` and a zero grid
/// minimum: 0 when Rprop also finds 0, else infinite.
pub fn relative_excess(rprop: f64, grid_min: f64, floor: f64) -> f64 {
    let d = rprop - grid_min;
    let den = grid_min.max(floor);
    if den > 0.0 {
        d / den
    } else if d <= 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

fn lerp((lo, hi): (f64, f64), u: f64) -> f64 {
    lo + (hi - lo) * u
}

#[cfg(test)]
mod tests {
    use super::relative_excess;

    #[test]
    fn excess_is_relative_to_the_grid_minimum_above_the_floor() {
        // Above the floor: the old ratio's meaning (1.05 = 5% excess).
        assert!((relative_excess(1.05e-2, 1e-2, 1e-4) - 0.05).abs() < 1e-12);
        assert!((relative_excess(2e-3, 1e-3, 1e-4) - 1.0).abs() < 1e-12);
        // Below it: the excess is measured against the floor (the old C4a's worst query,
        // 4.0e-7 against 2.4e-7 rad², a ratio of 1.65, is an excess of 0.0016).
        assert!((relative_excess(4.0e-7, 2.4e-7, 1e-4) - 0.0016).abs() < 1e-12);
        // A miss of the floor's size near zero still fails.
        assert!(relative_excess(1.1e-4, 1e-6, 1e-4) > 0.05);
        // Rprop may beat the grid (it searches between the grid points).
        assert!(relative_excess(0.9, 1.0, 1e-4) < 0.0);
    }

    #[test]
    fn a_zero_floor_gives_the_plain_relative_excess() {
        assert!((relative_excess(4.0e-7, 2.0e-7, 0.0) - 1.0).abs() < 1e-12);
        assert_eq!(relative_excess(0.0, 0.0, 0.0), 0.0);
        assert_eq!(relative_excess(1e-9, 0.0, 0.0), f64::INFINITY);
    }
}
