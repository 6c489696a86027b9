//! Physics throughput through the wrapper, against raw FFI calls and `mujoco-testspeed`.
//!
//! - `mj_step/pr2_wrapper_10k`: 10,000 guarded `Data::step` calls on the PR2 model from
//!   `mj_resetData` (zero controls), as `mujoco-testspeed models/pr2_right_arm.xml 10000 1 0` does.
//! - `mj_step/pr2_raw_10k`: the same with direct `sys::mj_step` calls (no guard, no warning check).
//! - `arm/control_period_pr2`: one control period of the environment (200 substeps with
//!   counterbalance and velocity clamp).
//! - `arm/babble20_pr2`: the paper's 20 babbling samples.
//!
//! Before the criterion groups, if `mujoco-testspeed` (Debian `libmujoco-samples`) is on the PATH,
//! `compare_with_testspeed` interleaves five rounds of {wrapper, raw FFI, `mujoco-testspeed
//! models/pr2_right_arm.xml 50000 1 0`} over 50,000 steps each and prints the best steps/s of each
//! and the ratios: interleaving and best-of-5 keep the comparison fair on a shared, loaded
//! machine, where separate runs minutes apart differ by 2x. `SKIP_TESTSPEED=1` skips it.

use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use criterion::{criterion_group, Criterion, Throughput};
use sensorimotor::env::{Arm, ArmConfig};
use sensorimotor::mujoco::{sys, Data, Model};

fn pr2_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/pr2_right_arm.xml")
}

const NSTEP: u64 = 10_000;

fn physics(c: &mut Criterion) {
    let model = Model::from_file(pr2_path()).expect("PR2 model");
    let mut g = c.benchmark_group("mj_step");
    g.throughput(Throughput::Elements(NSTEP));
    g.sample_size(30);
    let mut d = Data::new(&model).expect("data");
    g.bench_function("pr2_wrapper_10k", |b| {
        b.iter(|| {
            d.reset();
            for _ in 0..NSTEP {
                d.step().expect("step");
            }
            black_box(d.qpos()[0])
        })
    });
    let mut d = Data::new(&model).expect("data");
    let (m, p) = (model.as_ptr(), d.as_mut_ptr());
    g.bench_function("pr2_raw_10k", |b| {
        b.iter(|| {
            // SAFETY: valid model/data pair; the PR2 model raises no MuJoCo error.
            unsafe {
                sys::mj_resetData(m, p);
                for _ in 0..NSTEP {
                    sys::mj_step(m, p);
                }
                black_box(*(*p).qpos)
            }
        })
    });
    g.finish();
}

fn env(c: &mut Criterion) {
    let mut g = c.benchmark_group("arm");
    let mut arm = Arm::from_file(pr2_path(), ArmConfig::default()).expect("arm");
    let home = arm.home();
    let action = [2.0, -1.0, 0.5, -0.5, 0.3];
    let mut k = 0u32;
    g.bench_function("control_period_pr2", |b| {
        b.iter(|| {
            k += 1;
            if k % 20 == 0 {
                arm.reset(&home).expect("reset");
            }
            black_box(arm.step(&action).expect("step"))
        })
    });
    g.sample_size(20);
    g.bench_function("babble20_pr2", |b| {
        b.iter(|| {
            arm.reset(&home).expect("reset");
            black_box(arm.babble(20, 1).expect("babble"))
        })
    });
    g.finish();
}

/// Best-of-5 interleaved comparison of the wrapper, raw FFI and `mujoco-testspeed` (see top).
fn compare_with_testspeed() {
    if std::env::var_os("SKIP_TESTSPEED").is_some() {
        return;
    }
    let path = pr2_path();
    let n: u64 = 50_000;
    let testspeed = |p: &PathBuf| -> Option<f64> {
        let out = Command::new("mujoco-testspeed")
            .arg(p)
            .args([n.to_string(), "1".into(), "0".into()])
            .output()
            .ok()?;
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text.lines().find(|l| l.contains("Steps per second"))?;
        line.split(':').nth(1)?.trim().parse().ok()
    };
    if testspeed(&path).is_none() {
        eprintln!("mujoco-testspeed not found (apt-get install libmujoco-samples): skipping the comparison");
        return;
    }
    let model = Model::from_file(&path).expect("PR2 model");
    let mut d = Data::new(&model).expect("data");
    let mut d2 = Data::new(&model).expect("data");
    let (m, p) = (model.as_ptr(), d2.as_mut_ptr());
    let (mut wrapper, mut raw, mut ts) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..5 {
        let t = Instant::now();
        d.reset();
        for _ in 0..n {
            d.step().expect("step");
        }
        wrapper = wrapper.max(n as f64 / t.elapsed().as_secs_f64());
        let t = Instant::now();
        // SAFETY: valid model/data pair; the PR2 model raises no MuJoCo error.
        unsafe {
            sys::mj_resetData(m, p);
            for _ in 0..n {
                sys::mj_step(m, p);
            }
        }
        raw = raw.max(n as f64 / t.elapsed().as_secs_f64());
        ts = ts.max(testspeed(&path).unwrap_or(0.0));
    }
    println!(
        "pr2_right_arm.xml, dt 0.001, {n} steps from reset, best of 5 interleaved: wrapper {wrapper:.0} steps/s, \
         raw FFI {raw:.0} steps/s, mujoco-testspeed {ts:.0} steps/s; wrapper cost vs testspeed {:+.1}%, vs raw {:+.1}%",
        (ts / wrapper - 1.0) * 100.0,
        (raw / wrapper - 1.0) * 100.0
    );
}

criterion_group!(benches, physics, env);

fn main() {
    compare_with_testspeed();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
