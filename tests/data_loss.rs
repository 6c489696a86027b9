//! No data lost: no command's output directory may contain one of its inputs or the baseline it
//! replaces, and no write replaces what is not a plain file.

use crate::probe_util::{fails_in, scratch, write};

#[test]
fn check_refuses_run_directories_inside_or_around_the_baseline() {
    let d = scratch();
    let p = d.path();
    let base = p.join("B");
    std::fs::create_dir_all(base.join("learning/earlier-run")).unwrap();
    write(&base.join("learning"), "metrics.csv", "seed,x\n0,1\n");
    for (update, out) in [
        (true, "B"),
        (true, "B/runs"),
        (false, "B"),
        (false, "B/learning"),
        (true, "."),
        (true, "experiments"),
    ] {
        let mut args = vec![
            "check",
            "--baseline",
            "B",
            "--out",
            out,
            "--only",
            "learning",
        ];
        if update {
            args.push("--update");
        }
        fails_in(p, &args, &["check --out", "overlaps"]);
    }
    // Nothing in the baseline moved.
    assert!(base.join("learning/earlier-run").is_dir());
    assert!(base.join("learning/metrics.csv").is_file());
    assert_eq!(std::fs::read_dir(&base).unwrap().count(), 1);
}

#[test]
fn a_sweep_never_writes_into_or_around_the_specs() {
    let d = scratch();
    let p = d.path();
    // (`experiments` is a link into the crate here: `.` does not contain the specs themselves.)
    for out in ["experiments", "experiments/sw"] {
        fails_in(
            p,
            &[
                "sweep",
                "learning",
                "--seeds",
                "0",
                "--set",
                "targets.count=1,2",
                "--out",
                out,
            ],
            &["sweep --out", "overlaps --experiments"],
        );
    }
    assert!(!p.join("experiments/sweep.toml").exists());
}

#[test]
fn a_write_never_replaces_a_device_or_fifo_and_names_a_file_in_the_way() {
    let d = scratch();
    let p = d.path();
    let pr2 = crate::common::pr2();
    let m = pr2.to_str().unwrap();
    // A FIFO as --out is written through, not replaced by a plain file.
    let fifo = p.join("pipe");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let f2 = fifo.clone();
    let reader = std::thread::spawn(move || std::fs::read_to_string(f2).unwrap());
    let (code, _, err) = crate::probe_util::run_in(
        p,
        &[
            "babble",
            "--model",
            m,
            "--samples",
            "2",
            "--out",
            fifo.to_str().unwrap(),
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    let text = reader.join().unwrap();
    assert!(text.starts_with("q."), "{text}");
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    // A parent that is a file is named as the cause.
    let f = write(p, "file.csv", "a,b\n1,2\n");
    fails_in(
        p,
        &[
            "babble",
            "--model",
            m,
            "--samples",
            "2",
            "--out",
            &format!("{f}/x.csv"),
        ],
        &["file.csv is a file, not a directory"],
    );
    // A directory as --out is refused (it would be replaced).
    std::fs::create_dir(p.join("dir")).unwrap();
    fails_in(
        p,
        &["babble", "--model", m, "--samples", "2", "--out", "dir"],
        &["dir", "is a directory"],
    );
    assert!(p.join("dir").is_dir());
}

#[test]
fn two_specs_of_one_name_are_refused_wherever_specs_are_listed() {
    let d = scratch();
    let p = d.path();
    let exps = p.join("exps");
    std::fs::create_dir_all(&exps).unwrap();
    let body = std::fs::read_to_string(p.join("experiments/optimisation.toml")).unwrap();
    write(&exps, "a.toml", &body);
    write(&exps, "b.toml", &body);
    let needles = [
        "a.toml",
        "b.toml",
        "`optimisation` is also the name of",
        "rename one",
    ];
    fails_in(p, &["list", "--experiments", "exps"], &needles);
    fails_in(
        p,
        &[
            "check",
            "--update",
            "--experiments",
            "exps",
            "--baseline",
            "bl",
            "--out",
            "r",
        ],
        &needles,
    );
    fails_in(
        p,
        &[
            "check",
            "--experiments",
            "exps",
            "--baseline",
            "bl",
            "--out",
            "r",
        ],
        &needles,
    );
    fails_in(
        p,
        &["run", "all", "--experiments", "exps", "--out", "r"],
        &needles,
    );
    // Named one by one, too.
    fails_in(
        p,
        &[
            "check",
            "--only",
            "exps/a.toml",
            "--only",
            "exps/b.toml",
            "--baseline",
            "bl",
            "--out",
            "r",
        ],
        &needles,
    );
    assert!(
        !p.join("bl").exists() && !p.join("r").exists(),
        "nothing written"
    );
}
