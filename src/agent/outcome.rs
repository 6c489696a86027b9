//! What a move to one target came to ([`MoveOutcome`]): iterations, settling and overshoot.

use crate::env::Tolerance;
use crate::plan::Plan;

use super::Agent;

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
        tolerance: Tolerance,
        plans: usize,
        first_plan: Option<Plan>,
    ) -> MoveOutcome {
        let recs = &self.records[first..];
        let tolerance = tolerance.per_joint(self.arm.joints());
        let qs: Vec<&[f64]> = recs.iter().map(|r| r.q.as_slice()).collect();
        let (settled_after, overshoot) = settle_and_overshoot(&qs, start_q, target_q, &tolerance);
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

/// Iterations until all joints are within their `tolerance` (one per joint) of the target and
/// stay there, and the largest overshoot past the target in the direction of travel, over the
/// positions `qs` of a move's iterations.
pub fn settle_and_overshoot(
    qs: &[&[f64]],
    start_q: &[f64],
    target_q: &[f64],
    tolerance: &[f64],
) -> (Option<usize>, f64) {
    let within = |q: &[f64]| {
        q.iter()
            .zip(target_q)
            .zip(tolerance)
            .all(|((q, t), tol)| (q - t).abs() <= *tol)
    };
    let mut settled = None;
    for k in (0..qs.len()).rev() {
        if within(qs[k]) {
            settled = Some(k + 1);
        } else {
            break;
        }
    }
    let mut overshoot = 0.0f64;
    for q in qs {
        for j in 0..target_q.len() {
            let dir = (target_q[j] - start_q[j]).signum();
            if dir != 0.0 {
                overshoot = overshoot.max(dir * (q[j] - target_q[j]));
            }
        }
    }
    (settled, overshoot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_joint_settles_within_the_tolerance_of_its_kind() {
        // A hinge (0.05 rad) and a slide (0.02 m) joint moving to (1, 0.5): the slide is 0.03 m
        // off until the third iteration, which a single 0.05 tolerance would call settled.
        let qs: [&[f64]; 4] = [&[0.5, 0.2], &[0.97, 0.47], &[0.99, 0.49], &[1.0, 0.5]];
        let tol = crate::env::Tolerance { rad: 0.05, m: 0.02 };
        let kinds = [crate::env::JointKind::Hinge, crate::env::JointKind::Slide];
        let per: Vec<f64> = kinds.iter().map(|k| tol.of(*k)).collect();
        assert_eq!(per, vec![0.05, 0.02]);
        let (settled, overshoot) = settle_and_overshoot(&qs, &[0.0, 0.0], &[1.0, 0.5], &per);
        assert_eq!(settled, Some(3));
        assert_eq!(overshoot, 0.0);
        let (uniform, _) = settle_and_overshoot(&qs, &[0.0, 0.0], &[1.0, 0.5], &[0.05, 0.05]);
        assert_eq!(uniform, Some(2));
    }
}
