//! Benchmarks of action selection and RRT* planning.
//!
//! The learned model is a `ForwardModel` fitted (in setup, not timed) to 200 random transitions
//! of a closed-form 5-joint system (coupled damped double integrators, 0.1 s period), so the
//! figures are those of a GP with N = 200 after relevance pruning.
//!
//! Targets: `action_select/j5_n200` < 1 ms; `rrt_star/j5_n200_default` < 0.5 s.
//! Action selection fixes the model at the state once (`Dynamics::at_state`), so an evaluation
//! touches only each output's kept action inputs. `action_select/j5_n200` runs the default
//! (sequential starts); `..._parallel_starts` the same with the three starts on rayon.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorimotor::control::{select_action, SelectConfig};
use sensorimotor::dynamics::Dynamics;
use sensorimotor::model::{ForwardModel, ForwardModelConfig};
use sensorimotor::plan::{plan, Constraint, NoOvershoot, RrtStarConfig, VelocityLimit};

/// The closed-form systems of the integration tests (coupled damped double integrators,
/// semi-implicit Euler, `dt` = 0.1 s).
#[path = "../tests/systems.rs"]
mod systems;
use systems::Coupled;

fn bounds5() -> Vec<(f64, f64)> {
    vec![
        (-7.0, 7.0),
        (-7.0, 7.0),
        (-3.0, 3.0),
        (-3.0, 3.0),
        (-3.0, 3.0),
    ]
}

fn fitted(sys: &Coupled, n: usize, seed: u64) -> ForwardModel {
    let (ns, na) = (sys.state_dim(), sys.action_dim());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let s: Vec<f64> = (0..ns)
            .map(|i| {
                if i < ns / 2 {
                    rng.gen_range(-0.6..0.6)
                } else {
                    rng.gen_range(-1.5..1.5)
                }
            })
            .collect();
        let a: Vec<f64> = bounds5()
            .iter()
            .map(|&(lo, hi)| rng.gen_range(lo..hi))
            .collect();
        let mut ds = vec![0.0; ns];
        sys.predict_mean(&s, &a, &mut ds);
        x.push([s, a].concat());
        y.push(ds);
    }
    let inputs = (0..ns + na).map(|i| format!("x{i}")).collect();
    let outputs = (0..ns).map(|i| format!("d{i}")).collect();
    ForwardModel::fit(&x, &y, inputs, outputs, ForwardModelConfig::default()).expect("fit")
}

fn goal5() -> (Vec<f64>, Vec<f64>) {
    (
        vec![0.0; 10],
        vec![0.4, -0.3, 0.4, -0.3, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    )
}

/// Mean wall time of one call of `f` over 1000 calls (for the breakdown printed beside the
/// criterion figures).
fn mean_time(mut f: impl FnMut()) -> std::time::Duration {
    let t = std::time::Instant::now();
    for _ in 0..1000 {
        f();
    }
    t.elapsed() / 1000
}

fn benches(c: &mut Criterion) {
    let sys = Coupled::new(5);
    let t0 = std::time::Instant::now();
    let model = fitted(&sys, 200, 1);
    let kept: Vec<usize> = (0..10).map(|i| model.kept_inputs(i).len()).collect();
    eprintln!(
        "ForwardModel j5 n200 fitted in {:?}; kept inputs per output: {kept:?}",
        t0.elapsed()
    );
    let cfg = SelectConfig::default();
    let bounds = bounds5();

    let mut g = c.benchmark_group("action_select");
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let s = vec![0.1, -0.1, 0.0, 0.2, -0.2, 0.3, 0.0, -0.2, 0.1, 0.0];
    let t = vec![0.5, -0.5, 0.4, -0.3, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0];
    g.bench_function("j5_n200", |b| {
        b.iter(|| black_box(select_action(&model, &s, &t, &bounds, &cfg, &mut rng).unwrap()))
    });
    let par = SelectConfig {
        parallel_starts: true,
        ..SelectConfig::default()
    };
    g.bench_function("j5_n200_parallel_starts", |b| {
        b.iter(|| black_box(select_action(&model, &s, &t, &bounds, &par, &mut rng).unwrap()))
    });
    let seq = SelectConfig::default();
    let sel = select_action(&model, &s, &t, &bounds, &seq, &mut rng).unwrap();
    let (mut m, mut jac, mut var) = (vec![0.0; 10], vec![0.0; 50], vec![0.0; 10]);
    let full = mean_time(|| {
        model.predict_mean_action_jacobian(black_box(&s), black_box(&sel.action), &mut m, &mut jac)
    });
    let at = model.at_state(&s);
    let sliced = mean_time(|| at.mean_jacobian(black_box(&sel.action), &mut m, &mut jac));
    let condition = mean_time(|| drop(black_box(model.at_state(black_box(&s)))));
    let mean_var = mean_time(|| {
        model.predict_mean_var(black_box(&s), black_box(&sel.action), &mut m, &mut var)
    });
    eprintln!(
        "one selection uses {} objective evaluations (+1 mean/variance); one GP mean+Jacobian \
         evaluation takes {full:?} from scratch, {sliced:?} at a fixed state (Dynamics::at_state, \
         which takes {condition:?} once per selection); the final mean+variance {mean_var:?}",
        sel.iterations,
    );
    g.bench_function("j5_closed_form", |b| {
        b.iter(|| black_box(select_action(&sys, &s, &t, &bounds, &cfg, &mut rng).unwrap()))
    });
    g.finish();

    let (start, goal) = goal5();
    let cs: Vec<Box<dyn Constraint>> = vec![
        Box::new(NoOvershoot { tolerance: 0.0 }),
        Box::new(VelocityLimit { limit: 3.0 }),
    ];
    let pcfg = RrtStarConfig::default();
    for (name, m) in [
        ("j5_n200_default", &model as &dyn Dynamics),
        ("j5_closed_form_default", &sys as &dyn Dynamics),
    ] {
        let p = plan(
            m,
            &start,
            &goal,
            &bounds,
            &cs,
            &pcfg,
            &mut ChaCha8Rng::seed_from_u64(3),
        )
        .expect("plan");
        eprintln!(
            "rrt_star/{name}: reached {}, {} nodes, path {} steps, {} steers, {} model evaluations",
            p.reached_goal,
            p.tree.len(),
            p.path.len() - 1,
            p.stats.steers,
            p.stats.model_evals
        );
    }
    let mut g = c.benchmark_group("rrt_star");
    g.sample_size(10);
    let mut seed = 100;
    for (name, m) in [
        ("j5_n200_default", &model as &dyn Dynamics),
        ("j5_closed_form_default", &sys as &dyn Dynamics),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                black_box(plan(m, &start, &goal, &bounds, &cs, &pcfg, &mut rng).expect("plan"))
            })
        });
    }
    g.finish();
}

/// A whole decision of the loop on the 5-joint PR2 (Algorithm 2 update + warm refit + action
/// selection), measured on the real loop: each criterion iteration is one control iteration of
/// `Agent::go_to`, and only its decision time (`Record::decide_s`, wall clock) is reported, not the
/// physics. Prints the p50/p99 of the decision over every iteration and p99 / control period
/// (target: p99 under 10% of the period).
fn decision(c: &mut Criterion) {
    use sensorimotor::agent::Agent;
    use sensorimotor::env::{Arm, ArmConfig};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/pr2_right_arm.xml");
    let mut arm = Arm::from_file(&path, ArmConfig::default()).expect("PR2 model");
    let q0 = sensorimotor::studies::common::initial_pose(&arm);
    arm.reset(&q0).expect("reset");
    let period = arm.control_period();
    let mut agent = Agent::start(arm, Default::default(), 0).expect("babble + fit");
    let targets = sensorimotor::studies::common::make_targets(
        &agent.arm,
        &sensorimotor::studies::common::TargetsConfig::default(),
        0,
    );
    let mut all = Vec::new();
    let mut k = 0usize;
    c.bench_function("decision/pr2_j5", |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            for _ in 0..iters {
                let t = &targets[(k / 15) % targets.len()];
                k += 1;
                agent.go_to(t, 1, 0.05).expect("loop iteration");
                let d = agent.records.last().expect("a record").decide_s();
                all.push(d);
                total += std::time::Duration::from_secs_f64(d);
            }
            total
        })
    });
    if all.is_empty() {
        return; // filtered out by the bench-name filter
    }
    all.sort_by(f64::total_cmp);
    let pct =
        |p: f64| all[((p / 100.0 * all.len() as f64).ceil() as usize).clamp(1, all.len()) - 1];
    println!(
        "decision/pr2_j5: {} decisions, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms; p99 / control period ({} s) = {:.4}",
        all.len(),
        pct(50.0) * 1e3,
        pct(99.0) * 1e3,
        all.last().copied().unwrap_or(0.0) * 1e3,
        period,
        pct(99.0) / period
    );
}

criterion_group!(control, benches, decision);
criterion_main!(control);
