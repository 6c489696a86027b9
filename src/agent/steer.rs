//! Plan following under the plan's no-overshoot constraint ([Paper] Sec. III-C: the plan has
//! "no overshoot"; Algorithm 1 steers along its waypoints with SteerToState).
//!
//! SteerToState toward a waypoint minimises the predicted distance to the waypoint's full state
//! (positions and velocities). When the arm is not exactly at the node the waypoint was planned
//! from, the step that best matches a waypoint's velocity can be predicted past the target: the
//! plan's constraint held for the plan's own arrival, not for the step the loop actually takes.
//! [`step_not_past`] chooses the step under the same constraint as the plan: the search's choice
//! if its prediction is not past the target, otherwise the cheapest action predicted not past it
//! among the search's own start results and the line from the best of them to the search's choice.

use crate::control::select::{cost_of, predict_for_cost};
use crate::control::{SelectConfig, Selection};
use crate::dynamics::Dynamics;

/// Bisections of the line between an admissible start result and the search's choice: 2^-12 of
/// the line is below a thousandth of any action box, finer than the search itself resolves.
const BISECTIONS: usize = 12;

/// The no-overshoot constraint of a move: joint `j` must not be predicted past `goal[j]` by more
/// than `tolerance` in the direction from `origin[j]` to `goal[j]` (the plan's
/// [`crate::plan::NoOvershootFrom`] with the same origin and tolerance).
#[derive(Debug, Clone, PartialEq)]
pub struct NotPast<'a> {
    /// Where the plan's direction of travel starts (positions, one per joint).
    pub origin: &'a [f64],
    /// The move's target positions.
    pub goal: &'a [f64],
    /// Allowed excursion past the goal (rad or m, >= 0).
    pub tolerance: f64,
}

impl NotPast<'_> {
    /// How far the most-past joint of `state` (positions first) is beyond the allowed excursion;
    /// `<= 0` when no joint is past. A joint with no direction of travel counts as not past.
    pub fn excess(&self, state: &[f64]) -> f64 {
        self.origin
            .iter()
            .zip(self.goal)
            .zip(state)
            .map(|((&o, &g), &q)| {
                // `signum` of 0 is 1 in Rust: the no-travel case is tested first.
                if g == o {
                    f64::NEG_INFINITY
                } else {
                    (g - o).signum() * (q - g) - self.tolerance
                }
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether `state` satisfies the constraint.
    pub fn ok(&self, state: &[f64]) -> bool {
        self.excess(state) <= 0.0
    }
}

/// What [`step_not_past`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepChoice {
    /// The search's own choice is predicted not past the target.
    Unchanged,
    /// The search's choice was predicted past; a cheaper admissible action replaced it.
    Constrained,
    /// No evaluated action is predicted not past; the least-past one was taken.
    LeastPast,
}

/// The step from `s` toward `steer_to` under the constraint `c`: `sel` (the search's result
/// from `s` toward `steer_to` with settings `cfg`, whose cost ranks the candidates) when its
/// prediction satisfies `c`; otherwise the
/// admissible action of least predicted cost among the search's start results (final and
/// initial actions), no effort, and the points of the line from the cheapest admissible one to
/// `sel.action` (bisected toward the constraint's edge); with none admissible, the evaluated
/// action whose prediction is least past.
/// `bounds` is the action box of the search (no effort is clamped to it).
pub fn step_not_past<D: Dynamics + ?Sized>(
    model: &D,
    s: &[f64],
    steer_to: &[f64],
    bounds: &[(f64, f64)],
    cfg: &SelectConfig,
    c: &NotPast<'_>,
    sel: Selection,
) -> (Selection, StepChoice) {
    if c.ok(&sel.predicted_state) {
        return (sel, StepChoice::Unchanged);
    }
    // One prediction per candidate gives both its cost (the search's own kind) and how far past
    // the target it lands.
    let ns = model.state_dim();
    let w = cfg.weights(s.len());
    let evaluate = |a: &[f64]| -> (f64, f64) {
        let (mut mean, mut var) = (vec![0.0; ns], vec![0.0; ns]);
        predict_for_cost(model, s, a, cfg.cost, &mut mean, &mut var);
        let state: Vec<f64> = s.iter().zip(&mean).map(|(x, d)| x + d).collect();
        (
            cost_of(cfg.cost, s, &mean, &var, steer_to, &w),
            c.excess(&state),
        )
    };
    // (cost, excess, action) of every evaluated candidate: the starts' final and initial
    // actions (the search's minima and where it began) and no effort, which lets a joint at
    // rest stay where it is.
    let mut candidates: Vec<Vec<f64>> = sel
        .starts
        .iter()
        .flat_map(|r| [r.final_action.clone(), r.initial_action.clone()])
        .collect();
    candidates.push(
        bounds
            .iter()
            .map(|&(lo, hi)| 0.0f64.clamp(lo, hi))
            .collect(),
    );
    let mut evaluated: Vec<(f64, f64, Vec<f64>)> = candidates
        .into_iter()
        .map(|a| {
            let (cost, excess) = evaluate(&a);
            (cost, excess, a)
        })
        .collect();
    let cheapest_ok = |ev: &[(f64, f64, Vec<f64>)]| {
        ev.iter()
            .filter(|e| e.1 <= 0.0)
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .cloned()
    };
    if let Some((_, _, a_ok)) = cheapest_ok(&evaluated) {
        // Bisect `a(l) = a_ok + l (a* - a_ok)` for the largest admissible `l`: the admissible
        // action nearest to the search's unconstrained choice along that line.
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            let a: Vec<f64> = a_ok
                .iter()
                .zip(&sel.action)
                .map(|(x, y)| x + mid * (y - x))
                .collect();
            let (cost, e) = evaluate(&a);
            if e <= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
            evaluated.push((cost, e, a));
        }
    }
    let (choice, action) = match cheapest_ok(&evaluated) {
        Some((_, _, a)) => (StepChoice::Constrained, a),
        None => {
            let least = evaluated
                .iter()
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .map(|e| e.2.clone())
                .unwrap_or_else(|| sel.action.clone());
            (StepChoice::LeastPast, least)
        }
    };
    let (mut mean, mut var) = (vec![0.0; ns], vec![0.0; ns]);
    model.predict_mean_var(s, &action, &mut mean, &mut var);
    let cost = cost_of(cfg.cost, s, &mean, &var, steer_to, &w);
    let predicted_state = s.iter().zip(&mean).map(|(a, b)| a + b).collect();
    (
        Selection {
            action,
            predicted_state,
            predicted_var: var,
            cost,
            iterations: sel.iterations,
            starts: sel.starts,
        },
        choice,
    )
}
