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
use sensorimotor::control::{select_action, CostKind, SelectConfig};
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
    // The paper's cost (Eq. 6 at the mean): no variance, O(N) per evaluation against the
    // default expected cost's O(N^2).
    let mean_cost = SelectConfig {
        cost: CostKind::Mean,
        ..SelectConfig::default()
    };
    g.bench_function("j5_n200_mean", |b| {
        b.iter(|| black_box(select_action(&model, &s, &t, &bounds, &mean_cost, &mut rng).unwrap()))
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

/// A whole decision of the loop (Algorithm 2 update + warm refit + action selection), measured on
/// the real loop: each criterion iteration is one control iteration of `Agent::go_to`, and only
/// its decision time (`Record::decide_s`, wall clock) is reported, not the physics. Prints the
/// p50/p99 of the decision over every iteration and p99 / control period.
///
/// - `decision/pr2_j5`: the 5-joint PR2 after the default babbling (20 samples), so the model
///   holds 20 samples plus the learned ones (target: p99 under 10% of the period);
/// - `decision/pr2_j5_n300`: the same arm babbled to 300 samples, each output's budget
///   (`max_samples`), so every learned sample evicts the oldest: the model's largest size;
/// - `decision/seven_joint_n300`: the public 7-joint test arm (`tests/data/seven_joint.xml`,
///   21 inputs, 14 outputs) babbled to 300 samples (target: p99 under 2% of a 0.5 s period);
/// - `..._refit_staggered`: the same with `agent.model.refit_every` = the number of outputs, so
///   each update refits about one output (an option; the default refits every changed output).
fn decision(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let pr2 = root.join("models/pr2_right_arm.xml");
    let seven = root.join("tests/data/seven_joint.xml");
    decision_on(c, "decision/pr2_j5", &pr2, 20, 1);
    decision_on(c, "decision/pr2_j5_n300", &pr2, 300, 1);
    decision_on(c, "decision/seven_joint_n300", &seven, 300, 1);
    decision_on(c, "decision/pr2_j5_n300_refit_staggered", &pr2, 300, 10);
    decision_on(
        c,
        "decision/seven_joint_n300_refit_staggered",
        &seven,
        300,
        14,
    );
}

/// The decision bench `name` on the arm at `path` after `babble` babbling samples, each output
/// refitting every `refit_every`-th update (default loop settings otherwise).
fn decision_on(
    c: &mut Criterion,
    name: &str,
    path: &std::path::Path,
    babble: usize,
    refit_every: usize,
) {
    use sensorimotor::agent::{Agent, AgentConfig};
    use sensorimotor::env::{Arm, ArmConfig};
    use sensorimotor::util::Checked;
    // the bench-name filter: skip the (costly) babbling and first fit of a filtered-out bench
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    if !filter.is_empty()
        && !filter
            .iter()
            .any(|f| name == f || name.contains(f.as_str()))
    {
        return;
    }
    let mut arm = Arm::from_file(path, ArmConfig::default()).expect("arm model");
    let q0 = sensorimotor::studies::common::initial_pose(&arm);
    arm.reset(&q0).expect("reset");
    let period = arm.control_period();
    let mut cfg = AgentConfig {
        babble_samples: babble,
        ..Default::default()
    };
    cfg.model.refit_every = refit_every;
    let cfg = Checked::new(cfg).expect("agent settings");
    let t0 = std::time::Instant::now();
    let mut agent = Agent::start(arm, cfg, 0).expect("babble + fit");
    eprintln!(
        "{name}: babbled {babble} samples and fitted in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let targets = sensorimotor::studies::common::make_targets(
        &agent.arm,
        &sensorimotor::studies::common::TargetsConfig::default(),
        0,
    );
    let mut all = Vec::new();
    let mut parts: Vec<[f64; 3]> = Vec::new();
    let mut k = 0usize;
    let (group, id) = name.split_once('/').expect("group/name");
    let mut g = c.benchmark_group(group);
    if babble > 20 {
        // a decision of the full model takes up to a second before the levers: ten samples of
        // equal iteration counts keep the run within minutes
        g.sample_size(10);
        g.sampling_mode(criterion::SamplingMode::Flat);
    }
    g.bench_function(id, |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            for _ in 0..iters {
                let t = &targets[(k / 15) % targets.len()];
                k += 1;
                agent.go_to(t, 1, 0.05).expect("loop iteration");
                let r = agent.records.last().expect("a record");
                let d = r.decide_s();
                parts.push([r.update_s, r.refit_s, r.select_s]);
                all.push(d);
                total += std::time::Duration::from_secs_f64(d);
            }
            total
        })
    });
    g.finish();
    if all.is_empty() {
        return;
    }
    let model = agent
        .learned()
        .expect("the benchmark's loop learns (dynamics = \"gp\")");
    let sizes: Vec<usize> = (0..model.n_outputs()).map(|i| model.n_samples(i)).collect();
    let pct_of = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v[((p / 100.0 * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
    };
    let part_txt: Vec<String> = ["update", "refit", "selection"]
        .iter()
        .enumerate()
        .map(|(j, what)| {
            let mut v: Vec<f64> = parts.iter().map(|p| p[j]).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            format!(
                "{what} mean {:.2} ms p99 {:.2} ms",
                mean * 1e3,
                pct_of(&mut v, 99.0) * 1e3
            )
        })
        .collect();
    println!("{name}: {}", part_txt.join(", "));
    all.sort_by(f64::total_cmp);
    let pct =
        |p: f64| all[((p / 100.0 * all.len() as f64).ceil() as usize).clamp(1, all.len()) - 1];
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    println!(
        "{name}: {} decisions, mean {:.2} ms, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms; p99 / control period ({} s) = {:.4}; samples per output at the end {}..{}",
        all.len(),
        mean * 1e3,
        pct(50.0) * 1e3,
        pct(99.0) * 1e3,
        all.last().copied().unwrap_or(0.0) * 1e3,
        period,
        pct(99.0) / period,
        sizes.iter().min().unwrap_or(&0),
        sizes.iter().max().unwrap_or(&0),
    );
}

criterion_group!(control, benches, decision);
criterion_main!(control);
