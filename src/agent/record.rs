//! What the loop records per iteration ([`Record`]).

use serde::{Deserialize, Serialize};

/// What the loop was doing in an iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Motor babbling (random actions, no target).
    Babble,
    /// Greedy one-step control toward the target.
    Control,
    /// Following an RRT* plan.
    Plan,
}

impl Phase {
    /// The name written in `trajectory.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Babble => "babble",
            Phase::Control => "control",
            Phase::Plan => "plan",
        }
    }
}

/// One iteration of the loop.
#[derive(Debug, Clone)]
pub struct Record {
    /// Robot (simulated) time at the end of the iteration, s.
    pub time: f64,
    /// What the loop was doing.
    pub phase: Phase,
    /// Joint positions after the action, per controlled joint.
    pub q: Vec<f64>,
    /// Joint velocities after the action.
    pub qd: Vec<f64>,
    /// The commanded action (torque) held over the period.
    pub tau: Vec<f64>,
    /// Target position per joint (NaN while babbling).
    pub target: Vec<f64>,
    /// The model's predicted `q` after the action (NaN while babbling).
    pub pred_q: Vec<f64>,
    /// The model's predicted `qd` after the action.
    pub pred_qd: Vec<f64>,
    /// Prediction error: the largest absolute error over the state components (NaN while
    /// babbling).
    pub pred_err: f64,
    /// Training samples, summed over the output GPs divided by the number of outputs.
    pub model_size: f64,
    /// Samples added so far (summed over outputs).
    pub added: usize,
    /// Samples replaced so far (summed over outputs).
    pub replaced: usize,
    /// Inputs kept per output by relevance determination.
    pub kept: Vec<usize>,
    /// Payload in the gripper during the iteration, kg.
    pub payload_kg: f64,
    /// Wall time of Algorithm 2's sample update, s.
    pub update_s: f64,
    /// Wall time of the hyperparameter refit, s.
    pub refit_s: f64,
    /// Wall time of action selection, s.
    pub select_s: f64,
    /// Wall time of planning in this iteration, s (0 when it did not plan).
    pub plan_s: f64,
    /// The cost the search minimised (`agent.select.cost`: Eq. (6) at the model's mean, or its
    /// expectation) at the chosen action (NaN while babbling).
    pub cost_pred: f64,
    /// With `diagnose_true_best`: the action the same search finds on the simulator from the
    /// same state, its cost on the simulator, and the model's predicted cost of it (empty / NaN
    /// otherwise).
    pub true_best: Option<TrueBest>,
}

/// The simulator's answer to one decision of the learned loop (see
/// [`AgentConfig::diagnose_true_best`](super::AgentConfig::diagnose_true_best)).
#[derive(Debug, Clone)]
pub struct TrueBest {
    /// The action the search finds on the simulator.
    pub action: Vec<f64>,
    /// Its cost on the simulator.
    pub cost_true: f64,
    /// Its cost as the learned model predicts it (the kind the loop's search minimises).
    pub cost_pred: f64,
}

impl Record {
    /// The decision time of the real-time claim: update + refit + selection, s.
    pub fn decide_s(&self) -> f64 {
        self.update_s + self.refit_s + self.select_s
    }
}
