//! The `model info` / `babble` / `fit` / `predict` commands.

/// `sensorimotor model info` and `sensorimotor babble` (owned by the foundation work).
mod babble {
    use crate::common::{self, bin, fails_with_one_line};

    #[test]
    fn model_info_lists_the_controlled_joints() {
        let out = bin()
            .args(["model", "info"])
            .arg(common::pr2())
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        let s = String::from_utf8_lossy(&out.stdout);
        for needle in [
            "timestep: 0.001 s",
            "control period: 0.5 s (500 steps)",
            "controlled joints: 5",
            "r_shoulder_pan_joint",
            "[-2.2854, 0.7146]",
            "[-7, 7]",
            "r_forearm_roll_joint",
            "continuous",
            "[-3, 3]",
        ] {
            assert!(s.contains(needle), "missing {needle:?} in\n{s}");
        }
        // The joints' table: one header, its columns aligned with every row's.
        let header = s
            .lines()
            .find(|l| l.trim_start().starts_with("name"))
            .unwrap();
        let pan = s
            .lines()
            .find(|l| l.trim_start().starts_with("r_shoulder_pan_joint"))
            .unwrap();
        for (col, cell) in [
            ("kind", "hinge"),
            ("range", "[-2.2854, 0.7146]"),
            ("action bounds", "[-7, 7]"),
            ("usable effort", "7.0000"),
        ] {
            assert_eq!(header.find(col), pan.find(cell), "{col}:\n{header}\n{pan}");
        }
        assert!(
            header.ends_with("actuator") && header.contains("usable effort"),
            "{header}"
        );
        // Upper-arm roll and elbow flex are welded in the PR2 model: not joints at all.
        assert!(
            !s.contains("r_elbow_flex_joint") && !s.contains("uncontrolled"),
            "{s}"
        );
    }

    #[test]
    fn model_info_says_what_the_environment_applies() {
        let out = bin()
            .args(["model", "info"])
            .arg(common::pr2())
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        let s = String::from_utf8_lossy(&out.stdout);
        for needle in [
            "gravity compensation: on (arm.env.gravity_compensation)",
            "safety controller: on, velocity limit 3 rad/s",
            "payload body: `payload` (arm.env.payload_body), 0 kg now, carried by every controlled joint",
            "PID gains",
        ] {
            assert!(s.contains(needle), "missing {needle:?} in\n{s}");
        }
        // The wrist flex's safety controller and PID gains, as the model's numerics give them.
        let rows: Vec<&str> = s
            .lines()
            .filter(|l| l.trim_start().starts_with("r_wrist_flex_joint"))
            .collect();
        assert!(rows.iter().any(|l| l.contains("[-2, -0.1]")), "{s}");
        assert!(
            rows.iter().any(|l| l.contains("300") && l.contains("pid:")),
            "{s}"
        );
    }

    #[test]
    fn run_refuses_a_payload_that_changes_nothing_before_any_seed_runs() {
        // light_two_link's link2 weighs 0.3 kg, the adaptation study's payload: setting it
        // changes nothing.
        let dir = common::scratch();
        let model = common::data("light_two_link.xml");
        let model = model.to_str().unwrap();
        for (body, needle) in [
            ("link2", "changes nothing: the body already has that mass"),
            ("base", "is moved by none of the controlled joints (j1, j2)"),
        ] {
            let set = format!("arm.env.payload_body={body}");
            let args = [
                "run",
                "adaptation",
                "--model",
                model,
                "--set",
                &set,
                "--set",
                "arm.env.joints=[]",
            ];
            fails_with_one_line(
                dir.path(),
                &args,
                &["`params.arm.env.payload_body`", needle],
            );
        }
        assert!(!dir.path().join("runs").exists());
    }

    #[test]
    fn run_says_what_the_environment_applies() {
        let dir = tempfile::tempdir().unwrap();
        let out = bin()
            .args([
                "run",
                "learning",
                "--seed",
                "0",
                "--true-model",
                "false",
                "--model",
            ])
            .arg(common::data("light_two_link.xml"))
            .args(["--set", "arm.env.gravity_compensation=false", "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(matches!(out.status.code(), Some(0 | 1)), "{out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        for needle in [
            "light_two_link.xml (2 controlled joints: j1, j2):",
            "gravity compensation: off (arm.env.gravity_compensation = false)",
            "safety controller: on, velocity limit 3 rad/s",
            "payload body: `payload` (arm.env.payload_body), 0 kg now",
            "PID gains (the stock-PID reference): missing for j1, j2",
        ] {
            assert!(err.contains(needle), "missing {needle:?} in\n{err}");
        }
    }

    #[test]
    fn a_closed_stdout_is_not_an_error() {
        // The reader goes away before the program writes: the write fails with EPIPE, which the
        // program recognises by its io::ErrorKind and ends with 0, silently.
        let mut cmd = std::process::Command::new(assert_cmd::cargo::cargo_bin("sensorimotor"));
        cmd.args(["model", "info"]).arg(common::pr2());
        let out = common::output_with_closed_stdout(cmd);
        assert_eq!(out.status.code(), Some(0), "{out:?}");
        assert!(
            out.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    #[test]
    fn model_info_on_the_second_arm() {
        let out = bin()
            .args(["model", "info"])
            .arg(common::data("two_link_arm.xml"))
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(
            s.contains("controlled joints: 2") && s.contains("shoulder"),
            "{s}"
        );
        assert!(
            s.contains("uncontrolled joints (no motor actuator; not in the state): passive_wrist"),
            "{s}"
        );
    }

    #[test]
    fn load_warnings_go_to_stderr_and_the_command_succeeds() {
        let out = bin()
            .args(["model", "info"])
            .arg(common::data("load_warning.xml"))
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.starts_with("warning: MuJoCo") && err.contains("NaN"),
            "{err}"
        );
    }

    #[test]
    fn babble_writes_a_csv_named_by_joint_and_is_deterministic() {
        let dir = tempfile::tempdir().unwrap();
        let run = |name: &str, seed: &str| {
            let p = dir.path().join(name);
            bin()
                .args(["babble", "--model"])
                .arg(common::pr2())
                .args(["--samples", "20", "--seed", seed, "--out"])
                .arg(&p)
                .assert()
                .success();
            std::fs::read_to_string(p).unwrap()
        };
        let a = run("a.csv", "5");
        let header: Vec<&str> = a.lines().next().unwrap().split(',').collect();
        assert_eq!(header.len(), 25);
        assert_eq!(header[0], "q.r_shoulder_pan_joint");
        assert_eq!(header[5], "qd.r_shoulder_pan_joint");
        assert_eq!(header[10], "tau.r_shoulder_pan_joint");
        assert_eq!(header[15], "dq.r_shoulder_pan_joint");
        assert_eq!(header[24], "dqd.r_wrist_roll_joint");
        assert_eq!(a.lines().count(), 21);
        assert_eq!(a, run("b.csv", "5"), "same seed, same bytes");
        assert_ne!(a, run("c.csv", "6"));
    }

    #[test]
    fn babble_with_payload_on_the_second_arm() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.csv");
        bin()
            .args(["babble", "--model"])
            .arg(common::data("two_link_arm.xml"))
            .args(["--samples", "5", "--payload-kg", "0.3", "--out"])
            .arg(&p)
            .assert()
            .success();
        let s = std::fs::read_to_string(p).unwrap();
        assert!(s.starts_with("q.shoulder,q.elbow,qd.shoulder"), "{s}");
    }

    #[test]
    fn missing_model_is_one_clear_line_and_exit_2() {
        fails_with_one_line(
            &common::root(),
            &["model", "info", "no/such/model.xml"],
            &["no/such/model.xml"],
        );
        fails_with_one_line(
            &common::root(),
            &[
                "babble",
                "--model",
                "no/such/model.xml",
                "--samples",
                "3",
                "--out",
                "/tmp/x.csv",
            ],
            &["cannot read MJCF"],
        );
    }

    #[test]
    fn malformed_models_are_one_clear_line_and_exit_2() {
        let t = common::data("truncated.xml");
        fails_with_one_line(
            &common::root(),
            &["model", "info", t.to_str().unwrap()],
            &["cannot load MJCF"],
        );
        let u = common::data("unknown_attribute.xml");
        fails_with_one_line(
            &common::root(),
            &["model", "info", u.to_str().unwrap()],
            &["stiffnes"],
        );
    }

    #[test]
    fn model_without_actuators_is_one_clear_line_and_exit_2() {
        let n = common::data("no_actuators.xml");
        fails_with_one_line(
            &common::root(),
            &["model", "info", n.to_str().unwrap()],
            &["no motor actuators"],
        );
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.csv");
        fails_with_one_line(
            &common::root(),
            &[
                "babble",
                "--model",
                n.to_str().unwrap(),
                "--samples",
                "3",
                "--out",
                out.to_str().unwrap(),
            ],
            &["no motor actuators"],
        );
        assert!(!out.exists());
    }

    #[test]
    fn bad_flags_are_one_clear_line_and_exit_2() {
        let pr2 = common::pr2();
        let m = pr2.to_str().unwrap();
        fails_with_one_line(
            &common::root(),
            &[
                "babble",
                "--model",
                m,
                "--samples",
                "many",
                "--out",
                "/tmp/x.csv",
            ],
            &["--samples"],
        );
        // (src/cli/mod.rs prints only clap's first line, which for a missing flag does not name it.)
        fails_with_one_line(
            &common::root(),
            &["babble", "--model", m, "--out", "/tmp/x.csv"],
            &["required"],
        );
        fails_with_one_line(
            &common::root(),
            &[
                "babble",
                "--model",
                m,
                "--samples",
                "3",
                "--out",
                "/tmp/x.csv",
                "--bogus",
            ],
            &["--bogus"],
        );
        fails_with_one_line(
            &common::root(),
            &[
                "babble",
                "--model",
                m,
                "--samples",
                "0",
                "--out",
                "/tmp/x.csv",
            ],
            &["--samples"],
        );
        fails_with_one_line(
            &common::root(),
            &[
                "babble",
                "--model",
                m,
                "--samples",
                "2",
                "--payload-kg",
                "5",
                "--out",
                "/tmp/x.csv",
            ],
            &["payload"],
        );
        fails_with_one_line(
            &common::root(),
            &[
                "babble",
                "--model",
                m,
                "--samples",
                "2",
                "--control-period-s",
                "0.0005",
                "--out",
                "/tmp/x.csv",
            ],
            &["control_period_s"],
        );
    }
}

/// `fit` and `predict` (issue 3, item 4).
mod fit {
    use crate::common::{self, bin};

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
