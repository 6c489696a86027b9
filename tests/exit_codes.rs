//! Exit codes and one-line errors, no panic text.

use sensorimotor::experiment::runner::Outcome;
use sensorimotor::experiment::sweep::{self, SweepOptions};

use crate::common::{self, fails_with_one_line, gain_sweep_opts, registry, rows_csv};
use crate::fake_study::Fake;

#[test]
fn sweep_and_merge_exit_1_when_a_claim_fails_in_some_cell() {
    let d = tempfile::tempdir().unwrap();
    // gain 10: err = 1.0 + 0.01 seed, above C1's 0.5 in every cell.
    let o = SweepOptions {
        axes: vec!["gain=10".into()],
        ..gain_sweep_opts(&d.path().join("sw"))
    };
    let mut out = Vec::new();
    let oc = sweep::sweep_command(
        "fake",
        &common::data("specs"),
        &registry(Fake::default()),
        &o,
        &mut out,
    )
    .unwrap();
    assert_eq!(oc, Outcome::Fail);
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("claims failing: C1 in 2/2"), "{text}");
    let mut out = Vec::new();
    assert_eq!(
        sweep::merge_command(&[d.path().join("sw")], &d.path().join("m"), &mut out).unwrap(),
        Outcome::Fail
    );
    // Every claim passing: exit 0.
    let mut out = Vec::new();
    let pass = sweep::sweep_command(
        "fake",
        &common::data("specs"),
        &registry(Fake::default()),
        &SweepOptions {
            axes: vec!["gain=1".into()],
            ..gain_sweep_opts(&d.path().join("sw2"))
        },
        &mut out,
    )
    .unwrap();
    assert_eq!(pass, Outcome::Pass);
}

#[test]
fn the_binary_exits_2_with_one_line_on_bad_input_files() {
    let d = tempfile::tempdir().unwrap();
    let crlf = rows_csv(d.path(), 5, true);
    let mut text = std::fs::read_to_string(&crlf).unwrap();
    text.push_str("zz,1\r\n");
    std::fs::write(&crlf, text).unwrap();
    // The CRLF file's bad row is data row 6, on line 7 (the issue: one too low).
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            crlf.to_str().unwrap(),
            "--inputs",
            "x",
            "--outputs",
            "y",
        ],
        &["row 6 (line 7)", "`zz` is not a number"],
    );
    // A header-only trajectory draws no empty figure: nothing to draw is exit 2.
    let run = d.path().join("run");
    std::fs::create_dir_all(run.join("seed-0")).unwrap();
    std::fs::write(
        run.join("seed-0/trajectory.csv"),
        "time,phase,q.j1,target.j1,tau.j1\n",
    )
    .unwrap();
    fails_with_one_line(
        d.path(),
        &["plot", run.to_str().unwrap()],
        &["no figure drawn"],
    );
    assert!(!run.join("seed-0/figures/fig3.svg").exists());
}
