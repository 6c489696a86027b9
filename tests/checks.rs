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
    // `err` is declared lower-is-better: a rise is WORSE (a regression).
    assert!(text.contains("err") && text.contains("WORSE"), "{text}");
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
            "claims.json whose `passed` contradicts its value",
            Box::new(|| {
                let p = base.join("claims.json");
                let t = std::fs::read_to_string(&p).unwrap();
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                let mut v = v;
                v[0]["per_seed"][0]["passed"] = false.into();
                std::fs::write(&p, v.to_string()).unwrap();
            }),
        ),
        (
            "claims.json listing a seed twice",
            Box::new(|| {
                let p = base.join("claims.json");
                let mut v: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
                let first = v[0]["per_seed"][0].clone();
                v[0]["per_seed"].as_array_mut().unwrap().push(first);
                std::fs::write(&p, v.to_string()).unwrap();
            }),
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
                ExperimentError::BadBaseline { .. }
                    | ExperimentError::BadJson { .. }
                    | ExperimentError::InconsistentClaims { .. }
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

#[test]
fn check_set_tries_a_change_and_an_improvement_is_never_a_regression() {
    let d = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), true),
        &mut out,
    )
    .unwrap();
    // `--set` on `check --update` is refused: a baseline is the specs' defaults.
    let mut opts = check_opts(d.path(), true);
    opts.run.overrides = vec!["gain=1.0".into()];
    let e = check::check(&registry(Fake::default()), &opts, &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("--set"), "{e}");
    // A profile is a named set of defaults: `check --update --profile paper` writes that
    // profile's baseline (nothing of the fake study is a profile key, so it equals the other).
    let mut opts = check_opts(d.path(), true);
    opts.run.overrides = sensorimotor::experiment::profile::Profile::Paper.overrides();
    assert_eq!(
        check::check(&registry(Fake::default()), &opts, &mut Vec::new()).unwrap(),
        Outcome::Pass
    );
    // A lower gain lowers `err` (lower is better): improvements, exit 0, the spec's difference
    // from the baseline's named, and the JSON and JUnit reports written.
    let mut opts = check_opts(d.path(), false);
    opts.run.overrides = vec!["gain=1.0".into()];
    opts.report = Some(d.path().join("report.json"));
    opts.junit = Some(d.path().join("junit.xml"));
    let mut out = Vec::new();
    let o = check::check(&registry(Fake::default()), &opts, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert_eq!(o, Outcome::Pass, "{text}");
    assert!(
        text.contains("the spec differs from the baseline's: gain = 1.0 (baseline: 2.0)"),
        "{text}"
    );
    assert!(text.contains("better") && !text.contains("WORSE"), "{text}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["passed"], true);
    assert_eq!(report["regressions"], 0);
    assert_eq!(report["overrides"][0], "gain=1.0");
    let err_row = report["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["what"] == "err")
        .unwrap();
    assert_eq!(err_row["direction"], "lower");
    assert_eq!(err_row["status"], "better");
    assert_eq!(err_row["regression"], false);
    assert_eq!(
        report["experiments"][0]["spec_differences"][0]["key"],
        "gain"
    );
    let xml = std::fs::read_to_string(d.path().join("junit.xml")).unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites "));
    assert!(
        xml.contains("<testsuite name=\"fake\" tests=\"2\" failures=\"0\""),
        "{xml}"
    );
    assert_eq!(xml.matches("<testcase ").count(), 2, "one per claim: {xml}");
    assert!(!xml.contains("<failure"), "{xml}");
    // A higher gain: `err` WORSE, and C1 (err < 0.5) fails. Claims are printed first, then the
    // regressions; JUnit has a failed case per claim that regressed and per regressed value.
    let mut opts = check_opts(d.path(), false);
    opts.run.overrides = vec!["gain=5.0".into()];
    opts.junit = Some(d.path().join("junit.xml"));
    let mut out = Vec::new();
    let o = check::check(&registry(Fake::default()), &opts, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert_eq!(o, Outcome::Fail, "{text}");
    let at = |needle: &str| {
        text.find(needle)
            .unwrap_or_else(|| panic!("{needle:?} not in {text}"))
    };
    assert!(at("claim C1") < at("WORSE"), "claims first: {text}");
    let xml = std::fs::read_to_string(d.path().join("junit.xml")).unwrap();
    assert!(
        xml.contains("name=\"claim C1\"><failure message=\"claim C1: baseline"),
        "{xml}"
    );
    assert!(xml.contains("name=\"err\"><failure "), "{xml}");
    assert!(xml.contains("name=\"err[seed 0]\"><failure "), "{xml}");
    let failures = xml.matches("<failure ").count();
    assert!(
        xml.contains(&format!(
            "failures=\"{failures}\" errors=\"0\">\n  <testsuite"
        )),
        "{xml}"
    );
}

#[test]
fn the_committed_baseline_is_consistent_and_every_metric_has_a_declared_direction() {
    use sensorimotor::experiment::check::{direction, is_timing, Direction};
    let base = crate::common::root().join("results/baseline");
    for e in std::fs::read_dir(&base).unwrap() {
        let d = e.unwrap().path();
        if !d.is_dir() {
            continue;
        }
        sensorimotor::experiment::claims::read_json(&d.join("claims.json"))
            .unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    }
    // Spot checks of the table: an error is lower-better, a pass fraction higher-better, the
    // greedy controller (what C7 compares against) and references have no side, wall-clock
    // times are timings and robot time is not.
    assert_eq!(direction("final_err_max_rad"), Direction::Lower);
    assert_eq!(
        direction("settled_fraction.r_wrist_flex_joint"),
        Direction::Higher
    );
    assert_eq!(direction("gd_over_rprop_cost"), Direction::Higher);
    assert_eq!(direction("iae_ratio_without_over_with"), Direction::Higher);
    assert_eq!(direction("overshoot_greedy_rad"), Direction::Neither);
    assert_eq!(
        direction("true_model.final_err_max_rad"),
        Direction::Neither
    );
    assert_eq!(direction("samples_added"), Direction::Neither);
    assert!(is_timing("decide_p99_s") && is_timing("plan_mean_s") && is_timing("first_fit_s"));
    assert!(!is_timing("babble_robot_s") && !is_timing("settle_s_worst"));
    assert_eq!(direction("decide_p99_s"), Direction::Lower);
}
