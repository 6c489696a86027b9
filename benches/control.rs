//! Benchmarks of action selection and RRT* planning (issue 4, part 4).
//!
//! The learned model is a `ForwardModel` fitted (in setup, not timed) to 200 random transitions
//! of a closed-form 5-joint system (coupled damped double integrators, 0.1 s period), so the
//! figures are those of a GP with N = 200 after relevance pruning.
//!
//! Targets: `action_select/j5_n200` < 1 ms; `rrt_star/j5_n200_default` < 0.5 s.
//! `action_select/j5_n200` runs the default (sequential starts); `..._parallel_starts` the same
//! with the three starts on rayon.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorimotor::control::{select_action, SelectConfig};
use sensorimotor::dynamics::Dynamics;
use sensorimotor::model::{ForwardModel, ForwardModelConfig};
use sensorimotor::plan::{plan, Constraint, NoOvershoot, RrtStarConfig, VelocityLimit};

/// Coupled damped double integrators (semi-implicit Euler, `dt` = 0.1 s), as in tests/control.rs.
struct Coupled {
    n: usize,
    dt: f64,
    minv: Vec<f64>,
    damping: f64,
}

impl Coupled {
    fn new(n: usize) -> Self {
        let mut minv = vec![0.0; n * n];
        for j in 0..n {
            for k in 0..n {
                minv[j * n + k] = if j == k {
                    1.0 / (1.0 + 0.2 * j as f64)
                } else {
                    0.05
                };
            }
        }
        Self {
            n,
            dt: 0.1,
            minv,
            damping: 0.5,
        }
    }
}

impl Dynamics for Coupled {
    fn state_dim(&self) -> usize {
        2 * self.n
    }
    fn action_dim(&self) -> usize {
        self.n
    }
    fn predict_mean(&self, s: &[f64], a: &[f64], mean: &mut [f64]) {
        let (n, dt) = (self.n, self.dt);
        for j in 0..n {
            let qdd =
                (0..n).map(|k| self.minv[j * n + k] * a[k]).sum::<f64>() - self.damping * s[n + j];
            mean[j] = dt * (s[n + j] + dt * qdd);
            mean[n + j] = dt * qdd;
        }
    }
    fn predict_mean_action_jacobian(
        &self,
        s: &[f64],
        a: &[f64],
        mean: &mut [f64],
        jac: &mut [f64],
    ) {
        self.predict_mean(s, a, mean);
        let (n, dt) = (self.n, self.dt);
        for j in 0..n {
            for k in 0..n {
                jac[j * n + k] = dt * dt * self.minv[j * n + k];
                jac[(n + j) * n + k] = dt * self.minv[j * n + k];
            }
        }
    }
    fn predict_mean_var(&self, s: &[f64], a: &[f64], mean: &mut [f64], var: &mut [f64]) {
        self.predict_mean(s, a, mean);
        var.iter_mut().for_each(|v| *v = 1e-4);
    }
}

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
        b.iter(|| black_box(select_action(&model, &s, &t, &bounds, &cfg, &mut rng)))
    });
    let par = SelectConfig {
        parallel_starts: true,
        ..SelectConfig::default()
    };
    g.bench_function("j5_n200_parallel_starts", |b| {
        b.iter(|| black_box(select_action(&model, &s, &t, &bounds, &par, &mut rng)))
    });
    let seq = SelectConfig::default();
    let sel = select_action(&model, &s, &t, &bounds, &seq, &mut rng);
    let t1 = std::time::Instant::now();
    let mut m = vec![0.0; 10];
    let mut jac = vec![0.0; 50];
    for _ in 0..1000 {
        model.predict_mean_action_jacobian(black_box(&s), black_box(&sel.action), &mut m, &mut jac);
    }
    eprintln!(
        "one selection uses {} objective evaluations (+1 mean/variance); one GP mean+Jacobian evaluation takes {:?}",
        sel.iterations,
        t1.elapsed() / 1000
    );
    g.bench_function("j5_closed_form", |b| {
        b.iter(|| black_box(select_action(&sys, &s, &t, &bounds, &cfg, &mut rng)))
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
    g.bench_function("j5_n200_default", |b| {
        b.iter(|| {
            seed += 1;
            black_box(
                plan(
                    &model,
                    &start,
                    &goal,
                    &bounds,
                    &cs,
                    &pcfg,
                    &mut ChaCha8Rng::seed_from_u64(seed),
                )
                .expect("plan"),
            )
        })
    });
    g.bench_function("j5_closed_form_default", |b| {
        b.iter(|| {
            seed += 1;
            black_box(
                plan(
                    &sys,
                    &start,
                    &goal,
                    &bounds,
                    &cs,
                    &pcfg,
                    &mut ChaCha8Rng::seed_from_u64(seed),
                )
                .expect("plan"),
            )
        })
    });
    g.finish();
}

criterion_group!(control, benches);
criterion_main!(control);
