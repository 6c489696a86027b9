//! What a move to one target came to ([`MoveOutcome`]): iterations, settling and overshoot.

use crate::plan::Plan;

use super::{Agent, Record};

/// What happened while moving to one target.
#[derive(Debug, Clone)]
pub struct MoveOutcome {
    /// Index of the first record of this move in [`Agent::records`].
    pub first_record: usize,
    /// Number of iterations spent.
    pub iterations: usize,
    /// Iterations until every joint was within `tolerance` of the target and stayed there until
    /// the end of the move (None: never settled).
    pub settled_after: Option<usize>,
    /// Largest overshoot past the target over joints and iterations, in the direction of travel
    /// (rad or m; 0 when no joint passed its target).
    pub overshoot: f64,
    /// Plans made (0 for greedy moves).
    pub plans: usize,
    /// The first plan of the move, for the paper's Fig. 8.
    pub first_plan: Option<Plan>,
}

impl Agent {
    /// The outcome of the move whose records start at index `first`, from positions `start_q`
    /// toward `target_q`.
    pub(super) fn outcome(
        &self,
        first: usize,
        start_q: &[f64],
        target_q: &[f64],
        tolerance: f64,
        plans: usize,
        first_plan: Option<Plan>,
    ) -> MoveOutcome {
        let recs = &self.records[first..];
        let (settled_after, overshoot) = settle_and_overshoot(recs, start_q, target_q, tolerance);
        MoveOutcome {
            first_record: first,
            iterations: recs.len(),
            settled_after,
            overshoot,
            plans,
            first_plan,
        }
    }
}

/// Iterations until all joints are within `tolerance` of the target and stay there, and the
/// largest overshoot past the target in the direction of travel.
pub fn settle_and_overshoot(
    recs: &[Record],
    start_q: &[f64],
    target_q: &[f64],
    tolerance: f64,
) -> (Option<usize>, f64) {
    let within = |r: &Record| {
        r.q.iter()
            .zip(target_q)
            .all(|(q, t)| (q - t).abs() <= tolerance)
    };
    let mut settled = None;
    for k in (0..recs.len()).rev() {
        if within(&recs[k]) {
            settled = Some(k + 1);
        } else {
            break;
        }
    }
    let mut overshoot = 0.0f64;
    for r in recs {
        for j in 0..target_q.len() {
            let dir = (target_q[j] - start_q[j]).signum();
            if dir != 0.0 {
                overshoot = overshoot.max(dir * (r.q[j] - target_q[j]));
            }
        }
    }
    (settled, overshoot)
}
