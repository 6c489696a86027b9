//! GP benchmarks: N = 20, 100, 400 training samples, 15 inputs, 10 outputs.
//!
//! - `gp_fit/n{N}_d15_out10`: a full [`ForwardModel::fit`] of 10 outputs (default settings:
//!   relevance on, 100 Rprop iterations at most, rayon over outputs).
//! - `gp_fit_one/n{N}_d15`: the same fit of one output (`dqd1`, its targets with Gaussian noise of
//!   std 0.01 as in `benches/sklearn_compare.py`), N = 100, 200, 400: one output is one rayon task,
//!   so this is one core's time, the figure to compare with scikit-learn's single-threaded fit.
//! - `gp_lml/n{N}_d15`: one evaluation of the log marginal likelihood and its gradient (output
//!   `dqd1`, at the data-scaled start), N = 100, 200, 400: the unit of work of every fit.
//! - `mean_jac/n{N}_d15_out10`: mean + action Jacobian of all 10 outputs for one query, after
//!   relevance has pruned the inputs (the action-selection hot path).
//! - `mean_var/n{N}_d15_out10`: mean + variance of all 10 outputs for one query (RRT*'s check).
//! - `rank_one_add/n{N}_d15` vs `refactorize/n{N}_d15`: adding one sample with fixed
//!   hyperparameters (bordered Cholesky, O(N^2)) against a fresh factorisation of the same GP.
//! - `warm_refit/n300_d{D}`: one warm refit of one output at the forward model's budget of 300
//!   samples (`ExactGp::refit` with the loop's `refit_iters` = 20), after one sample was added to
//!   a GP fitted on the other 299, over `D` = 5 inputs (a pruned output) and 15 (all): the unit of
//!   the loop's refit, one per changed output per decision by default. Prints the evaluations.
//!
//! The data are a 5-joint arm's one-step dynamics (`S = [q, qd]`, `A = tau`, like the paper's
//! PR2 setting): `qdd = (tau - b qd - g sin q) / I`, `dq = qd dt + qdd dt^2 / 2`, `dqd = qdd dt`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensorimotor::dynamics::Dynamics;
use sensorimotor::gp::{DataScales, ExactGp, GpFitConfig, Hyperparams, LmlWorkspace};
use sensorimotor::model::{ForwardModel, ForwardModelConfig};

const JOINTS: usize = 5;

/// `n` samples of the 5-joint arm: inputs `[q, qd, tau]` (15), outputs `[dq, dqd]` (10).
fn arm_data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dt = 0.05;
    let inertia = [0.9, 0.7, 0.2, 0.15, 0.1];
    let damping = [0.5, 0.5, 0.2, 0.2, 0.1];
    let grav = [0.0, 2.0, 0.0, 0.5, 0.0];
    let tau_max = [7.0, 7.0, 3.0, 3.0, 3.0];
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    for _ in 0..n {
        let q: Vec<f64> = (0..JOINTS).map(|_| rng.gen_range(-1.5..1.5)).collect();
        let qd: Vec<f64> = (0..JOINTS).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let tau: Vec<f64> = (0..JOINTS)
            .map(|j| rng.gen_range(-tau_max[j]..tau_max[j]))
            .collect();
        let qdd: Vec<f64> = (0..JOINTS)
            .map(|j| (tau[j] - damping[j] * qd[j] - grav[j] * q[j].sin()) / inertia[j])
            .collect();
        let mut out: Vec<f64> = (0..JOINTS)
            .map(|j| qd[j] * dt + 0.5 * qdd[j] * dt * dt)
            .collect();
        out.extend((0..JOINTS).map(|j| qdd[j] * dt));
        x.push([q, qd, tau].concat());
        y.push(out);
    }
    (x, y)
}

fn names() -> (Vec<String>, Vec<String>) {
    let mut i = Vec::new();
    for p in ["q", "qd", "tau"] {
        i.extend((1..=JOINTS).map(|j| format!("{p}{j}")));
    }
    let mut o = Vec::new();
    for p in ["dq", "dqd"] {
        o.extend((1..=JOINTS).map(|j| format!("{p}{j}")));
    }
    (i, o)
}

fn fit(n: usize) -> ForwardModel {
    let (x, y) = arm_data(n, 42);
    let (i, o) = names();
    let cfg = ForwardModelConfig {
        max_samples: n.max(300),
        ..Default::default()
    };
    ForwardModel::fit(&x, &y, i, o, cfg).expect("fit")
}

fn bench_fit(c: &mut Criterion) {
    let mut g = c.benchmark_group("gp_fit");
    g.sample_size(10);
    for n in [20, 100, 400] {
        if n == 400 {
            g.measurement_time(std::time::Duration::from_secs(30));
        }
        g.bench_function(format!("n{n}_d15_out10"), |b| b.iter(|| fit(n)));
    }
    g.finish();
}

fn bench_fit_one(c: &mut Criterion) {
    let mut g = c.benchmark_group("gp_fit_one");
    g.sample_size(10);
    for n in [100, 200, 400] {
        let (x, y) = arm_data(n, 42);
        let mut rng = ChaCha8Rng::seed_from_u64(43);
        let noise = rand_distr::Normal::new(0.0, 0.01).expect("normal");
        let y1: Vec<Vec<f64>> = y
            .iter()
            .map(|r| vec![r[JOINTS] + rng.sample(noise)])
            .collect();
        let (i, o) = names();
        let cfg = ForwardModelConfig {
            max_samples: n.max(300),
            ..Default::default()
        };
        if n == 400 {
            g.measurement_time(std::time::Duration::from_secs(20));
        }
        g.bench_function(format!("n{n}_d15"), |b| {
            b.iter(|| {
                ForwardModel::fit(&x, &y1, i.clone(), vec![o[JOINTS].clone()], cfg.clone())
                    .expect("fit")
            })
        });
    }
    g.finish();
}

fn bench_lml(c: &mut Criterion) {
    let mut g = c.benchmark_group("gp_lml");
    for n in [100, 200, 400] {
        let (x, y) = arm_data(n, 42);
        let xf: Vec<f64> = x.concat();
        let y1: Vec<f64> = y.iter().map(|r| r[JOINTS]).collect();
        let scales = DataScales::of(&xf, 15, &y1);
        let theta = Hyperparams::data_scaled(&scales, 0.01).to_log();
        let mut ws = LmlWorkspace::new(&xf, n, 15);
        let mut grad = vec![0.0; 17];
        g.bench_function(format!("n{n}_d15"), |b| {
            b.iter(|| ws.lml(&y1, std::hint::black_box(&theta), Some(&mut grad)))
        });
    }
    g.finish();
}

fn bench_predict(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for n in [20, 100, 400] {
        let m = fit(n);
        let kept: Vec<usize> = (0..10).map(|i| m.kept_inputs(i).len()).collect();
        eprintln!("n{n}: kept inputs per output {kept:?}");
        let s: Vec<f64> = (0..10).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let a: Vec<f64> = (0..5).map(|_| rng.gen_range(-2.0..2.0)).collect();
        let (mut mean, mut jac, mut var) = (vec![0.0; 10], vec![0.0; 50], vec![0.0; 10]);
        c.bench_function(&format!("mean_jac/n{n}_d15_out10"), |b| {
            b.iter(|| {
                m.predict_mean_action_jacobian(std::hint::black_box(&s), &a, &mut mean, &mut jac)
            })
        });
        c.bench_function(&format!("mean_var/n{n}_d15_out10"), |b| {
            b.iter(|| m.predict_mean_var(std::hint::black_box(&s), &a, &mut mean, &mut var))
        });
    }
}

fn bench_rank_one(c: &mut Criterion) {
    for n in [20, 100, 400] {
        let (x, y) = arm_data(n + 1, 9);
        let y0: Vec<f64> = y.iter().map(|r| r[5]).collect();
        // hyperparameters from a short fit on all 15 inputs, then fixed
        let cfg = GpFitConfig {
            rprop: sensorimotor::optim::RpropConfig {
                max_iters: 20,
                ..GpFitConfig::default().rprop
            },
            ..Default::default()
        };
        let (gp, _) = ExactGp::fit(&x[..n], &y0[..n], &cfg).expect("fit");
        let (xn, yn) = (x[n].clone(), y0[n]);
        c.bench_function(&format!("rank_one_add/n{n}_d15"), |b| {
            b.iter_batched(
                || {
                    // a GP that grows (the forward model's) has the room reserved
                    let mut g = gp.clone();
                    g.reserve(1);
                    g
                },
                |mut g| g.add_sample(&xn, yn).expect("add"),
                BatchSize::LargeInput,
            )
        });
        let mut full = gp.clone();
        full.add_sample(&xn, yn).expect("add");
        c.bench_function(&format!("refactorize/n{n}_d15"), |b| {
            b.iter_batched(
                || full.clone(),
                |mut g| g.refactorize().expect("refactorize"),
                BatchSize::LargeInput,
            )
        });
    }
}

fn bench_warm_refit(c: &mut Criterion) {
    let mut g = c.benchmark_group("warm_refit");
    g.sample_size(20);
    for d in [5usize, 15] {
        let (x, y) = arm_data(301, 13);
        // output dqd2 over its own joint's inputs (q2, qd2, tau2 and two more) or all 15
        let cols: Vec<usize> = if d == 5 {
            vec![1, 6, 11, 0, 2]
        } else {
            (0..15).collect()
        };
        let xs: Vec<Vec<f64>> = x
            .iter()
            .map(|r| cols.iter().map(|&c| r[c]).collect())
            .collect();
        let ys: Vec<f64> = y.iter().map(|r| r[JOINTS + 1]).collect();
        let (mut gp, _) =
            ExactGp::fit(&xs[..300], &ys[..300], &GpFitConfig::default()).expect("fit");
        gp.remove_sample(0).expect("remove");
        gp.add_sample(&xs[300], ys[300]).expect("add");
        let cfg = GpFitConfig {
            rprop: sensorimotor::optim::RpropConfig {
                max_iters: 20,
                ..GpFitConfig::default().rprop
            },
            ..Default::default()
        };
        let rep = gp.clone().refit(&cfg).expect("refit");
        eprintln!("warm_refit/n300_d{d}: {} evaluations", rep.evals);
        g.bench_function(format!("n300_d{d}"), |b| {
            b.iter_batched(
                || gp.clone(),
                |mut m| m.refit(&cfg).expect("refit"),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    bench_warm_refit,
    bench_fit,
    bench_fit_one,
    bench_lml,
    bench_predict,
    bench_rank_one
);
criterion_main!(benches);
