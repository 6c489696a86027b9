//! Constraints on planned states, as pluggable predicates ([Paper] Sec. III-C: "no overshoot",
//! velocity limits).
//!
//! States are `S = [q, qdot]` with `n = S.len() / 2` joints. A constraint sees the plan's start
//! (the tree's root), its goal and the state to judge.

/// A predicate on states: `ok` is false for a state the plan must not visit.
pub trait Constraint: Send + Sync {
    /// Short name, for errors and reports.
    fn name(&self) -> &str;
    /// Whether `state` is allowed on a plan from `start` to `goal`.
    fn ok(&self, start: &[f64], goal: &[f64], state: &[f64]) -> bool;
}

/// Whether position `q` is not past `goal` by more than `tolerance` in the direction of `travel`
/// (no direction, `travel == 0`: always).
fn not_past(travel: f64, q: f64, goal: f64, tolerance: f64) -> bool {
    if travel > 0.0 {
        q <= goal + tolerance
    } else if travel < 0.0 {
        q >= goal - tolerance
    } else {
        true
    }
}

/// No overshoot: no joint position past its goal in the direction of travel (by more than
/// `tolerance`, rad). A joint whose goal equals its start has no direction of travel and is not
/// constrained by this predicate (combine with [`JointRanges`] to hold it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoOvershoot {
    /// Allowed excursion past the goal, rad (>= 0).
    pub tolerance: f64,
}

impl Constraint for NoOvershoot {
    fn name(&self) -> &str {
        "no_overshoot"
    }

    fn ok(&self, start: &[f64], goal: &[f64], state: &[f64]) -> bool {
        let nq = state.len() / 2;
        (0..nq).all(|j| not_past(goal[j] - start[j], state[j], goal[j], self.tolerance))
    }
}

/// No overshoot in the direction of a whole move: like [`NoOvershoot`], but the direction of
/// travel of each joint is taken from `origin` (the positions where the move started), not from
/// the plan's start. A replan from a state already past the goal then keeps the move's side of
/// the goal: with [`NoOvershoot`] the replan's own start would reverse the direction, so the
/// plan could carry the arm further past (`planning_light` seed 4: a replan from
/// 0.007 rad past the wrist flex's goal planned a step to 0.08 rad past it).
#[derive(Debug, Clone, PartialEq)]
pub struct NoOvershootFrom {
    /// The move's start positions (one per joint; a joint beyond the list is not constrained).
    pub origin: Vec<f64>,
    /// Allowed excursion past the goal, rad (>= 0).
    pub tolerance: f64,
}

impl Constraint for NoOvershootFrom {
    fn name(&self) -> &str {
        "no_overshoot"
    }

    fn ok(&self, _start: &[f64], goal: &[f64], state: &[f64]) -> bool {
        let nq = state.len() / 2;
        (0..nq).all(|j| {
            let Some(&o) = self.origin.get(j) else {
                return true;
            };
            not_past(goal[j] - o, state[j], goal[j], self.tolerance)
        })
    }
}

/// Every joint speed at most `limit` (rad/s for hinges, m/s for slides).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityLimit {
    /// The speed limit (> 0); [Paper] Sec. IV-A: 3 rad/s.
    pub limit: f64,
}

impl Constraint for VelocityLimit {
    fn name(&self) -> &str {
        "velocity_limit"
    }

    fn ok(&self, _start: &[f64], _goal: &[f64], state: &[f64]) -> bool {
        let nq = state.len() / 2;
        state[nq..2 * nq].iter().all(|v| v.abs() <= self.limit)
    }
}

/// Joint position ranges: `ranges[j] = Some((lo, hi))` keeps joint `j` inside `[lo, hi]`; `None`
/// (or a joint beyond the list) leaves it free (a continuous joint).
#[derive(Debug, Clone, PartialEq)]
pub struct JointRanges {
    /// One entry per joint.
    pub ranges: Vec<Option<(f64, f64)>>,
}

impl Constraint for JointRanges {
    fn name(&self) -> &str {
        "joint_ranges"
    }

    fn ok(&self, _start: &[f64], _goal: &[f64], state: &[f64]) -> bool {
        let nq = state.len() / 2;
        self.ranges
            .iter()
            .take(nq)
            .enumerate()
            .all(|(j, r)| match r {
                Some((lo, hi)) => state[j] >= *lo && state[j] <= *hi,
                None => true,
            })
    }
}

/// The first constraint that `state` violates, if any.
pub fn first_violated<'c>(
    constraints: &'c [Box<dyn Constraint>],
    start: &[f64],
    goal: &[f64],
    state: &[f64],
) -> Option<&'c dyn Constraint> {
    constraints
        .iter()
        .map(|c| c.as_ref())
        .find(|c| !c.ok(start, goal, state))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_overshoot_follows_direction_of_travel() {
        let c = NoOvershoot { tolerance: 0.01 };
        let (start, goal) = (
            [0.0, 1.0, 0.5, 0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5, 0.0, 0.0, 0.0],
        );
        assert!(c.ok(&start, &goal, &[0.505, 0.6, 9.0, 1.0, -1.0, 0.0]));
        assert!(!c.ok(&start, &goal, &[0.52, 0.6, 0.5, 0.0, 0.0, 0.0]));
        assert!(!c.ok(&start, &goal, &[0.2, 0.48, 0.5, 0.0, 0.0, 0.0]));
        // Behind the start is not an overshoot.
        assert!(c.ok(&start, &goal, &[-0.3, 1.3, 0.5, 0.0, 0.0, 0.0]));
    }

    #[test]
    fn no_overshoot_from_keeps_the_move_direction_on_a_replan() {
        // The move went from 0 toward 0.5; a replan starts at 0.52, already past the goal.
        let (replan_start, goal) = ([0.52, 0.0], [0.5, 0.0]);
        let from_plan = NoOvershoot { tolerance: 0.0 };
        let from_move = NoOvershootFrom {
            origin: vec![0.0],
            tolerance: 0.0,
        };
        let further_past = [0.6, 0.0];
        // Judged from the replan's own start, further past the goal is "behind the start".
        assert!(from_plan.ok(&replan_start, &goal, &further_past));
        assert!(!from_move.ok(&replan_start, &goal, &further_past));
        assert!(from_move.ok(&replan_start, &goal, &[0.45, 0.0]));
        // A joint without an origin is not constrained.
        let short = NoOvershootFrom {
            origin: vec![],
            tolerance: 0.0,
        };
        assert!(short.ok(&replan_start, &goal, &further_past));
    }

    #[test]
    fn velocity_limit_and_ranges() {
        let v = VelocityLimit { limit: 3.0 };
        assert!(v.ok(&[], &[], &[10.0, -20.0, 2.0, -3.0]));
        assert!(!v.ok(&[], &[], &[0.0, 0.0, 3.1, 0.0]));
        let r = JointRanges {
            ranges: vec![Some((-1.0, 1.0)), None],
        };
        assert!(r.ok(&[], &[], &[0.5, 100.0, 0.0, 0.0]));
        assert!(!r.ok(&[], &[], &[1.5, 0.0, 0.0, 0.0]));
        let cs: Vec<Box<dyn Constraint>> = vec![Box::new(v), Box::new(r)];
        assert_eq!(
            first_violated(&cs, &[], &[], &[1.5, 0.0, 0.0, 0.0]).map(|c| c.name()),
            Some("joint_ranges")
        );
        assert!(first_violated(&cs, &[], &[], &[0.5, 0.0, 0.0, 0.0]).is_none());
    }
}
