//! Plan following respects the plan's no-overshoot constraint: the step toward a waypoint is
//! chosen under the same constraint as the plan ([`step_not_past`]).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensorimotor::agent::{step_not_past, NotPast, StepChoice};
use sensorimotor::control::{select_action, SelectConfig};
use sensorimotor::dynamics::Dynamics;

use crate::systems::Coupled;

/// One joint at rest at 0, its target at 0.01 rad, and a waypoint just short of the target that
/// still moves toward it at 0.5 rad/s (the arm lags the node the waypoint was planned from).
/// With the test system (`dq = 0.01 a`, `dqd = 0.1 a` from rest) matching the waypoint's
/// velocity pulls the unconstrained step to the box's edge, `a = 3`, predicted 0.02 rad past
/// the target; the constrained step is the largest action predicted not past, `a = 1`.
#[test]
fn the_step_toward_a_waypoint_is_not_predicted_past_the_target() {
    let model = Coupled::new(1);
    let s = [0.0, 0.0];
    let target = [0.01];
    let waypoint = [0.0099, 0.5];
    let bounds = [(-3.0, 3.0)];
    let cfg = SelectConfig::default();
    let sel = select_action(
        &model,
        &s,
        &waypoint,
        &bounds,
        &cfg,
        &mut ChaCha8Rng::seed_from_u64(1),
    )
    .unwrap();
    let c = NotPast {
        origin: &[0.0],
        goal: &target,
        tolerance: 0.0,
    };
    // The case is one where the plain search overshoots.
    assert!(
        sel.predicted_state[0] > target[0] + 0.005,
        "unconstrained step predicted at {} (target {})",
        sel.predicted_state[0],
        target[0]
    );
    let (chosen, how) = step_not_past(&model, &s, &waypoint, &bounds, &cfg, &c, sel);
    assert_eq!(how, StepChoice::Constrained);
    assert!(
        chosen.predicted_state[0] <= target[0],
        "chosen step predicted at {} past the target {}",
        chosen.predicted_state[0],
        target[0]
    );
    // The prediction is the model's at the chosen action, and the action is the constrained
    // optimum (the cost falls toward the box's edge, so the best admissible action is the one
    // that lands on the target: a = 1), to within the bisection's resolution.
    let mut m = [0.0; 2];
    model.predict_mean(&s, &chosen.action, &mut m);
    assert!((chosen.predicted_state[0] - m[0]).abs() < 1e-12);
    assert!(
        chosen.action[0] > 0.99 && chosen.action[0] <= 1.0,
        "action {}",
        chosen.action[0]
    );
}

/// A step predicted short of the target is left as the search chose it.
#[test]
fn a_step_short_of_the_target_is_unchanged() {
    let model = Coupled::new(1);
    let s = [0.0, 0.0];
    let waypoint = [0.05, 0.0];
    let cfg = SelectConfig::default();
    let sel = select_action(
        &model,
        &s,
        &waypoint,
        &[(-3.0, 3.0)],
        &cfg,
        &mut ChaCha8Rng::seed_from_u64(2),
    )
    .unwrap();
    let before = sel.action.clone();
    let c = NotPast {
        origin: &[0.0],
        goal: &[0.5],
        tolerance: 0.0,
    };
    let (chosen, how) = step_not_past(&model, &s, &waypoint, &[(-3.0, 3.0)], &cfg, &c, sel);
    assert_eq!(how, StepChoice::Unchanged);
    assert_eq!(chosen.action, before);
}

/// The direction of travel comes from the origin: moving down toward the target, a step below
/// it is past; a joint with no travel is never past; the tolerance allows its excursion.
#[test]
fn not_past_follows_the_direction_of_travel() {
    let c = NotPast {
        origin: &[1.0, 0.3],
        goal: &[0.5, 0.3],
        tolerance: 0.01,
    };
    assert!(c.ok(&[0.495, 5.0, 0.0, 0.0]));
    assert!(!c.ok(&[0.48, 0.3, 0.0, 0.0]));
    assert!((c.excess(&[0.48, -7.0, 0.0, 0.0]) - 0.01).abs() < 1e-12);
}
