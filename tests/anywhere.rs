//! Runs from any folder: the named experiments and the PR2 model ship in the binary; a spec
//! file's relative paths resolve against its experiment root, command-line paths against the
//! working directory; a missing experiments folder is exit 2.

use std::path::Path;

use crate::common::{bin, data, fails_with_one_line, pr2, root};

/// The binary run in `dir` (a folder outside the repository) with its own cache folder, so the
/// shipped tree is written where the test can see it.
fn outside(dir: &Path, cache: &Path, args: &[&str]) -> std::process::Output {
    bin()
        .current_dir(dir)
        .env("XDG_CACHE_HOME", cache)
        .args(args)
        .output()
        .unwrap()
}

/// The one input file a run read, from its `provenance.toml`: (path, sha256).
fn input_of(run_root: &Path) -> (String, String) {
    let exp = std::fs::read_dir(run_root)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let run = std::fs::read_dir(&exp)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let prov: toml::Table = std::fs::read_to_string(run.join("provenance.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let inputs = prov["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 1, "{prov}");
    (
        inputs[0]["path"].as_str().unwrap().to_string(),
        inputs[0]["sha256"].as_str().unwrap().to_string(),
    )
}

/// The cheap learning run of these tests (one seed, one target, no true-model reference).
const CHEAP: [&str; 7] = [
    "--seed",
    "0",
    "--true-model",
    "false",
    "--set",
    "targets.count=1",
    "--quiet",
];

#[test]
fn named_experiments_and_the_pr2_model_work_outside_the_repository() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    let work = d.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    assert!(!work.join("experiments").exists());
    let out = outside(&work, &cache, &["list"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    for name in [
        "learning",
        "optimisation",
        "relevance",
        "adaptation",
        "planning",
    ] {
        assert!(stdout.contains(&format!("{name}  (")), "{stdout}");
    }
    assert!(stderr.contains("shipped"), "the note says where: {stderr}");
    // The shipped tree, as the repository lays it out, byte for byte.
    let shipped: Vec<_> = std::fs::read_dir(cache.join("sensorimotor"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(shipped.len(), 1, "{shipped:?}");
    let tree = &shipped[0];
    assert_eq!(
        std::fs::read(tree.join("models/pr2_right_arm.xml")).unwrap(),
        std::fs::read(pr2()).unwrap()
    );
    assert_eq!(
        std::fs::read(tree.join("experiments/learning.toml")).unwrap(),
        std::fs::read(root().join("experiments/learning.toml")).unwrap()
    );
    // A named experiment runs there, on the shipped PR2 model.
    let mut args = vec!["run", "learning", "--out", "runs"];
    args.extend_from_slice(&CHEAP);
    let out = outside(&work, &cache, &args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("C3"));
    // Recorded by its path in the shipped tree (the experiment root) and its contents.
    let (path, sha) = input_of(&work.join("runs"));
    assert_eq!(path, "models/pr2_right_arm.xml");
    assert_eq!(sha, sensorimotor::util::sha256_file(&pr2()).unwrap());
}

#[test]
fn a_spec_files_paths_resolve_against_it_and_command_line_paths_against_the_working_directory() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    // A spec in a folder of its own naming a model beside it, run by absolute path from another.
    let specs = d.path().join("mine");
    std::fs::create_dir_all(specs.join("arms")).unwrap();
    std::fs::copy(data("light_two_link.xml"), specs.join("arms/light.xml")).unwrap();
    let text = std::fs::read_to_string(root().join("experiments/learning.toml"))
        .unwrap()
        .replace("models/pr2_right_arm.xml", "arms/light.xml");
    std::fs::write(specs.join("mine.toml"), text).unwrap();
    let work = d.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    let spec = specs.join("mine.toml").display().to_string();
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec!["run", spec.as_str(), "--out", out];
        args.extend_from_slice(&CHEAP);
        args.extend_from_slice(extra);
        let o = outside(&work, &cache, &args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        input_of(&work.join(out))
    };
    // Inputs inside the experiment root are recorded relative to it, others by absolute path.
    let light = sensorimotor::util::sha256_file(&data("light_two_link.xml")).unwrap();
    assert_eq!(
        run("runs1", &[]),
        ("arms/light.xml".to_string(), light.clone())
    );
    // `--set arm.model=...` is a command-line path: relative to the working directory.
    std::fs::copy(data("light_two_link.xml"), work.join("here.xml")).unwrap();
    let (read, _) = run("runs2", &["--set", "arm.model=here.xml"]);
    assert_eq!(
        Path::new(&read),
        sensorimotor::util::canonical_path(&work.join("here.xml"))
    );
    // The repository's own spec by absolute path, from elsewhere: its `models/...` is the
    // repository's (the folder above `experiments/`).
    let repo_spec = root()
        .join("experiments/learning.toml")
        .display()
        .to_string();
    let mut args = vec!["run", repo_spec.as_str(), "--out", "runs3"];
    args.extend_from_slice(&CHEAP);
    let o = outside(&work, &cache, &args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The repository is the root: its models/, not the working directory's (there is none).
    assert_eq!(
        input_of(&work.join("runs3")),
        (
            "models/pr2_right_arm.xml".to_string(),
            sensorimotor::util::sha256_file(&pr2()).unwrap()
        )
    );
    assert!(
        !cache.exists(),
        "a spec given by path needs no shipped tree"
    );
}

#[test]
fn a_missing_experiments_folder_is_exit_2_naming_it() {
    let d = tempfile::tempdir().unwrap();
    for args in [
        &["list", "--experiments", "nowhere"][..],
        &["run", "learning", "--experiments", "nowhere"][..],
        &["sweep", "learning", "--experiments", "nowhere"][..],
    ] {
        fails_with_one_line(
            d.path(),
            args,
            &[
                "experiments folder nowhere does not exist",
                "--experiments DIR",
            ],
        );
    }
}
