//! `fit` and `predict` on files: models read back are validated, inputs are never written
//! over, the fit keeps its sample budget and reports progress.

use std::path::{Path, PathBuf};

use crate::common::{self, bin, fails_with_one_line, rows_csv};

/// A small fitted model: 40 rows of `y = sin(x1) + 0.1 x2`.
fn fitted(dir: &Path) -> (PathBuf, PathBuf) {
    let data = dir.join("d.csv");
    let mut text = String::from("x1,x2,y\n");
    for i in 0..40 {
        let (a, b) = ((i as f64 * 0.37).sin(), (i as f64 * 0.73).cos());
        text.push_str(&format!("{a},{b},{}\n", a.sin() + 0.1 * b));
    }
    std::fs::write(&data, text).unwrap();
    let model = dir.join("m.json");
    let out = bin()
        .args([
            "fit",
            data.to_str().unwrap(),
            "--inputs",
            "x1,x2",
            "--outputs",
            "y",
        ])
        .args(["--out", model.to_str().unwrap(), "--max-iters", "50"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    (data, model)
}

#[test]
fn predict_refuses_edited_models_with_one_line() {
    let d = tempfile::tempdir().unwrap();
    let (data, model) = fitted(d.path());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let edits: Vec<(&str, Edit, &str)> = vec![
        (
            "kept shuffled",
            Box::new(|j| j["model"]["outputs"][0]["kept"] = serde_json::json!([1, 0])),
            "kept inputs",
        ),
        (
            "kept out of range",
            Box::new(|j| j["model"]["outputs"][0]["kept"] = serde_json::json!([5])),
            "kept inputs",
        ),
        (
            "huge signal_var",
            Box::new(|j| {
                j["model"]["outputs"][0]["gp"]["hyperparams"]["signal_var"] = 1e300.into()
            }),
            "signal_var",
        ),
        (
            "negative noise",
            Box::new(|j| {
                j["model"]["outputs"][0]["gp"]["hyperparams"]["noise_std"] = (-1.0).into()
            }),
            "bad.json",
        ),
        (
            "input_names of another length",
            Box::new(|j| j["model"]["input_names"] = serde_json::json!(["x1"])),
            "bad.json",
        ),
        (
            "summary inputs edited",
            Box::new(|j| j["inputs"] = serde_json::json!(["x2", "x1"])),
            "inputs",
        ),
        (
            "summary kept edited",
            Box::new(|j| j["outputs"][0]["kept_inputs"] = serde_json::json!(["x2"])),
            "kept",
        ),
        (
            "training set truncated",
            Box::new(|j| {
                let t = j["model"]["outputs"][0]["x"].as_array().unwrap().len();
                j["model"]["outputs"][0]["x"] = serde_json::Value::Array(
                    j["model"]["outputs"][0]["x"].as_array().unwrap()[..t - 2].to_vec(),
                )
            }),
            "training input values",
        ),
    ];
    for (what, edit, needle) in edits {
        let mut j = json.clone();
        edit(&mut j);
        let bad = d.path().join("bad.json");
        std::fs::write(&bad, serde_json::to_string(&j).unwrap()).unwrap();
        let out = d.path().join("p.csv");
        let line = fails_with_one_line(
            d.path(),
            &[
                "predict",
                bad.to_str().unwrap(),
                data.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            &[needle],
        );
        assert!(!out.exists(), "{what}: {line}");
    }
    // The intact model predicts.
    let out = d.path().join("p.csv");
    let o = bin()
        .args([
            "predict",
            model.to_str().unwrap(),
            data.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success() && out.is_file(), "{o:?}");
}

#[test]
fn fit_and_predict_and_babble_refuse_to_write_over_their_inputs() {
    let d = tempfile::tempdir().unwrap();
    let (data, model) = fitted(d.path());
    let data_before = std::fs::read(&data).unwrap();
    let model_before = std::fs::read(&model).unwrap();
    let ds = data.to_str().unwrap();
    let ms = model.to_str().unwrap();
    let dotted = d.path().join(".").join("d.csv");
    let link = d.path().join("link.csv");
    std::fs::hard_link(&data, &link).unwrap();
    for out in [ds, dotted.to_str().unwrap(), link.to_str().unwrap()] {
        fails_with_one_line(
            d.path(),
            &[
                "fit",
                ds,
                "--inputs",
                "x1,x2",
                "--outputs",
                "y",
                "--out",
                out,
            ],
            &["--out", "is the input"],
        );
    }
    for out in [ms, ds] {
        fails_with_one_line(
            d.path(),
            &["predict", ms, ds, "--out", out],
            &["--out", "is the input"],
        );
    }
    let arm = d.path().join("arm.xml");
    std::fs::copy(common::data("two_link_arm.xml"), &arm).unwrap();
    let arm_before = std::fs::read(&arm).unwrap();
    let a = arm.to_str().unwrap();
    fails_with_one_line(
        d.path(),
        &["babble", "--model", a, "--samples", "2", "--out", a],
        &["--out", "model file"],
    );
    assert_eq!(std::fs::read(&data).unwrap(), data_before);
    assert_eq!(std::fs::read(&model).unwrap(), model_before);
    assert_eq!(std::fs::read(&arm).unwrap(), arm_before);
}

#[test]
fn fit_honours_its_sample_budget_and_reports_progress_on_large_data() {
    let d = tempfile::tempdir().unwrap();
    let big = rows_csv(d.path(), 1200, false);
    let b = big.to_str().unwrap();
    // Above the budget: refused, naming the budget and the ways out.
    fails_with_one_line(
        d.path(),
        &["fit", b, "--inputs", "x", "--outputs", "y"],
        &["1200 rows", "--max-samples", "--subsample"],
    );
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            b,
            "--inputs",
            "x",
            "--outputs",
            "y",
            "--max-samples",
            "100000",
        ],
        &["--max-samples", "MAX_MODEL_SAMPLES"],
    );
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            b,
            "--inputs",
            "x",
            "--outputs",
            "y",
            "--restarts",
            "5000",
        ],
        &["--restarts", "MAX_FIT_RESTARTS"],
    );
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            b,
            "--inputs",
            "x",
            "--outputs",
            "y",
            "--max-iters",
            "10000000",
        ],
        &["--max-iters", "MAX_FIT_ITERS"],
    );
    // --subsample: a seeded subset of the budget, the same file twice, and progress on stderr.
    let fit = |out: &str| {
        bin()
            .current_dir(d.path())
            .args(["fit", b, "--inputs", "x", "--outputs", "y", "--subsample"])
            .args(["--max-samples", "600", "--max-iters", "10", "--out", out])
            .output()
            .unwrap()
    };
    let o1 = fit("m1.json");
    assert!(o1.status.success(), "{o1:?}");
    let err = String::from_utf8_lossy(&o1.stderr);
    assert!(err.contains("600 of the 1200 rows"), "{err}");
    assert!(err.contains("fit: output y done"), "progress: {err}");
    let o2 = fit("m2.json");
    assert!(o2.status.success());
    let model = |p: &str| {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.path().join(p)).unwrap()).unwrap();
        (j["model"].clone(), j["outputs"][0]["n_samples"].clone())
    };
    assert_eq!(model("m1.json"), model("m2.json"));
    assert_eq!(model("m1.json").1, serde_json::json!(600));
}

/// `scripts/heldout_error.py` on a babble of the damped two-link arm: one table row per output,
/// the held-out error falling from 5 to 20 training rows on the shoulder's `dq`, and a file
/// that is not a babble CSV refused with exit 2.
#[test]
fn the_heldout_error_script_scores_a_babble() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("b.csv");
    let o = bin()
        .args(["babble", "--model"])
        .arg(common::data("two_link_arm.xml"))
        .args(["--samples", "40", "--seed", "0", "--out"])
        .arg(&data)
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let script = |args: &[&str]| {
        std::process::Command::new("python3")
            .arg(common::root().join("scripts/heldout_error.py"))
            .args(args)
            .env("SENSORIMOTOR", assert_cmd::cargo::cargo_bin("sensorimotor"))
            .output()
            .expect("python3 runs scripts/heldout_error.py")
    };
    let o = script(&[
        data.to_str().unwrap(),
        "--train",
        "5,20",
        "--test-from",
        "20",
    ]);
    assert!(o.status.success(), "{o:?}");
    let text = String::from_utf8_lossy(&o.stdout);
    let row = |name: &str| -> Vec<f64> {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("| `{name}` |")))
            .unwrap_or_else(|| panic!("no row for {name}: {text}"));
        line.split('|')
            .skip(2)
            .filter(|c| !c.trim().is_empty())
            .map(|c| c.trim().parse().unwrap())
            .collect()
    };
    for out in ["dq.shoulder", "dq.elbow", "dqd.shoulder", "dqd.elbow"] {
        let r = row(out);
        assert_eq!(r.len(), 2, "{out}: {r:?}");
        assert!(r.iter().all(|v| v.is_finite() && *v >= 0.0), "{out}: {r:?}");
    }
    let shoulder = row("dq.shoulder");
    assert!(
        shoulder[1] < 0.2 && shoulder[0] > 2.0 * shoulder[1],
        "{shoulder:?}"
    );

    let o = script(&[common::data("two_link_arm.xml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a babble CSV"));
}
