//! A result that means nothing is not reported as a result: `fit` refuses what it cannot fit
//! and never writes a model `predict` rejects; targets the arm cannot reach are errors before
//! the run; a repeated sweep axis key is an error; no figure is drawn with nothing in it;
//! `check` fails closed on values its baseline lacks; `merge` compares every cell's identity.

use crate::probe_util::{fails_in, run_in, scratch, write, TINY};

#[test]
fn fit_refuses_data_it_cannot_fit_and_writes_nothing() {
    let d = scratch();
    let p = d.path();
    let model = p.join("m.json");
    let m = model.to_str().unwrap();
    let cases: &[(&str, &str, &str, &[&str])] = &[
        (
            "one.csv",
            "a,b\n1,2\n",
            "a",
            &["one.csv", "1 data row", "at least 2"],
        ),
        ("none.csv", "a,b\n", "a", &["none.csv"]),
        (
            "huge.csv",
            "a,b\n1e300,1\n2e300,2\n3e300,4\n",
            "a",
            &["`a`", "3e300", "rescale"],
        ),
        (
            "huge_out.csv",
            "a,b\n1,1e200\n2,-2e200\n3,4\n",
            "a",
            &["`b`", "-2e200", "rescale"],
        ),
        (
            "flat_in.csv",
            "a,b\n7,1\n7,2\n7,4\n",
            "a",
            &["`a`", "every row", "--inputs"],
        ),
        (
            "flat_out.csv",
            "a,b\n1,3\n2,3\n3,3\n",
            "a",
            &["`b`", "every row", "--outputs"],
        ),
    ];
    for (name, text, input, needles) in cases {
        let data = write(p, name, text);
        fails_in(
            p,
            &[
                "fit",
                &data,
                "--inputs",
                input,
                "--outputs",
                "b",
                "--out",
                m,
            ],
            needles,
        );
        assert!(!model.exists(), "{name}: a model was written");
    }
    // A column cannot be its own model.
    let data = write(p, "ok.csv", "a,b\n1,1\n2,4\n3,9\n4,16\n");
    fails_in(
        p,
        &[
            "fit",
            &data,
            "--inputs",
            "a,b",
            "--outputs",
            "b",
            "--out",
            m,
        ],
        &["`b`", "both"],
    );
    // What fit writes, predict accepts.
    let (code, _, err) = run_in(
        p,
        &["fit", &data, "--inputs", "a", "--outputs", "b", "--out", m],
    );
    assert_eq!(code, Some(0), "{err}");
    let (code, _, err) = run_in(p, &["predict", m, &data, "--out", "pred.csv"]);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn targets_the_arm_cannot_reach_fail_before_anything_runs() {
    let d = scratch();
    let p = d.path();
    let cases: &[(&[&str], &[&str])] = &[
        // explicit, outside the shoulder pan's range
        (
            &["--set", "targets.explicit=[[5,0,0,0,0]]"],
            &[
                "params.targets.explicit[0]",
                "r_shoulder_pan_joint",
                "outside",
            ],
        ),
        // explicit, below a range
        (
            &["--set", "targets.explicit=[[0,0,0,-3,0]]"],
            &[
                "params.targets.explicit[0]",
                "r_wrist_flex_joint",
                "outside",
            ],
        ),
        // explicit, one position per joint
        (
            &["--set", "targets.explicit=[[0,0]]"],
            &[
                "params.targets.explicit[0]",
                "2 positions",
                "5 controlled joints",
            ],
        ),
        // seeded, with a margin that leaves no room on a joint's range
        (
            &["--set", "targets.margin=1.5"],
            &["params.targets.margin", "no room"],
        ),
        (
            &["--set", "targets.margin=100"],
            &["params.targets.margin", "no room"],
        ),
        // a slide joint's tolerance on an arm of hinges would be ignored
        (
            &["--set", "targets.tolerance_m=0.01"],
            &["params.targets.tolerance_m", "slide joints", "has none"],
        ),
        // PID gains for a joint the arm does not control would be ignored
        (
            &[
                "--set",
                "baselines.pid_gains={ elbow = { p = 1.0, i = 0.0, d = 0.0, i_clamp = 0.0 } }",
            ],
            &["params.baselines.pid_gains.elbow", "no controlled joint"],
        ),
    ];
    for (sets, needles) in cases {
        let mut args = vec!["run", "learning", "--seed", "0", "--out", "r"];
        args.extend_from_slice(sets);
        fails_in(p, &args, needles);
        assert!(
            !p.join("r/learning").exists(),
            "{sets:?}: a run directory was made"
        );
    }
    // The planning and adaptation studies (two joints) and relevance's own target sets too.
    fails_in(
        p,
        &[
            "run",
            "planning",
            "--seed",
            "0",
            "--out",
            "r",
            "--set",
            "targets.explicit=[[0.1,9],[0,0]]",
        ],
        &["params.targets.explicit[0]", "r_shoulder_lift_joint"],
    );
    fails_in(
        p,
        &[
            "run",
            "adaptation",
            "--seed",
            "0",
            "--out",
            "r",
            "--set",
            "targets.margin=2",
        ],
        &["params.targets.margin"],
    );
    fails_in(
        p,
        &[
            "run",
            "relevance",
            "--seed",
            "0",
            "--out",
            "r",
            "--set",
            "all_joints_targets.explicit=[[0,0,0,-5,0]]",
        ],
        &[
            "params.all_joints_targets.explicit[0]",
            "r_wrist_flex_joint",
        ],
    );
    // A sweep checks every cell before it creates anything.
    fails_in(
        p,
        &[
            "sweep",
            "learning",
            "--seeds",
            "0",
            "--out",
            "sw",
            "--set",
            "targets.margin=0.1,1.5",
        ],
        &["params.targets.margin"],
    );
    assert!(!p.join("sw").exists());
}

#[test]
fn seeded_targets_stay_inside_the_range_shrunk_by_the_margin() {
    use sensorimotor::env::{Arm, ArmConfig};
    use sensorimotor::studies::common::{check_targets, make_targets, TargetsConfig};
    let arm = Arm::from_file(crate::common::pr2(), ArmConfig::default()).unwrap();
    for margin in [0.0, 0.15, 0.5, 1.0] {
        let cfg = TargetsConfig {
            count: 50,
            step: 0.7,
            margin,
            ..TargetsConfig::default()
        };
        match check_targets(&arm, &cfg, "targets") {
            Ok(()) => {
                for t in make_targets(&arm, &cfg, 3) {
                    for (v, j) in t.iter().zip(arm.joints()) {
                        if let Some((lo, hi)) = j.usable_range {
                            assert!(
                                lo + margin - 1e-12 <= *v && *v <= hi - margin + 1e-12,
                                "margin {margin}: {} at {v} outside [{lo}, {hi}]",
                                j.name
                            );
                        }
                    }
                }
            }
            Err(e) => assert!(e.to_string().contains("no room"), "{e}"),
        }
    }
}

#[test]
fn a_repeated_sweep_axis_key_is_an_error() {
    let d = scratch();
    let p = d.path();
    for (a, b) in [
        ("targets.count=1", "targets.count=2"),
        ("targets.count=1,2", "params.targets.count=3"),
        ("agent.select.starts=2", "agent.select.starts=2"),
    ] {
        fails_in(
            p,
            &[
                "sweep", "learning", "--seeds", "0", "--out", "sw", "--set", a, "--set", b,
            ],
            &["two axes", "one axis"],
        );
        assert!(!p.join("sw").exists());
    }
}

#[test]
fn no_figure_is_drawn_with_nothing_in_it() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    // Rows, but no finite joint position: fig3 (and fig6, fig7) are skipped, so nothing is drawn.
    write(
        p,
        "trajectory.csv",
        "time,phase,q.j1,target.j1,tau.j1,payload_kg\n0.5,control,nan,0.1,0.2,0.3\n1.0,control,nan,0.1,0.2,0.3\n",
    );
    let (code, out, err) = run_in(p, &["plot", ".", "--out", "figs"]);
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(
        out.contains("skipped fig3") && out.contains("no finite joint position"),
        "{out}"
    );
    assert!(err.contains("no figure drawn"), "{err}");
    assert!(!p.join("figs/fig3.svg").exists());
    // A relevance table with weights only at no drawn iteration, a tree without finite nodes.
    std::fs::remove_file(p.join("trajectory.csv")).unwrap();
    write(
        p,
        "ard.csv",
        "iteration,output,input,weight\n0,dq.j1,q.j1,nan\n1,dq.j1,q.j1,nan\n",
    );
    write(
        p,
        "tree.csv",
        "node,parent,on_path,q.j1,qd.j1,tau.j1\n0,-1,1,nan,nan,0\n",
    );
    let (code, out, _) = run_in(p, &["plot", ".", "--out", "figs"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(
        out.contains("skipped fig5") && out.contains("skipped fig8"),
        "{out}"
    );
    assert!(!p.join("figs").join("fig5.svg").exists() && !p.join("figs").join("fig8.svg").exists());
}

#[test]
fn check_counts_a_value_the_baseline_lacks_as_a_regression() {
    use sensorimotor::experiment::check::{compare, Status};
    use std::collections::BTreeMap;
    let m = |pairs: &[(&str, f64)]| -> BTreeMap<u64, BTreeMap<String, f64>> {
        let row: BTreeMap<String, f64> = pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        [(0u64, row)].into_iter().collect()
    };
    let base = m(&[("a", 1.0)]);
    let now = m(&[("a", 1.0), ("b", 2.0)]);
    let rows = compare("e", &Default::default(), &base, &[], &now, &[]);
    let b = rows.iter().find(|r| r.what == "b").unwrap();
    assert_eq!(b.status, Status::New);
    assert!(Status::New.is_regression());
    assert!(Status::Missing.is_regression());
    assert!(!Status::Ok.is_regression() && !Status::Skipped.is_regression());
}

#[test]
fn merge_refuses_cells_computed_on_other_inputs_whatever_the_sweep_files_say() {
    let d = scratch();
    let p = d.path();
    // The same arm with a comment added: the same physics, another file by content.
    let pr2 = std::fs::read_to_string(crate::common::pr2()).unwrap();
    let other = write(
        p,
        "pr2_copy.xml",
        &format!("{pr2}\n<!-- another file -->\n"),
    );
    let shard = |k: &str, model: Option<&str>| {
        let out = format!("s{}", &k[..1]);
        let mut args = vec![
            "sweep",
            "learning",
            "--seeds",
            "0",
            "--jobs",
            "1",
            "--out",
            &out,
            "--set",
            "targets.iterations=1,2",
            "--shard",
            k,
        ];
        args.extend_from_slice(&TINY[..4]);
        if let Some(m) = model {
            args.extend_from_slice(&["--model", m]);
        }
        let (code, o, e) = run_in(p, &args);
        assert!(code == Some(0) || code == Some(1), "{o}{e}");
        out
    };
    let a = shard("1/2", None);
    let b = shard("2/2", Some(&other));
    // The sweep files say they differ ...
    fails_in(p, &["merge", &a, &b, "--out", "m1"], &["merge"]);
    // ... and without them, the cells still do.
    for s in [&a, &b] {
        std::fs::remove_file(p.join(s).join("sweep.toml")).unwrap();
    }
    fails_in(
        p,
        &["merge", &a, &b, "--out", "m2"],
        &["computed on", "sha256:"],
    );
    assert!(!p.join("m2/summary.csv").exists());
}

/// Reads `claims.json` of the one run under `out/<experiment>/`.
fn run_claims(out: &std::path::Path, experiment: &str) -> serde_json::Value {
    let d = std::fs::read_dir(out.join(experiment))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.is_dir() && !p.file_name().unwrap().to_str().unwrap().starts_with('.'))
        .expect("a run directory");
    serde_json::from_str(&std::fs::read_to_string(d.join("claims.json")).unwrap()).unwrap()
}

fn claim<'a>(claims: &'a serde_json::Value, id: &str) -> &'a serde_json::Value {
    claims
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no claim {id} in {claims}"))
}

#[test]
fn a_claim_on_targets_that_never_settled_fails_whatever_the_budget() {
    let d = scratch();
    let p = d.path();
    // One iteration per target: no target settles, C3's value (iterations + 1 = 2) is under
    // its threshold of 10, and the claim must still fail: 2 is a bound, not a measurement.
    let (code, out, err) = run_in(
        p,
        &[
            "run",
            "learning",
            "--seed",
            "0",
            "--true-model",
            "false",
            "--set",
            "targets.iterations=1",
            "--out",
            "r",
        ],
    );
    assert_eq!(code, Some(1), "{out}{err}");
    let c3 = out.lines().find(|l| l.starts_with("C3 ")).unwrap();
    assert!(c3.contains("FAIL") && c3.contains("(censored)"), "{out}");
    assert!(out.contains("never settled within 1 iteration(s)"), "{out}");
    let claims = run_claims(&p.join("r"), "learning");
    let c3 = claim(&claims, "C3");
    assert_eq!(c3["passed"], false);
    assert_eq!(c3["per_seed"][0]["censored"], true);
    assert_eq!(c3["per_seed"][0]["passed"], false);
    // planning_light at two iterations: C7c's 3 is under 20, and fails.
    let (code, out, err) = run_in(
        p,
        &[
            "run",
            "planning_light",
            "--seed",
            "0",
            "--true-model",
            "false",
            "--set",
            "targets.iterations=2",
            "--out",
            "r",
        ],
    );
    assert_eq!(code, Some(1), "{out}{err}");
    let c7c = out.lines().find(|l| l.starts_with("C7c ")).unwrap();
    assert!(c7c.contains("FAIL") && c7c.contains("(censored)"), "{out}");
    let claims = run_claims(&p.join("r"), "planning_light");
    assert_eq!(claim(&claims, "C7c")["per_seed"][0]["censored"], true);
}

#[test]
fn a_claims_words_follow_the_values_it_was_measured_with() {
    let d = scratch();
    let p = d.path();
    let mut args = vec![
        "run",
        "learning",
        "--seed",
        "0",
        "--true-model",
        "false",
        "--out",
        "r",
        "--set",
        "targets.tolerance=0.2",
        "--set",
        "arm.env.control_period_s=0.25",
    ];
    args.extend_from_slice(&TINY[..4]);
    let (code, out, err) = run_in(p, &args);
    assert!(code == Some(0) || code == Some(1), "{out}{err}");
    let c3 = claim(&run_claims(&p.join("r"), "learning"), "C3").clone();
    assert_eq!(
        c3["description"],
        "worst iterations until all joints are within 0.2 rad of a new target and stay (budget: 10 = 2.5 s)"
    );
    assert!(out.contains("within 0.2 rad"), "{out}");
    assert!(!out.contains("0.05 rad") && !out.contains("{"), "{out}");
}

#[test]
fn a_spec_without_claims_is_refused_unless_it_says_so() {
    let d = scratch();
    let p = d.path();
    let body = "name = \"bare\"\ndescription = \"no claims\"\nstudy = \"learning\"\n[params.arm]\nmodel = \"models/pr2_right_arm.xml\"\n";
    let spec = write(p, "bare.toml", body);
    let mut args = vec!["run", spec.as_str(), "--seed", "0", "--out", "r"];
    args.extend_from_slice(TINY);
    let e = fails_in(
        p,
        &args,
        &["bare.toml", "declares no claims", "no_claims = true"],
    );
    assert!(!e.contains("panicked"));
    assert!(!p.join("r").exists(), "nothing runs");
    let allowed = write(p, "allowed.toml", &format!("no_claims = true\n{body}"));
    args[1] = allowed.as_str();
    let (code, out, err) = run_in(p, &args);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("no claims declared"), "{out}");
}

#[test]
fn compare_and_check_refuse_a_claims_json_that_contradicts_itself() {
    use sensorimotor::experiment::claims::{check_consistent, ClaimResult};
    let good: Vec<ClaimResult> = serde_json::from_str(
        &std::fs::read_to_string(
            crate::common::root().join("results/baseline/learning/claims.json"),
        )
        .unwrap(),
    )
    .unwrap();
    check_consistent(&good).unwrap();
    let c3 = good.iter().position(|c| c.id == "C3").unwrap();
    let mut twice = good.clone();
    let again = twice[c3].per_seed[0].clone();
    twice[c3].per_seed.push(again);
    assert!(check_consistent(&twice)
        .unwrap_err()
        .contains("seed 0 twice"));
    let mut lying = good.clone();
    lying[c3].per_seed[1].value = Some(99.0);
    let e = check_consistent(&lying).unwrap_err();
    assert!(
        e.contains("C3") && e.contains("seed 1") && e.contains("99"),
        "{e}"
    );
    let mut overall = good.clone();
    overall[c3].passed = !overall[c3].passed;
    assert!(check_consistent(&overall)
        .unwrap_err()
        .contains("its seeds say"));
    let mut censored = good.clone();
    censored[c3].per_seed[0].censored = true;
    assert!(check_consistent(&censored).is_err());
    let mut dup = good.clone();
    dup.push(good[0].clone());
    assert!(check_consistent(&dup).unwrap_err().contains("twice"));
    // Through the binary: `compare` names the file and what contradicts what.
    let d = scratch();
    let p = d.path();
    let mut args = vec![
        "run",
        "learning",
        "--seed",
        "0",
        "--out",
        "r",
        "--true-model",
        "false",
    ];
    args.extend_from_slice(TINY);
    let (code, out, err) = run_in(p, &args);
    assert!(code == Some(0) || code == Some(1), "{out}{err}");
    let run = std::fs::read_dir(p.join("r/learning"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|x| x.is_dir())
        .unwrap();
    let cj = run.join("claims.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cj).unwrap()).unwrap();
    let c1 = v
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|c| c["id"] == "C1")
        .unwrap();
    let flipped = !c1["per_seed"][0]["passed"].as_bool().unwrap();
    c1["per_seed"][0]["passed"] = flipped.into();
    std::fs::write(&cj, serde_json::to_string(&v).unwrap()).unwrap();
    let r = run.to_str().unwrap();
    fails_in(
        p,
        &["compare", r, r, "--out", "cmp"],
        &["claims.json", "inconsistent claims", "claim C1, seed 0"],
    );
}
