//! Benchmark of claim C5d: the computational load relevance determination saves, at equal work.
//!
//! The fixture (built in setup, not timed) is the `relevance` study's all-joints loop with
//! relevance determination on the PR2's five joints, seed 0, default settings: its final model
//! (each output keeps its own inputs) and, on the same training sets, the same model with every
//! input ([`EqualWork`]). Each benchmark times what a decision does after learning a sample in
//! every output: one warm refit of every output (its full `refit_iters` budget) plus one action
//! selection (the loop's search, full budget, the same random starts) toward the loop's last
//! target.
//!
//! - `relevance_equal_work/{kept,all}_inputs`: on a one-thread pool, as the study's metric runs
//!   it (the work of a decision on one core). C5d's target: `all_inputs / kept_inputs > 1`.
//! - `relevance_equal_work/{kept,all}_inputs_parallel`: on rayon's global pool, the outputs'
//!   refits in parallel as the loop runs them (wall time, the cores shared with whatever else
//!   runs).
//!
//! After the criterion figures, the study's own measure (median CPU time of 31 interleaved pairs)
//! is printed for the same fixture.

use std::path::Path;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use sensorimotor::experiment::study::{RunCtx, Study};
use sensorimotor::studies::relevance::{all_joints_loop, EqualWork, RelevanceParams};
use sensorimotor::studies::Relevance;

fn fixture() -> EqualWork {
    let ctx = RunCtx::at("relevance", 0, Path::new(env!("CARGO_MANIFEST_DIR")));
    let pr = Relevance
        .check(RelevanceParams::default())
        .expect("the default relevance settings pass their check");
    let (agent, target) = all_joints_loop(&ctx, &pr).expect("the all-joints loop runs");
    EqualWork::of(&agent, &target, ctx.seed).expect("the equal-work fixture")
}

fn equal_work(c: &mut Criterion) {
    let eq = fixture();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let mut g = c.benchmark_group("relevance_equal_work");
    g.sample_size(30);
    for (name, all) in [("kept_inputs", false), ("all_inputs", true)] {
        g.bench_function(name, |b| {
            one.install(|| {
                b.iter_batched(
                    || eq.model(all).clone(),
                    |mut m| eq.decide(&mut m).expect("refit and select"),
                    BatchSize::SmallInput,
                )
            })
        });
        g.bench_function(format!("{name}_parallel"), |b| {
            b.iter_batched(
                || eq.model(all).clone(),
                |mut m| eq.decide(&mut m).expect("refit and select"),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
    let t = eq.measure(31).expect("the study's measure");
    println!(
        "relevance_equal_work (study's measure, 31 interleaved pairs, one thread): CPU median kept {:.3} ms (refit {:.3}, select {:.3}), all {:.3} ms (refit {:.3}, select {:.3}); ratio all / kept = {:.3} (wall {:.3}); inputs per output {:.1} vs {:.0}, samples per output {:.1}",
        t.cpu_s[0] * 1e3,
        t.refit_cpu_s[0] * 1e3,
        t.select_cpu_s[0] * 1e3,
        t.cpu_s[1] * 1e3,
        t.refit_cpu_s[1] * 1e3,
        t.select_cpu_s[1] * 1e3,
        t.ratio(),
        t.wall_ratio(),
        t.inputs_mean[0],
        t.inputs_mean[1],
        t.samples_mean
    );
}

criterion_group!(relevance, equal_work);
criterion_main!(relevance);
