//! The settings of RRT* ([`RrtStarConfig`]): limits, sampling, admissibility, the radius rule,
//! edge costs and the action selections the planner steers with.

use serde::{Deserialize, Serialize};

use super::PlanError;
use crate::control::SelectConfig;
use crate::util::{Checked, Validate};

/// Parameters of RRT* (PlanPathToGoal). Distances are in the [`Metric`](super::Metric) (metric units: rad for
/// positions, `sqrt(velocity_weight / position_weight)` s times rad/s for velocities).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RrtStarConfig {
    /// Tree size limit, root included (default: 200).
    pub max_nodes: usize,
    /// Iteration limit (samples drawn, accepted or not; default: 2000).
    pub max_iterations: usize,
    /// Redraws of a sample that violates a constraint before the iteration is given up (default: 20).
    pub sample_attempts: usize,
    /// Probability of sampling the goal itself (default: 0.1, a common RRT choice).
    pub goal_bias: f64,
    /// Concentration of samples near the goal along the start–goal axis: the axial coordinate is
    /// `t = 1 - (1 - U)^goal_density`; 1 = uniform, larger = denser near the goal (default: 2.0).
    pub goal_density: f64,
    /// Cross semi-axes of the sampling ellipsoid as a multiple of the axial semi-axis (default: 1.5;
    /// it must leave room for the velocities a move needs).
    pub ellipse_minor_ratio: f64,
    /// Smallest semi-axis of the ellipsoid, metric units (default: 0.05; used when start ≈ goal).
    pub ellipse_min_semi_axis: f64,
    /// Largest acceptable predictive variance of any output of an edge (default: 0.05, i.e. a
    /// standard deviation of about 0.22 rad or rad/s per control period).
    pub max_variance: f64,
    /// Goal tolerance on each joint position, rad (default: 0.01).
    pub goal_tolerance_pos: f64,
    /// Goal tolerance on each joint velocity, rad/s (default: 0.05).
    pub goal_tolerance_vel: f64,
    /// A new node within this metric distance of the goal tries a goal connection (module doc,
    /// step 6; default: 0.2).
    pub goal_connect_radius: f64,
    /// Most control periods of a goal connection (default: 10).
    pub goal_connect_steps: usize,
    /// Velocity weight of the goal connection's steering (default: 0.01; see the module doc).
    pub goal_connect_velocity_weight: f64,
    /// Multiplier of the k-nearest rule `k(n) = ceil(k_factor e (1 + 1/d) ln n)` (default: 1.0,
    /// [KF2011]).
    pub k_factor: f64,
    /// Cap on `k(n)` (default: 4; bounds the work per iteration, see the module doc).
    pub max_neighbours: usize,
    /// Largest metric distance between a re-steered arrival and the node it should reach, for
    /// choose-parent and rewiring (default: 0.01).
    pub rewire_tolerance: f64,
    /// Random starts of the action selection that extends the tree toward a sample (default: 1:
    /// the extension is an exploration heuristic, a good action suffices and the global minimum is
    /// not needed; the loop's SteerToState keeps `select.starts`. The plan time scales with the
    /// starts, `benches/` has the 5-joint case).
    pub extend_starts: usize,
    /// Random starts of the action selection used for choose-parent, rewiring and the goal
    /// connection (default: 1).
    pub rewire_starts: usize,
    /// Iteration budget per start of those cheaper selections (default: 10).
    pub rewire_max_iters: usize,
    /// Edge cost per control period (default: 1.0).
    pub time_weight: f64,
    /// Edge cost per unit of mean squared normalised action (default: 0.1).
    pub effort_weight: f64,
    /// Action selection that steers the tree's edges, and in the loop every step of a planned
    /// move (default: [`SelectConfig::default`], without the Gauss–Newton start that the loop's
    /// greedy steps add: a plan's waypoints are chosen under its no-overshoot constraint, and
    /// steering to them as the plan's edges were steered keeps the plan's prediction).
    pub select: SelectConfig,
}

impl Default for RrtStarConfig {
    fn default() -> Self {
        Self {
            max_nodes: 200,
            max_iterations: 2000,
            sample_attempts: 20,
            goal_bias: 0.1,
            goal_density: 2.0,
            ellipse_minor_ratio: 1.5,
            ellipse_min_semi_axis: 0.05,
            max_variance: 0.05,
            goal_tolerance_pos: 0.01,
            goal_tolerance_vel: 0.05,
            goal_connect_radius: 0.2,
            goal_connect_steps: 10,
            goal_connect_velocity_weight: 0.01,
            k_factor: 1.0,
            max_neighbours: 4,
            rewire_tolerance: 0.01,
            extend_starts: 1,
            rewire_starts: 1,
            rewire_max_iters: 10,
            time_weight: 1.0,
            effort_weight: 0.1,
            select: SelectConfig::default(),
        }
    }
}

impl RrtStarConfig {
    /// Rejects out-of-range values, naming the key.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |key: &str, reason: String| {
            Err(PlanError::InvalidConfig {
                key: key.into(),
                reason,
            })
        };
        if self.max_nodes < 1 {
            return bad("max_nodes", "must be >= 1".into());
        }
        use crate::util::limits::{self, over};
        let per = "an action selection each, per iteration";
        for (key, value, name, bound, why) in [
            (
                "max_nodes",
                self.max_nodes,
                "MAX_PLAN_NODES",
                limits::MAX_PLAN_NODES,
                "each iteration scans the tree",
            ),
            (
                "max_iterations",
                self.max_iterations,
                "MAX_PLAN_ITERATIONS",
                limits::MAX_PLAN_ITERATIONS,
                "an action selection each",
            ),
            (
                "sample_attempts",
                self.sample_attempts,
                "MAX_PLAN_REPEATS",
                limits::MAX_PLAN_REPEATS,
                "redraws per iteration",
            ),
            (
                "max_neighbours",
                self.max_neighbours,
                "MAX_PLAN_REPEATS",
                limits::MAX_PLAN_REPEATS,
                per,
            ),
            (
                "goal_connect_steps",
                self.goal_connect_steps,
                "MAX_PLAN_REPEATS",
                limits::MAX_PLAN_REPEATS,
                per,
            ),
            (
                "extend_starts",
                self.extend_starts,
                "MAX_SELECT_STARTS",
                limits::MAX_SELECT_STARTS,
                "a whole optimisation each, per extension",
            ),
            (
                "rewire_starts",
                self.rewire_starts,
                "MAX_SELECT_STARTS",
                limits::MAX_SELECT_STARTS,
                "a whole optimisation each, per re-steering",
            ),
            (
                "rewire_max_iters",
                self.rewire_max_iters,
                "MAX_SELECT_ITERS",
                limits::MAX_SELECT_ITERS,
                "one model evaluation each, per start",
            ),
        ] {
            if let Some(reason) = over(value, name, bound, why) {
                return bad(key, reason);
            }
        }
        // Zero would be run as one: refused rather than silently changed.
        for (key, value) in [
            ("extend_starts", self.extend_starts),
            ("rewire_starts", self.rewire_starts),
            ("rewire_max_iters", self.rewire_max_iters),
        ] {
            if value == 0 {
                return bad(key, "= 0: must be at least 1".into());
            }
        }
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return bad("goal_bias", format!("{} must be in [0, 1]", self.goal_bias));
        }
        for (key, v) in [
            ("goal_density", self.goal_density),
            ("ellipse_minor_ratio", self.ellipse_minor_ratio),
            ("ellipse_min_semi_axis", self.ellipse_min_semi_axis),
            ("max_variance", self.max_variance),
            ("goal_tolerance_pos", self.goal_tolerance_pos),
            ("goal_tolerance_vel", self.goal_tolerance_vel),
            ("goal_connect_radius", self.goal_connect_radius),
            (
                "goal_connect_velocity_weight",
                self.goal_connect_velocity_weight,
            ),
            ("k_factor", self.k_factor),
            ("rewire_tolerance", self.rewire_tolerance),
            ("time_weight", self.time_weight),
            ("effort_weight", self.effort_weight),
        ] {
            if v.is_nan() || v < 0.0 {
                return bad(key, format!("{v} must be >= 0"));
            }
        }
        if self.goal_density < 1.0 {
            return bad(
                "goal_density",
                format!("{} must be >= 1", self.goal_density),
            );
        }
        if self.time_weight <= 0.0 {
            return bad(
                "time_weight",
                "must be > 0 (the candidate pruning relies on it)".into(),
            );
        }
        if !(self.select.position_weight > 0.0 && self.select.velocity_weight > 0.0) {
            return bad(
                "select.position_weight",
                "planning needs both weights > 0 (they define its metric)".into(),
            );
        }
        if self.select.bounds != crate::control::ActionBounds::Paper {
            return bad(
                "select.bounds",
                "the planner steers inside the loop's action box: set `agent.select.bounds` instead (the planner follows it)".into(),
            );
        }
        self.select.validate().map_err(PlanError::from)
    }

    /// The keys that have no effect with these settings (relative to this section):
    /// `select.starts` and `select.record_paths` (every selection of the planner takes its starts
    /// from `extend_starts` or `rewire_starts` and records no paths), and what
    /// [`SelectConfig::inert`] lists under `select`.
    pub fn inert(&self) -> Vec<crate::util::Inert> {
        use crate::util::Inert;
        let mut out = vec![
            Inert::by(
                "select.starts",
                "extend_starts",
                "extensions run `extend_starts` random starts; choose-parent, rewiring and goal connections `rewire_starts`",
            ),
            Inert::unused(
                "select.record_paths",
                "the planner keeps no search paths",
            ),
        ];
        out.extend(Inert::all_under(self.select.inert(false), "select"));
        out
    }

    /// The action selections the planner steers with, derived from `select` once per plan:
    /// extending toward a sample (`extend_starts`), the cheaper re-steering of choose-parent and
    /// rewiring (`rewire_starts`, `rewire_max_iters`), and the goal connection (its velocity
    /// weight).
    pub(super) fn steering(&self) -> Result<Steering, PlanError> {
        let mut extend = self.select.clone();
        extend.record_paths = false;
        extend.starts = self.extend_starts;
        let mut cheap = self.select.clone();
        cheap.starts = self.rewire_starts;
        cheap.max_iters = self.rewire_max_iters;
        cheap.record_paths = false;
        let mut connect = cheap.clone();
        connect.velocity_weight = self.goal_connect_velocity_weight;
        Ok(Steering {
            extend: extend.checked()?,
            cheap: cheap.checked()?,
            connect: connect.checked()?,
        })
    }

    /// `k(n)` of the radius rule.
    pub fn neighbours(&self, n: usize, d: usize) -> usize {
        let n = n.max(2) as f64;
        let k =
            (self.k_factor * std::f64::consts::E * (1.0 + 1.0 / d.max(1) as f64) * n.ln()).ceil();
        (k as usize).min(self.max_neighbours)
    }
}

impl Validate for RrtStarConfig {
    type Error = PlanError;
    fn validate(&self) -> Result<(), PlanError> {
        RrtStarConfig::validate(self)
    }
}

/// The checked action-selection settings of one plan ([`RrtStarConfig::steering`]).
pub(super) struct Steering {
    pub(super) extend: Checked<SelectConfig>,
    pub(super) cheap: Checked<SelectConfig>,
    pub(super) connect: Checked<SelectConfig>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_rule_is_k_nearest_capped() {
        let cfg = RrtStarConfig {
            max_neighbours: 100,
            ..Default::default()
        };
        // k(n) = ceil(e (1 + 1/d) ln n): d = 10, n = 100 -> ceil(2.990 * 4.605) = 14.
        assert_eq!(cfg.neighbours(100, 10), 14);
        assert!(cfg.neighbours(1000, 10) > cfg.neighbours(100, 10));
        assert_eq!(RrtStarConfig::default().neighbours(1000, 10), 4);
    }

    #[test]
    fn validate_names_the_key() {
        assert!(RrtStarConfig::default().validate().is_ok());
        for (cfg, key) in [
            (
                RrtStarConfig {
                    goal_bias: 1.5,
                    ..Default::default()
                },
                "goal_bias",
            ),
            (
                RrtStarConfig {
                    goal_density: 0.5,
                    ..Default::default()
                },
                "goal_density",
            ),
            (
                RrtStarConfig {
                    max_variance: f64::NAN,
                    ..Default::default()
                },
                "max_variance",
            ),
            (
                RrtStarConfig {
                    time_weight: 0.0,
                    ..Default::default()
                },
                "time_weight",
            ),
            (
                RrtStarConfig {
                    max_nodes: 0,
                    ..Default::default()
                },
                "max_nodes",
            ),
        ] {
            let e = cfg.validate().expect_err(key).to_string();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn configs_roundtrip_through_toml_and_reject_unknown_keys() {
        let cfg = RrtStarConfig::default();
        let text = toml::to_string(&cfg).expect("serialise");
        let back: RrtStarConfig = toml::from_str(&text).expect("deserialise");
        assert_eq!(back.max_nodes, cfg.max_nodes);
        assert_eq!(back.select.starts, 3);
        let partial: RrtStarConfig =
            toml::from_str("max_nodes = 50\n[select]\nstarts = 5\n").expect("partial");
        assert_eq!(
            (
                partial.max_nodes,
                partial.select.starts,
                partial.select.max_iters
            ),
            (50, 5, 20)
        );
        assert!(toml::from_str::<RrtStarConfig>("max_node = 50\n").is_err());
        let sel: SelectConfig =
            toml::from_str("optimizer = \"gradient_descent\"\n").expect("select");
        assert_eq!(
            sel.optimizer,
            crate::control::OptimizerKind::GradientDescent
        );
    }
}
