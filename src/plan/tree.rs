//! The planner's tree (an arena of nodes) and the returned plan.

use serde::{Deserialize, Serialize};

/// One node of the RRT* tree: a state reached by one control period from its parent.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TreeNode {
    /// The state `S = [q, qdot]`: exactly the model's mean prediction from the parent's state
    /// with `action` (the root: the start state).
    pub state: Vec<f64>,
    /// Parent node id (`None` for the root).
    pub parent: Option<usize>,
    /// Action applied at the parent to reach this node (empty for the root).
    pub action: Vec<f64>,
    /// Cost from the root: the sum of the edge costs along the path.
    pub cost: f64,
    /// Largest predictive variance of the edge into this node (0 for the root).
    pub variance: f64,
    /// Cost of the edge from the parent (0 for the root).
    pub edge_cost: f64,
    /// Children ids.
    pub children: Vec<usize>,
}

/// Counters of one planning run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PlanStats {
    /// Iterations (samples drawn, accepted or not).
    pub iterations: usize,
    /// Samples rejected by a constraint.
    pub rejected_samples: usize,
    /// Extensions rejected for their variance.
    pub rejected_variance: usize,
    /// Extensions rejected by a constraint.
    pub rejected_constraint: usize,
    /// New nodes that took a parent other than the nearest node.
    pub parent_changes: usize,
    /// Rewires of existing nodes.
    pub rewires: usize,
    /// Rewires undone because the re-predicted subtree became inadmissible.
    pub rejected_rewires: usize,
    /// Successful goal connections (0 or 1).
    pub connections: usize,
    /// Goal connections tried and given up.
    pub failed_connections: usize,
    /// Calls of action selection (steering).
    pub steers: usize,
    /// Model evaluations (objective evaluations of the steering plus one mean/variance
    /// prediction per steer and per re-predicted node): the load-independent measure of the work.
    pub model_evals: usize,
}

/// The result of [`super::plan`]: the best path and the whole tree (for [Paper] Fig. 8).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plan {
    /// Node ids from the root (`path[0] == 0`) to the end node.
    pub path: Vec<usize>,
    /// Every node of the tree; node 0 is the root (the start state).
    pub tree: Vec<TreeNode>,
    /// Whether the end node is within the goal tolerances.
    pub reached_goal: bool,
    /// Counters.
    pub stats: PlanStats,
}

impl Plan {
    /// The states to steer to, in order: the path's states after the root (the root is the
    /// current state). Empty if the start is already at the goal.
    pub fn waypoints(&self) -> Vec<Vec<f64>> {
        self.path
            .iter()
            .skip(1)
            .map(|&i| self.tree[i].state.clone())
            .collect()
    }

    /// The planned actions, one per waypoint: `actions()[k]` drives `path[k]` to `path[k + 1]`.
    pub fn actions(&self) -> Vec<Vec<f64>> {
        self.path
            .iter()
            .skip(1)
            .map(|&i| self.tree[i].action.clone())
            .collect()
    }

    /// The end node of the path.
    pub fn end(&self) -> &TreeNode {
        &self.tree[*self.path.last().unwrap_or(&0)]
    }

    /// The path's cost (the end node's cost).
    pub fn cost(&self) -> f64 {
        self.end().cost
    }
}
