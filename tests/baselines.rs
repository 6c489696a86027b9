//! The baselines of the control studies: the simulator as a model (`TrueModel`) and the PR2's
//! stock joint PID (`Arm::run_pid`); the safety controller's and actuators' settings they share.

use sensorimotor::control::{select_action_from, SelectConfig};
use sensorimotor::dynamics::Dynamics;
use sensorimotor::env::{Arm, ArmConfig, EnvError, PidGains, TrueModel};

use crate::common;

fn pr2(joints: &[&str]) -> Arm {
    let cfg = ArmConfig {
        joints: joints.iter().map(|s| s.to_string()).collect(),
        ..ArmConfig::default()
    };
    Arm::from_file(common::pr2(), cfg).expect("PR2 model loads")
}

/// A state reached by a period of gentle motion (no joint near a limit), so the velocities are
/// not zero.
fn moving(arm: &mut Arm) -> Vec<f64> {
    let a: Vec<f64> = arm
        .action_bounds()
        .iter()
        .enumerate()
        .map(|(i, b)| b.1 * if i % 2 == 0 { 0.06 } else { -0.04 })
        .collect();
    arm.step(&a).unwrap();
    arm.state()
}

#[test]
fn true_model_predicts_exactly_what_the_arm_does() {
    let mut arm = pr2(&[]);
    let s = moving(&mut arm);
    let tm = TrueModel::of(&arm).unwrap();
    let a = [1.5, -2.0, 0.2, -0.05, 0.1];
    let (mut mean, mut var) = (vec![0.0; 10], vec![1.0; 10]);
    tm.predict_mean_var(&s, &a, &mut mean, &mut var);
    assert!(var.iter().all(|&v| v == 0.0));
    // Asking the model does not move the arm.
    assert_eq!(arm.state(), s);
    let mut rolled = vec![0.0; 10];
    tm.rollout(&s, &a, &mut rolled);
    let s1 = arm.step(&a).unwrap();
    assert_eq!(rolled, s1, "the same simulation, bit for bit");
    for i in 0..10 {
        assert!((s[i] + mean[i] - s1[i]).abs() <= 1e-15 * (1.0 + s1[i].abs()));
    }
    // From another state than the arm's: the controlled joints are set, the rest kept.
    let mut other = s.clone();
    other[2] += 0.3;
    other[7] = -1.0;
    let mut m2 = vec![0.0; 10];
    tm.predict_mean(&other, &a, &mut m2);
    assert!(m2.iter().all(|x| x.is_finite()));
    assert_ne!(m2, mean);
}

#[test]
fn true_model_jacobian_matches_central_differences() {
    let mut arm = pr2(&[]);
    let s = moving(&mut arm);
    let tm = TrueModel::of(&arm).unwrap();
    // Small torques: no joint reaches the velocity limit, so the response is smooth.
    let a = [0.5, -0.4, 0.05, -0.04, 0.03];
    let (mut mean, mut jac) = (vec![0.0; 10], vec![0.0; 50]);
    tm.predict_mean_action_jacobian(&s, &a, &mut mean, &mut jac);
    for j in 0..5 {
        let h = 1e-3;
        let (mut ap, mut am) = (a, a);
        ap[j] += h;
        am[j] -= h;
        let (mut mp, mut mm) = (vec![0.0; 10], vec![0.0; 10]);
        tm.predict_mean(&s, &ap, &mut mp);
        tm.predict_mean(&s, &am, &mut mm);
        for i in 0..10 {
            let fd = (mp[i] - mm[i]) / (2.0 * h);
            let tol = 1e-3 * (1.0 + fd.abs());
            assert!(
                (fd - jac[i * 5 + j]).abs() < tol,
                "d{i}/da{j}: {fd} vs {}",
                jac[i * 5 + j]
            );
        }
    }
    // A joint's own torque moves it; the serial and parallel columns agree bit for bit.
    assert!(jac[2 * 5 + 2] > 0.1 && jac[7 * 5 + 2] > 0.1);
    let mut serial = TrueModel::of(&arm).unwrap();
    serial.parallel = false;
    let (mut m2, mut j2) = (vec![0.0; 10], vec![0.0; 50]);
    serial.predict_mean_action_jacobian(&s, &a, &mut m2, &mut j2);
    assert_eq!((m2, j2), (mean, jac));
}

#[test]
fn true_model_follows_the_payload() {
    let mut arm = pr2(&["r_shoulder_pan_joint", "r_shoulder_lift_joint"]);
    let s = moving(&mut arm);
    let mut tm = TrueModel::of(&arm).unwrap();
    let a = [0.0, 0.0];
    let mut before = vec![0.0; 4];
    tm.predict_mean(&s, &a, &mut before);
    arm.set_payload(0.3).unwrap();
    tm.sync(&arm).unwrap();
    let mut after = vec![0.0; 4];
    tm.predict_mean(&s, &a, &mut after);
    // The payload's weight is not counterbalanced: the lift (positive = down) sags.
    assert!(after[1] > before[1] + 1e-3, "{before:?} -> {after:?}");
    let mut rolled = vec![0.0; 4];
    tm.rollout(&s, &a, &mut rolled);
    assert_eq!(rolled, arm.step(&a).unwrap());
}

#[test]
fn the_papers_search_on_the_true_model_settles_a_light_joint() {
    // One light joint (forearm roll, 0.034 kg m^2, 0.1 N m s/rad): the greedy rule on the exact
    // model settles a 0.5 rad step within 0.05 rad in a few periods.
    let mut arm = pr2(&["r_forearm_roll_joint"]);
    let target = arm.state()[0] + 0.5;
    let goal = [target, 0.0];
    let cfg = SelectConfig::default();
    let bounds = arm.action_bounds();
    let mut tm = TrueModel::of(&arm).unwrap();
    let mut within = Vec::new();
    for k in 0..8 {
        tm.sync(&arm).unwrap();
        let s = arm.state();
        let starts = vec![vec![0.0], vec![2.0 * ((k % 3) as f64 - 1.0)]];
        let sel = select_action_from(&tm, &s, &goal, &bounds, &cfg, &starts).unwrap();
        let s1 = arm.step(&sel.action).unwrap();
        assert!(
            (sel.predicted_state[0] - s1[0]).abs() < 1e-12,
            "exact prediction"
        );
        within.push((s1[0] - target).abs() <= 0.05);
    }
    let first = within.iter().position(|&w| w).expect("reaches the target");
    assert!(first <= 3, "{within:?}");
    assert!(within[first..].iter().all(|&w| w), "stays: {within:?}");
}

#[test]
fn pr2_stock_pid_settles_a_step_on_every_joint() {
    let mut arm = pr2(&[]);
    let gains: Vec<PidGains> = arm
        .model_pid_gains()
        .unwrap()
        .into_iter()
        .map(|g| g.expect("the PR2 model carries every joint's gains"))
        .collect();
    assert_eq!(
        gains[0],
        PidGains {
            p: 2400.0,
            i: 800.0,
            d: 18.0,
            i_clamp: 4.0
        }
    );
    let q0 = arm.state()[..5].to_vec();
    let target: Vec<f64> = q0
        .iter()
        .enumerate()
        .map(|(i, q)| if i == 3 { q - 0.5 } else { q + 0.5 })
        .collect();
    let o = arm.run_pid(&target, &gains, 10, 0.05).unwrap();
    let t = o.settle_s.expect("the stock PID settles");
    assert!(t > 0.1 && t < 3.0, "settle {t} s");
    assert!(o.final_err < 0.01, "{}", o.final_err);
    assert_eq!(o.states.len(), 10);
    // Efforts stay inside the paper's bounds (the same actuator limits as the learned loop).
    for e in &o.efforts {
        assert!(
            e[0].abs() <= 7.0 + 1e-9 && e[2].abs() <= 3.0 + 1e-9,
            "{e:?}"
        );
    }
    // Bad gains are refused with the joint named.
    let mut bad = gains.clone();
    bad[4].d = -1.0;
    let e = arm.run_pid(&target, &bad, 1, 0.05).unwrap_err();
    assert!(
        matches!(e, EnvError::Config { key: "pid", .. })
            && e.to_string().contains("r_wrist_roll_joint"),
        "{e}"
    );
}

#[test]
fn an_arm_without_pid_gains_reports_none() {
    let arm = Arm::from_file(common::data("two_link_arm.xml"), ArmConfig::default()).unwrap();
    assert_eq!(arm.model_pid_gains().unwrap(), vec![None, None]);
}

#[test]
fn soft_limits_bound_the_usable_range_and_hold_the_joint() {
    let mut arm = pr2(&["r_wrist_flex_joint"]);
    let j = &arm.joints()[0];
    assert_eq!(j.range, Some((-2.18, 0.0)));
    assert_eq!(j.usable_range, Some((-2.0, -0.1)));
    // Full torque toward the lower hard limit for 1 s: the safety controller stops the joint
    // near the soft limit, not at the hard limit.
    arm.step(&[-3.0]).unwrap();
    let s = arm.step(&[-3.0]).unwrap();
    assert!(s[0] > -2.03 && s[0] < -1.97, "q {}", s[0]);
    // Without a velocity limit the safety controller is off and the usable range is the range.
    let cfg = ArmConfig {
        joints: vec!["r_wrist_flex_joint".into()],
        velocity_limit_rad_s: None,
        ..ArmConfig::default()
    };
    let arm = Arm::from_file(common::pr2(), cfg).unwrap();
    assert_eq!(arm.joints()[0].usable_range, Some((-2.18, 0.0)));
}

#[test]
fn safety_and_friction_knobs_replace_the_models_values_and_name_bad_joints() {
    let mut cfg = ArmConfig::default();
    cfg.safety.insert(
        "r_wrist_roll_joint".into(),
        sensorimotor::env::JointSafety::velocity_only(5.0),
    );
    cfg.frictionloss.insert("r_forearm_roll_joint".into(), 0.38);
    let arm = Arm::from_file(common::pr2(), cfg).unwrap();
    assert_eq!(arm.joints()[4].safety.k_velocity, 5.0);
    assert_eq!(
        arm.joints()[3].safety.k_velocity,
        4.0,
        "others keep the model's"
    );
    assert_eq!(arm.model().dof_frictionloss(arm.joints()[2].dof_adr), 0.38);
    for key in ["safety", "frictionloss"] {
        let mut cfg = ArmConfig::default();
        if key == "safety" {
            cfg.safety.insert(
                "r_wrist_rol_joint".into(),
                sensorimotor::env::JointSafety::velocity_only(5.0),
            );
        } else {
            cfg.frictionloss.insert("r_wrist_rol_joint".into(), 0.1);
        }
        let e = Arm::from_file(common::pr2(), cfg).unwrap_err().to_string();
        assert!(
            e.contains(key) && e.contains("r_wrist_rol_joint") && e.contains("r_wrist_roll_joint"),
            "{e}"
        );
    }
    // A model numeric naming a joint that is not motor-driven is an error, not silently ignored.
    let xml = std::fs::read_to_string(common::data("two_link_arm.xml"))
        .unwrap()
        .replace(
            "</mujoco>",
            "<custom><numeric name=\"safety:passive_wrist\" data=\"1\"/></custom></mujoco>",
        );
    let e = Arm::from_xml(&xml, ArmConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("passive_wrist") && e.contains("shoulder"), "{e}");
}
