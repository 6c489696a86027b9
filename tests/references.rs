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

/// The light seven-joint test arm one period after a push from home, asked to come to rest
/// 0.1 rad from where it is on every joint: a state where the search on the simulator itself
/// (the true model) needs efforts of a few thousandths of the bounds.
fn light_seven_question() -> (Arm, Vec<f64>, Vec<f64>) {
    let mut arm = Arm::from_file(common::data("light_seven_joint.xml"), ArmConfig::default())
        .expect("light seven-joint arm loads");
    arm.step(&[0.05, -0.05, 0.02, -0.02, 0.005, -0.005, 0.005])
        .unwrap();
    let s = arm.state();
    let n = s.len() / 2;
    let mut goal: Vec<f64> = s[..n].iter().map(|q| q + 0.1).collect();
    goal.extend(std::iter::repeat_n(0.0, n));
    (arm, s, goal)
}

#[test]
fn the_gauss_newton_start_reaches_in_20_iterations_what_the_default_search_needs_200_for() {
    use sensorimotor::control::ExtraStart;
    let (arm, s, goal) = light_seven_question();
    let bounds = arm.action_bounds();
    let tm = TrueModel::of(&arm).unwrap();
    let default = SelectConfig::default().checked().unwrap();
    let gn = SelectConfig {
        extra_starts: vec![
            ExtraStart::Zero,
            ExtraStart::Previous,
            ExtraStart::GaussNewton,
        ],
        ..SelectConfig::default()
    }
    .checked()
    .unwrap();
    let pick = |cfg| {
        select_action_checked(
            &tm,
            &s,
            &goal,
            &bounds,
            cfg,
            None,
            &mut ChaCha8Rng::seed_from_u64(1),
        )
        .unwrap()
    };
    let long = SelectConfig {
        max_iters: 200,
        ..SelectConfig::default()
    }
    .checked()
    .unwrap();
    let (d, g, l) = (pick(&default), pick(&gn), pick(&long));
    // The same random starts, one more start.
    assert_eq!(d.starts[0].initial_action, g.starts[0].initial_action);
    // 20 iterations per start stop well above what 200 reach; the Gauss-Newton start brings
    // them close (the Gauss-Newton start's page of docs/results/).
    assert!(
        d.cost > 1.2 * l.cost,
        "default {} against 200 iterations' {}",
        d.cost,
        l.cost
    );
    assert!(
        g.cost < 1.05 * l.cost,
        "Gauss-Newton {} against 200 iterations' {}",
        g.cost,
        l.cost
    );
    // The costs are the simulator's.
    let fresh = TrueModel::of(&arm).unwrap();
    assert_eq!(g.cost, action_cost(&fresh, &s, &goal, &g.action, &gn));
}
