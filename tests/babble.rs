//! Motor babbling on arms nobody tuned it for: every joint moves (or the babble says which did
//! not and why), redraws and fallbacks act per joint, and the sensed amplitude finds a usable
//! range far below the bound.

use sensorimotor::env::{
    Arm, ArmConfig, BabbleDraw, BabbleLookahead, JointBabble, Samples, MIN_ACTION_SPREAD,
    RANGE_START_SLACK,
};

use crate::common;

fn babble(model: &str, draw: BabbleDraw, seed: u64) -> (Arm, Samples) {
    let cfg = ArmConfig {
        babble_draw: draw,
        ..ArmConfig::default()
    };
    let mut arm = Arm::from_file(common::data(model), cfg).expect("test arm loads");
    let s = arm.babble(20, seed).unwrap();
    (arm, s)
}

/// The light 7-joint arm with little damping: a babble that redraws and falls back on all
/// joints together ends on the zero action; per joint, every joint's actions spread, for the
/// default draw and the paper's uniform one, on several seeds.
#[test]
fn babbling_moves_every_joint_of_the_light_seven_joint_arm() {
    for draw in [
        BabbleDraw::Sensed,
        BabbleDraw::Uniform,
        BabbleDraw::UsableEffort,
    ] {
        for seed in 0..3 {
            let (arm, s) = babble("light_seven_joint.xml", draw, seed);
            assert!(
                s.unmoved().is_empty(),
                "{draw:?} seed {seed}: {:?}",
                s.unmoved()
            );
            for (j, b) in arm.joints().iter().zip(&s.per_joint) {
                assert!(
                    b.spread >= MIN_ACTION_SPREAD,
                    "{draw:?} seed {seed}: {} spread {}",
                    j.name,
                    b.spread
                );
                let k = index(&arm, &j.name);
                let moved = s.ds.iter().map(|d| d[k].abs()).fold(0.0, f64::max);
                assert!(
                    moved > 1e-3,
                    "{draw:?} seed {seed}: {} moved at most {moved} rad",
                    j.name
                );
            }
        }
    }
}

fn index(arm: &Arm, name: &str) -> usize {
    arm.joints().iter().position(|j| j.name == name).unwrap()
}

/// Motors geared 30:1 on light links: a hundredth of the bound already reaches the velocity limit
/// in a period, so every uniform sample is cut by the safety controller; the sensed amplitude
/// shrinks below a tenth of the bound and most of its later samples are not cut.
#[test]
fn the_sensed_amplitude_finds_the_usable_range_of_over_strong_motors() {
    let (_, uniform) = babble("strong_motor_two_link.xml", BabbleDraw::Uniform, 0);
    let cut = |s: &Samples, from: usize| {
        s.limited[from..].iter().flatten().filter(|&&c| c).count() as f64
            / s.limited[from..].iter().flatten().count() as f64
    };
    assert!(
        cut(&uniform, 0) > 0.9,
        "uniform cut fraction {}",
        cut(&uniform, 0)
    );
    for seed in 0..3 {
        let (_, s) = babble("strong_motor_two_link.xml", BabbleDraw::Sensed, seed);
        for b in &s.per_joint {
            assert!(
                b.amplitude_end < 0.1,
                "seed {seed}: amplitude {}",
                b.amplitude_end
            );
        }
        assert!(
            cut(&s, 10) < 0.5,
            "seed {seed}: cut fraction of the last 10 samples {}",
            cut(&s, 10)
        );
    }
}

/// Joints whose range (0.08 rad) is narrower than twice the babbling margin: babbling keeps a
/// quarter of the range as their margin and stays inside the range; on this light arm no draw,
/// brake or zero effort keeps a joint within 0.02 rad of where it is for a whole 0.5 s period, so
/// the babble reports each joint with that reason (never a silent all-zero babble).
#[test]
fn a_joint_narrower_than_the_babbling_margin_is_moved_or_reported() {
    let xml = std::fs::read_to_string(common::data("light_two_link.xml"))
        .unwrap()
        .replace("range=\"-2 2\"", "range=\"-0.04 0.04\"");
    let mut arm = Arm::from_xml(&xml, ArmConfig::default()).unwrap();
    let s = arm.babble(20, 1).unwrap();
    let unmoved = s.unmoved();
    for (j, b) in s.per_joint.iter().enumerate() {
        assert!(
            (b.margin - 0.02).abs() < 1e-12,
            "joint {j}: margin {}",
            b.margin
        );
        let name = &s.joint_names[j];
        match unmoved.iter().find(|(n, _)| n == name) {
            Some((_, why)) => assert!(why.contains("[-0.04, 0.04]"), "{why}"),
            None => assert!(
                b.spread >= MIN_ACTION_SPREAD,
                "joint {j}: spread {}",
                b.spread
            ),
        }
        for (s0, d) in s.s.iter().zip(&s.ds) {
            let q = s0[j] + d[j];
            assert!(q.abs() <= 0.04 + 0.01, "joint {j} left its range: {q}");
        }
    }
}

/// A babble in which a joint's actions have almost no spread names the joint and the reason.
#[test]
fn a_joint_babbling_did_not_move_is_reported_with_its_reason() {
    let joint = |spread, fallbacks| JointBabble {
        amplitude_end: 1.0,
        envelope: (-1.0, 1.0),
        spread,
        fallbacks,
        cut: 0,
        margin: 0.05,
        range: Some((-0.1, 0.1)),
    };
    let s = Samples {
        joint_names: vec!["a".into(), "b".into()],
        s: vec![vec![0.0; 4]; 4],
        a: vec![vec![0.0; 2]; 4],
        ds: vec![vec![0.0; 4]; 4],
        limited: vec![vec![false; 2]; 4],
        per_joint: vec![joint(0.5, 0), joint(0.0, 4)],
    };
    let u = s.unmoved();
    assert_eq!(u.len(), 1, "{u:?}");
    assert_eq!(u[0].0, "b");
    assert!(u[0].1.contains("out of its usable range"), "{}", u[0].1);
}

/// The PR2's wrist flex (0.026 kg m^2 with armature, 0.1 N m s/rad, 3 rad/s velocity limit):
/// with the default look-ahead a full-amplitude draw leaves it where only the full brake keeps it
/// inside, and that brake, held for the period, drives it to the velocity limit, so nearly every
/// later sample is cut and its amplitude ends at the floor. The `rest` look-ahead refuses such
/// draws, so far fewer of the wrist's samples are cut (the babbling page of `docs/results/`).
#[test]
fn the_rest_lookahead_keeps_the_pr2_wrist_flex_from_swinging_at_its_velocity_limit() {
    let flex = |lookahead: BabbleLookahead, seed: u64| {
        let cfg = ArmConfig {
            babble_lookahead: lookahead,
            ..ArmConfig::default()
        };
        let mut arm = Arm::from_file(common::pr2(), cfg).expect("the PR2 model loads");
        let s = arm.babble(20, seed).unwrap();
        let j = s
            .joint_names
            .iter()
            .position(|n| n == "r_wrist_flex_joint")
            .expect("the wrist flex is controlled");
        let cut = s.limited.iter().filter(|l| l[j]).count() as f64 / s.limited.len() as f64;
        (cut, s.per_joint[j].amplitude_end)
    };
    for seed in [1, 7] {
        let (cut_stop, amp_stop) = flex(BabbleLookahead::Stop, seed);
        let (cut_rest, amp_rest) = flex(BabbleLookahead::Rest, seed);
        assert!(cut_stop >= 0.85, "seed {seed}: stop cut {cut_stop}");
        assert!(cut_rest <= 0.25, "seed {seed}: rest cut {cut_rest}");
        assert!(
            amp_rest > 8.0 * amp_stop,
            "seed {seed}: amplitude rest {amp_rest}, stop {amp_stop}"
        );
    }
}

/// A joint that starts at the end of its range (`range_end_two_link.xml`: the elbow at 0, its
/// range [-1.1, 0]) is babbled: its draws toward the inside stay possible, so it moves inward
/// and then both ways, on several seeds and for the default and the uniform draw.
#[test]
fn a_joint_that_starts_at_the_end_of_its_range_is_babbled() {
    for draw in [BabbleDraw::Sensed, BabbleDraw::Uniform] {
        for seed in 0..3 {
            let (arm, s) = babble("range_end_two_link.xml", draw, seed);
            assert!(
                s.unmoved().is_empty(),
                "{draw:?} seed {seed}: {:?}",
                s.unmoved()
            );
            let k = index(&arm, "j2");
            let (lo, hi) = arm.joints()[k].range.unwrap();
            let q: Vec<f64> = s.s.iter().map(|x| x[k]).collect();
            let min = q.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                min < hi - 0.1,
                "{draw:?} seed {seed}: j2 stayed above {min}"
            );
            // A start inside the margin may drift outward by the slack, from each sample's start;
            // the model's joint limit holds it within a fraction of the margin past the end.
            let m = s.per_joint[k].margin;
            assert!(RANGE_START_SLACK * m > 0.0);
            assert!(
                q.iter().all(|&v| v >= lo - m && v <= hi + m),
                "{draw:?} seed {seed}: j2 left [{lo}, {hi}] by more than its margin {m}: {q:?}"
            );
            let (up, down) = (
                s.ds.iter().any(|d| d[k] > 1e-3),
                s.ds.iter().any(|d| d[k] < -1e-3),
            );
            assert!(
                up && down,
                "{draw:?} seed {seed}: j2 moved up {up}, down {down}"
            );
        }
    }
}

/// Every joint of the xArm 7 test arm is babbled, its light wrist roll (0.17 kg, about 1e-4
/// kg m^2, no safety controller of its own) included: the default velocity gain is capped
/// where the clamp would ring ([`sensorimotor::env::DEFAULT_GAIN_STABILITY_FRACTION`]).
#[test]
fn babbling_moves_every_joint_of_the_xarm7_arm() {
    for seed in 0..2 {
        let (_, s) = babble("xarm7_arm.xml", BabbleDraw::Sensed, seed);
        assert!(s.unmoved().is_empty(), "seed {seed}: {:?}", s.unmoved());
    }
}
