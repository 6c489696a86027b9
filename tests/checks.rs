//! `check` against a baseline: passing unchanged, a moved metric, and failing closed on a
//! missing, empty, truncated, edited or mixed baseline (never "0 regressions" from one).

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

/// Rewrites a baseline CSV through `f` on its rows (the header is row 0).
fn edit_csv(path: &std::path::Path, f: impl Fn(&mut Vec<Vec<String>>)) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    f(&mut rows);
    let out: String = rows.iter().map(|r| format!("{}\n", r.join(","))).collect();
    std::fs::write(path, out).unwrap();
}

/// Rewrites a baseline's claims.json through `f`.
fn edit_claims(path: &std::path::Path, f: impl Fn(&mut serde_json::Value)) {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(path, v.to_string()).unwrap();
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
    let root = d.path().join("baseline");
    let base = root.join("fake");
    assert!(
        base.join(check::CHECKSUMS).is_file(),
        "the update records checksums"
    );
    let pristine = read_all(&base);
    let restore = || {
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        for (p, b) in &pristine {
            std::fs::write(p, b).unwrap();
        }
    };
    type Damage<'a> = Box<dyn Fn() + 'a>;
    // Each damage, and what the error says of it when the baseline has no SHA256SUMS (read by
    // its structure and consistency alone); with SHA256SUMS every one is refused too.
    let damage: Vec<(&str, &str, Damage)> = vec![
        (
            "claims.json missing",
            "claims.json: is missing",
            Box::new(|| std::fs::remove_file(base.join("claims.json")).unwrap()),
        ),
        (
            "claims.json empty",
            "claims.json: is empty",
            Box::new(|| std::fs::write(base.join("claims.json"), "").unwrap()),
        ),
        (
            "claims.json lists no claims",
            "lacks claim(s) C1, C4",
            Box::new(|| std::fs::write(base.join("claims.json"), "[]").unwrap()),
        ),
        (
            "claims.json not JSON",
            "is not a claims.json written by `run`",
            Box::new(|| std::fs::write(base.join("claims.json"), "{oops").unwrap()),
        ),
        (
            "claims.json truncated",
            "is not a claims.json written by `run`",
            Box::new(|| {
                let p = base.join("claims.json");
                let t = std::fs::read(&p).unwrap();
                std::fs::write(&p, &t[..t.len() / 2]).unwrap();
            }),
        ),
        (
            "claims.json whose `passed` contradicts its value",
            "claims.json: claim C1",
            Box::new(|| {
                edit_claims(&base.join("claims.json"), |v| {
                    v[0]["per_seed"][0]["passed"] = false.into()
                })
            }),
        ),
        (
            "claims.json listing a seed twice",
            "twice",
            Box::new(|| {
                edit_claims(&base.join("claims.json"), |v| {
                    let first = v[0]["per_seed"][0].clone();
                    v[0]["per_seed"].as_array_mut().unwrap().push(first);
                })
            }),
        ),
        (
            "claims.json missing a seed",
            "has claim C4 on seeds [0, 1, 2, 3], but",
            Box::new(|| {
                edit_claims(&base.join("claims.json"), |v| {
                    v[1]["per_seed"].as_array_mut().unwrap().pop();
                })
            }),
        ),
        (
            "metrics.csv empty",
            "metrics.csv: is empty",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "").unwrap()),
        ),
        (
            "metrics.csv header only",
            "has a header but no rows",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "seed,err\n").unwrap()),
        ),
        (
            "metrics.csv without seeds",
            "has no `seed` column",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "err\n0.1\n").unwrap()),
        ),
        (
            "metrics.csv garbage cell",
            "`abc` is not a number",
            Box::new(|| {
                edit_csv(&base.join("metrics.csv"), |r| {
                    let last = r[1].len() - 1;
                    r[1][last] = "abc".into()
                })
            }),
        ),
        (
            "metrics.csv cut after a row",
            "metrics.csv: has rows for seeds [0, 1, 2, 3], but",
            Box::new(|| edit_csv(&base.join("metrics.csv"), |r| drop(r.pop()))),
        ),
        (
            "metrics.csv cut inside a row",
            "is not CSV",
            Box::new(|| {
                edit_csv(&base.join("metrics.csv"), |r| {
                    let last = r.last_mut().unwrap();
                    last.truncate(1);
                })
            }),
        ),
        (
            "metrics.csv with a seed of another run",
            "has rows for seeds [0, 1, 2, 3, 7], but",
            Box::new(|| edit_csv(&base.join("metrics.csv"), |r| r[5][0] = "7".into())),
        ),
        (
            "provenance.toml missing",
            "provenance.toml: is missing",
            Box::new(|| std::fs::remove_file(base.join("provenance.toml")).unwrap()),
        ),
        (
            "provenance.toml cut short",
            "is not a run's provenance.toml",
            Box::new(|| {
                let p = base.join("provenance.toml");
                let t = std::fs::read_to_string(&p).unwrap();
                std::fs::write(&p, t.lines().take(3).collect::<Vec<_>>().join("\n")).unwrap();
            }),
        ),
        (
            "provenance.toml of another experiment",
            "was written for experiment `learning`, not `fake`",
            Box::new(|| {
                let p = base.join("provenance.toml");
                let t = std::fs::read_to_string(&p).unwrap();
                std::fs::write(
                    &p,
                    t.replace("experiment = \"fake\"", "experiment = \"learning\""),
                )
                .unwrap();
            }),
        ),
        (
            "spec.resolved.toml empty",
            "spec.resolved.toml: is empty",
            Box::new(|| std::fs::write(base.join("spec.resolved.toml"), " \n").unwrap()),
        ),
        (
            "spec.resolved.toml of another experiment",
            "was written for experiment `other`, not `fake`",
            Box::new(|| {
                let p = base.join("spec.resolved.toml");
                let t = std::fs::read_to_string(&p).unwrap();
                std::fs::write(&p, t.replace("name = \"fake\"", "name = \"other\"")).unwrap();
            }),
        ),
        (
            "spec.resolved.toml with a value edited",
            "records spec_hash",
            Box::new(|| {
                let p = base.join("spec.resolved.toml");
                let t = std::fs::read_to_string(&p).unwrap();
                assert!(t.contains("gain = 2.0"), "{t}");
                std::fs::write(&p, t.replace("gain = 2.0", "gain = 3.0")).unwrap();
            }),
        ),
        (
            "the experiment's folder missing",
            "no baseline for experiment `fake`",
            Box::new(|| std::fs::remove_dir_all(&base).unwrap()),
        ),
    ];
    let run = |what: &str| -> String {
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
                ExperimentError::BadBaseline { .. } | ExperimentError::NoBaseline { .. }
            ),
            "{what}: {e}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("check --update"),
            "{what}: names the fix: {msg}"
        );
        msg
    };
    for (what, without_sums, f) in &damage {
        restore();
        f();
        let msg = run(what);
        if base.is_dir() && !what.contains("missing") && !what.contains("empty") {
            // The file as damaged no longer matches its checksum, whatever else is wrong.
            assert!(msg.contains("does not match its SHA-256"), "{what}: {msg}");
        }
        restore();
        std::fs::remove_file(base.join(check::CHECKSUMS)).unwrap();
        f();
        let msg = run(what);
        assert!(
            msg.contains(without_sums),
            "{what} (no {}): {msg}",
            check::CHECKSUMS
        );
    }
    restore();
    // --baseline naming a file: refused before anything runs, also by an update.
    let file = d.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    for update in [false, true] {
        let mut opts = check_opts(d.path(), update);
        opts.baseline = file.clone();
        let fake = Fake::default();
        let e = check::check(&registry(fake.clone()), &opts, &mut Vec::new()).unwrap_err();
        assert!(e.to_string().contains("is not a folder"), "{e}");
        assert_eq!(
            fake.calls.load(std::sync::atomic::Ordering::SeqCst),
            0,
            "nothing ran"
        );
    }
    // --baseline naming one experiment's folder instead of the folder of experiments.
    let mut one = check_opts(d.path(), false);
    one.baseline = base.clone();
    let e = check::check(&registry(Fake::default()), &one, &mut Vec::new()).unwrap_err();
    assert!(
        e.to_string().contains("give its parent")
            && e.to_string()
                .contains(&format!("--baseline {}", root.display())),
        "{e}"
    );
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
    assert!(
        !String::from_utf8(out).unwrap().contains("note:"),
        "a checksummed baseline gets no note"
    );
}

#[test]
fn a_value_edited_in_a_checksummed_baseline_is_refused_and_without_checksums_it_is_said() {
    let d = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), true),
        &mut out,
    )
    .unwrap();
    let base = d.path().join("baseline/fake");
    let sums = std::fs::read_to_string(base.join(check::CHECKSUMS)).unwrap();
    for f in check::BASELINE_FILES {
        assert!(sums.contains(&format!("  {f}\n")), "{sums}");
    }
    // A NaN where a number was, in a checksummed baseline: an error naming the file.
    let m = base.join("metrics.csv");
    let pristine = std::fs::read(&m).unwrap();
    edit_csv(&m, |r| {
        let last = r[1].len() - 1;
        r[1][last] = "NaN".into()
    });
    let e = check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), false),
        &mut Vec::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("metrics.csv")
            && e.contains("does not match its SHA-256")
            && e.contains("check --update"),
        "{e}"
    );
    // Line ends converted by a checkout (CRLF) are the same bytes to the checksum.
    let crlf: Vec<u8> = String::from_utf8(pristine.clone())
        .unwrap()
        .replace('\n', "\r\n")
        .into_bytes();
    std::fs::write(&m, crlf).unwrap();
    let mut out = Vec::new();
    let o = check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap();
    assert_eq!(o, Outcome::Pass, "{}", String::from_utf8_lossy(&out));
    // Without SHA256SUMS (a baseline from before it): compared, with a note that says so.
    std::fs::write(&m, &pristine).unwrap();
    std::fs::remove_file(base.join(check::CHECKSUMS)).unwrap();
    let mut out = Vec::new();
    let o = check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap();
    let text = String::from_utf8(out).unwrap();
    assert_eq!(o, Outcome::Pass, "{text}");
    assert!(
        text.contains("has no SHA256SUMS") && text.contains("check --update"),
        "{text}"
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
    // Every committed baseline (ours and the paper profile's) passes the reader's checks.
    for folder in ["results/baseline", "results/paper-profile"] {
        let base = crate::common::root().join(folder);
        for e in std::fs::read_dir(&base).unwrap() {
            let d = e.unwrap().path();
            if !d.is_dir() {
                continue;
            }
            let name = d.file_name().unwrap().to_str().unwrap().to_string();
            let spec = sensorimotor::experiment::spec::Spec::load(
                &crate::common::root().join(format!("experiments/{name}.toml")),
            )
            .unwrap();
            check::read_baseline(&base, &spec).unwrap_or_else(|e| panic!("{folder}/{name}: {e}"));
        }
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
