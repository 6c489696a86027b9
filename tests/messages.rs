//! Messages that say what is wrong: one line naming the flag or key, the value as given and the
//! fix; negative numbers reach the range check instead of clap's "unexpected argument".

use std::path::Path;

use crate::probe_util::{fails_in, run_in, scratch, write};

#[test]
fn negative_numbers_for_numeric_flags_name_the_flag_and_its_range() {
    let d = scratch();
    let p = d.path();
    let pr2 = crate::common::pr2();
    let m = pr2.to_str().unwrap();
    let data = crate::common::data("babble_two_link.csv");
    let data = data.to_str().unwrap();
    let fit = |flag: &'static str, v: &'static str| -> Vec<String> {
        [
            "fit",
            data,
            "--inputs",
            "q.j2",
            "--outputs",
            "dq.j1",
            flag,
            v,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let babble = |flag: &'static str, v: &'static str| -> Vec<String> {
        let mut a: Vec<String> = ["babble", "--model", m, "--out", "b.csv"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        if flag != "--samples" {
            a.extend(["--samples".to_string(), "2".to_string()]);
        }
        a.extend([flag.to_string(), v.to_string()]);
        a
    };
    let s = |v: &[&str]| -> Vec<String> { v.iter().map(|x| x.to_string()).collect() };
    let cases: Vec<(Vec<String>, &str, &str)> = vec![
        (s(&["run", "learning", "--seed", "-1"]), "--seed", "0..="),
        (s(&["run", "learning", "--jobs", "-1"]), "--jobs", "1..=256"),
        (s(&["run", "learning", "--jobs", "-0"]), "--jobs", "1..=256"),
        (
            s(&["sweep", "learning", "--jobs", "-2"]),
            "--jobs",
            "1..=256",
        ),
        (s(&["check", "--jobs", "-3"]), "--jobs", "1..=256"),
        (
            s(&["compare", "a", "b", "--resamples", "-5"]),
            "--resamples",
            "1000..=1000000",
        ),
        (
            s(&["compare", "a", "b", "--bootstrap-seed", "-1"]),
            "--bootstrap-seed",
            "0..=",
        ),
        (
            s(&["plot", "x", "--resamples", "-5"]),
            "--resamples",
            "1000..=1000000",
        ),
        (
            s(&["sweep", "learning", "--seeds", "-1..3"]),
            "--seeds",
            ">= 0",
        ),
        (
            s(&["sweep", "learning", "--seeds", "-4"]),
            "--seeds",
            ">= 0",
        ),
        (
            s(&["sweep", "learning", "--shard", "-1/2"]),
            "--shard",
            "1 <= K <= N",
        ),
        (s(&["plot", "runs", "--seed", "-7"]), "--seed", "0..="),
        (babble("--samples", "-3"), "--samples", "1..=100000"),
        (babble("--seed", "-1"), "--seed", "0..="),
        (babble("--payload-kg", "-1"), "--payload-kg", "[0, 2]"),
        (
            babble("--control-period-s", "-1"),
            "--control-period-s",
            "(0, 10]",
        ),
        (
            babble("--control-period-s", "-inf"),
            "--control-period-s",
            "(0, 10]",
        ),
        (fit("--max-iters", "-1"), "--max-iters", "1..=100000"),
        (fit("--restarts", "-1"), "--restarts", "0..=1000"),
        (fit("--max-samples", "-1"), "--max-samples", "2..=2000"),
        (fit("--seed", "-1"), "--seed", "2^64"),
        (
            fit("--relevance-threshold", "-0.5"),
            "--relevance-threshold",
            "[0, 1)",
        ),
    ];
    for (args, flag, range) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let line = fails_in(p, &a, &[flag, range]);
        assert!(!line.contains("unexpected argument"), "{line}");
        // The value as given.
        let v = &args[args.iter().position(|x| x == flag).unwrap() + 1];
        assert!(line.contains(v.as_str()), "{line} lacks {v}");
    }
}

#[test]
fn spec_values_are_described_in_words_not_rust_types() {
    let d = scratch();
    let p = d.path();
    for (set, needle) in [
        ("agent.model.fit.rprop.max_iters=-5", "whole number >= 0"),
        ("targets.count=-1", "whole number >= 0"),
        ("agent.select.extra_starts=5", "array"),
    ] {
        let line = fails_in(
            p,
            &["run", "learning", "--print-spec", "--set", set],
            &[needle],
        );
        assert!(!line.contains("a sequence"), "{set}: {line}");
    }
}

#[test]
fn a_clap_error_is_one_line() {
    let d = scratch();
    for args in [
        &["run", "learning", "--bogus"][..],
        &["babble", "--samples", "2"][..],
        &["frobnicate"][..],
    ] {
        fails_in(d.path(), args, &["--help)"]);
    }
}

#[test]
fn a_missing_argument_is_named_with_the_command_s_help() {
    let d = scratch();
    let p = d.path();
    fails_in(
        p,
        &["run"],
        &["not provided: <TARGET>", "(see sensorimotor run --help)"],
    );
    fails_in(p, &["sweep"], &["<TARGET>", "sensorimotor sweep --help"]);
    fails_in(p, &["merge", "--out", "m"], &["<INPUTS>"]);
    fails_in(
        p,
        &["fit", "x.csv", "--inputs", "a"],
        &["--outputs <OUTPUTS>", "sensorimotor fit --help"],
    );
    fails_in(
        p,
        &["run", "learning", "--sed", "3"],
        &["'--sed'", "a similar argument exists: '--seed'"],
    );
}

/// A model written by `fit` on the two-link data, edited by `edit` and written to `dir/name`.
fn edited_model(dir: &Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> String {
    let good = dir.join("good.json");
    if !good.exists() {
        let data = crate::common::data("babble_two_link.csv");
        let (code, _, err) = run_in(
            dir,
            &[
                "fit",
                data.to_str().unwrap(),
                "--inputs",
                "q.j1,qd.j1,tau.j1",
                "--outputs",
                "dq.j1",
                "--out",
                good.to_str().unwrap(),
            ],
        );
        assert_eq!(code, Some(0), "{err}");
    }
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&good).unwrap()).unwrap();
    edit(&mut v);
    write(dir, name, &v.to_string())
}

#[test]
fn predict_names_the_bad_field_of_a_model_in_a_short_line_without_rust_types() {
    let d = scratch();
    let p = d.path();
    let data = crate::common::data("babble_two_link.csv");
    let data = data.to_str().unwrap();
    let predict = |model: &str, needles: &[&str]| {
        let line = fails_in(p, &["predict", model, data, "--out", "pred.csv"], needles);
        assert!(line.len() < 400, "{} bytes: {line}", line.len());
        for rust in ["Hyperparams {", "struct", "f64", "ModelFile", "elements"] {
            assert!(!line.contains(rust), "{rust}: {line}");
        }
        assert!(!p.join("pred.csv").exists(), "{line}");
    };
    let negative = edited_model(p, "neg.json", |v| {
        v["model"]["outputs"][0]["gp"]["hyperparams"]["inv_sq_lengthscales"][0] = (-1.0).into();
    });
    predict(
        &negative,
        &[
            "neg.json",
            "`model.outputs[0].gp`",
            "inv_sq_lengthscales[0] = -1",
            "refit it with `sensorimotor fit`",
        ],
    );
    let typed = edited_model(p, "typed.json", |v| {
        v["model"]["outputs"][0]["gp"]["hyperparams"]["signal_var"] = "x".into();
    });
    predict(
        &typed,
        &[
            "`model.outputs[0].gp.hyperparams.signal_var`",
            "expected a number",
        ],
    );
    let missing = edited_model(p, "missing.json", |v| {
        v.as_object_mut().unwrap().remove("inputs");
    });
    predict(&missing, &["missing field `inputs`"]);
    for (name, text) in [("list.json", "[]"), ("number.json", "7")] {
        let path = write(p, name, text);
        predict(&path, &[name, "not a JSON object", "fit_seconds, inputs"]);
    }
}

#[test]
fn a_flag_without_effect_where_it_is_given_is_an_error() {
    let d = scratch();
    let p = d.path();
    std::fs::create_dir_all(p.join("run")).unwrap();
    for flag in [["--resamples", "5000"], ["--bootstrap-seed", "5"]] {
        fails_in(
            p,
            &["plot", "run", flag[0], flag[1]],
            &[flag[0], "has no effect on the run directory run", "drop it"],
        );
    }
    let data = crate::common::data("babble_two_link.csv");
    let fit = [
        "fit",
        data.to_str().unwrap(),
        "--inputs",
        "q.j1,qd.j1,tau.j1",
        "--outputs",
        "dq.j1",
        "--out",
        "m.json",
        "--no-relevance",
    ];
    fails_in(
        p,
        &[&fit[..], &["--relevance-threshold", "0.5"]].concat(),
        &[
            "--relevance-threshold has no effect with --no-relevance",
            "drop it",
        ],
    );
    assert!(!p.join("m.json").exists());
    // Its default is not a flag given: --no-relevance alone fits.
    assert_eq!(run_in(p, &fit).0, Some(0));
}

#[test]
fn a_setting_is_named_by_its_own_key_and_control_characters_are_escaped() {
    let d = scratch();
    let p = d.path();
    for (set, key) in [
        (
            "agent.model.bounds.lengthscale_rel_min=-1",
            "params.agent.model.bounds.lengthscale_rel_min",
        ),
        (
            "agent.model.bounds.signal_var_rel_max=1e-9",
            "params.agent.model.bounds.signal_var_rel_max",
        ),
    ] {
        fails_in(
            p,
            &["run", "learning", "--print-spec", "--set", set],
            &[key],
        );
    }
    // A name with an escape sequence and a newline stays one readable line.
    let line = fails_in(
        p,
        &[
            "babble",
            "--model",
            "x\u{1b}[31my\nz.xml",
            "--samples",
            "2",
            "--out",
            "b.csv",
        ],
        &["x\\u{1b}[31my\\nz.xml"],
    );
    assert!(!line.contains('\u{1b}'), "{line:?}");
}

#[test]
fn a_set_given_twice_says_which_value_is_dropped() {
    let d = scratch();
    let (code, out, err) = run_in(
        d.path(),
        &[
            "run",
            "learning",
            "--print-spec",
            "--set",
            "agent.select.starts=3",
            "--set",
            "params.agent.select.starts=4",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("`--set agent.select.starts=3` is dropped")
            && err.contains("the last one wins"),
        "{err}"
    );
    let select = out.split("[params.agent.select]").nth(1).unwrap();
    assert!(select.contains("\nstarts = 4\n"), "{select}");
    // One --set per key: no note.
    let (_, _, err) = run_in(
        d.path(),
        &[
            "run",
            "learning",
            "--print-spec",
            "--set",
            "agent.select.starts=4",
        ],
    );
    assert!(!err.contains("dropped"), "{err}");
}
