//! What makes the control studies' references cheap without making them different: the true
//! model remembers what it simulated, the secant search's costs are the simulator's exact ones;
//! and a reference that cannot run says why with a typed reason.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensorimotor::control::{action_cost, select_action_checked, Gradient, SelectConfig};
use sensorimotor::dynamics::Dynamics;
use sensorimotor::env::{Arm, ArmConfig, TrueModel};
use sensorimotor::studies::baselines::{pid_gains, Baselines, NoPidGains};
use sensorimotor::util::Validate;

use crate::common;

fn pr2_pair() -> Arm {
    let cfg = ArmConfig {
        joints: vec![
            "r_shoulder_pan_joint".into(),
            "r_shoulder_lift_joint".into(),
        ],
        ..ArmConfig::default()
    };
    let mut arm = Arm::from_file(common::pr2(), cfg).expect("PR2 model loads");
    arm.step(&[0.4, -0.3]).unwrap();
    arm
}

#[test]
fn the_true_model_answers_a_repeated_question_from_memory_with_the_same_bits() {
    let mut arm = pr2_pair();
    let s = arm.state();
    let mut tm = TrueModel::of(&arm).unwrap();
    let a = [1.0, -0.5];
    let (mut m1, mut j1) = (vec![0.0; 4], vec![0.0; 8]);
    tm.predict_mean_action_jacobian(&s, &a, &mut m1, &mut j1);
    let c0 = tm.counts();
    assert_eq!(
        (c0.rollouts, c0.hits),
        (3, 0),
        "n + 1 periods, nothing recalled"
    );
    let (mut m2, mut j2, mut v) = (vec![0.0; 4], vec![0.0; 8], vec![1.0; 4]);
    tm.predict_mean_action_jacobian(&s, &a, &mut m2, &mut j2);
    tm.predict_mean_var(&s, &a, &mut m2, &mut v);
    let c1 = tm.counts();
    assert_eq!((c1.rollouts, c1.hits), (3, 2), "both answered from memory");
    assert_eq!((&m1, &j1), (&m2, &j2));
    // What the memory answers is what a fresh model simulates.
    let fresh = TrueModel::of(&arm).unwrap();
    let (mut m3, mut j3) = (vec![0.0; 4], vec![0.0; 8]);
    fresh.predict_mean_action_jacobian(&s, &a, &mut m3, &mut j3);
    assert_eq!((m1.clone(), j1), (m3, j3));
    // After the arm moves, a sync forgets: the simulation now starts from the arm's new full
    // state (time, the joints outside `s`), so the same question is simulated again.
    arm.step(&a).unwrap();
    tm.sync(&arm).unwrap();
    tm.predict_mean(&s, &a, &mut m2);
    assert_eq!(tm.counts().rollouts, 4, "simulated again after the sync");
}

#[test]
fn a_secant_search_reports_the_simulators_exact_cost_of_its_action() {
    let arm = pr2_pair();
    let s = arm.state();
    let goal = [s[0] + 0.3, s[1] - 0.3, 0.0, 0.0];
    let bounds = arm.action_bounds();
    let tm = TrueModel::of(&arm).unwrap();
    let cfg = SelectConfig {
        gradient: Gradient::Secant,
        cost: sensorimotor::control::CostKind::Mean,
        ..SelectConfig::default()
    };
    let checked = cfg.clone().checked().unwrap();
    let before = tm.counts().rollouts;
    let sel = select_action_checked(
        &tm,
        &s,
        &goal,
        &bounds,
        &checked,
        Some(&[0.4, -0.3]),
        &mut ChaCha8Rng::seed_from_u64(3),
    )
    .unwrap();
    // Five starts (three random, zero, previous): each one Jacobian (n + 1 = 3 periods) at its
    // first point, then one period per iteration; the chosen action is recalled, not simulated.
    let rollouts = tm.counts().rollouts - before;
    let max = 5 * (3 + (cfg.max_iters - 1));
    assert!(rollouts <= max, "{rollouts} rollouts > {max}");
    // The cost it reports is the simulator's, from a model that remembers nothing.
    let fresh = TrueModel::of(&arm).unwrap();
    assert_eq!(sel.cost, action_cost(&fresh, &s, &goal, &sel.action, &cfg));
    // Its action is no worse than any start's first point (each evaluated exactly), letting go
    // (the zero start, after the three random ones) among them.
    assert_eq!(sel.starts.len(), 5);
    for st in &sel.starts {
        assert!(sel.cost <= action_cost(&fresh, &s, &goal, &st.initial_action, &cfg));
    }
}

#[test]
fn a_missing_pid_gain_is_a_typed_reason_naming_the_joint() {
    let arm = Arm::from_file(common::data("two_link_arm.xml"), ArmConfig::default()).unwrap();
    let e: NoPidGains = pid_gains(&arm, &Baselines::default()).unwrap().unwrap_err();
    let first = arm.joint_names()[0].clone();
    assert_eq!(e.joint, first);
    assert_eq!(e.to_string(), format!("no gains for `{first}`"));
}
