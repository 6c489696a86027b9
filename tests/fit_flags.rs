//! The fit's knobs on `sensorimotor fit`: `--restarts`, `--max-iters`,
//! `--relevance-threshold`, `--seed`, and both likelihoods in the model JSON.

use crate::common;

const ARM_IN: &str = "q.j1,q.j2,qd.j1,qd.j2,tau.j1,tau.j2";
const ARM_OUT: &str = "dq.j1,dq.j2,dqd.j1,dqd.j2";

fn fit(extra: &[&str], out: &std::path::Path) -> assert_cmd::assert::Assert {
    common::bin()
        .arg("fit")
        .arg(common::data("babble_two_link.csv"))
        .args(["--inputs", ARM_IN, "--outputs", ARM_OUT, "--out"])
        .arg(out)
        .args(extra)
        .assert()
}

fn model(path: &std::path::Path) -> serde_json::Value {
    let mut j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    // the one field that is not a function of the inputs
    j["fit_seconds"] = serde_json::Value::Null;
    j
}

#[test]
fn help_documents_each_knob_with_its_default() {
    let a = common::bin().args(["fit", "--help"]).assert().success();
    let help = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    for flag in [
        "--restarts <N>",
        "--max-iters <N>",
        "--relevance-threshold <W>",
        "--seed <SEED>",
    ] {
        let line = help.lines().find(|l| l.contains(flag)).unwrap_or("");
        assert!(line.contains("[default: "), "{flag}: {help}");
    }
}

#[test]
fn json_reports_the_likelihood_before_and_after_pruning() {
    let dir = tempfile::tempdir().unwrap();
    let (pruned, full) = (dir.path().join("p.json"), dir.path().join("f.json"));
    fit(&[], &pruned).success();
    fit(&["--no-relevance"], &full).success();
    let (p, f) = (model(&pruned), model(&full));
    for (op, of) in p["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .zip(f["outputs"].as_array().unwrap())
    {
        let (kept, before) = (
            op["log_marginal_likelihood"].as_f64().unwrap(),
            op["log_marginal_likelihood_full"].as_f64().unwrap(),
        );
        // the fit before pruning is the same fit as without relevance determination
        assert_eq!(before, of["log_marginal_likelihood_full"].as_f64().unwrap());
        assert_eq!(
            of["log_marginal_likelihood"],
            of["log_marginal_likelihood_full"]
        );
        if op["kept_inputs"].as_array().unwrap().len() == 6 {
            assert_eq!(kept, before);
        } else {
            assert_ne!(kept, before, "{}", op["name"]);
        }
    }
}

#[test]
fn same_seed_same_model_and_the_seed_reaches_the_fit() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    fit(&["--seed", "5", "--restarts", "3"], &p("a.json")).success();
    fit(&["--seed", "5", "--restarts", "3"], &p("b.json")).success();
    assert_eq!(model(&p("a.json")), model(&p("b.json")));
    // the settings are recorded in the model
    let m = model(&p("a.json"));
    assert_eq!(m["model"]["cfg"]["fit"]["seed"], 5);
    assert_eq!(m["model"]["cfg"]["fit"]["restarts"], 3);
    // a budget of one iteration per start gives another (worse or equal) fit
    fit(&["--max-iters", "1", "--restarts", "0"], &p("c.json")).success();
    let c = model(&p("c.json"));
    assert_eq!(c["model"]["cfg"]["fit"]["rprop"]["max_iters"], 1);
    for (oc, oa) in c["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .zip(m["outputs"].as_array().unwrap())
    {
        let (lc, la) = (
            oc["log_marginal_likelihood_full"].as_f64().unwrap(),
            oa["log_marginal_likelihood_full"].as_f64().unwrap(),
        );
        assert!(lc < la, "{}: {lc} vs {la}", oc["name"]);
    }
}

#[test]
fn relevance_threshold_zero_keeps_more_inputs_than_a_high_one() {
    let dir = tempfile::tempdir().unwrap();
    let (lo, hi) = (dir.path().join("lo.json"), dir.path().join("hi.json"));
    fit(&["--relevance-threshold", "0"], &lo).success();
    fit(&["--relevance-threshold", "0.5"], &hi).success();
    let kept = |p: &std::path::Path| -> usize {
        model(p)["outputs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| o["kept_inputs"].as_array().unwrap().len())
            .sum()
    };
    assert!(kept(&lo) > kept(&hi), "{} vs {}", kept(&lo), kept(&hi));
    assert_eq!(model(&hi)["model"]["cfg"]["relevance_threshold"], 0.5);
}

#[test]
fn each_bad_value_is_a_one_line_error_naming_the_flag_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.json");
    for (args, flag) in [
        (vec!["--restarts", "-1"], "--restarts"),
        (vec!["--restarts", "two"], "--restarts"),
        (vec!["--max-iters", "0"], "--max-iters"),
        (vec!["--max-iters", "1.5"], "--max-iters"),
        (vec!["--relevance-threshold", "1"], "--relevance-threshold"),
        (
            vec!["--relevance-threshold", "-0.1"],
            "--relevance-threshold",
        ),
        (
            vec!["--relevance-threshold", "nan"],
            "--relevance-threshold",
        ),
        (vec!["--seed", "-3"], "--seed"),
    ] {
        let a = fit(&args, &out).code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        let first = err.lines().next().unwrap_or("");
        assert!(first.contains(flag), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote a model");
    }
}

#[test]
fn fit_without_out_says_the_model_was_not_saved() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::bin()
        .current_dir(dir.path())
        .arg("fit")
        .arg(common::data("babble_two_link.csv"))
        .args(["--inputs", ARM_IN, "--outputs", "dq.j1"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("the model was not saved (no --out); give --out model.json"),
        "{err}"
    );
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
    // With --out it says where it saved, and no note.
    let path = dir.path().join("m.json");
    let a = fit(&[], &path).success();
    let o = a.get_output();
    assert!(String::from_utf8_lossy(&o.stdout).contains("wrote "));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("not saved"));
}
