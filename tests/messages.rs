//! Messages that say what is wrong: one line naming the flag or key, the value as given and the
//! fix; negative numbers reach the range check instead of clap's "unexpected argument".

use crate::probe_util::{fails_in, scratch};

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
        fails_in(d.path(), args, &["see --help"]);
    }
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
