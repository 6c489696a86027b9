//! The closed loop of Algorithm 1 on the simulated PR2 arm.

use sensorimotor::agent::{AfterPlan, Agent, AgentConfig, Phase};
use sensorimotor::env::{Arm, ArmConfig};
use sensorimotor::util::Validate;

use crate::common;

/// Iteration budget of "a few iterations" (at the default 0.5 s control period: 5 s).
const FEW_ITERATIONS: usize = 10;
const TOLERANCE: f64 = 0.05;

fn pr2(joints: &[&str]) -> Arm {
    let cfg = ArmConfig {
        joints: joints.iter().map(|s| s.to_string()).collect(),
        ..ArmConfig::default()
    };
    let mut arm = Arm::from_file(common::pr2(), cfg).expect("PR2 model loads");
    let q0 = sensorimotor::studies::common::initial_pose(&arm);
    arm.reset(&q0).unwrap();
    arm
}

/// A 0.5 rad step per joint, toward the side with room.
fn step_target(arm: &Arm, step: f64) -> Vec<f64> {
    let n = arm.n_joints();
    let q = arm.state()[..n].to_vec();
    arm.joints()
        .iter()
        .zip(&q)
        .map(|(j, &q)| match j.range {
            Some((_, hi)) if q + step > hi - 0.1 => q - step,
            _ => q + step,
        })
        .collect()
}

fn reach_steps(joints: &[&str], seed: u64) {
    let arm = pr2(joints);
    let mut agent = Agent::start(arm, Default::default(), seed).unwrap();
    for k in 0..2 {
        let sign = if k == 0 { 1.0 } else { -1.0 };
        let t = step_target(&agent.arm, sign * 0.5);
        let m = agent.go_to(&t, FEW_ITERATIONS + 5, TOLERANCE).unwrap();
        let settled = m.settled_after.unwrap_or(usize::MAX);
        assert!(
            settled <= FEW_ITERATIONS,
            "target {k}: settled after {:?} iterations (budget {FEW_ITERATIONS}), overshoot {:.3}",
            m.settled_after,
            m.overshoot
        );
    }
}

#[test]
fn greedy_loop_reaches_half_radian_steps_on_the_shoulder_joints() {
    reach_steps(&["r_shoulder_pan_joint", "r_shoulder_lift_joint"], 1);
}

/// All five PR2 joints, with the default (expected) cost. The PR2's forearm-roll and wrist joints
/// (0.026-0.036 kg m^2 with their rotor inertia, damping 0.1) reach the 3 rad/s limit within tens
/// of milliseconds under the paper's +-3 N m; with the paper's mean cost the search picked torques
/// far outside what babbling used, where the GP's mean falls back to "no change"; this test was
/// ignored until the expected cost became the default (docs/results/2026-12-17-expected-cost.md).
#[test]
fn greedy_loop_reaches_half_radian_steps_on_all_five_pr2_joints() {
    reach_steps(&[], 1);
}

#[test]
fn planned_control_reaches_the_target_without_overshoot() {
    let joints = ["r_shoulder_pan_joint", "r_shoulder_lift_joint"];
    let mut agent = Agent::start(pr2(&joints), Default::default(), 2).unwrap();
    // Warm up the model with one greedy move, then the planned move.
    let t0 = step_target(&agent.arm, 0.5);
    agent.go_to(&t0, FEW_ITERATIONS, TOLERANCE).unwrap();
    let t1 = step_target(&agent.arm, -0.5);
    let m = agent.go_to_planned(&t1, 25, TOLERANCE).unwrap();
    assert!(m.plans >= 1);
    assert!(
        m.overshoot <= 0.01,
        "planned overshoot {:.4} rad > 0.01",
        m.overshoot
    );
    assert!(m.settled_after.is_some(), "planned move did not settle");
}

/// Following a plan that the arm does not leave takes one control period per waypoint, the first
/// one included (`Plan::waypoints` already leaves out the root: skipping one more would steer in
/// one period to a state the plan reaches in two).
#[test]
fn a_planned_move_steers_to_every_waypoint_of_its_plan() {
    let joints = ["r_shoulder_pan_joint", "r_shoulder_lift_joint"];
    // One plan, held greedily after it (no replan once it is followed), so that the periods
    // steered along it are the periods of that plan alone.
    let cfg = AgentConfig {
        after_plan: AfterPlan::Greedy,
        ..AgentConfig::default()
    };
    let mut agent = Agent::start(pr2(&joints), cfg.checked().unwrap(), 2).unwrap();
    let t0 = step_target(&agent.arm, 0.5);
    agent.go_to(&t0, FEW_ITERATIONS, TOLERANCE).unwrap();
    let t1 = step_target(&agent.arm, -0.5);
    let iterations = 25;
    let m = agent.go_to_planned(&t1, iterations, TOLERANCE).unwrap();
    assert_eq!(
        m.plans, 1,
        "the arm left the path: this case needs one plan"
    );
    let plan = m.first_plan.as_ref().expect("a plan");
    let waypoints = plan.waypoints().len();
    assert!(waypoints >= 2, "a 0.5 rad move takes more than one period");
    let followed = agent.records[m.first_record..]
        .iter()
        .take_while(|r| r.phase == Phase::Plan)
        .count();
    assert_eq!(
        followed,
        waypoints.min(iterations),
        "{waypoints} waypoints, {followed} periods steered along the plan"
    );
}

/// [Paper] Algorithm 1 (`while S_t != S*`): with `after_plan = "replan"` (the default) a planned
/// move that ends a plan away from the goal plans again; with `"greedy"` it never plans more
/// often than the arm leaves the path. Same seed, same targets: the default plans at least as
/// often, and the move is followed along plans until the arm is at the goal or out of replans.
#[test]
fn after_a_plan_the_loop_replans_until_the_goal() {
    let joints = ["r_shoulder_pan_joint", "r_shoulder_lift_joint"];
    let run = |after_plan: AfterPlan| {
        let cfg = AgentConfig {
            after_plan,
            ..AgentConfig::default()
        };
        let mut agent = Agent::start(pr2(&joints), cfg.checked().unwrap(), 1).unwrap();
        let t0 = step_target(&agent.arm, 0.5);
        agent.go_to(&t0, FEW_ITERATIONS, TOLERANCE).unwrap();
        let t1 = step_target(&agent.arm, -0.5);
        let m = agent.go_to_planned(&t1, 20, TOLERANCE).unwrap();
        let first_hold = agent.records[m.first_record..]
            .iter()
            .position(|r| r.phase != Phase::Plan);
        let at_hold = first_hold.filter(|&k| k > 0).map(|k| {
            let r = &agent.records[m.first_record + k - 1];
            r.q.iter()
                .zip(&t1)
                .all(|(q, t)| (q - t).abs() <= agent.cfg.planner.goal_tolerance_pos)
                && r.qd
                    .iter()
                    .all(|v| v.abs() <= agent.cfg.planner.goal_tolerance_vel)
        });
        (m.plans, at_hold)
    };
    let (greedy_plans, _) = run(AfterPlan::Greedy);
    let (plans, at_hold) = run(AfterPlan::Replan);
    assert!(plans >= greedy_plans, "{plans} plans < {greedy_plans}");
    // The greedy hold starts only at the goal, or once the replans are used up.
    if let Some(at_goal) = at_hold {
        assert!(
            at_goal || plans > AgentConfig::default().max_replans,
            "held greedily away from the goal after {plans} plans"
        );
    }
}

#[test]
fn payload_added_mid_run_is_detected_and_the_target_reacquired() {
    let joints = ["r_shoulder_pan_joint", "r_shoulder_lift_joint"];
    let mut agent = Agent::start(pr2(&joints), Default::default(), 3).unwrap();
    let t = step_target(&agent.arm, 0.5);
    agent.go_to(&t, FEW_ITERATIONS, TOLERANCE).unwrap();
    let replaced_before = agent.total_replaced();
    agent.schedule_payload(agent.arm.time(), 0.3);
    let m = agent.go_to(&t, 20, TOLERANCE).unwrap();
    assert!((agent.arm.payload() - 0.3).abs() < 1e-12);
    assert!(
        agent.total_replaced() > replaced_before,
        "no sample replaced after loading"
    );
    // Re-acquired: within 0.05 rad at the end of the move and staying there. How many iterations
    // it takes is claim C6b of the `adaptation` experiment.
    assert!(
        m.settled_after.is_some(),
        "target not re-acquired after loading"
    );
}

#[test]
fn same_seed_gives_the_same_records() {
    let run = |seed| {
        let joints = ["r_shoulder_pan_joint", "r_shoulder_lift_joint"];
        let mut agent = Agent::start(pr2(&joints), Default::default(), seed).unwrap();
        let t = step_target(&agent.arm, 0.5);
        agent.go_to(&t, 6, TOLERANCE).unwrap();
        agent
            .records
            .iter()
            .map(|r| {
                (
                    r.phase,
                    r.q.clone(),
                    r.qd.clone(),
                    r.tau.clone(),
                    r.pred_q.clone(),
                    r.added,
                    r.replaced,
                )
            })
            .collect::<Vec<_>>()
    };
    let a = run(7);
    let b = run(7);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert!(a.iter().any(|r| r.0 == Phase::Babble) && a.iter().any(|r| r.0 == Phase::Control));
    let c = run(8);
    assert_ne!(
        format!("{a:?}"),
        format!("{c:?}"),
        "a different seed should differ"
    );
}

/// The real studies through the binary on the small test arm (`--model`): every experiment runs,
/// writes its files with the documented columns, and exits 0 or 1 (a claim outcome), never 2.
#[test]
fn every_study_runs_on_another_arm_through_the_cli() {
    let out = tempfile::tempdir().unwrap();
    for exp in sensorimotor::studies::names() {
        let o = common::bin()
            .current_dir(common::root())
            // The true-model baselines are tested on their own (below); here, every study's files.
            .args([
                "run",
                exp,
                "--seed",
                "0",
                "--true-model",
                "false",
                "--model",
            ])
            .arg(common::data("two_link_arm.xml"))
            .arg("--out")
            .arg(out.path())
            .output()
            .unwrap();
        let code = o.status.code();
        assert!(matches!(code, Some(0) | Some(1)), "{exp}: {o:?}");
        let runs: Vec<_> = std::fs::read_dir(out.path().join(exp)).unwrap().collect();
        assert_eq!(runs.len(), 1, "{exp}: one run directory");
        let dir = runs[0].as_ref().unwrap().path();
        for f in [
            "spec.resolved.toml",
            "provenance.toml",
            "metrics.csv",
            "claims.json",
        ] {
            assert!(dir.join(f).is_file(), "{exp}: {f} missing");
        }
        let traj = std::fs::read_to_string(dir.join("seed-0/trajectory.csv")).unwrap();
        let header: Vec<&str> = traj.lines().next().unwrap().split(',').collect();
        for c in [
            "time",
            "phase",
            "q.shoulder",
            "qd.shoulder",
            "tau.shoulder",
            "target.elbow",
            "decide_s",
        ] {
            assert!(
                header.contains(&c),
                "{exp}: trajectory.csv lacks {c}: {header:?}"
            );
        }
        assert!(
            traj.lines().count() > 21,
            "{exp}: babbling and control rows"
        );
        let claims: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("claims.json")).unwrap())
                .unwrap();
        for c in claims.as_array().unwrap() {
            for k in ["id", "description", "value", "threshold", "passed"] {
                assert!(c.get(k).is_some(), "{exp}: claims.json entry lacks {k}");
            }
        }
        let prov = std::fs::read_to_string(dir.join("provenance.toml")).unwrap();
        assert!(prov.contains("mujoco_version = \"2.2.2\""), "{prov}");
    }
}

/// `run learning` reports the true model's and the stock PID's values beside C3 (claims.json and
/// metrics), on an arm whose PID gains come from the spec.
#[test]
fn learning_reports_the_true_model_and_pid_beside_c3() {
    let out = tempfile::tempdir().unwrap();
    let o = common::bin()
        .current_dir(common::root())
        .args(["run", "learning", "--seed", "0", "--model"])
        .arg(common::data("two_link_arm.xml"))
        .args([
            "--set",
            "targets.count=1",
            "--set",
            "targets.iterations=4",
            "--set",
            "baselines.pid_gains={shoulder={p=40.0,i=5.0,d=2.0,i_clamp=1.0},elbow={p=20.0,i=2.0,d=1.0,i_clamp=0.5}}",
            "--out",
        ])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0) | Some(1)), "{o:?}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("reference (worst)") && stdout.contains("true model"),
        "{stdout}"
    );
    let dir = std::fs::read_dir(out.path().join("learning"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("claims.json")).unwrap()).unwrap();
    let c3 = claims
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == "C3")
        .unwrap();
    let labels: Vec<&str> = c3["references"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["stock PID (control periods)", "true model"]);
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let header = metrics.lines().next().unwrap();
    for c in [
        "true_model.settle_iters_worst",
        "pid.settle_s_worst",
        "babble_limited_fraction.shoulder",
        "pred_err_q_median.elbow",
    ] {
        assert!(header.split(',').any(|h| h == c), "metrics.csv lacks {c}");
    }
    assert!(dir.join("seed-0/decisions.csv").is_file());
    assert!(dir.join("seed-0/true_model_trajectory.csv").is_file());
}

/// With `--model`, a joint subset set on the command line that names that arm's joints is the
/// controlled set (it was once dropped with the spec's PR2 names); one that also names a joint the
/// arm lacks is refused with exit 2, naming it; one naming none of its joints is not applied, and
/// a note on stderr says so.
#[test]
fn a_joint_subset_of_the_model_given_by_model_is_controlled() {
    let out = tempfile::tempdir().unwrap();
    let run = |joints: &str| {
        let subset = format!("arm.env.joints={joints}");
        let sets = [
            subset.as_str(),
            "targets.count=1",
            "targets.iterations=2",
            "agent.babble_samples=5",
        ];
        test_arm_command("learning", &sets, out.path(), false)
            .output()
            .unwrap()
    };
    let o = run(r#"["shoulder"]"#);
    assert!(matches!(o.status.code(), Some(0) | Some(1)), "{o:?}");
    let (_, _, dir) = run_metrics(out.path(), "learning");
    let traj = std::fs::read_to_string(dir.join("seed-0/trajectory.csv")).unwrap();
    let head: Vec<&str> = traj.lines().next().unwrap().split(',').collect();
    assert!(head.contains(&"q.shoulder"), "{head:?}");
    assert!(!head.contains(&"q.elbow"), "the elbow is locked: {head:?}");

    let o = run(r#"["shoulder","wrist"]"#);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("'wrist' is not a motor-driven joint"), "{err}");

    let o = run(r#"["shouldr"]"#);
    assert!(matches!(o.status.code(), Some(0) | Some(1)), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(r#"arm.env.joints ["shouldr"] names none of the motor-driven joints"#)
            && err.contains("(shoulder, elbow)"),
        "{err}"
    );
}

/// Runs `learning` on the five default seeds on `model` (learned loop only) and returns the
/// claims of the run.
fn learning_claims_on(model: &str) -> serde_json::Value {
    let out = tempfile::tempdir().unwrap();
    let o = common::bin()
        .current_dir(common::root())
        .args(["run", "learning", "--true-model", "false", "--model"])
        .arg(common::data(model))
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0) | Some(1)), "{o:?}");
    let dir = std::fs::read_dir(out.path().join("learning"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    serde_json::from_str(&std::fs::read_to_string(dir.join("claims.json")).unwrap()).unwrap()
}

fn claim<'a>(claims: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    claims
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap()
}

/// Runs `learning` (learned loop) on `model` over seeds 0-9 with `sets` through `sweep`, and
/// returns per seed whether C2 and C3 passed and C3's value.
fn learning_over_ten_seeds(model: &str, sets: &[&str]) -> Vec<(u64, bool, bool, String)> {
    let out = tempfile::tempdir().unwrap();
    let mut c = common::bin();
    c.current_dir(common::root())
        .args(["sweep", "learning", "--seeds", "0..10", "--model"])
        .arg(common::data(model))
        .arg("--out")
        .arg(out.path().join("sweep"));
    for s in sets {
        c.args(["--set", s]);
    }
    let o = c.output().unwrap();
    // 0: every claim passed on every seed; 1: some claim failed on a seed (the rows say which).
    assert!(matches!(o.status.code(), Some(0) | Some(1)), "{o:?}");
    let mut r = csv::Reader::from_path(out.path().join("sweep").join("summary.csv")).unwrap();
    let head = r.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let (seed, c2, c3, c3v) = (
        col("seed"),
        col("claim_C2_passed"),
        col("claim_C3_passed"),
        col("claim_C3"),
    );
    let rows: Vec<_> = r
        .records()
        .map(|row| {
            let row = row.unwrap();
            (
                row[seed].parse().unwrap(),
                &row[c2] == "1",
                &row[c3] == "1",
                row[c3v].to_string(),
            )
        })
        .collect();
    assert_eq!(rows.len(), 10, "one row per seed");
    rows
}

/// Asserts that C2 and C3 passed on every seed of `rows`, naming the seeds that did not.
fn assert_c2_c3_on_every_seed(arm: &str, rows: &[(u64, bool, bool, String)]) {
    let failed: Vec<String> = rows
        .iter()
        .filter(|(_, c2, c3, _)| !(c2 & c3))
        .map(|(s, c2, c3, v)| format!("seed {s}: C2 {c2}, C3 {c3} ({v})"))
        .collect();
    assert!(failed.is_empty(), "{arm}: {failed:?}");
}

/// The learning study settles every new target within its budget (C3, 10 iterations) on a light
/// planar two-link arm of about 0.005 kg m^2 per link and 0.05 N m s/rad (motors of +-0.5 N m,
/// so 0.15 N m already drives a joint to the 3 rad/s limit), on every default seed, with C1 and
/// C2 passing too; C2 and C3 on seeds 0-9.
#[test]
fn learning_settles_on_a_light_two_link_arm() {
    let c = learning_claims_on("light_two_link.xml");
    for id in ["C1", "C2", "C3"] {
        assert_eq!(claim(&c, id)["passed"], true, "{id}: {}", claim(&c, id));
    }
    let rows = learning_over_ten_seeds("light_two_link.xml", &[]);
    assert_c2_c3_on_every_seed("light_two_link.xml", &rows);
}

/// The same on a 7-joint arm (3-joint shoulder, elbow, forearm roll, 2-joint wrist; 0.02-2.2
/// kg m^2, 0.3-8 N m s/rad), over seeds 0-9 with the default babbling (sensed amplitude,
/// centred on the stopping brake); the figures per seed are on the babbling page of
/// `docs/results/`.
#[test]
fn learning_settles_on_a_seven_joint_arm() {
    let c = learning_claims_on("seven_joint.xml");
    for id in ["C1", "C2", "C3"] {
        assert_eq!(claim(&c, id)["passed"], true, "{id}: {}", claim(&c, id));
    }
    let rows = learning_over_ten_seeds("seven_joint.xml", &[]);
    assert_c2_c3_on_every_seed("seven_joint.xml", &rows);
}

/// On the two-link arm whose motors are geared far beyond its links' need
/// (`strong_motor_two_link.xml`: about a hundredth of the bound drives a joint to its velocity
/// limit in one period), the default babbling finds the usable range, and with the action box
/// narrowed to what babbling used (`agent.select.bounds = "babbled"`) the loop settles the
/// targets on seeds 0-9 (with the paper's box, 16 on every seed: the search then explores a box
/// a hundred times the range the model has seen). C2 passes on every seed and C3 on at least 9;
/// a seed whose C3 misses is split by the true-model reference: the same search on the
/// simulator settles it within the budget, so the miss is the learned model's, not the search's
/// (seed 1 with the Gauss–Newton start: 11, the simulator 3).
#[test]
fn learning_settles_on_the_strong_motor_arm_in_the_babbled_box() {
    let arm = "strong_motor_two_link.xml";
    let bounds = "agent.select.bounds=\"babbled\"";
    let rows = learning_over_ten_seeds(arm, &[bounds]);
    assert!(rows.iter().all(|r| r.1), "{arm}: C2 failed: {rows:?}");
    let missed: Vec<u64> = rows.iter().filter(|r| !r.2).map(|r| r.0).collect();
    assert!(
        missed.len() <= 1,
        "{arm}: C3 missed on seeds {missed:?}: {rows:?}"
    );
    for seed in missed {
        let out = tempfile::tempdir().unwrap();
        let o = common::bin()
            .current_dir(common::root())
            .args(["run", "learning", "--true-model", "true", "--seed"])
            .arg(seed.to_string())
            .arg("--model")
            .arg(common::data(arm))
            .args(["--set", bounds, "--out"])
            .arg(out.path())
            .output()
            .unwrap();
        assert!(matches!(o.status.code(), Some(0) | Some(1)), "{o:?}");
        let (_, claims, _) = run_metrics(out.path(), "learning");
        let reference = claims["C3"]["references"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["label"] == "true model")
            .unwrap()["value"]
            .as_f64()
            .unwrap();
        assert!(
            reference <= FEW_ITERATIONS as f64,
            "{arm} seed {seed}: the simulator as the model needs {reference} iterations too"
        );
    }
}

/// Reads `metrics.csv` (one seed) of the only run directory under `out/exp` as a map, and the
/// claims of `claims.json` by id.
pub(crate) fn run_metrics(
    out: &std::path::Path,
    exp: &str,
) -> (
    std::collections::BTreeMap<String, f64>,
    std::collections::BTreeMap<String, serde_json::Value>,
    std::path::PathBuf,
) {
    let runs: Vec<_> = std::fs::read_dir(out.join(exp)).unwrap().collect();
    assert_eq!(runs.len(), 1, "{exp}: one run directory");
    let dir = runs[0].as_ref().unwrap().path();
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let vals: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let m = head.iter().map(|h| h.to_string()).zip(vals).collect();
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("claims.json")).unwrap()).unwrap();
    let c = claims
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["id"].as_str().unwrap().to_string(), c.clone()))
        .collect();
    (m, c, dir)
}

/// The command that runs `exp` on seed 0 of the two-link test arm, with `sets` (`--set`) and the
/// true-model baselines on or off, into `out`.
fn test_arm_command(
    exp: &str,
    sets: &[&str],
    out: &std::path::Path,
    true_model: bool,
) -> assert_cmd::Command {
    let mut c = common::bin();
    c.current_dir(common::root())
        .args(["run", exp, "--seed", "0", "--true-model"])
        .arg(if true_model { "true" } else { "false" })
        .arg("--model")
        .arg(common::data("two_link_arm.xml"))
        .arg("--out")
        .arg(out);
    for s in sets {
        c.args(["--set", s]);
    }
    c
}

/// Runs [`test_arm_command`]; a claim outcome (exit 0 or 1) is expected.
fn run_on_test_arm(exp: &str, sets: &[&str], out: &std::path::Path, true_model: bool) {
    let o = test_arm_command(exp, sets, out, true_model)
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0) | Some(1)), "{exp}: {o:?}");
}

pub(crate) fn run_small(exp: &str, sets: &[&str], out: &std::path::Path) {
    run_on_test_arm(exp, sets, out, false);
}

/// C5c and C5d are the all-joint comparison's ratios, written with the parts they are made of.
#[test]
fn relevance_study_reports_the_all_joint_comparison() {
    let out = tempfile::tempdir().unwrap();
    let sets = [
        "targets.count=1",
        "targets.iterations=4",
        "all_joints_targets.count=1",
        "all_joints_targets.iterations=4",
    ];
    run_small("relevance", &sets, out.path());
    let (m, c, dir) = run_metrics(out.path(), "relevance");
    let ratio = |a: &str, b: &str| m[a] / m[b];
    let c5c = c["C5c"]["value"].as_f64().unwrap();
    assert_eq!(
        c5c,
        ratio(
            "all_joints_iae_without_relevance",
            "all_joints_iae_with_relevance"
        )
    );
    assert_eq!(c5c, m["all_joints_iae_ratio_without_over_with"]);
    // C5d: at equal work (CPU time, all inputs over kept); the loops' ratio is its reference
    let c5d = c["C5d"]["value"].as_f64().unwrap();
    assert_eq!(
        c5d,
        ratio(
            "equal_work_decide_cpu_without_relevance_s",
            "equal_work_decide_cpu_with_relevance_s"
        )
    );
    assert_eq!(c5d, m["equal_work_ratio_without_over_with"]);
    assert_eq!(
        c["C5d"]["references"][0]["value"].as_f64().unwrap(),
        ratio(
            "all_joints_decide_mean_without_relevance_s",
            "all_joints_decide_mean_with_relevance_s"
        )
    );
    assert_eq!(m["equal_work_inputs_mean_without_relevance"], 6.0);
    assert!(m["equal_work_inputs_mean_with_relevance"] <= 6.0);
    for w in ["with", "without"] {
        let cpu = m[&format!("equal_work_decide_cpu_{w}_relevance_s")];
        assert!(cpu > 0.0, "{w}: {cpu}");
        assert!(m[&format!("equal_work_refit_cpu_{w}_relevance_s")] <= cpu);
    }
    for w in ["with", "without"] {
        let d = m[&format!("all_joints_decide_mean_{w}_relevance_s")];
        let parts = m[&format!("all_joints_refit_mean_{w}_relevance_s")]
            + m[&format!("all_joints_select_mean_{w}_relevance_s")];
        assert!(d > 0.0 && parts <= d * (1.0 + 1e-9), "{w}: {parts} > {d}");
        assert!(m[&format!("all_joints_added_{w}_relevance")] >= 0.0);
    }
    for t in [
        "trajectory_all_joints_relevance.csv",
        "trajectory_all_joints_no_relevance.csv",
    ] {
        assert!(dir.join("seed-0").join(t).is_file(), "{t} missing");
    }
    // count = 0 skips the comparison: no value, the claims not measured
    let out = tempfile::tempdir().unwrap();
    run_small(
        "relevance",
        &[
            "targets.count=1",
            "targets.iterations=4",
            "all_joints_targets.count=0",
        ],
        out.path(),
    );
    let (m, c, _) = run_metrics(out.path(), "relevance");
    assert!(!m.contains_key("all_joints_iae_ratio_without_over_with"));
    assert!(c["C5c"]["value"].is_null(), "{:?}", c["C5c"]);
    assert_eq!(c["C5c"]["passed"], false);
}

/// C4a is the worst relative excess over the grid, `(rprop - grid) / max(grid, cost_floor)`, of
/// the queries in `queries.csv`; the plain ratio stays a metric.
#[test]
fn optimisation_c4a_is_the_worst_relative_excess_of_the_queries() {
    let out = tempfile::tempdir().unwrap();
    run_small(
        "optimisation",
        &["grid_points=21", "targets.count=2", "targets.iterations=2"],
        out.path(),
    );
    let (m, c, dir) = run_metrics(out.path(), "optimisation");
    let q = std::fs::read_to_string(dir.join("seed-0/queries.csv")).unwrap();
    let mut lines = q.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (g, r, it) = (col("grid_min"), col("rprop_cost"), col("iteration"));
    let (mut excess, mut ratio, mut onset) = (f64::NEG_INFINITY, 0.0f64, 0.0f64);
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let e = (v[r] - v[g]) / v[g].max(1e-4);
        assert!((e - v[col("rprop_excess")]).abs() <= 1e-9 * (1.0 + e.abs()));
        excess = excess.max(e);
        ratio = ratio.max(v[r] / v[g].max(1e-12));
        if v[it] == 0.0 {
            onset = onset.max(v[r] / v[g].max(1e-12));
        }
    }
    let c4a = c["C4a"]["value"].as_f64().unwrap();
    assert!(
        (c4a - excess).abs() <= 1e-9 * (1.0 + excess.abs()),
        "{c4a} vs {excess}"
    );
    assert_eq!(c4a, m["rprop_excess_worst"]);
    assert!((m["rprop_over_grid_worst"] - ratio).abs() <= 1e-9 * ratio);
    assert!((m["rprop_over_grid_worst_onset"] - onset).abs() <= 1e-9 * onset);
    assert_eq!(c["C4a"]["threshold"].as_f64(), Some(0.05));
}

/// Runs `experiment` on the two-link test arm with small settings and returns, per claim id,
/// the labels of its references.
fn reference_labels(
    experiment: &str,
    sets: &[&str],
) -> std::collections::BTreeMap<String, Vec<String>> {
    let out = tempfile::tempdir().unwrap();
    let mut all: Vec<&str> = sets.to_vec();
    // The adaptation study runs no PID baseline, so gains there would have no effect (refused).
    if experiment != "adaptation" {
        all.push("baselines.pid_gains={shoulder={p=40.0,i=5.0,d=2.0,i_clamp=1.0},elbow={p=20.0,i=2.0,d=1.0,i_clamp=0.5}}");
    }
    run_on_test_arm(experiment, &all, out.path(), true);
    let dir = std::fs::read_dir(out.path().join(experiment))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("claims.json")).unwrap()).unwrap();
    claims
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let labels = c["references"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|r| r["label"].as_str().unwrap().to_string())
                        .collect()
                })
                .unwrap_or_default();
            (c["id"].as_str().unwrap().to_string(), labels)
        })
        .collect()
}

#[test]
fn planning_reports_the_true_model_beside_c7_and_the_pid_beside_c7b() {
    let refs = reference_labels(
        "planning",
        &[
            "targets.count=2",
            "targets.iterations=3",
            "agent.planner.max_nodes=8",
        ],
    );
    assert_eq!(refs["C7a"], ["true model"], "{refs:?}");
    assert_eq!(refs["C7b"], ["stock PID", "true model"], "{refs:?}");
    assert_eq!(refs["C7c"], ["true model"], "{refs:?}");
}

#[test]
fn adaptation_reports_the_true_model_beside_c6b_and_c6c() {
    let refs = reference_labels(
        "adaptation",
        &[
            "targets.iterations=3",
            "hold_iterations=2",
            "torque_window=1",
        ],
    );
    assert!(refs["C6a"].is_empty(), "{refs:?}");
    assert_eq!(refs["C6b"], ["true model"], "{refs:?}");
    assert_eq!(refs["C6c"], ["true model"], "{refs:?}");
}

/// The loop's greedy steps search with the Gauss–Newton start by default; the planner's own
/// selection does not (a plan's edges, and every step of a planned move, keep the search that
/// built the plan).
#[test]
fn the_loop_adds_the_gauss_newton_start_and_the_planner_does_not() {
    use sensorimotor::control::ExtraStart;
    let cfg = AgentConfig::default();
    assert_eq!(
        cfg.select.extra_starts,
        [
            ExtraStart::Zero,
            ExtraStart::Previous,
            ExtraStart::GaussNewton
        ]
    );
    assert_eq!(
        cfg.planner.select.extra_starts,
        [ExtraStart::Zero, ExtraStart::Previous]
    );
}

/// A planned move steers with `planner.select` alone: with the loop's selection changed (one
/// random start instead of three, no extra starts) and the planner's left as it is, a planned
/// move from the same babbling gives the same records bit for bit, its hold included; a greedy
/// move does change with it.
#[test]
fn a_planned_move_steers_with_the_planners_selection() {
    let joints = ["r_shoulder_pan_joint", "r_shoulder_lift_joint"];
    let run = |select_starts: usize, planned: bool| {
        let mut cfg = AgentConfig::default();
        cfg.select.starts = select_starts;
        cfg.select.extra_starts.clear();
        if select_starts == 3 {
            cfg.select = AgentConfig::default().select;
        }
        let mut agent = Agent::start(pr2(&joints), cfg.checked().unwrap(), 4).unwrap();
        // 0.3 rad from where babbling left each joint, toward the middle of its usable range.
        let n = agent.arm.n_joints();
        let q = agent.arm.state()[..n].to_vec();
        let t: Vec<f64> = agent
            .arm
            .joints()
            .iter()
            .zip(&q)
            .map(|(j, &q)| {
                let (lo, hi) = j.usable_range.unwrap();
                q + 0.3f64.copysign(0.5 * (lo + hi) - q)
            })
            .collect();
        if planned {
            agent.go_to_planned(&t, 12, TOLERANCE).unwrap();
        } else {
            agent.go_to(&t, 12, TOLERANCE).unwrap();
        }
        agent
            .records
            .iter()
            .map(|r| (r.tau.clone(), r.q.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        run(3, true),
        run(1, true),
        "a planned move read agent.select"
    );
    assert_ne!(
        run(3, false),
        run(1, false),
        "a greedy move ignored agent.select"
    );
}

/// The learning study settles on a 7-joint arm built from a public arm's published data
/// (`xarm7_arm.xml`: UFactory's xArm 7, damped, with joint friction and a 0.17 kg wrist link),
/// C3 within its budget on at least 8 of seeds 0-9 with the defaults (20 babbling samples).
#[test]
fn learning_settles_on_the_xarm7_arm() {
    let rows = learning_over_ten_seeds("xarm7_arm.xml", &[]);
    let passed: Vec<u64> = rows.iter().filter(|r| r.2).map(|r| r.0).collect();
    assert!(
        passed.len() >= 8,
        "C3 passed on seeds {passed:?} only: {:?}",
        rows.iter().map(|r| (r.0, r.3.as_str())).collect::<Vec<_>>()
    );
}
