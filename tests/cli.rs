// (filled by the owner of this area)

/// `fit` and `predict` (issue 3, item 4).
mod fit {
    use crate::common;
    use assert_cmd::Command;

    fn bin() -> Command {
        Command::cargo_bin("sensorimotor").unwrap()
    }

    const ARM_IN: &str = "q.j1,q.j2,qd.j1,qd.j2,tau.j1,tau.j2";
    const ARM_OUT: &str = "dq.j1,dq.j2,dqd.j1,dqd.j2";

    #[test]
    fn fit_babble_csv_prints_and_writes_the_documented_json() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("model.json");
        let a = bin()
            .arg("fit")
            .arg(common::data("babble_two_link.csv"))
            .args(["--inputs", ARM_IN, "--outputs", ARM_OUT, "--out"])
            .arg(&out)
            .assert()
            .success();
        let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
        for o in ARM_OUT.split(',') {
            assert!(
                stdout.contains(&format!(
                    "output {o}: n_samples 20, log_marginal_likelihood"
                )),
                "{stdout}"
            );
        }
        assert!(
            stdout.contains("lambda: q.j1 ")
                && stdout.contains("kept: ")
                && stdout.contains("sf ")
                && stdout.contains("sn ")
        );
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert!(j["fit_seconds"].as_f64().unwrap() > 0.0);
        assert!(j["model"].is_object());
        let outs = j["outputs"].as_array().unwrap();
        assert_eq!(outs.len(), 4);
        for (o, name) in outs.iter().zip(ARM_OUT.split(',')) {
            assert_eq!(o["name"], name);
            for key in ["log_marginal_likelihood", "signal_var", "noise_std"] {
                assert!(o[key].as_f64().unwrap().is_finite(), "{key}");
            }
            assert_eq!(o["n_samples"], 20);
            let lam = o["inv_sq_lengthscales"].as_object().unwrap();
            assert_eq!(lam.len(), 6);
            assert!(ARM_IN.split(',').all(|i| lam[i].as_f64().unwrap() > 0.0));
            assert!(!o["kept_inputs"].as_array().unwrap().is_empty());
        }
        // the position change of joint 1 is governed by its own velocity and torque ([Paper] Sec. IV-D)
        let kept: Vec<&str> = outs[0]["kept_inputs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(kept, ["qd.j1", "tau.j1"]);
    }

    #[test]
    fn fit_synthetic_csv_keeps_the_relevant_inputs_unless_told_not_to() {
        let inputs: Vec<String> = (0..15).map(|j| format!("x{j}")).collect();
        let inputs = inputs.join(",");
        let a = bin()
            .arg("fit")
            .arg(common::data("synthetic_15.csv"))
            .args(["--inputs", &inputs, "--outputs", "y"])
            .assert()
            .success();
        let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
        assert!(stdout.contains("kept: x3, x9\n"), "{stdout}");
        let a = bin()
            .arg("fit")
            .arg(common::data("synthetic_15.csv"))
            .args(["--inputs", &inputs, "--outputs", "y", "--no-relevance"])
            .assert()
            .success();
        let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
        assert!(
            stdout.contains(&format!("kept: {}\n", inputs.replace(',', ", "))),
            "{stdout}"
        );
    }

    #[test]
    fn predict_writes_mean_and_var_per_output() {
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("model.json");
        let pred = dir.path().join("pred.csv");
        bin()
            .arg("fit")
            .arg(common::data("babble_two_link.csv"))
            .args(["--inputs", ARM_IN, "--outputs", ARM_OUT, "--out"])
            .arg(&model)
            .assert()
            .success();
        bin()
            .arg("predict")
            .arg(&model)
            .arg(common::data("babble_two_link.csv"))
            .arg("--out")
            .arg(&pred)
            .assert()
            .success();
        let t = sensorimotor::data::Table::read(&pred).unwrap();
        let want: Vec<String> = ARM_OUT
            .split(',')
            .flat_map(|o| [format!("{o}.mean"), format!("{o}.var")])
            .collect();
        assert_eq!(t.columns(), &want[..]);
        assert_eq!(t.n_rows(), 20);
        let p = t.numeric(&want).unwrap();
        let truth = sensorimotor::data::Table::read(&common::data("babble_two_link.csv")).unwrap();
        let y = truth
            .numeric(&ARM_OUT.split(',').map(String::from).collect::<Vec<_>>())
            .unwrap();
        for (pr, yr) in p.iter().zip(&y) {
            for k in 0..4 {
                // training inputs: the mean is close to the targets, variances are >= 0
                assert!(
                    (pr[2 * k] - yr[k]).abs() < 0.05 * (1.0 + yr[k].abs()),
                    "{pr:?} {yr:?}"
                );
                assert!(pr[2 * k + 1] >= 0.0);
            }
        }
    }

    fn bad_csv(body: &str, expect: &[&str]) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.csv");
        std::fs::write(&p, body).unwrap();
        let a = bin()
            .arg("fit")
            .arg(&p)
            .args(["--inputs", "a,b", "--outputs", "c"])
            .assert()
            .code(2);
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        for e in expect {
            assert!(stderr.contains(e), "expected `{e}` in: {stderr}");
        }
    }

    #[test]
    fn bad_csv_errors_name_row_and_column_and_exit_2() {
        bad_csv("a,b\n1,2\n", &["missing column `c`"]);
        bad_csv(
            "a,b,c\n1,2,3\n1,2\n",
            &["row 2 (line 3)", "column `c` is missing"],
        );
        bad_csv(
            "a,b,c\n1,2,3\n4,five,6\n",
            &["row 2 (line 3), column `b`", "`five` is not a number"],
        );
        bad_csv(
            "a,b,c\n1,2,3\n4,5,NaN\n",
            &["row 2 (line 3), column `c`", "not finite"],
        );
    }

    #[test]
    fn predict_with_a_bad_model_file_exits_2() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.json");
        std::fs::write(&m, "{\"not\": \"a model\"}").unwrap();
        let a = bin()
            .arg("predict")
            .arg(&m)
            .arg(common::data("babble_two_link.csv"))
            .arg("--out")
            .arg(dir.path().join("p.csv"))
            .assert()
            .code(2);
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(
            stderr.contains("is not a model written by `sensorimotor fit --out`"),
            "{stderr}"
        );
    }
}
