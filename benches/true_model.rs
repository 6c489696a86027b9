//! One true-model decision: the action search of the loop (SteerToState, default settings: three
//! random starts, the zero start and the previous action, 20 Rprop iterations each) on the
//! simulator itself ([`TrueModel`]), on the five PR2 joints (`models/pr2_right_arm.xml`, 0.5 s
//! control period), from the state after the learning study's 20 babbling samples (seed 0)
//! toward its first target.
//!
//! - `true_model/decision_j5_exact`: the search with the simulator's finite-difference Jacobian
//!   at every iterate (`select.gradient = "exact"`: `n + 1` control periods of physics per
//!   iteration);
//! - `true_model/decision_j5_secant`: the same search with the Jacobian at each start's first
//!   point and Broyden's update after (`"secant"`, the references' default: one period per
//!   iteration after the first).
//!
//! Before the criterion group it prints each variant's rollouts per decision and its action, and
//! the process CPU time of one decision of each, best of three interleaved rounds (the figure
//! to compare on a shared machine).

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensorimotor::agent::goal_state;
use sensorimotor::control::{select_action_checked, Gradient, SelectConfig};
use sensorimotor::dynamics::Dynamics;
use sensorimotor::env::{Arm, ArmConfig, TrueModel};
use sensorimotor::studies::common::{initial_pose, make_targets, TargetsConfig};
use sensorimotor::util::{Checked, Validate};

fn pr2_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/pr2_right_arm.xml")
}

/// The decision's inputs: the arm after babbling, its state, the goal and the previous action.
struct Case {
    arm: Arm,
    s: Vec<f64>,
    goal: Vec<f64>,
    previous: Vec<f64>,
    bounds: Vec<(f64, f64)>,
}

fn case() -> Case {
    let mut arm = Arm::from_file(pr2_path(), ArmConfig::default()).expect("PR2 model");
    let q0 = initial_pose(&arm);
    arm.reset(&q0).expect("initial pose");
    let samples = arm.babble(20, 0).expect("babble");
    let target = make_targets(&arm, &TargetsConfig::default(), 0).remove(0);
    Case {
        s: arm.state(),
        goal: goal_state(&target),
        previous: samples.a.last().expect("20 samples").clone(),
        bounds: arm.action_bounds(),
        arm,
    }
}

fn decide(c: &Case, model: &dyn Dynamics, cfg: &Checked<SelectConfig>) -> (Vec<f64>, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    select_action_checked(
        model,
        &c.s,
        &c.goal,
        &c.bounds,
        cfg,
        Some(&c.previous),
        &mut rng,
    )
    .map(|sel| (sel.action, sel.cost))
    .expect("selection")
}

fn settings(gradient: Gradient) -> Checked<SelectConfig> {
    SelectConfig {
        gradient,
        ..SelectConfig::default()
    }
    .checked()
    .expect("default settings")
}

/// User + system CPU time of this process (all threads) from `/proc/self/stat`, s.
fn process_cpu_s() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").expect("/proc/self/stat");
    // Fields after the command name (which is in parentheses): utime and stime are the 12th and
    // 13th, in clock ticks (100 per second on Linux).
    let rest = &stat[stat.rfind(')').expect("stat format") + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f[11].parse::<f64>().expect("utime") + f[12].parse::<f64>().expect("stime");
    ticks / 100.0
}

fn bench(c: &mut Criterion) {
    let case = case();
    let mut truth = TrueModel::of(&case.arm).expect("true model");
    let variants = [
        ("exact", settings(Gradient::Exact)),
        ("secant", settings(Gradient::Secant)),
    ];
    // One decision of each: its rollouts and its action.
    for (name, cfg) in &variants {
        truth.sync(&case.arm).expect("sync");
        let before = truth.counts();
        let (a, cost) = decide(&case, &truth, cfg);
        let after = truth.counts();
        println!(
            "{name}: one decision = {} rollouts of {} physics steps, {} memo hits; action {a:.4?}, cost {cost:.6}",
            after.rollouts - before.rollouts,
            case.arm.substeps(),
            after.hits - before.hits,
        );
    }
    // Interleaved rounds, process CPU time (all threads): on a shared machine the ratio of two
    // figures measured minutes apart means little, CPU time of interleaved rounds more.
    let mut best = [f64::INFINITY; 2];
    for _ in 0..3 {
        for (k, (_, cfg)) in variants.iter().enumerate() {
            truth.sync(&case.arm).expect("sync");
            let t = process_cpu_s();
            black_box(decide(&case, &truth, cfg));
            best[k] = best[k].min(process_cpu_s() - t);
        }
    }
    println!(
        "CPU time of one decision, best of 3 interleaved: exact {:.3} s, secant {:.3} s, exact / secant {:.2}",
        best[0],
        best[1],
        best[0] / best[1]
    );
    let mut g = c.benchmark_group("true_model");
    g.sample_size(10);
    for (name, cfg) in &variants {
        g.bench_function(format!("decision_j5_{name}"), |b| {
            b.iter(|| {
                // A new decision: nothing remembered from the last one.
                truth.sync(&case.arm).expect("sync");
                black_box(decide(&case, &truth, cfg))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
