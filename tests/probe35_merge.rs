//! `merge` never reports a grid complete that it cannot know: the items missing from the grid
//! the shards declare are named, a shard not given is named, an unreadable cell file is an item
//! missing, no declared grid is "grid unknown", and a result outside the declared grid, a
//! damaged `sweep.toml` or shards of different experiments are errors.

use std::path::{Path, PathBuf};

use sensorimotor::experiment::runner::Outcome;
use sensorimotor::experiment::sweep::{self, CellRecord, SweepOptions};
use sensorimotor::experiment::ExperimentError;

use crate::common::{cell_files, fake_spec, registry};
use crate::fake_study::Fake;

/// The fake study over gain=1,2 × control.starts=1,3, seeds 0-2 (12 items), into `out`.
fn opts(out: &Path, shard: Option<(usize, usize)>) -> SweepOptions {
    SweepOptions {
        axes: vec!["gain=1,2".into(), "control.starts=1,3".into()],
        seeds: vec![0, 1, 2],
        jobs: Some(2),
        out: Some(out.to_path_buf()),
        shard,
        progress: sensorimotor::experiment::progress::ProgressMode::Quiet,
        ..SweepOptions::default()
    }
}

/// The three shards of the grid, each in its own directory below `root`.
fn shards(root: &Path) -> Vec<PathBuf> {
    (1..=3)
        .map(|k| {
            let d = root.join(format!("shard-{k}"));
            sweep::sweep(
                &fake_spec(),
                &registry(Fake::default()),
                &opts(&d, Some((k, 3))),
            )
            .unwrap();
            d
        })
        .collect()
}

/// The (cell, seed) items of a shard's cell files, sorted.
fn items_of(dir: &Path) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = cell_files(dir)
        .iter()
        .map(|p| {
            let r: CellRecord = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            (r.cell, r.seed)
        })
        .collect();
    v.sort();
    v
}

fn merge_text(inputs: &[PathBuf], out: &Path) -> (Outcome, String) {
    let mut buf = Vec::new();
    let o = sweep::merge_command(inputs, out, &mut buf).unwrap();
    (o, String::from_utf8(buf).unwrap())
}

#[test]
fn merge_names_the_items_and_the_shard_missing_from_the_declared_grid() {
    let d = tempfile::tempdir().unwrap();
    let s = shards(d.path());
    let (o, text) = merge_text(&s, &d.path().join("all"));
    assert_eq!(o, Outcome::Pass, "{text}");
    assert!(
        text.contains("complete: every item of the grid (12)"),
        "{text}"
    );
    let inputs = [s[0].clone(), s[2].clone()];
    let out = d.path().join("some");
    let r = sweep::merge(&inputs, &out).unwrap();
    let mut missing = r.missing.clone().expect("the grid is declared");
    missing.sort();
    assert_eq!(
        missing,
        items_of(&s[1]),
        "exactly shard 2's items are missing"
    );
    assert_eq!(r.shards_missing, vec!["2/3".to_string()]);
    assert!(!r.complete());
    let (o, text) = merge_text(&inputs, &d.path().join("some2"));
    assert_eq!(o, Outcome::Fail);
    assert!(
        text.contains("incomplete: 4 of the grid's 12 items missing")
            && text.contains("shard(s) 2/3 of the sweep not among the inputs"),
        "{text}"
    );
    for (cell, _) in items_of(&s[1]) {
        assert!(
            text.contains(&format!("    {cell}: seeds [")),
            "{cell}: {text}"
        );
    }
    // merge.toml lists every missing item.
    let meta: toml::Table = std::fs::read_to_string(out.join("merge.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(meta["missing"].as_array().unwrap().len(), 4, "{meta}");
}

#[test]
fn an_unreadable_cell_file_is_a_missing_item_named_by_the_merge() {
    let d = tempfile::tempdir().unwrap();
    let s = shards(d.path());
    let victim = cell_files(&s[1])[0].clone();
    let rec: CellRecord = serde_json::from_str(&std::fs::read_to_string(&victim).unwrap()).unwrap();
    let bytes = std::fs::read(&victim).unwrap();
    std::fs::write(&victim, &bytes[..bytes.len() / 2]).unwrap();
    let out = d.path().join("m");
    let r = sweep::merge(&s, &out).unwrap();
    assert_eq!(r.missing, Some(vec![(rec.cell.clone(), rec.seed)]));
    assert_eq!(r.unreadable.len(), 1);
    assert_eq!(r.unreadable[0].0, victim);
    let (o, text) = merge_text(&s, &d.path().join("m2"));
    assert_eq!(o, Outcome::Fail, "{text}");
    assert!(
        text.contains("incomplete: 1 of the grid's 12 items missing")
            && text.contains("unreadable cell file")
            && text.contains(&victim.display().to_string()),
        "{text}"
    );
    // The shard's sweep recomputes the item; then the merge is complete.
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &opts(&s[1], Some((2, 3))),
    )
    .unwrap();
    let (o, text) = merge_text(&s, &d.path().join("m3"));
    assert_eq!(o, Outcome::Pass, "{text}");
}

#[test]
fn shards_without_a_declared_grid_are_never_reported_complete() {
    let d = tempfile::tempdir().unwrap();
    let s = shards(d.path());
    for dir in &s {
        std::fs::remove_file(dir.join("sweep.toml")).unwrap();
    }
    let r = sweep::merge(&s, &d.path().join("m")).unwrap();
    assert_eq!(r.missing, None);
    assert!(!r.complete());
    let (o, text) = merge_text(&s, &d.path().join("m2"));
    assert_eq!(o, Outcome::Fail, "{text}");
    assert!(
        text.contains("grid unknown") && !text.contains("complete:"),
        "{text}"
    );
}

#[test]
fn a_result_outside_the_declared_grid_or_a_damaged_sweep_toml_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let s = shards(d.path());
    // A cell file of another sweep of the same experiment (gain = 5) copied into a shard.
    let other = d.path().join("other");
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &SweepOptions {
            axes: vec!["gain=5".into(), "control.starts=1,3".into()],
            ..opts(&other, None)
        },
    )
    .unwrap();
    let stray = cell_files(&other)[0].clone();
    let copy = s[0].join("cells").join(stray.file_name().unwrap());
    std::fs::copy(&stray, &copy).unwrap();
    let e = sweep::merge(&s, &d.path().join("m")).unwrap_err();
    assert!(
        matches!(e, ExperimentError::MergeOutsideGrid { ref path, .. } if *path == copy),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("gain=5") && msg.contains("not an item of the grid"),
        "{msg}"
    );
    assert!(!d.path().join("m").exists(), "nothing is written");
    std::fs::remove_file(&copy).unwrap();
    // A sweep.toml cut short, one whose counts disagree with its axes, one of another
    // experiment: errors naming the file.
    let meta = s[1].join("sweep.toml");
    let pristine = std::fs::read_to_string(&meta).unwrap();
    std::fs::write(&meta, &pristine[..pristine.len() / 3]).unwrap();
    let e = sweep::merge(&s, &d.path().join("m")).unwrap_err();
    assert!(
        matches!(e, ExperimentError::BadShardMeta { ref path, .. } if *path == meta),
        "{e}"
    );
    std::fs::write(
        &meta,
        pristine.replace("total_items = 12", "total_items = 8"),
    )
    .unwrap();
    let e = sweep::merge(&s[1..], &d.path().join("m")).unwrap_err();
    assert!(e.to_string().contains("total_items = 8"), "{e}");
    std::fs::write(
        &meta,
        pristine.replace("experiment = \"fake\"", "experiment = \"other\""),
    )
    .unwrap();
    let e = sweep::merge(&s, &d.path().join("m")).unwrap_err();
    assert!(
        matches!(e, ExperimentError::MixedShards { .. }) && e.to_string().contains("experiment"),
        "{e}"
    );
}

#[test]
fn an_input_that_is_no_sweep_directory_or_holds_nothing_is_an_error_naming_it() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let missing = p.join("nope");
    let e = sweep::merge(std::slice::from_ref(&missing), &p.join("m")).unwrap_err();
    assert!(
        matches!(e, ExperimentError::NotAShard { ref input, .. } if *input == missing)
            && e.to_string().contains("does not exist"),
        "{e}"
    );
    std::fs::create_dir_all(p.join("other")).unwrap();
    let file = p.join("other/notes.txt");
    std::fs::write(&file, "x").unwrap();
    let e = sweep::merge(std::slice::from_ref(&file), &p.join("m")).unwrap_err();
    assert!(e.to_string().contains("has no cells/ folder"), "{e}");
    let empty = p.join("empty");
    std::fs::create_dir_all(empty.join("cells")).unwrap();
    let e = sweep::merge(std::slice::from_ref(&empty), &p.join("m")).unwrap_err();
    assert!(e.to_string().contains("nothing to merge"), "{e}");
    assert!(!p.join("m").exists(), "nothing is written");
    // A shard that has not started (a sweep.toml, no cell yet) is no error: its items are
    // missing.
    let s = shards(p);
    for f in cell_files(&s[2]) {
        std::fs::remove_file(f).unwrap();
    }
    let r = sweep::merge(&s, &p.join("m")).unwrap();
    assert_eq!(r.missing.unwrap().len(), 4);
}
