//! Every number checked where it is read: finite, in range, bounded where work scales.

use sensorimotor::experiment::sweep::{self, SweepOptions};
use sensorimotor::experiment::ExperimentError;

use crate::common::{fails_with_one_line, fake_spec, gain_sweep_opts, registry, scratch};
use crate::fake_study::Fake;

#[test]
fn non_finite_and_unbounded_params_fail_before_running_naming_key_and_bound() {
    let d = scratch();
    let cases: &[(&[&str], &[&str])] = &[
        // non-finite values and values past a bound
        (
            &["run", "learning", "--set", "targets.tolerance=inf"],
            &["params.targets.tolerance", "finite"],
        ),
        (
            &["run", "learning", "--set", "targets.tolerance_m=inf"],
            &["params.targets.tolerance_m", "finite"],
        ),
        (
            &["run", "learning", "--set", "targets.tolerance_m=-0.01"],
            &["params.targets.tolerance_m", "> 0 (m)"],
        ),
        (
            &["run", "learning", "--set", "targets.step=inf"],
            &["params.targets.step", "finite"],
        ),
        (
            &[
                "run",
                "learning",
                "--set",
                "targets.explicit=[[nan,0,0,0,0]]",
            ],
            &["params.targets.explicit[0]", "finite"],
        ),
        (
            &[
                "run",
                "learning",
                "--set",
                "agent.babble_samples=1000000000",
            ],
            &["params.agent.babble_samples", "max_samples"],
        ),
        (
            &["run", "optimisation", "--set", "grid_points=1000000"],
            &["params.grid_points", "MAX_GRID_POINTS"],
        ),
        (
            &["run", "learning", "--set", "arm.env.control_period_s=1e12"],
            &["params.arm.env.control_period_s", "MAX_CONTROL_PERIOD_S"],
        ),
        (
            &["run", "learning", "--seed", "9223372036854775808"],
            &["--seed", "MAX_SEED"],
        ),
        (
            &["run", "learning", "--jobs", "100000"],
            &["--jobs", "MAX_JOBS"],
        ),
        (
            &["sweep", "learning", "--seeds", "0..=18446744073709551615"],
            &["--seeds", "MAX_SEEDS"],
        ),
        (
            &["sweep", "learning", "--seeds", "0..100000000"],
            &["--seeds", "MAX_SEEDS"],
        ),
        (
            &["sweep", "learning", "--seeds", "9223372036854775808"],
            &["--seeds", "MAX_SEED"],
        ),
        (
            &["sweep", "learning", "--jobs", "100000", "--seeds", "0"],
            &["--jobs", "MAX_JOBS"],
        ),
        (
            &["sweep", "learning", "--set", "targets.count=2,2"],
            &["params.targets.count", "twice"],
        ),
        // others of the same class
        (
            &["run", "learning", "--set", "targets.margin=-1"],
            &["params.targets.margin"],
        ),
        (
            &["run", "learning", "--set", "targets.margin=nan"],
            &["params.targets.margin"],
        ),
        (
            &["run", "learning", "--set", "targets.iterations=100000"],
            &["params.targets.iterations", "MAX_TARGET_ITERATIONS"],
        ),
        (
            &["run", "learning", "--set", "targets.count=1000000"],
            &["params.targets.count", "MAX_TARGETS"],
        ),
        (
            &[
                "run",
                "learning",
                "--set",
                "targets.explicit=[[0,0,0,0,0],[0,0]]",
            ],
            &["params.targets.explicit[1]"],
        ),
        (
            &["run", "learning", "--set", "agent.model.max_samples=100000"],
            &["params.agent.model.max_samples", "MAX_MODEL_SAMPLES"],
        ),
        (
            &["run", "learning", "--set", "arm.env.control_period_s=nan"],
            &["params.arm.env.control_period_s"],
        ),
        (&["run", "learning", "--jobs", "0"], &["--jobs"]),
        (
            &["sweep", "learning", "--seeds", "0..=9223372036854775808"],
            &["MAX_SEED"],
        ),
        (
            &["sweep", "learning", "--seeds", "5..5"],
            &["--seeds", "empty"],
        ),
        (
            &["sweep", "learning", "--set", "targets.tolerance=0.1,inf"],
            &["params.targets.tolerance"],
        ),
        (
            &[
                "sweep",
                "learning",
                "--set",
                "targets.count=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "targets.iterations=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "agent.babble_samples=2,3,4,5,6,7,8,9,10,11",
                "--set",
                "targets.step=0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0",
                "--set",
                "targets.margin=0,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09",
            ],
            &["MAX_SWEEP_CELLS"],
        ),
        (
            &[
                "sweep",
                "learning",
                "--set",
                "targets.count=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "targets.iterations=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "targets.margin=0,0.01",
                "--seeds",
                "0..10000",
            ],
            &["MAX_SWEEP_ITEMS"],
        ),
        (
            &[
                "babble",
                "--model",
                "models/pr2_right_arm.xml",
                "--samples",
                "1000000000",
                "--out",
                "b.csv",
            ],
            &["--samples", "MAX_BABBLE_SAMPLES"],
        ),
        (
            &[
                "babble",
                "--model",
                "models/pr2_right_arm.xml",
                "--samples",
                "2",
                "--control-period-s",
                "1e12",
                "--out",
                "b.csv",
            ],
            &["control_period_s", "MAX_CONTROL_PERIOD_S"],
        ),
        (
            &[
                "babble",
                "--model",
                "models/pr2_right_arm.xml",
                "--samples",
                "2",
                "--control-period-s",
                "inf",
                "--out",
                "b.csv",
            ],
            &["control_period_s"],
        ),
    ];
    for (args, needles) in cases {
        let t0 = std::time::Instant::now();
        fails_with_one_line(d.path(), args, needles);
        assert!(
            t0.elapsed().as_secs_f64() < 30.0,
            "{args:?} took {:?}: rejected only after work",
            t0.elapsed()
        );
    }
    assert!(
        !d.path().join("runs").exists(),
        "no run directory was started"
    );
    assert!(!d.path().join("b.csv").exists());
}

#[test]
fn cells_that_resolve_to_one_spec_are_refused() {
    let d = tempfile::tempdir().unwrap();
    // `gain` is a float: 1 and 1.0 are one value.
    let e = sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &SweepOptions {
            axes: vec!["gain=1,1.0".into()],
            ..gain_sweep_opts(d.path())
        },
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::DuplicateCell { .. }), "{e}");
    // The library's own option checks, without the CLI's parser.
    for o in [
        SweepOptions {
            seeds: vec![u64::MAX],
            ..gain_sweep_opts(d.path())
        },
        SweepOptions {
            jobs: Some(1_000_000),
            ..gain_sweep_opts(d.path())
        },
    ] {
        let e = sweep::sweep(&fake_spec(), &registry(Fake::default()), &o).unwrap_err();
        assert!(matches!(e, ExperimentError::OverBound { .. }), "{e}");
    }
    assert!(!d.path().join("cells").exists());
}
