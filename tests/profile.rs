//! `--profile paper`: every setting of the README's "Where we differ from the paper" table back
//! to the paper's choice, below `--set`, and only where the study runs the part it sets.

use sensorimotor::experiment::profile::Profile;

use crate::common;

/// `run <experiment> --print-spec` with `args`, parsed: the resolved `[params]`.
fn resolved(experiment: &str, args: &[&str]) -> toml::Table {
    let out = common::bin()
        .current_dir(common::root())
        .args(["run", experiment, "--print-spec"])
        .args(args)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{args:?}: {out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    let spec: toml::Table = text.parse().unwrap_or_else(|e| panic!("{e}\n{text}"));
    spec["params"].as_table().unwrap().clone()
}

fn at<'a>(params: &'a toml::Table, key: &str) -> &'a toml::Value {
    let mut v = params.get(key.split('.').next().unwrap()).unwrap();
    for part in key.split('.').skip(1) {
        v = v
            .get(part)
            .unwrap_or_else(|| panic!("no `{key}` in {params:?}"));
    }
    v
}

/// The backquoted keys of the first column of the README's "Where we differ" table.
fn readme_difference_keys() -> Vec<String> {
    let readme = std::fs::read_to_string(common::root().join("README.md")).unwrap();
    let section = readme
        .split("## Where we differ from the paper")
        .nth(1)
        .expect("README has the section")
        .split("\n## ")
        .next()
        .unwrap();
    let mut keys = Vec::new();
    for row in section.lines().filter(|l| l.starts_with("| `")) {
        let first = row.split('|').nth(1).unwrap();
        for (i, part) in first.split('`').enumerate() {
            if i % 2 == 1 {
                keys.push(part.to_string());
            }
        }
    }
    keys
}

#[test]
fn the_paper_profile_covers_every_row_of_where_we_differ() {
    let keys = readme_difference_keys();
    assert!(keys.len() >= 8, "{keys:?}");
    let set: Vec<&str> = Profile::Paper.settings().iter().map(|(k, _)| *k).collect();
    for k in &keys {
        assert!(
            set.contains(&k.as_str()),
            "README row `{k}` is not in the paper profile"
        );
    }
    // planning_light runs every part: each setting lands there with the paper's value.
    let paper = resolved("planning_light", &["--profile", "paper"]);
    let ours = resolved("planning_light", &[]);
    for (key, value) in Profile::Paper.settings() {
        let want = sensorimotor::experiment::overrides::parse_value(value);
        assert_eq!(at(&paper, key), &want, "{key}");
        assert_ne!(at(&ours, key), &want, "{key}: ours is the paper's already");
    }
    assert_eq!(resolved("planning_light", &["--profile", "ours"]), ours);
}

#[test]
fn a_set_wins_over_the_profile_and_parts_a_study_does_not_run_keep_their_defaults() {
    let p = resolved(
        "learning",
        &[
            "--profile",
            "paper",
            "--set",
            "agent.select.cost=\"expected\"",
        ],
    );
    assert_eq!(at(&p, "agent.select.cost").as_str(), Some("expected"));
    assert_eq!(at(&p, "arm.env.babble_draw").as_str(), Some("uniform"));
    // The learning study makes no planned moves: the planner's settings stay (changing them
    // would be refused as having no effect).
    assert_eq!(
        at(&p, "agent.planner.select.cost").as_str(),
        Some("expected")
    );
}

#[test]
fn an_unknown_profile_is_refused_with_the_profiles_named() {
    let d = tempfile::tempdir().unwrap();
    common::fails_with_one_line(
        d.path(),
        &["run", "learning", "--profile", "papers", "--print-spec"],
        &["--profile", "papers", "`ours`, `paper`"],
    );
}

#[test]
fn the_committed_paper_profile_baseline_was_run_under_the_paper_profile() {
    let dir = common::root().join("results/paper-profile");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        if !e.path().is_dir() || e.file_name().to_string_lossy().starts_with('.') {
            continue;
        }
        n += 1;
        let text = std::fs::read_to_string(e.path().join("spec.resolved.toml")).unwrap();
        let spec: toml::Table = text.parse().unwrap();
        let params = spec["params"].as_table().unwrap();
        assert_eq!(
            at(params, "agent.select.cost").as_str(),
            Some("mean"),
            "{e:?}"
        );
        assert_eq!(
            at(params, "agent.select.extra_starts")
                .as_array()
                .map(Vec::len),
            Some(0),
            "{e:?}"
        );
        if params.get("arm").is_some() {
            assert_eq!(
                at(params, "arm.env.babble_draw").as_str(),
                Some("uniform"),
                "{e:?}"
            );
        }
    }
    assert!(
        n >= 6,
        "every experiment has a paper-profile baseline ({n} found)"
    );
}
