//! `check` against a baseline: passing unchanged, a moved metric, and failing closed on a
//! missing, empty or unreadable baseline.

use sensorimotor::experiment::check;
use sensorimotor::experiment::runner::Outcome;
use sensorimotor::experiment::ExperimentError;

use crate::common::{check_opts, read_all, registry};
use crate::fake_study::Fake;

#[test]
fn check_passes_unchanged_and_detects_a_moved_metric() {
    let d = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    // No baseline yet: an error with advice, exit 2.
    let e = check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap_err();
    assert!(e.to_string().contains("--update"), "{e}");
    // Write it explicitly.
    assert_eq!(
        check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), true),
            &mut out
        )
        .unwrap(),
        Outcome::Pass
    );
    for f in check::BASELINE_FILES {
        assert!(d.path().join("baseline/fake").join(f).is_file(), "{f}");
    }
    // Unchanged: pass. wall_s differs? It is deterministic here, and skipped anyway.
    let mut out = Vec::new();
    assert_eq!(
        check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), false),
            &mut out
        )
        .unwrap(),
        Outcome::Pass
    );
    // A moved metric: regression, exit 1, and the table says what moved.
    let mut out = Vec::new();
    let o = check::check(
        &registry(Fake {
            offset: 1e-3,
            ..Fake::default()
        }),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap();
    assert_eq!(o, Outcome::Fail);
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("err") && text.contains("MOVED"), "{text}");
    assert!(
        !text.contains("wall_s"),
        "skipped metrics are not shown: {text}"
    );
    // A claim that passed in the baseline and fails now.
    let mut out = Vec::new();
    let o = check::check(
        &registry(Fake {
            offset: 0.5,
            ..Fake::default()
        }),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap();
    assert_eq!(o, Outcome::Fail);
    assert!(String::from_utf8(out).unwrap().contains("REGRESSED"));
}

#[test]
fn check_fails_closed_on_a_missing_empty_or_unreadable_baseline_file() {
    let d = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), true),
        &mut out,
    )
    .unwrap();
    let base = d.path().join("baseline").join("fake");
    let pristine = read_all(&base);
    let restore = || {
        for (p, b) in &pristine {
            std::fs::write(p, b).unwrap();
        }
    };
    type Damage<'a> = Box<dyn Fn() + 'a>;
    let damage: Vec<(&str, Damage)> = vec![
        (
            "claims.json missing",
            Box::new(|| std::fs::remove_file(base.join("claims.json")).unwrap()),
        ),
        (
            "claims.json empty",
            Box::new(|| std::fs::write(base.join("claims.json"), "").unwrap()),
        ),
        (
            "claims.json lists no claims",
            Box::new(|| std::fs::write(base.join("claims.json"), "[]").unwrap()),
        ),
        (
            "claims.json not JSON",
            Box::new(|| std::fs::write(base.join("claims.json"), "{oops").unwrap()),
        ),
        (
            "metrics.csv empty",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "").unwrap()),
        ),
        (
            "metrics.csv header only",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "seed,err\n").unwrap()),
        ),
        (
            "metrics.csv without seeds",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "err\n0.1\n").unwrap()),
        ),
        (
            "metrics.csv garbage cell",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "seed,err\n0,abc\n").unwrap()),
        ),
        (
            "provenance.toml missing",
            Box::new(|| std::fs::remove_file(base.join("provenance.toml")).unwrap()),
        ),
        (
            "spec.resolved.toml empty",
            Box::new(|| std::fs::write(base.join("spec.resolved.toml"), " \n").unwrap()),
        ),
    ];
    for (what, f) in damage {
        restore();
        f();
        let mut out = Vec::new();
        let r = check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), false),
            &mut out,
        );
        let e = match r {
            Err(e) => e,
            Ok(o) => panic!("{what}: check returned {o:?}, not an error"),
        };
        assert!(
            matches!(
                e,
                ExperimentError::BadBaseline { .. } | ExperimentError::BadJson { .. }
            ),
            "{what}: {e}"
        );
    }
    restore();
    let mut out = Vec::new();
    assert_eq!(
        check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), false),
            &mut out
        )
        .unwrap(),
        Outcome::Pass
    );
}
