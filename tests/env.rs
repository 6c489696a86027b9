//! The MuJoCo wrapper, the PR2 model and the arm environment.

use std::sync::Arc;

use sensorimotor::env::{Arm, ArmConfig, EnvError};
use sensorimotor::mujoco::{Data, MjError, Model, ObjType};

use crate::common;

fn pr2() -> Arm {
    Arm::from_file(common::pr2(), ArmConfig::default()).expect("PR2 model loads")
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// MuJoCo must never leave its log file behind (errors and warnings go to our handlers).
fn assert_no_mujoco_log() {
    for dir in [common::root(), std::env::current_dir().unwrap()] {
        assert!(
            !dir.join("MUJOCO_LOG.TXT").exists(),
            "MUJOCO_LOG.TXT created in {}",
            dir.display()
        );
    }
}

#[test]
fn version_matches_headers() {
    assert_eq!(
        sensorimotor::mujoco::library_version().unwrap(),
        sensorimotor::mujoco::HEADER_VERSION
    );
    assert_eq!(sensorimotor::mujoco::version_string().unwrap(), "2.2.2");
}

#[test]
fn model_and_arm_are_thread_safe_types() {
    fn send_sync<T: Send + Sync>() {}
    fn send<T: Send>() {}
    send_sync::<Model>();
    send::<Data<Arc<Model>>>();
    send::<Data<&'static Model>>();
    send::<Arm>();
}

#[test]
fn pr2_loads_with_the_papers_five_joints() {
    let arm = pr2();
    let names: Vec<&str> = arm.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "r_shoulder_pan_joint",
            "r_shoulder_lift_joint",
            "r_forearm_roll_joint",
            "r_wrist_flex_joint",
            "r_wrist_roll_joint"
        ]
    );
    let bounds: Vec<(f64, f64)> = arm.joints().iter().map(|j| j.action_bounds).collect();
    assert_eq!(
        bounds,
        [
            (-7.0, 7.0),
            (-7.0, 7.0),
            (-3.0, 3.0),
            (-3.0, 3.0),
            (-3.0, 3.0)
        ]
    );
    assert_eq!(arm.joints()[0].range, Some((-2.2854, 0.7146)));
    assert_eq!(arm.joints()[2].range, None, "forearm roll is continuous");
    assert_eq!(arm.n_joints(), 5);
    assert_eq!(arm.state().len(), 10);
    assert!((arm.control_period() - 0.5).abs() < 1e-12);
    assert_eq!(arm.timestep(), 0.001);
    assert_eq!(arm.payload(), 0.0);
    assert!(arm.load_warnings().is_empty(), "{:?}", arm.load_warnings());
    // Moving mass from the shoulder lift outward: 15.199 kg in the facts sheet, minus the gripper
    // helpers (0.021 kg) and the URDF's three 0.1 kg dummy links (removed, see the model's
    // comment) we omit.
    let m = arm.model();
    let lift = m.require_id(ObjType::Body, "r_shoulder_lift_link").unwrap();
    let total: f64 = (1..m.nbody())
        .filter(|&b| m.body_in_subtree(b, lift))
        .map(|b| m.body_mass(b))
        .sum();
    assert!(
        (total - (15.199 - 0.021 - 0.3)).abs() < 0.01,
        "moving mass {total}"
    );
    let subtree = |name: &str| {
        let r = m.require_id(ObjType::Body, name).unwrap();
        (1..m.nbody())
            .filter(|&b| m.body_in_subtree(b, r))
            .map(|b| m.body_mass(b))
            .sum::<f64>()
    };
    assert!((subtree("r_shoulder_pan_link") - (41.0 - 0.021 - 0.3)).abs() < 0.01);
    // The reflected rotor inertia of the facts sheet is each controlled joint's armature.
    let armature: Vec<f64> = arm
        .joints()
        .iter()
        .map(|j| m.dof_armature(j.dof_adr))
        .collect();
    assert_eq!(armature, [0.0550, 0.0529, 0.0283, 0.0250, 0.0250]);
    // The safety controller per joint: k_velocity, and k_position with the soft limits.
    let safety: Vec<(f64, f64, Option<[f64; 2]>)> = arm
        .joints()
        .iter()
        .map(|j| {
            (
                j.safety.k_velocity,
                j.safety.k_position,
                j.safety.soft_limits,
            )
        })
        .collect();
    assert_eq!(
        safety,
        [
            (10.0, 100.0, Some([-2.1354, 0.5646])),
            (10.0, 100.0, Some([-0.3536, 1.2963])),
            (1.0, 0.0, None),
            (4.0, 20.0, Some([-2.0, -0.10])),
            (2.0, 0.0, None),
        ]
    );
    assert!(
        (subtree("r_gripper_palm_link") - 1.0136).abs() < 1e-4,
        "gripper without helpers"
    );
    // Uncompensated, the arm's weight on the lift joint is far beyond the paper's ±7 N·m.
    let mut d = Data::new(m).unwrap();
    d.qpos_mut().copy_from_slice(&arm.home());
    d.forward().unwrap();
    assert!(
        d.qfrc_bias()[1].abs() > 20.0,
        "lift gravity torque {}",
        d.qfrc_bias()[1]
    );
    assert_no_mujoco_log();
}

#[test]
fn model_from_string_equals_model_from_file() {
    let xml = std::fs::read_to_string(common::pr2()).unwrap();
    let mut a = Arm::from_xml(&xml, ArmConfig::default()).unwrap();
    let mut b = pr2();
    let act = [1.0, -2.0, 0.5, 0.3, -0.2];
    assert_eq!(a.step(&act).unwrap(), b.step(&act).unwrap());
}

#[test]
fn truncated_xml_fails_with_mujocos_message() {
    let e = Model::from_file(common::data("truncated.xml")).unwrap_err();
    let MjError::Load {
        source_name,
        message,
    } = &e
    else {
        panic!("{e:?}")
    };
    assert!(source_name.ends_with("truncated.xml"));
    assert!(
        message.contains("XML") || message.contains("Error"),
        "{message}"
    );
    assert!(!e.to_string().contains('\n'), "one line: {e}");
    let e = Arm::from_file(common::data("truncated.xml"), ArmConfig::default()).unwrap_err();
    assert!(matches!(e, EnvError::Mujoco(MjError::Load { .. })), "{e:?}");
    assert_no_mujoco_log();
}

#[test]
fn unknown_attribute_fails_naming_it() {
    let e = Model::from_file(common::data("unknown_attribute.xml")).unwrap_err();
    assert!(e.to_string().contains("stiffnes"), "{e}");
    let xml = std::fs::read_to_string(common::data("unknown_attribute.xml")).unwrap();
    let e = Model::from_xml_str(&xml).unwrap_err();
    assert!(
        e.to_string().contains("stiffnes") && e.to_string().contains("<string>"),
        "{e}"
    );
}

#[test]
fn model_without_motor_actuators_is_a_clear_error() {
    let e = Arm::from_file(common::data("no_actuators.xml"), ArmConfig::default()).unwrap_err();
    assert!(matches!(e, EnvError::NoMotorActuators), "{e:?}");
    assert!(e.to_string().contains("motor"), "{e}");
}

#[test]
fn missing_file_is_an_io_error() {
    let e = Model::from_file(common::data("does_not_exist.xml")).unwrap_err();
    assert!(matches!(e, MjError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("does_not_exist.xml"));
}

#[test]
fn load_warnings_are_surfaced_not_failures() {
    let m = Model::from_file(common::data("load_warning.xml")).unwrap();
    assert_eq!(m.nv(), 1);
    assert!(
        m.load_warnings().iter().any(|w| w.contains("NaN")),
        "{:?}",
        m.load_warnings()
    );
    let arm = Arm::from_file(common::data("load_warning.xml"), ArmConfig::default()).unwrap();
    assert_eq!(arm.load_warnings(), m.load_warnings());
    // A clean model has none.
    assert!(Model::from_file(common::pr2())
        .unwrap()
        .load_warnings()
        .is_empty());
    assert_no_mujoco_log();
}

#[test]
fn engine_error_inside_a_step_is_caught_and_the_process_lives() {
    // Once the boxes land, the constraint solver needs more than the model's small stack and
    // MuJoCo calls mju_error inside mj_step.
    let model = Model::from_file(common::data("stack_overflow.xml")).unwrap();
    let mut d = Data::new(&model).unwrap();
    let mut steps = 0;
    let e = loop {
        match d.step() {
            Ok(()) => steps += 1,
            Err(e) => break e,
        }
        assert!(steps < 2000, "no engine error provoked");
    };
    let MjError::Engine { call, message } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(*call, "mj_step");
    assert!(message.contains("Stack overflow"), "{message}");
    assert!(e.to_string().contains("reset"), "{e}");
    // The data was reset (time 0, boxes back up) and simulates again, failing the same way.
    assert_eq!(d.time(), 0.0);
    assert_eq!(d.qpos()[3], 0.5);
    let mut again = 0;
    while d.step().is_ok() {
        again += 1;
        assert!(again < 2000);
    }
    assert_eq!(again, steps, "same failure point after the reset");
    // The same through the arm environment: an EnvError, the arm back at home, time 0.
    // The boxes are not arm bodies (no controlled joint moves them), so they keep their weight.
    let mut arm = Arm::from_file(common::data("stack_overflow.xml"), ArmConfig::default()).unwrap();
    let e = (0..10)
        .find_map(|_| arm.step(&[0.5]).err())
        .expect("engine error within 2 s");
    assert!(
        matches!(e, EnvError::Mujoco(MjError::Engine { .. })),
        "{e:?}"
    );
    assert_eq!(arm.time(), 0.0);
    // Other models still simulate in this process.
    let mut good = pr2();
    good.step(&[0.0; 5]).unwrap();
    assert_no_mujoco_log();
}

#[test]
fn nan_state_is_a_physics_fault_not_a_silent_reset() {
    let model = Model::from_file(common::pr2()).unwrap();
    let mut d = Data::new(&model).unwrap();
    d.step().unwrap();
    d.qvel_mut()[1] = f64::NAN;
    let e = d.step().unwrap_err();
    let MjError::Physics { warnings, .. } = &e else {
        panic!("{e:?}")
    };
    assert!(
        warnings.iter().any(|w| w.contains("mjWARN_BADQVEL")),
        "{warnings:?}"
    );
    // A huge position too.
    d.reset();
    d.qpos_mut()[0] = 1e12;
    let e = d.step().unwrap_err();
    assert!(e.to_string().contains("mjWARN_BADQPOS"), "{e}");
    // After a reset the data steps cleanly again.
    d.reset();
    d.step().unwrap();
    assert_no_mujoco_log();
}

#[test]
fn non_finite_or_wrong_length_actions_are_rejected() {
    let mut arm = pr2();
    assert!(matches!(
        arm.step(&[0.0; 4]),
        Err(EnvError::Length {
            expected: 5,
            got: 4,
            ..
        })
    ));
    assert!(matches!(
        arm.step(&[0.0, f64::NAN, 0.0, 0.0, 0.0]),
        Err(EnvError::NonFinite { index: 1, .. })
    ));
    assert_eq!(arm.time(), 0.0);
}

#[test]
fn unloaded_arm_with_zero_torque_stays_put() {
    let mut arm = pr2();
    for q0 in [
        arm.home(),
        vec![-1.5, 1.0, 0.7, -1.5, 2.0],
        vec![0.3, -0.3, -2.0, -0.3, 0.0],
    ] {
        arm.reset(&q0).unwrap();
        let mut worst: f64 = 0.0;
        while arm.time() < 2.0 - 1e-9 {
            let s = arm.step(&[0.0; 5]).unwrap();
            worst = worst.max(max_abs_diff(&s[..5], &q0));
        }
        assert!((arm.time() - 2.0).abs() < 1e-9);
        assert!(worst < 1e-3, "drift {worst} rad from {q0:?}");
    }
}

#[test]
fn without_counterbalance_the_arm_falls() {
    let cfg = ArmConfig {
        gravity_compensation: false,
        ..ArmConfig::default()
    };
    let mut arm = Arm::from_file(common::pr2(), cfg).unwrap();
    let q0 = arm.home();
    for _ in 0..5 {
        arm.step(&[0.0; 5]).unwrap();
    }
    // Positive lift lowers the arm.
    assert!(arm.state()[1] - q0[1] > 0.05, "{:?}", arm.state());
}

#[test]
fn payload_of_300_g_sags_and_is_not_compensated() {
    let mut arm = pr2();
    let q0 = arm.home();
    arm.set_payload(0.3).unwrap();
    assert_eq!(arm.payload(), 0.3);
    while arm.time() < 2.0 - 1e-9 {
        arm.step(&[0.0; 5]).unwrap();
    }
    let s = arm.state();
    let sag: Vec<f64> = s[..5].iter().zip(&q0).map(|(a, b)| a - b).collect();
    eprintln!("sag over 2 s under 0.3 kg (rad, per joint): {sag:?}");
    // The lift joint goes down (positive), the wrist flexes.
    assert!(sag[1] > 0.01, "lift sag {sag:?}");
    assert!(
        sag.iter().map(|x| x.abs()).fold(0.0, f64::max) > 0.02,
        "{sag:?}"
    );
    // Removing the payload again: the arm stays put where it is.
    arm.set_payload(0.0).unwrap();
    let q1 = arm.state()[..5].to_vec();
    let s = arm.step(&[0.0; 5]).unwrap();
    // It is still moving from the sag; the velocities only decay (damping), no new sag.
    assert!(s[..5].iter().zip(&q1).all(|(a, b)| (a - b).abs() < 0.2));
}

#[test]
fn payload_out_of_range_or_without_body_is_an_error() {
    let mut arm = pr2();
    assert!(matches!(
        arm.set_payload(2.5),
        Err(EnvError::PayloadRange { .. })
    ));
    assert!(matches!(
        arm.set_payload(-0.1),
        Err(EnvError::PayloadRange { .. })
    ));
    assert!(matches!(
        arm.set_payload(f64::NAN),
        Err(EnvError::PayloadRange { .. })
    ));
    arm.set_payload(2.0).unwrap();
    let cfg = ArmConfig {
        payload_body: "no_such_body".into(),
        ..ArmConfig::default()
    };
    let mut arm = Arm::from_file(common::pr2(), cfg).unwrap();
    let e = arm.set_payload(0.3).unwrap_err();
    assert!(
        matches!(e, EnvError::NoPayloadBody { .. }) && e.to_string().contains("no_such_body"),
        "{e}"
    );
}

#[test]
fn velocity_limit_holds_on_a_single_joint() {
    // Full torque on the light wrist roll only (damping 0.1: unlimited it would spin to 30 rad/s).
    let cfg = ArmConfig {
        control_period_s: 0.001,
        ..ArmConfig::default()
    };
    let mut arm = Arm::from_file(common::pr2(), cfg).unwrap();
    let mut vmax: f64 = 0.0;
    for _ in 0..1000 {
        let s = arm.step(&[0.0, 0.0, 0.0, 0.0, 3.0]).unwrap();
        vmax = vmax.max(s[9].abs());
    }
    // Steady state of b qd = -k_vel (qd - v_max) with the wrist roll's k_vel = 2 and b = 0.1:
    // qd = k v_max / (k + b) = 2.857 rad/s. The clamp acts one timestep late, so the first
    // approach may overshoot by a few mrad/s.
    let steady = 2.0 * 3.0 / 2.1;
    assert!(
        vmax <= steady + 0.01 && vmax > steady - 0.01,
        "max speed {vmax}"
    );
}

/// The PR2 safety controller's limit is soft: a joint pushed by a coupled joint exceeds it by
/// the disturbance torque / k_vel (here ~0.6 N·m / 10 = 0.06 rad/s at most).
#[test]
fn velocity_limit_holds() {
    // 10 ms periods so every period boundary is checked; full torque on the light wrist roll
    // (damping 0.1: unlimited it would spin up to 30 rad/s).
    let cfg = ArmConfig {
        control_period_s: 0.01,
        ..ArmConfig::default()
    };
    let mut arm = Arm::from_file(common::pr2(), cfg.clone()).unwrap();
    let mut vmax: f64 = 0.0;
    for _ in 0..150 {
        let s = arm.step(&[0.0, 0.0, 3.0, 0.0, -3.0]).unwrap();
        vmax = vmax.max(s[5..].iter().map(|v| v.abs()).fold(0.0, f64::max));
    }
    assert!(vmax <= 3.0 * 1.025, "max speed {vmax}");
    assert!(vmax > 2.5, "the limit is reached, not avoided: {vmax}");
    // The applied torque shrinks: at the limit the wrist roll gets far less than the 3 N·m asked.
    let tau = arm.last_applied_torque();
    assert!(tau[4] > -1.0 && tau[4] < 0.0, "{tau:?}");
    // Off: the joint goes well past 3 rad/s.
    let mut arm = Arm::from_file(
        common::pr2(),
        ArmConfig {
            velocity_limit_rad_s: None,
            ..cfg
        },
    )
    .unwrap();
    let mut vmax: f64 = 0.0;
    for _ in 0..150 {
        let s = arm.step(&[0.0, 0.0, 3.0, 0.0, -3.0]).unwrap();
        vmax = vmax.max(s[5..].iter().map(|v| v.abs()).fold(0.0, f64::max));
    }
    assert!(vmax > 5.0, "{vmax}");
}

#[test]
fn actions_are_clipped_to_the_bounds() {
    let mut arm = pr2();
    arm.step(&[100.0, -100.0, 0.0, 0.0, 0.0]).unwrap();
    let tau = arm.last_applied_torque();
    assert!(
        (tau[0] - 7.0).abs() < 1e-9 && (tau[1] + 7.0).abs() < 1e-9,
        "{tau:?}"
    );
}

#[test]
fn babbling_respects_bounds_and_ranges() {
    let mut arm = pr2();
    let n = 60;
    let s = arm.babble(n, 7).unwrap();
    assert_eq!((s.s.len(), s.a.len(), s.ds.len()), (n, n, n));
    let margin = arm.config().babble_range_margin_rad;
    for i in 0..n {
        for (j, info) in arm.joints().iter().enumerate() {
            let (lo, hi) = info.action_bounds;
            assert!(s.a[i][j] >= lo && s.a[i][j] <= hi, "action {i} {j}");
            if let Some((qlo, qhi)) = info.range {
                let q = s.s[i][j] + s.ds[i][j];
                assert!(
                    q >= qlo + margin - 1e-9 && q <= qhi - margin + 1e-9,
                    "sample {i}: {} = {q}",
                    info.name
                );
            }
            assert!(
                s.s[i][5 + j].abs() <= 3.0 * 1.025,
                "velocity limit in babbling"
            );
        }
        if i + 1 < n {
            let next: Vec<f64> = s.s[i].iter().zip(&s.ds[i]).map(|(a, b)| a + b).collect();
            assert!(max_abs_diff(&next, &s.s[i + 1]) < 1e-12, "S_t+1 = S_t + dS");
        }
    }
    // The actions are spread over the bounds, not timid.
    let big = s.a.iter().filter(|a| a[0].abs() > 3.5).count();
    assert!(big > n / 5, "{big}");
    assert!((arm.time() - n as f64 * 0.5).abs() < 1e-6);
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    let run = |seed| {
        let mut arm = pr2();
        arm.set_payload(0.3).unwrap();
        arm.babble(20, seed).unwrap()
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert_eq!(a, b);
    assert_eq!(a.to_csv_string(), b.to_csv_string());
    assert_ne!(a, c);
}

#[test]
fn one_model_many_threads_each_with_its_own_data() {
    let model = Arc::new(Model::from_file(common::pr2()).unwrap());
    let run = |m: Arc<Model>, k: f64| {
        let mut d = Data::new(m).unwrap();
        d.ctrl_mut()[2] = k;
        for _ in 0..500 {
            d.step().unwrap();
        }
        d.qpos().to_vec()
    };
    let seq: Vec<Vec<f64>> = (0..4)
        .map(|k| run(Arc::clone(&model), k as f64 * 0.5))
        .collect();
    let par: Vec<Vec<f64>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4)
            .map(|k| {
                let m = Arc::clone(&model);
                s.spawn(move || run(m, k as f64 * 0.5))
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(seq, par);
    // Borrowed model, scoped threads.
    let m: &Model = &model;
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(move || {
                let mut d = Data::new(m).unwrap();
                d.step().unwrap();
            });
        }
    });
}

#[test]
fn jacobian_and_inverse_dynamics_agree_with_the_forward_pass() {
    let model = Model::from_file(common::pr2()).unwrap();
    let mut d = Data::new(&model).unwrap();
    let nv = model.nv();
    d.qpos_mut().copy_from_slice(&[-0.3, 0.4, 0.5, -0.7, 0.2]);
    d.qvel_mut().copy_from_slice(&[0.1, -0.2, 0.3, 0.0, 0.5]);
    d.ctrl_mut().copy_from_slice(&[1.0, 2.0, -0.5, 0.4, 0.1]);
    d.forward().unwrap();
    let qacc = d.qacc().to_vec();
    let qfrc_act = d.qfrc_actuator().to_vec();
    // Inverse dynamics of the forward accelerations returns the applied (actuator) forces.
    d.qacc_mut().copy_from_slice(&qacc);
    d.inverse().unwrap();
    for (k, (inv, act)) in d.qfrc_inverse().iter().zip(&qfrc_act).enumerate() {
        assert!((inv - act).abs() < 1e-6, "dof {k}: {inv} vs {act}");
    }
    // Jacobian of the payload's COM against a finite difference of its position.
    let b = model.require_id(ObjType::Body, "payload").unwrap();
    let mut jac = vec![0.0; 3 * nv];
    d.kinematics().unwrap();
    d.com_pos().unwrap();
    d.jac_body_com(b, &mut jac, None).unwrap();
    let x0 = d.xipos(b);
    let h = 1e-6;
    for k in 0..nv {
        d.qpos_mut()[k] += h;
        d.kinematics().unwrap();
        let x1 = d.xipos(b);
        d.qpos_mut()[k] -= h;
        for r in 0..3 {
            let fd = (x1[r] - x0[r]) / h;
            assert!(
                (fd - jac[r * nv + k]).abs() < 1e-4,
                "J[{r}][{k}] {fd} vs {}",
                jac[r * nv + k]
            );
        }
    }
    let mut short = vec![0.0; 2];
    assert!(matches!(
        d.jac_body_com(b, &mut short, None),
        Err(MjError::InvalidArgument(_))
    ));
    assert!(d.jac_body_com(10_000, &mut jac, None).is_err());
}

#[test]
fn name_lookups() {
    let model = Model::from_file(common::pr2()).unwrap();
    let j = model
        .require_id(ObjType::Joint, "r_wrist_flex_joint")
        .unwrap();
    assert_eq!(
        model.name(ObjType::Joint, j).as_deref(),
        Some("r_wrist_flex_joint")
    );
    assert_eq!(model.jnt_range(j), Some((-2.18, 0.0)));
    let e = model.require_id(ObjType::Actuator, "nope").unwrap_err();
    assert!(e.to_string().contains("no actuator named 'nope'"), "{e}");
    assert_eq!(model.name(ObjType::Body, 10_000), None);
    assert!(model.id(ObjType::Key, "home").is_some());
}

#[test]
fn reset_sets_the_pose_and_rejects_bad_ones() {
    let mut arm = pr2();
    arm.step(&[1.0; 5]).unwrap();
    arm.reset(&[0.1, 0.2, 0.3, -0.4, 0.5]).unwrap();
    assert_eq!(arm.time(), 0.0);
    assert_eq!(
        arm.state(),
        vec![0.1, 0.2, 0.3, -0.4, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0]
    );
    let e = arm.reset(&[0.0, 0.0, 0.0, 0.5, 0.0]).unwrap_err();
    assert!(
        matches!(e, EnvError::OutOfRange { .. }) && e.to_string().contains("r_wrist_flex_joint"),
        "{e}"
    );
    assert!(matches!(arm.reset(&[0.0; 3]), Err(EnvError::Length { .. })));
}

#[test]
fn a_second_small_arm_runs_through_the_same_code() {
    let path = common::data("two_link_arm.xml");
    let mut arm = Arm::from_file(&path, ArmConfig::default()).unwrap();
    // The passive wrist has no actuator, so it is not part of the state.
    let names: Vec<&str> = arm.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["shoulder", "elbow"]);
    assert_eq!(arm.state().len(), 4);
    assert_eq!(arm.timestep(), 0.002);
    assert_eq!(arm.substeps(), 250);
    // Counterbalanced and unloaded, it stays put (RK4 integrator path).
    let q0 = arm.home();
    for _ in 0..10 {
        arm.step(&[0.0, 0.0]).unwrap();
    }
    assert!(
        max_abs_diff(&arm.state()[..2], &q0) < 1e-3,
        "{:?}",
        arm.state()
    );
    arm.set_payload(0.5).unwrap();
    for _ in 0..5 {
        arm.step(&[0.0, 0.0]).unwrap();
    }
    assert!(
        max_abs_diff(&arm.state()[..2], &q0) > 0.01,
        "payload sags: {:?}",
        arm.state()
    );
    // Babbling and determinism.
    let mut a = Arm::from_file(&path, ArmConfig::default()).unwrap();
    let mut b = Arm::from_file(&path, ArmConfig::default()).unwrap();
    let sa = a.babble(30, 11).unwrap();
    assert_eq!(sa, b.babble(30, 11).unwrap());
    for (i, s) in sa.s.iter().enumerate() {
        assert!(
            s[0].abs() <= 1.5 && s[1].abs() <= 2.0,
            "sample {i}: {s:?} a {:?} prev {:?} {:?}",
            sa.a[i],
            sa.s[i - 1],
            sa.a[i - 1]
        );
        assert!(sa.a[i][0].abs() <= 2.0 && sa.a[i][1].abs() <= 1.0);
    }
    assert_eq!(
        sa.header(),
        [
            "q.shoulder",
            "q.elbow",
            "qd.shoulder",
            "qd.elbow",
            "tau.shoulder",
            "tau.elbow",
            "dq.shoulder",
            "dq.elbow",
            "dqd.shoulder",
            "dqd.elbow"
        ]
    );
}

#[test]
fn control_period_must_be_a_multiple_of_the_timestep() {
    let cfg = ArmConfig {
        control_period_s: 0.0015,
        ..ArmConfig::default()
    };
    let e = Arm::from_file(common::pr2(), cfg).unwrap_err();
    assert!(
        matches!(
            e,
            EnvError::Config {
                key: "control_period_s",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn samples_csv_is_written_atomically_with_a_header() {
    let mut arm = pr2();
    let s = arm.babble(3, 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("out/babble.csv");
    s.write_csv(&p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap().split(',').count(), 25);
    assert_eq!(lines.count(), 3);
    assert_eq!(std::fs::read_dir(p.parent().unwrap()).unwrap().count(), 1);
}

#[test]
fn armature_setting_slows_a_light_joint_and_names_bad_joints() {
    // Wrist roll alone, 0.3 N m from rest for one 0.5 s period: with 0.2 kg m^2 of armature
    // (time constant I/b = 2 s instead of 0.26 s with the model's 0.025) it moves far less.
    let run = |armature: Option<f64>| {
        let mut cfg = ArmConfig {
            joints: vec!["r_wrist_roll_joint".into()],
            ..ArmConfig::default()
        };
        if let Some(a) = armature {
            cfg.armature.insert("r_wrist_roll_joint".into(), a);
        }
        let mut arm = Arm::from_file(common::pr2(), cfg).unwrap();
        let dof = arm.joints()[0].dof_adr;
        let armature_in_model = arm.model().dof_armature(dof);
        let q0 = arm.state()[0];
        let s = arm.step(&[0.3]).unwrap();
        (s[0] - q0, s[1], armature_in_model)
    };
    let (dq0, v0, a0) = run(None);
    let (dq1, v1, a1) = run(Some(0.2));
    assert_eq!((a0, a1), (0.025, 0.2));
    // with the model's armature (I = 0.0258 with the palm): v = 3 (1 - e^(-0.5 * 0.1 / 0.0258))
    // = 2.57 rad/s, below the 2.857 rad/s where the safety controller (k_vel 2) starts to bite
    assert!((v0 - 2.57).abs() < 0.05, "v0 {v0}");
    // with it: v = (tau/b)(1 - e^(-t b/I)) = 3 (1 - e^-0.25) = 0.66 rad/s
    assert!((v1 - 0.66).abs() < 0.1, "v1 {v1}");
    assert!(dq1 < 0.5 * dq0, "dq {dq1} vs {dq0}");

    let mut cfg = ArmConfig::default();
    cfg.armature.insert("r_wrist_rol_joint".into(), 0.2);
    let e = Arm::from_file(common::pr2(), cfg).unwrap_err().to_string();
    assert!(
        e.contains("armature")
            && e.contains("r_wrist_rol_joint")
            && e.contains("r_wrist_roll_joint"),
        "{e}"
    );
    let mut cfg = ArmConfig::default();
    cfg.armature.insert("r_wrist_roll_joint".into(), -1.0);
    assert!(Arm::from_file(common::pr2(), cfg)
        .unwrap_err()
        .to_string()
        .contains("armature"));
}

/// A joint without a safety controller of its own gets the default velocity gain, capped at
/// half the gain at which the explicit clamp overshoots at its inertia: the xArm 7's light wrist
/// roll gets far less than the default 10, its heavy shoulder the default; the PR2's joints keep
/// the gains of its `safety:<joint>` numerics.
#[test]
fn the_default_velocity_gain_is_capped_at_the_clamps_stable_gain() {
    let arm = Arm::from_file(common::data("xarm7_arm.xml"), ArmConfig::default()).unwrap();
    let k = |name: &str| {
        arm.joints()
            .iter()
            .find(|j| j.name == name)
            .unwrap()
            .safety
            .k_velocity
    };
    let default = ArmConfig::default().velocity_gain;
    assert_eq!(k("joint1"), default);
    let wrist = k("joint7");
    // Inertia about 1.3e-4 kg m^2 plus 2 N m s/rad of damping at 1 ms: (I + b dt) / dt / 2.
    assert!(wrist > 1.0 && wrist < 1.2, "joint7 k_velocity {wrist}");
    let pr2 = Arm::from_file(common::pr2(), ArmConfig::default()).unwrap();
    let flex = pr2
        .joints()
        .iter()
        .find(|j| j.name == "r_wrist_flex_joint")
        .unwrap();
    assert_eq!(flex.safety.k_velocity, 4.0, "the model's numeric is kept");
}

#[test]
fn a_payload_that_changes_nothing_is_an_error() {
    let light = |payload_body: &str, joints: &[&str]| {
        let cfg = ArmConfig {
            payload_body: payload_body.into(),
            joints: joints.iter().map(|j| j.to_string()).collect(),
            ..ArmConfig::default()
        };
        Arm::from_file(common::data("light_two_link.xml"), cfg).unwrap()
    };
    // A link of 0.3 kg given a payload of 0.3 kg: its mass does not change.
    let mut arm = light("link2", &[]);
    let e = arm.set_payload(0.3).unwrap_err();
    assert!(matches!(e, EnvError::PayloadUnchanged { .. }), "{e}");
    assert!(e.to_string().contains("`arm.env.payload_body`"), "{e}");
    // Another mass on it changes the arm.
    arm.set_payload(0.5).unwrap();
    // A body above the controlled joints: nothing carries it.
    let arm = light("base", &[]);
    let e = arm.check_payload(0.3).unwrap_err();
    assert!(
        matches!(e, EnvError::PayloadNotCarried { .. }) && e.to_string().contains("j1, j2"),
        "{e}"
    );
    // link1 moves with j1 only: with j2 alone controlled, nothing controlled carries it.
    let e = light("link1", &["j2"]).check_payload(0.5).unwrap_err();
    assert!(matches!(e, EnvError::PayloadNotCarried { .. }), "{e}");
    assert!(light("link1", &["j1"]).check_payload(0.5).is_ok());
    // The missing body's error names the real key.
    let e = light("no_such_body", &[]).check_payload(0.3).unwrap_err();
    assert!(e.to_string().contains("`arm.env.payload_body`"), "{e}");
}

#[test]
fn the_env_report_says_what_is_applied() {
    use sensorimotor::env::{PayloadReport, PidGains, Source};
    let mut cfg = ArmConfig {
        gravity_compensation: false,
        ..ArmConfig::default()
    };
    cfg.safety.insert(
        "r_wrist_roll_joint".into(),
        sensorimotor::env::JointSafety::velocity_only(3.0),
    );
    let arm = Arm::from_file(common::pr2(), cfg).unwrap();
    let mut gains = std::collections::BTreeMap::new();
    let g = PidGains {
        p: 1.0,
        i: 0.0,
        d: 0.5,
        i_clamp: 0.0,
    };
    gains.insert("r_wrist_flex_joint".to_string(), g);
    let r = arm.env_report(&gains).unwrap();
    assert_eq!(r.gravity_compensation, None);
    assert_eq!(r.velocity_limit, Some(3.0));
    assert_eq!(r.velocity_unit, "rad/s");
    let sources: Vec<Source> = r.safety.iter().map(|(_, _, s)| *s).collect();
    assert_eq!(sources[0], Source::Model);
    assert_eq!(sources[4], Source::Config);
    assert_eq!(r.safety[4].1.k_velocity, 3.0);
    assert!(
        matches!(&r.payload, PayloadReport::Carried { name, kg, joints }
        if name == "payload" && *kg == 0.0 && joints.len() == 5)
    );
    assert_eq!(r.pid[3].1, Some((g, Source::Config)));
    assert!(matches!(r.pid[0].1, Some((_, Source::Model))));
    let s = r.summary(true);
    assert!(s.contains("gravity compensation: off"), "{s}");
    assert!(s.contains("r_wrist_roll_joint from arm.env.safety"), "{s}");
    assert!(
        s.contains("r_wrist_flex_joint from baselines.pid_gains"),
        "{s}"
    );
    assert!(!r.summary(false).contains("PID"), "{s}");
    // Defaults on the light arm: compensation on, the fallback gain where the model has none,
    // and no PID gains.
    let cfg = ArmConfig {
        velocity_gain: 7.0,
        ..ArmConfig::default()
    };
    let arm = Arm::from_file(common::data("two_link_arm.xml"), cfg).unwrap();
    let r = arm.env_report(&Default::default()).unwrap();
    assert!(matches!(r.gravity_compensation, Some((n, kg)) if n >= 2 && kg > 0.0));
    assert!(r
        .safety
        .iter()
        .all(|(_, s, src)| *src == Source::Fallback && s.k_velocity == 7.0));
    let d = r.detailed();
    assert!(d.contains("missing (add <numeric name=\"pid:"), "{d}");
    assert!(d.contains("arm.env.velocity_gain"), "{d}");
    assert!(r.pid.iter().all(|(_, g)| g.is_none()));
}
