//! The `model info` / `babble` / `fit` / `predict` commands.

/// `sensorimotor model info` and `sensorimotor babble` (owned by the foundation work).
mod babble {
    use assert_cmd::Command;

    use crate::common;

    fn bin() -> Command {
        Command::cargo_bin("sensorimotor").expect("binary built")
    }

    /// Runs the binary, expects exit code 2 and one clear line on stderr (no panic, no backtrace).
    fn fails_with_one_line(args: &[&str], needle: &str) {
        let out = bin().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        let lines: Vec<&str> = err
            .lines()
            .filter(|l| !l.starts_with("For more information"))
            .collect();
        assert_eq!(lines.len(), 1, "{args:?}: stderr was {err:?}");
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
        assert!(!common::root().join("MUJOCO_LOG.TXT").exists());
    }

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
        // Upper-arm roll and elbow flex are welded in the PR2 model: not joints at all.
        assert!(
            !s.contains("r_elbow_flex_joint") && !s.contains("uncontrolled"),
            "{s}"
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
        fails_with_one_line(&["model", "info", "no/such/model.xml"], "no/such/model.xml");
        fails_with_one_line(
            &[
                "babble",
                "--model",
                "no/such/model.xml",
                "--samples",
                "3",
                "--out",
                "/tmp/x.csv",
            ],
            "cannot read MJCF",
        );
    }

    #[test]
    fn malformed_models_are_one_clear_line_and_exit_2() {
        let t = common::data("truncated.xml");
        fails_with_one_line(&["model", "info", t.to_str().unwrap()], "cannot load MJCF");
        let u = common::data("unknown_attribute.xml");
        fails_with_one_line(&["model", "info", u.to_str().unwrap()], "stiffnes");
    }

    #[test]
    fn model_without_actuators_is_one_clear_line_and_exit_2() {
        let n = common::data("no_actuators.xml");
        fails_with_one_line(
            &["model", "info", n.to_str().unwrap()],
            "no motor actuators",
        );
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.csv");
        fails_with_one_line(
            &[
                "babble",
                "--model",
                n.to_str().unwrap(),
                "--samples",
                "3",
                "--out",
                out.to_str().unwrap(),
            ],
            "no motor actuators",
        );
        assert!(!out.exists());
    }

    #[test]
    fn bad_flags_are_one_clear_line_and_exit_2() {
        let pr2 = common::pr2();
        let m = pr2.to_str().unwrap();
        fails_with_one_line(
            &[
                "babble",
                "--model",
                m,
                "--samples",
                "many",
                "--out",
                "/tmp/x.csv",
            ],
            "--samples",
        );
        // (src/cli/mod.rs prints only clap's first line, which for a missing flag does not name it.)
        fails_with_one_line(&["babble", "--model", m, "--out", "/tmp/x.csv"], "required");
        fails_with_one_line(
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
            "--bogus",
        );
        fails_with_one_line(
            &[
                "babble",
                "--model",
                m,
                "--samples",
                "0",
                "--out",
                "/tmp/x.csv",
            ],
            "--samples",
        );
        fails_with_one_line(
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
            "payload",
        );
        fails_with_one_line(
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
            "control_period_s",
        );
    }
}
