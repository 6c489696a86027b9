//! RRT* over the state space with the learned model as the steering function ([Paper]
//! Sec. III-C, IV-F; [KF2011]).
//!
//! # The algorithm
//! The tree is rooted at the current state. Each iteration:
//! 1. **Sample** `S_rand` from the [`EllipsoidSampler`] (ellipsoid spanned by start and goal,
//!    denser near the goal); a sample violating a constraint is rejected (and redrawn, up to
//!    `sample_attempts` times).
//! 2. **Nearest** node under the [`Metric`] `d(x, y) = sqrt(sum_i w_i (x_i - y_i)^2)`, `w` the
//!    diagonal of the steering cost's `W` (positions 1, velocities 0.1): the squared metric is the
//!    cost that SteerToState minimises, so the nearest node is the one the sample is cheapest to
//!    steer toward when the action does nothing.
//! 3. **Steer**: action selection
//!    ([`select_action_checked`](crate::control::select_action_checked)) from the nearest node
//!    toward `S_rand` (one control period per edge); the model's mean gives `S_new`. It is kept
//!    only if the largest predictive variance is at most `max_variance` and `S_new` satisfies
//!    every constraint.
//! 4. **Choose parent** among the `k` nearest nodes of `S_new` (the radius rule below): a candidate
//!    `j` is re-steered toward `S_new`; if its predicted arrival is within `rewire_tolerance` of
//!    `S_new` (metric units), obeys the variance bound and the constraints, and gives a lower
//!    cost, it becomes the parent and the node's state becomes *that* arrival (so a new node's state
//!    is always exactly the model's prediction from its parent with its action).
//! 5. **Rewire**: each near node `j` is re-steered from `S_new` toward its own state; if the
//!    arrival is within `rewire_tolerance`, admissible, and `cost(S_new) + edge < cost(j)`, `j`
//!    takes `S_new` as parent and its subtree's costs drop by the difference. Its state is kept
//!    (its children's edges start from it), so after a rewire a node's state is within
//!    `rewire_tolerance` of the model's prediction from its parent. The loop re-steers to every
//!    waypoint anyway, which absorbs that difference. Rewiring never raises a cost.
//! 6. **Goal**: if `S_new` is within the goal tolerances, stop. Otherwise, if it is within
//!    `goal_connect_radius` of the goal, try to *connect*: steer greedily toward the goal for up to
//!    `goal_connect_steps` control periods (each step an action selection toward the goal, each
//!    arrival admissible); if an arrival is within the tolerances, the chain's nodes join the tree
//!    and the search stops, otherwise the chain is discarded. The connection steers with the
//!    velocity weight `goal_connect_velocity_weight` instead of `select.velocity_weight`: with the
//!    paper's 0.1 a one-step greedy approach closes only ~10% of the remaining position error per
//!    period at a 0.1 s period (the optimum trades `(e + dt v)^2` against `0.1 v^2`), so the last
//!    0.05 rad would take ~40 periods; with 0.01 it halves the error each period while the speed
//!    stays proportional to the error, so it still brakes before the goal.
//!
//! The search also stops at `max_nodes` nodes or `max_iterations` iterations; the path then ends at
//! the node nearest the goal (`reached_goal == false`).
//!
//! # Radius rule
//! The near set is the `k(n)` nearest nodes, `k(n) = ceil(k_factor * e (1 + 1/d) ln n)`, capped at
//! `max_neighbours` (`n` the tree size, `d` the state dimension). This is the k-nearest form of
//! RRT* ([KF2011] Sec. 3.3 and Thm. 38, OMPL's `k_rrt = e (1 + 1/d)`), which keeps asymptotic
//! optimality for `k_factor >= 1`, and is preferred here over the ball form
//! `r(n) = gamma (log n / n)^(1/d)` because in `d = 10` that radius barely shrinks over a few
//! hundred nodes, while the work per iteration must stay bounded: each neighbour costs an action
//! selection (the dominant cost), so the cap bounds it at `2 * max_neighbours + 2` selections per
//! iteration. Candidates that cannot win are skipped without steering, since every edge costs at
//! least `time_weight` (a parent `j` needs `cost(j) + time_weight < cost(S_new)`, a rewire needs
//! `cost(S_new) + time_weight < cost(j)`); this also excludes every ancestor of `S_new` from the
//! rewire, so no cycle can form (checked again explicitly).
//!
//! # Edge cost
//! `edge = time_weight + effort_weight * mean_j u_j^2`, `u_j = (a_j - c_j) / h_j` the action
//! normalised to `[-1, 1]` by its box: one control period of time plus the normalised effort.
//! With the defaults the path cost is the number of control periods plus a tie-breaking effort
//! term (a minimum-time plan that prefers gentler torques).

//!
//! # Notes and deviations
//! - **Deviation from [Paper]:** the paper does not say how the tree reaches the goal exactly;
//!   the greedy goal connection (step 6) is ours. Without it, hitting a 10-D goal box of
//!   0.01 rad x 0.05 rad/s with one-period edges from random growth took the whole 200-node budget
//!   and failed on 5 joints (tests/control.rs, before the connection was added).
//! - Like the paper (Sec. III-C, "when the goal state can be reached ... the optimal path ... is
//!   computed"), the search stops at the first goal connection; the tree is not refined further.
//! - In a dynamics tree with one-period edges, choose-parent and rewiring rarely succeed once the
//!   state has more dimensions than the action: from another node, one action (n-D) reaches a 2n-D
//!   state only by coincidence. In tests/control.rs: a few parent changes and rewires in
//!   1-joint trees, almost none on 5 joints. They are kept (RRT* by the book, and cheap thanks to
//!   the pruning above), but most of the path quality comes from the sampler and the connection.
//! - Everything is sequential and uses only `rng`, so a seed gives the same tree bit for bit
//!   (`rrt_star_is_deterministic_for_a_seed`).

use rand::Rng;

use super::config::{RrtStarConfig, Steering};
use super::constraints::{first_violated, Constraint};
use super::sampler::{EllipsoidSampler, SamplerParams};
use super::tree::{Plan, PlanStats, TreeNode};
use super::PlanError;
use crate::control::{select_action_checked, SelectConfig};
use crate::dynamics::Dynamics;
use crate::util::work::{Work, WorkReporter};
use crate::util::{Checked, Validate};

/// The planner's metric: `d(x, y) = sqrt(sum_i w_i (x_i - y_i)^2)`, `w` the steering weights.
#[derive(Debug, Clone)]
pub struct Metric {
    /// The weights.
    pub w: Vec<f64>,
}

impl Metric {
    /// Squared distance.
    #[inline]
    pub fn dist2(&self, x: &[f64], y: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..x.len() {
            let e = x[i] - y[i];
            s += self.w[i] * e * e;
        }
        s
    }

    /// Distance.
    #[inline]
    pub fn dist(&self, x: &[f64], y: &[f64]) -> f64 {
        self.dist2(x, y).sqrt()
    }
}

/// Whether `state` is within the goal tolerances of `goal`.
pub fn in_goal(state: &[f64], goal: &[f64], tol_pos: f64, tol_vel: f64) -> bool {
    let nq = state.len() / 2;
    (0..state.len()).all(|i| (state[i] - goal[i]).abs() <= if i < nq { tol_pos } else { tol_vel })
}

struct Planner<'a, D: Dynamics + ?Sized> {
    model: &'a D,
    start: &'a [f64],
    goal: &'a [f64],
    bounds: &'a [(f64, f64)],
    constraints: &'a [Box<dyn Constraint>],
    cfg: &'a RrtStarConfig,
    metric: Metric,
    tree: Vec<TreeNode>,
    stats: PlanStats,
}

/// A steering result that passed the admissibility checks.
struct Edge {
    action: Vec<f64>,
    arrival: Vec<f64>,
    variance: f64,
    cost: f64,
}

impl<D: Dynamics + ?Sized> Planner<'_, D> {
    fn edge_cost(&self, a: &[f64]) -> f64 {
        let mut e = 0.0;
        for (x, &(lo, hi)) in a.iter().zip(self.bounds) {
            let h = 0.5 * (hi - lo);
            if h > 0.0 {
                let u = (x - 0.5 * (lo + hi)) / h;
                e += u * u;
            }
        }
        let m = a.len().max(1) as f64;
        self.cfg.time_weight + self.cfg.effort_weight * e / m
    }

    /// Steers from `from` toward `to`; `None` if the arrival is inadmissible.
    fn steer(
        &mut self,
        from: usize,
        to: &[f64],
        cfg: &Checked<SelectConfig>,
        rng: &mut impl Rng,
    ) -> Result<Option<Edge>, PlanError> {
        self.stats.steers += 1;
        let sel = select_action_checked(
            self.model,
            &self.tree[from].state,
            to,
            self.bounds,
            cfg,
            None,
            rng,
        )?;
        self.stats.model_evals += sel.iterations + 1;
        let variance = sel.predicted_var.iter().cloned().fold(0.0, f64::max);
        if (variance.is_nan() || variance > self.cfg.max_variance)
            || sel.predicted_state.iter().any(|v| !v.is_finite())
        {
            self.stats.rejected_variance += 1;
            return Ok(None);
        }
        if first_violated(
            self.constraints,
            self.start,
            self.goal,
            &sel.predicted_state,
        )
        .is_some()
        {
            self.stats.rejected_constraint += 1;
            return Ok(None);
        }
        let cost = self.edge_cost(&sel.action);
        Ok(Some(Edge {
            action: sel.action,
            arrival: sel.predicted_state,
            variance,
            cost,
        }))
    }

    fn nearest(&self, x: &[f64]) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, n) in self.tree.iter().enumerate() {
            let d = self.metric.dist2(&n.state, x);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// The `k` nearest nodes of `x` (ties by id), excluding `exclude`.
    fn k_nearest(&self, x: &[f64], k: usize, exclude: usize) -> Vec<usize> {
        let mut d: Vec<(f64, usize)> = self
            .tree
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != exclude)
            .map(|(i, n)| (self.metric.dist2(&n.state, x), i))
            .collect();
        d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        d.into_iter().take(k).map(|(_, i)| i).collect()
    }

    fn is_ancestor(&self, anc: usize, mut node: usize) -> bool {
        while let Some(p) = self.tree[node].parent {
            if p == anc {
                return true;
            }
            node = p;
        }
        false
    }

    fn add_node(&mut self, parent: usize, e: Edge) -> usize {
        let id = self.tree.len();
        let cost = self.tree[parent].cost + e.cost;
        self.tree.push(TreeNode {
            state: e.arrival,
            parent: Some(parent),
            action: e.action,
            cost,
            variance: e.variance,
            edge_cost: e.cost,
            children: Vec::new(),
        });
        self.tree[parent].children.push(id);
        id
    }

    /// Re-parents `node` under `parent` with edge `e`: the node moves to the edge's arrival and
    /// its subtree is re-predicted open loop (each descendant from its parent's new state with its
    /// own stored action), so every state stays exactly the model's prediction. If any re-predicted
    /// state is inadmissible (variance, constraints, non-finite) nothing changes and `false` is
    /// returned. Costs of the subtree drop by the same amount (edge costs depend on actions only).
    fn reparent(&mut self, node: usize, parent: usize, e: Edge) -> bool {
        let ns = self.model.state_dim();
        let (mut mean, mut var) = (vec![0.0; ns], vec![0.0; ns]);
        // (id, new state, new variance), in BFS order from `node`.
        let mut moved: Vec<(usize, Vec<f64>, f64)> = vec![(node, e.arrival.clone(), e.variance)];
        let mut k = 0;
        while k < moved.len() {
            let (id, ref st, _) = moved[k];
            let st = st.clone();
            for &c in &self.tree[id].children {
                self.model
                    .predict_mean_var(&st, &self.tree[c].action, &mut mean, &mut var);
                self.stats.model_evals += 1;
                let x: Vec<f64> = st.iter().zip(&mean).map(|(a, b)| a + b).collect();
                let v = var.iter().cloned().fold(0.0, f64::max);
                if (v.is_nan() || v > self.cfg.max_variance)
                    || x.iter().any(|z| !z.is_finite())
                    || first_violated(self.constraints, self.start, self.goal, &x).is_some()
                {
                    return false;
                }
                moved.push((c, x, v));
            }
            k += 1;
        }
        if let Some(old) = self.tree[node].parent {
            self.tree[old].children.retain(|&c| c != node);
        }
        let new_cost = self.tree[parent].cost + e.cost;
        let delta = new_cost - self.tree[node].cost;
        {
            let n = &mut self.tree[node];
            n.parent = Some(parent);
            n.action = e.action;
            n.edge_cost = e.cost;
            n.cost = new_cost;
        }
        self.tree[parent].children.push(node);
        for (i, (id, st, v)) in moved.into_iter().enumerate() {
            let n = &mut self.tree[id];
            n.state = st;
            n.variance = v;
            if i > 0 {
                n.cost += delta;
            }
        }
        true
    }

    /// Greedy connection from `from` to the goal (module doc, step 6): the goal node's id if the
    /// chain reached the goal tolerances within `goal_connect_steps` periods and the node limit.
    fn connect(
        &mut self,
        from: usize,
        cfg: &Checked<SelectConfig>,
        rng: &mut impl Rng,
    ) -> Result<Option<usize>, PlanError> {
        let (tp, tv) = (self.cfg.goal_tolerance_pos, self.cfg.goal_tolerance_vel);
        let room = self.cfg.max_nodes.saturating_sub(self.tree.len());
        let mut chain: Vec<Edge> = Vec::new();
        let mut state = self.tree[from].state.clone();
        for _ in 0..self.cfg.goal_connect_steps.min(room) {
            self.stats.steers += 1;
            let sel =
                select_action_checked(self.model, &state, self.goal, self.bounds, cfg, None, rng)?;
            self.stats.model_evals += sel.iterations + 1;
            let variance = sel.predicted_var.iter().cloned().fold(0.0, f64::max);
            if (variance.is_nan() || variance > self.cfg.max_variance)
                || sel.predicted_state.iter().any(|v| !v.is_finite())
                || first_violated(
                    self.constraints,
                    self.start,
                    self.goal,
                    &sel.predicted_state,
                )
                .is_some()
            {
                return Ok(None);
            }
            let cost = self.edge_cost(&sel.action);
            state.clone_from(&sel.predicted_state);
            chain.push(Edge {
                action: sel.action,
                arrival: sel.predicted_state,
                variance,
                cost,
            });
            if in_goal(&state, self.goal, tp, tv) {
                let mut parent = from;
                for e in chain {
                    parent = self.add_node(parent, e);
                }
                self.stats.connections += 1;
                return Ok(Some(parent));
            }
        }
        self.stats.failed_connections += 1;
        Ok(None)
    }

    fn backtrack(&self, end: usize) -> Vec<usize> {
        let mut path = vec![end];
        let mut n = end;
        while let Some(p) = self.tree[n].parent {
            path.push(p);
            n = p;
        }
        path.reverse();
        path
    }
}

/// PlanPathToGoal ([Paper] Sec. III-C): RRT* from `start` toward `goal` with `model` as the
/// one-period steering function and actions in `bounds`. Deterministic for a given `rng` state.
///
/// Returns the path (root to the goal node, or to the node nearest the goal if the limits were hit
/// first) and the whole tree. Errors: dimension mismatch, invalid config, a goal that violates a
/// constraint (no plan could be admissible). The root itself is not checked (the arm is where it
/// is).
pub fn plan<D: Dynamics + ?Sized>(
    model: &D,
    start: &[f64],
    goal: &[f64],
    bounds: &[(f64, f64)],
    constraints: &[Box<dyn Constraint>],
    cfg: &RrtStarConfig,
    rng: &mut impl Rng,
) -> Result<Plan, PlanError> {
    let cfg = cfg.clone().checked()?;
    plan_checked(model, start, goal, bounds, constraints, &cfg, rng)
}

/// [`plan`] with settings the caller checked once (the loop replans with the same settings).
pub fn plan_checked<D: Dynamics + ?Sized>(
    model: &D,
    start: &[f64],
    goal: &[f64],
    bounds: &[(f64, f64)],
    constraints: &[Box<dyn Constraint>],
    cfg: &Checked<RrtStarConfig>,
    rng: &mut impl Rng,
) -> Result<Plan, PlanError> {
    plan_checked_reporting(model, start, goal, bounds, constraints, cfg, rng, None)
}

/// [`plan_checked`], reporting each iteration to `work` ([`Work::Plan`]).
#[allow(clippy::too_many_arguments)]
pub fn plan_checked_reporting<D: Dynamics + ?Sized>(
    model: &D,
    start: &[f64],
    goal: &[f64],
    bounds: &[(f64, f64)],
    constraints: &[Box<dyn Constraint>],
    cfg: &Checked<RrtStarConfig>,
    rng: &mut impl Rng,
    work: Option<&WorkReporter>,
) -> Result<Plan, PlanError> {
    let cfg: &RrtStarConfig = cfg;
    check_inputs(model, start, goal, bounds, constraints)?;
    let steering = cfg.steering()?;
    let mut p = Planner::new(model, start, goal, bounds, constraints, cfg);
    let mut sampler = EllipsoidSampler::new(
        start,
        goal,
        &p.metric.w,
        SamplerParams {
            goal_bias: cfg.goal_bias,
            goal_density: cfg.goal_density,
            minor_ratio: cfg.ellipse_minor_ratio,
            min_semi_axis: cfg.ellipse_min_semi_axis,
        },
    );
    let mut goal_node = p.in_goal(start).then_some(0);
    let mut x_rand = vec![0.0; start.len()];
    while goal_node.is_none()
        && p.tree.len() < cfg.max_nodes
        && p.stats.iterations < cfg.max_iterations
    {
        p.stats.iterations += 1;
        if let Some(w) = work {
            w.report(&Work::Plan {
                iteration: p.stats.iterations,
                of: cfg.max_iterations,
            });
        }
        // 1. Sample (reject constraint violations).
        if !p.sample(&mut sampler, rng, &mut x_rand) {
            continue;
        }
        // 2-4. Nearest, steer, choose the parent among the k nearest of S_new.
        let Some((new, near_set)) = p.extend(&x_rand, &steering, rng)? else {
            continue;
        };
        // 5. Rewire the near nodes through S_new.
        p.rewire(new, &near_set, &steering.cheap, rng)?;
        // 6. Goal.
        if p.in_goal(&p.tree[new].state) {
            goal_node = Some(new);
        } else if p.metric.dist(&p.tree[new].state, goal) <= cfg.goal_connect_radius {
            goal_node = p.connect(new, &steering.connect, rng)?;
        }
    }
    Ok(p.finish(goal_node))
}

/// The dimensions of the inputs, and a goal that some constraint rules out.
fn check_inputs<D: Dynamics + ?Sized>(
    model: &D,
    start: &[f64],
    goal: &[f64],
    bounds: &[(f64, f64)],
    constraints: &[Box<dyn Constraint>],
) -> Result<(), PlanError> {
    let (ns, na) = (model.state_dim(), model.action_dim());
    for (what, expected, got) in [
        ("start", ns, start.len()),
        ("goal", ns, goal.len()),
        ("bounds", na, bounds.len()),
    ] {
        if expected != got {
            return Err(PlanError::DimensionMismatch {
                what: what.into(),
                expected,
                got,
            });
        }
    }
    if let Some(c) = first_violated(constraints, start, goal, goal) {
        return Err(PlanError::GoalViolatesConstraint {
            name: c.name().to_string(),
        });
    }
    Ok(())
}

impl<'a, D: Dynamics + ?Sized> Planner<'a, D> {
    /// A tree holding only the root, `start`.
    fn new(
        model: &'a D,
        start: &'a [f64],
        goal: &'a [f64],
        bounds: &'a [(f64, f64)],
        constraints: &'a [Box<dyn Constraint>],
        cfg: &'a RrtStarConfig,
    ) -> Self {
        Planner {
            model,
            start,
            goal,
            bounds,
            constraints,
            cfg,
            metric: Metric {
                w: cfg.select.weights(start.len()),
            },
            tree: vec![TreeNode {
                state: start.to_vec(),
                parent: None,
                action: Vec::new(),
                cost: 0.0,
                variance: 0.0,
                edge_cost: 0.0,
                children: Vec::new(),
            }],
            stats: PlanStats::default(),
        }
    }

    fn in_goal(&self, state: &[f64]) -> bool {
        in_goal(
            state,
            self.goal,
            self.cfg.goal_tolerance_pos,
            self.cfg.goal_tolerance_vel,
        )
    }

    /// Step 1: draws into `x_rand` until a sample satisfies the constraints, at most
    /// `sample_attempts` times; false if none did.
    fn sample(
        &mut self,
        sampler: &mut EllipsoidSampler,
        rng: &mut impl Rng,
        x_rand: &mut [f64],
    ) -> bool {
        for _ in 0..self.cfg.sample_attempts.max(1) {
            sampler.sample(rng, x_rand);
            if first_violated(self.constraints, self.start, self.goal, x_rand).is_none() {
                return true;
            }
            self.stats.rejected_samples += 1;
        }
        false
    }

    /// Steps 2-4: steers the nearest node toward `x_rand`, then lets the `k` nearest nodes of the
    /// arrival compete as its parent; adds the node. Returns it with its near set (for the
    /// rewire), or None if the arrival is inadmissible.
    fn extend(
        &mut self,
        x_rand: &[f64],
        steering: &Steering,
        rng: &mut impl Rng,
    ) -> Result<Option<(usize, Vec<usize>)>, PlanError> {
        let near = self.nearest(x_rand);
        let Some(mut best) = self.steer(near, x_rand, &steering.extend, rng)? else {
            return Ok(None);
        };
        let mut best_parent = near;
        let mut best_cost = self.tree[near].cost + best.cost;
        let target = best.arrival.clone();
        let k = self.cfg.neighbours(self.tree.len() + 1, self.start.len());
        let near_set = self.k_nearest(&target, k, near);
        for &j in &near_set {
            if self.tree[j].cost + self.cfg.time_weight >= best_cost {
                continue;
            }
            if let Some(e) = self.steer(j, &target, &steering.cheap, rng)? {
                let c = self.tree[j].cost + e.cost;
                if self.metric.dist(&e.arrival, &target) <= self.cfg.rewire_tolerance
                    && c < best_cost
                {
                    best_cost = c;
                    best_parent = j;
                    best = e;
                }
            }
        }
        if best_parent != near {
            self.stats.parent_changes += 1;
        }
        Ok(Some((self.add_node(best_parent, best), near_set)))
    }

    /// Step 5: each near node that `new` could reach more cheaply takes it as parent.
    fn rewire(
        &mut self,
        new: usize,
        near_set: &[usize],
        cheap: &Checked<SelectConfig>,
        rng: &mut impl Rng,
    ) -> Result<(), PlanError> {
        let parent = self.tree[new].parent;
        for &j in near_set {
            if Some(j) == parent
                || self.tree[new].cost + self.cfg.time_weight >= self.tree[j].cost
                || self.is_ancestor(j, new)
            {
                continue;
            }
            let to = self.tree[j].state.clone();
            if let Some(e) = self.steer(new, &to, cheap, rng)? {
                let c = self.tree[new].cost + e.cost;
                if self.metric.dist(&e.arrival, &to) <= self.cfg.rewire_tolerance
                    && c < self.tree[j].cost
                {
                    if self.reparent(j, new, e) {
                        self.stats.rewires += 1;
                    } else {
                        self.stats.rejected_rewires += 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// The plan: the path to the goal node, or to the node nearest the goal (ties: the cheaper).
    fn finish(self, goal_node: Option<usize>) -> Plan {
        let (end, reached_goal) = match goal_node {
            Some(g) => (g, true),
            None => {
                let mut best = (f64::INFINITY, f64::INFINITY, 0);
                for (i, n) in self.tree.iter().enumerate() {
                    let d = self.metric.dist2(&n.state, self.goal);
                    if d < best.0 || (d == best.0 && n.cost < best.1) {
                        best = (d, n.cost, i);
                    }
                }
                (best.2, false)
            }
        };
        let path = self.backtrack(end);
        Plan {
            path,
            tree: self.tree,
            reached_goal,
            stats: self.stats,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_and_goal_test() {
        let m = Metric { w: vec![1.0, 0.1] };
        assert!((m.dist(&[0.0, 0.0], &[0.3, 1.0]) - (0.09f64 + 0.1).sqrt()).abs() < 1e-12);
        assert!(in_goal(&[0.505, 0.04], &[0.5, 0.0], 0.01, 0.05));
        assert!(!in_goal(&[0.505, 0.06], &[0.5, 0.0], 0.01, 0.05));
    }
}
